"""Commands of the MuJoCo engine: ``compare-engines`` (sim-to-sim report) and ``render``."""

from __future__ import annotations

import enum
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pandas as pd
import typer

from platoonlab.cli.common import (
    ControllersOpt,
    DpiOpt,
    EnsembleOpt,
    FigureFormat,
    FigureFormatOpt,
    ForceOpt,
    OutOpt,
    console,
    exit_if_diverged,
    load_world,
    out_dir,
    print_frame,
    status,
)  # fmt: skip
from platoonlab.cli.verdict_print import print_verdict
from platoonlab.engine import get_engine
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_dir
from platoonlab.metrics.engines import ENGINES, build_comparison
from platoonlab.pipeline import run_keeping_divergence
from platoonlab.report.compare import write_comparison_figures, write_comparison_page
from platoonlab.report.figstyle import DPI, check_format
from platoonlab.report.verdict import claims_frame, verdict_section
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import load_scenario


def _json_safe(obj: Any) -> Any:
    """NaN (e.g. no sample near a bump) becomes JSON null."""
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def run_both(
    world: CompiledScenario, controllers: list[str], update: Callable[[str], None] | None = None
) -> tuple[dict[tuple[str, str], RunResult], dict[tuple[str, str], dict[str, Any]]]:
    """Run each controller on both engines; a diverged run keeps its samples up to then.

    Parameters
    ----------
    world : CompiledScenario
        The scenario to run.
    controllers : list of str
        Controller labels of the scenario, each run on the embedded and the MuJoCo engine.
    update : callable, optional
        Called with a status line before each run (``update`` of :func:`status`).

    Returns
    -------
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> the run; a diverged run is cut at its divergence.
    info : dict of (str, str) to dict
        ``(engine, controller)`` -> ``wall_s`` (s), ``simulated_s`` (s),
        ``real_time_factor`` (simulated over wall time, None for a zero wall time),
        ``diverged`` (the divergence message, or None) and ``diverged_at_s`` (the time of
        the divergence, s, or None).

    Raises
    ------
    SimulationDiverged
        When a run diverged before its second sample (nothing to report).
    """
    results: dict[tuple[str, str], RunResult] = {}
    info: dict[tuple[str, str], dict[str, Any]] = {}
    for eng in ENGINES:
        get_engine(eng)
        for c in controllers:
            if update is not None:
                update(f"running {world.scenario.name} with {c} ({eng})")
            t0 = time.perf_counter()
            res, err = run_keeping_divergence(world, world.controller(c), eng)
            diverged = None if err is None else str(err)
            if err is not None and res.t.size < 2:
                raise err
            wall = time.perf_counter() - t0
            results[(eng, c)] = res
            info[(eng, c)] = {"wall_s": wall, "simulated_s": float(res.t[-1]),
                              "real_time_factor": float(res.t[-1]) / wall if wall > 0 else None,
                              "diverged": diverged,
                              "diverged_at_s": None if err is None else float(err.time)}  # fmt: skip
    return results, info


def engine_answers(world: CompiledScenario, names: list[str], results: dict[tuple[str, str], RunResult],
                   info: dict[tuple[str, str], dict[str, Any]], ensemble: int | None,
                   update: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """The sensitivity probe, replicas and claims of each engine's runs (docs/model.md §12).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    names : list of str
        The controllers compared.
    results, info : dict
        As returned by :func:`run_both`.
    ensemble : int or None
        Replicas per engine and controller (``--ensemble N``); None: the scenario's.
    update : callable, optional
        Called with a status line.

    Returns
    -------
    dict of str to Study
        Engine → :class:`platoonlab.ensemble.study.Study`.
    """
    from platoonlab.ensemble.study import study

    out = {}
    for eng in ENGINES:
        records = {c: {"status": "diverged" if info[(eng, c)]["diverged"] else "completed",
                       "time_s": info[(eng, c)]["diverged_at_s"]} for c in names}  # fmt: skip
        out[eng] = study(world, {c: results[(eng, c)] for c in names}, records, eng, ensemble, update)
    return out


def compare_engines(spec: str, controllers: list[str] | None, out: Path, *, figure_format: str = "png",
                    dpi: float | None = None, ensemble: int | None = None) -> dict[str, Any]:  # fmt: skip
    """Run a scenario on both engines and write the sim-to-sim report to ``out``.

    Prints Tables I and II and the contact table, then writes, replacing ``out``
    atomically: ``compare.json``, the tables as CSV, ``contact.csv``, ``runs.csv``,
    ``timeseries.parquet``, ``figures/`` and ``report.html``.

    Parameters
    ----------
    spec : str
        A scenario TOML file or built-in name.
    controllers : list of str or None
        Controllers to run; None or empty: the scenario's own.
    out : Path
        Output folder.
    figure_format : {"png", "svg", "pdf"}
        File format of the figures.
    dpi : float, optional
        Raster resolution (dots per inch); None: :data:`platoonlab.report.figstyle.DPI`.
    ensemble : int, optional
        Replicas per engine and controller (docs/model.md §12.2); None: the scenario's
        ``[ensemble]`` size, 1 without one.

    Returns
    -------
    dict
        The content of ``compare.json``: ``scenario``, ``status`` (``"completed"`` or
        ``"diverged"``), ``controllers``, ``runs`` (one row per engine and controller,
        as ``info`` of :func:`run_both`), ``metrics`` (``"<engine>/<controller>"`` ->
        :func:`platoonlab.metrics.summarize`), ``answers`` (engine -> its ``ensemble``,
        ``claims`` and ``sensitivity``), ``contact`` and ``notes``.
    """
    from platoonlab.engine.mjcf import lateral_mu_mismatch

    dpi = DPI if dpi is None else dpi
    check_format(figure_format, dpi)
    world = load_world(spec)
    names = list(controllers) if controllers else list(world.scenario.controllers)
    for n in names:
        world.controller(n)  # validates the names before running anything
    with status(f"running {world.scenario.name} on both engines…") as update:
        results, info = run_both(world, names, update)
        cmp = build_comparison(world, names, results, info)
        answers = engine_answers(world, names, results, info, ensemble, update)
    metrics, tables, contact, flags = cmp["metrics"], cmp["tables"], cmp["contact"], cmp["flags"]
    claims = {eng: claims_frame(st.claims) for eng, st in answers.items()}
    for eng, st in answers.items():
        print_verdict(claims[eng], st.as_dict(), f" on {eng}")
    for line in cmp["warnings"]:
        console.print(line, style="yellow", markup=False, soft_wrap=True, highlight=False)
    marked = {col: f"{col} [{flag}]" for col, flag in flags.items()}
    print_frame(tables["table1_tracking"].rename(columns=marked),
                "Table I — RMS tracking error (m), embedded vs MuJoCo")
    print_frame(tables["table2_gap"].rename(columns=marked),
                "Table II — RMS gap error along the path (m), embedded vs MuJoCo")
    short = {"controller": "ctrl", "lateral_slip_rms": "lat rms", "lateral_slip_max": "lat max",
             "wheel_slip_rms": "wheel rms", "wheel_slip_max": "wheel max", "pitch_max_deg": "pitch max",
             "bump_speed_transient": "bump |v-v_c|", "lost_at_s": "lost at", "flipped_at_s": "flipped at"}
    print_frame(contact.rename(columns=short),
                "MuJoCo contact physics: slip (m/s), pitch (deg), bump transient |v − v_c| (m/s), times (s)")
    info_rows = [dict(engine=e, controller=c, **v, status=cmp["status"][(e, c)])
                 for (e, c), v in info.items()]  # fmt: skip
    mism = lateral_mu_mismatch(world)
    notes = [
        f"Scenario {world.scenario.name}; the embedded engine is the paper's model (docs/model.md),"
        " MuJoCo adds contact physics.",
        "MuJoCo contact friction is isotropic: lateral friction equals the tile's μ"
        + (f"; it differs from arena.lateral_mu = {world.scenario.arena.lateral_mu:g} on: {', '.join(mism)}."
           if mism else "."),  # fmt: skip
        "A diverged run is reported over the samples before its divergence.",
        *cmp["warnings"],
        f"Near a bump: within arena.bump_window = {world.scenario.arena.bump_window:g} m of a bump's axis,"
        " as in every other report.",
    ]
    report = {
        "scenario": world.scenario.name,
        "status": "diverged" if any(r["diverged"] for r in info_rows) else "completed",
        "controllers": names,
        "runs": info_rows,
        "metrics": {f"{e}/{c}": m for (e, c), m in metrics.items()},
        "answers": {eng: st.as_dict() for eng, st in answers.items()},
        "contact": contact.to_dict("records"),
        "notes": notes,
    }
    runs = cmp["runs"].drop(columns=["diverged_at_s"])
    runs["diverged"] = runs["diverged"].map(lambda d: d or "no")
    with status("writing the report…"), atomic_dir(out) as tmp:
        (tmp / "compare.json").write_text(json.dumps(_json_safe(report), indent=2, allow_nan=False))
        for name, df in tables.items():
            df.to_csv(tmp / f"{name}.csv", index=False)
        contact.to_csv(tmp / "contact.csv", index=False)
        for eng, st in answers.items():
            claims[eng].to_csv(tmp / f"claims_{eng}.csv", index=False)
            if st.config.size > 1:
                st.values_table().to_csv(tmp / f"ensemble_values_{eng}.csv", index=False)
        # The series of every run, a diverged one up to its divergence.
        pd.concat([r.to_frame().assign(engine=e) for (e, _), r in results.items()],
                  ignore_index=True).to_parquet(tmp / "timeseries.parquet", index=False)  # fmt: skip
        pd.DataFrame(info_rows).to_csv(tmp / "runs.csv", index=False)
        figs = write_comparison_figures(world, results, names, tmp / "figures", fmt=figure_format,
                                        dpi=dpi)  # fmt: skip
        title = ("DIVERGED — " if report["status"] == "diverged" else "")
        title += f"{world.scenario.name}: embedded vs MuJoCo"
        write_comparison_page(tmp / "report.html", title, tables,
                              contact, runs, figs, notes,
                              {"scenario": world.scenario.name, "engines": " and ".join(ENGINES),
                               "controllers": ", ".join(names)},
                              flags=flags, stopped=cmp["stopped"], headline=cmp["headline"],
                              lead=[verdict_section(st.as_dict(), claims[eng], f"Verdict on {eng}")
                                    for eng, st in answers.items()])  # fmt: skip
    console.print(f"wrote {out}/ (compare.json, tables CSV, figures, report.html)")
    return report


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


def render_run(run_dir: Path, video: Path, follow: str | None, fps: float, duration: float | None,
               controller: str | None, backend: str, arena: bool = False) -> int:  # fmt: skip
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
    """Add ``compare-engines`` and ``render`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("compare-engines")
    def compare_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: ControllersOpt = None,
        out: OutOpt = None,
        force: ForceOpt = False,
        figure_format: FigureFormatOpt = FigureFormat.png,
        dpi: DpiOpt = None,
        ensemble: EnsembleOpt = None,
    ) -> None:
        """Run a scenario on the embedded and MuJoCo engines and write a sim-to-sim report.

        Exit code 3 when any run diverged (the report is written either way).
        """
        from platoonlab.io import claim_output

        name = Path(scenario).stem if scenario.endswith(".toml") else Path(scenario).name
        target = out_dir(out, f"{name}-compare")
        with claim_output(target, force=force):
            report = compare_engines(scenario, controller, target, figure_format=figure_format, dpi=dpi,
                                     ensemble=ensemble)  # fmt: skip
        runs = report["runs"]
        exit_if_diverged(sum(1 for r in runs if r["diverged"]), len(runs))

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
