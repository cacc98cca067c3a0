"""``render``: a recorded run as a video (MuJoCo offscreen or matplotlib).

``compare-engines`` lives in :mod:`platoonlab.cli.compare_cmds` (its runs in
:mod:`platoonlab.cli.engine_runs`); its functions are
re-exported here for the callers that import them from this module.
"""

from __future__ import annotations

import enum
import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from platoonlab.cli.common import console, status
from platoonlab.errors import ScenarioError

if TYPE_CHECKING:
    from platoonlab.cli.compare_cmds import compare_engines
    from platoonlab.cli.engine_runs import engine_answers, run_engines


class RenderBackend(enum.StrEnum):
    """Renderers of ``render --backend``: auto picks MuJoCo for a MuJoCo run, else matplotlib.

    Each member equals its name as a string.

    Parameters
    ----------
    value : str
        Looks a member up by its value: ``RenderBackend("mujoco")`` is
        ``RenderBackend.mujoco``; any other string raises ValueError.
    names, module, qualname, type, start, boundary
        Arguments of :class:`enum.Enum`'s functional API, which makes a new enum; not
        used with this class, which has its members.
    """

    auto = "auto"
    mujoco = "mujoco"
    matplotlib = "matplotlib"


def render_run(
    run_dir: Path,
    video: Path,
    follow: str | None,
    fps: float,
    duration: float | None,
    controller: str | None,
    backend: str,
    arena: bool = False,
) -> int:
    """Render RUN_DIR's recorded run to ``video``; returns the number of frames.

    Parameters
    ----------
    run_dir : Path
        A run folder written by ``platoonlab run`` or ``paper`` (``scenario.toml`` and
        ``timeseries.parquet``).
    video : Path
        Output file, ``.mp4`` or ``.gif``.
    follow : str or None
        Name of a robot the camera follows; None frames the whole platoon.
    fps : float
        Frames per second of the video (> 0).
    duration : float or None
        Seconds of the run to render (> 0); None: all of it.
    controller : str or None
        Which controller's run of the folder; None: the first one in
        ``timeseries.parquet``.
    backend : {"auto", "mujoco", "matplotlib"}
        Renderer; ``auto`` picks MuJoCo when ``metrics.json`` names the MuJoCo engine,
        matplotlib otherwise.
    arena : bool
        Show the whole arena; not together with ``follow``.

    Returns
    -------
    int
        Number of frames written.
    """
    from platoonlab.engine import render
    from platoonlab.scenario.compile import compile_scenario
    from platoonlab.scenario.load import load_scenario

    run_dir = Path(run_dir)
    scen = run_dir / "scenario.toml"
    if not scen.is_file():
        raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} has no scenario.toml (not a run folder)")
    if fps <= 0:
        raise ScenarioError(f"--fps: must be > 0, got {fps:g}")
    if duration is not None and duration <= 0:
        raise ScenarioError(f"--duration: must be > 0 s, got {duration:g}")
    why = "--backend"
    if backend == "auto":
        engine = "embedded"
        mfile = run_dir / "metrics.json"
        if mfile.is_file():
            engine = json.loads(mfile.read_text()).get("engine", "embedded")
        backend = "mujoco" if engine == "mujoco" else "matplotlib"
        why = f"auto: a run of the {engine} engine"
    if backend not in ("mujoco", "matplotlib"):
        raise ScenarioError(f"--backend: unknown {backend!r}, accepted: auto, mujoco, matplotlib")
    world = compile_scenario(*load_scenario(scen, recorded=True))  # the law is not needed
    _, poses = render.load_poses(run_dir, controller)
    if list(poses) != list(world.names):
        raise ScenarioError("RUN_DIR: the robots of timeseries.parquet do not match scenario.toml")
    fn = render.render_mujoco if backend == "mujoco" else render.render_matplotlib
    if backend == "mujoco":
        gl = render.choose_gl_backend()  # before mujoco is imported: it reads MUJOCO_GL once
        import mujoco  # noqa: F401  (a missing extra is reported by the CLI's error handler)

        used = f"MuJoCo offscreen, MUJOCO_GL={gl}"
    else:
        used = "matplotlib"
    if follow and arena:
        raise ScenarioError("--follow, --arena: give one of them, not both")
    view = f"following {follow}" if follow else ("whole arena" if arena else "whole platoon framed")
    with status(f"rendering with {used} ({why}), {view}…"):
        n = fn(world, poses, video, follow=follow, fps=fps, duration=duration, arena=arena)
    console.print(f"wrote {video} ({n} frames at {fps:g} fps; renderer: {used}, chosen by {why}; {view})")
    return n


def register(app: typer.Typer) -> None:
    """Add ``render`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("render")
    def render_cmd(
        run_dir: Annotated[Path, typer.Argument(help="A run folder (platoonlab run/paper output).")],
        video: Annotated[Path, typer.Option("--video", help="Output video: .mp4 or .gif.")],
        follow: Annotated[
            str | None, typer.Option("--follow", help="Robot to follow (default: frame the whole platoon).")
        ] = None,
        arena: Annotated[bool, typer.Option("--arena", help="Show the whole arena instead.")] = False,
        fps: Annotated[float, typer.Option("--fps", help="Frames per second.")] = 30.0,
        duration: Annotated[float | None, typer.Option("--duration", help="Seconds of the run.")] = None,
        controller: Annotated[str | None, typer.Option("--controller", "-c", help="Which run.")] = None,
        backend: Annotated[
            RenderBackend, typer.Option("--backend", help="Renderer; auto: MuJoCo for a MuJoCo run.")
        ] = RenderBackend.auto,
    ) -> None:
        """Render a recorded run: MuJoCo offscreen (EGL/OSMesa) or a matplotlib animation."""
        render_run(run_dir, video, follow, fps, duration, controller, backend, arena)


__all__ = ["RenderBackend", "compare_engines", "engine_answers", "register", "render_run", "run_engines"]
