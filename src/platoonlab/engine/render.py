"""Videos of a recorded run: offscreen MuJoCo rendering, or a matplotlib animation.

Both replay the poses logged in a run folder (``timeseries.parquet``), so they work
for runs of either engine: the MuJoCo renderer places each robot's free joint at the
logged (x, y, θ) on the road (bump height added) and spins the wheels by the logged
speeds, then ``mj_kinematics`` and an offscreen ``mujoco.Renderer`` (EGL, falling back
to OSMesa) draw the frame.
"""

from __future__ import annotations

import ctypes.util
import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from platoonlab.errors import MissingExtra, PlatoonlabError, ScenarioError
from platoonlab.model.terrain import bump_height
from platoonlab.scenario.compile import CompiledScenario


class RenderBackendError(PlatoonlabError):
    """No offscreen OpenGL backend or video writer is available."""


def choose_gl_backend() -> str:
    """Set ``MUJOCO_GL`` (unless the user did): EGL if libEGL is found, else OSMesa."""
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    for backend, lib in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            return backend
    raise RenderBackendError(
        "offscreen rendering needs EGL or OSMesa, neither library was found: install"
        " libegl1 (GPU or Mesa EGL) or libosmesa6, or set MUJOCO_GL"
    )


def _writer(path: Path, fps: float):  # noqa: ANN202
    try:
        import imageio.v2 as imageio
    except ModuleNotFoundError:
        raise MissingExtra("imageio") from None
    suffix = path.suffix.lower()
    if suffix == ".gif":
        # imageio's pillow GIF writer takes the frame duration in milliseconds.
        return imageio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ModuleNotFoundError:
            raise MissingExtra("imageio_ffmpeg") from None
        return imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8)
    raise ScenarioError(f"--video: use a .mp4 or .gif file name, got {path.name!r}")


def load_poses(run_dir: Path, controller: str | None) -> tuple[str, dict[str, pd.DataFrame]]:
    """Per-robot pose tables (t, x, y, theta, v, omega) of one controller's run.

    Parameters
    ----------
    run_dir : Path
        A run folder (written by ``platoonlab run``) with its ``timeseries.parquet``.
    controller : str or None
        The controller whose run to replay; ``None``: the first one in the file.

    Returns
    -------
    (str, dict of str to pandas.DataFrame)
        The controller, and robot name -> its samples sorted by time, with the columns
        ``controller``, ``robot``, ``t`` (s), ``x``, ``y`` (m), ``theta`` (rad),
        ``v`` (m/s) and ``omega`` (rad/s).

    Raises
    ------
    ScenarioError
        When the folder has no ``timeseries.parquet`` or not that controller.
    """
    ts = Path(run_dir) / "timeseries.parquet"
    if not ts.is_file():
        raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} has no timeseries.parquet (not a run folder)")
    df = pd.read_parquet(ts, columns=["controller", "robot", "t", "x", "y", "theta", "v", "omega"])
    ctrls = list(dict.fromkeys(df["controller"]))
    if controller is None:
        controller = ctrls[0]
    elif controller not in ctrls:
        raise ScenarioError(f"--controller: {controller!r} is not in this run; runs: {', '.join(ctrls)}")
    sub = df[df["controller"] == controller]
    robots = list(dict.fromkeys(sub["robot"]))
    return controller, {r: sub[sub["robot"] == r].sort_values("t").reset_index(drop=True) for r in robots}


def platoon_box(
    poses: dict[str, pd.DataFrame], k: int, margin: float = 1.5
) -> tuple[float, float, float, float]:
    """Centre (cx, cy) and half-extents (hx, hy) of the robots at sample ``k``, plus ``margin`` (m).

    Parameters
    ----------
    poses : dict of str to pandas.DataFrame
        Robot name -> pose table (:func:`load_poses`).
    k : int
        Row (sample index) of the pose tables.
    margin : float
        Added to each half-extent (m).

    Returns
    -------
    (float, float, float, float)
        ``(cx, cy, hx, hy)`` in m: the centre of the robots' bounding box and its
        half-widths along x and y plus ``margin``.
    """
    xs = np.array([float(p["x"][k]) for p in poses.values()])
    ys = np.array([float(p["y"][k]) for p in poses.values()])
    cx, cy = (xs.max() + xs.min()) / 2, (ys.max() + ys.min()) / 2
    return cx, cy, np.ptp(xs) / 2 + margin, np.ptp(ys) / 2 + margin


def _frame_indices(t: np.ndarray, fps: float, duration: float | None) -> np.ndarray:
    end = t[-1] if duration is None else min(t[-1], t[0] + duration)
    times = np.arange(t[0], end + 1e-9, 1.0 / fps)
    return np.clip(np.searchsorted(t, times), 0, len(t) - 1)


def render_mujoco(
    world: CompiledScenario,
    poses: dict[str, pd.DataFrame],
    out: Path,
    *,
    follow: str | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    width: int = 960,
    height: int = 540,
    arena: bool = False,
) -> int:
    """Render the replayed run offscreen with MuJoCo; return the number of frames.

    The camera follows ``follow`` (a robot name) from behind; without it, it frames the
    whole platoon at each frame, or the whole arena with ``arena=True``.

    Parameters
    ----------
    world : CompiledScenario
        The run's scenario (arena, bumps, robots), compiled from the run folder's
        ``scenario.toml``.
    poses : dict of str to pandas.DataFrame
        Robot name -> its pose table, as :func:`load_poses` returns it; every robot of
        ``world`` must have one, all on the same time samples.
    out : Path
        The video file: ``.mp4`` (needs ``imageio-ffmpeg``) or ``.gif``.
    follow : str, optional
        Name of the robot the camera follows; ``None``: the whole platoon or arena.
    fps : float
        Frames per second of the video; frames are taken every 1/fps s of simulated
        time (the nearest logged sample at or after it), so the video plays in real time.
    duration : float, optional
        Simulated time (s) rendered from the start of the run; ``None``: all of it.
    width, height : int
        Frame size in pixels.
    arena : bool
        Without ``follow``: frame the whole path (seen from above at 70°) instead of the platoon.

    Returns
    -------
    int
        The number of frames written.

    Raises
    ------
    ScenarioError
        When ``follow`` is not a robot of ``world`` or ``out`` is neither ``.mp4`` nor
        ``.gif``.
    MissingExtra
        When ``imageio`` (or, for ``.mp4``, ``imageio-ffmpeg``) is not installed.
    RenderBackendError
        When no offscreen OpenGL context can be opened (neither EGL nor OSMesa).
    """
    choose_gl_backend()
    import mujoco

    from platoonlab.engine.mujoco_engine import MujocoWorld

    mw = MujocoWorld(world, settle=False)
    m, d = mw.model, mw.data
    names = list(world.names)
    if follow is not None and follow not in names:
        raise ScenarioError(f"--follow: {follow!r} is not a robot; robots: {', '.join(names)}")
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as exc:  # noqa: BLE001 - the GL stack raises many kinds
        raise RenderBackendError(
            f"MuJoCo could not open an offscreen context with MUJOCO_GL={os.environ.get('MUJOCO_GL')}:"
            f" {exc}; install libegl1 or libosmesa6"
        ) from None
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    t = poses[names[0]]["t"].to_numpy()
    idx = _frame_indices(t, fps, duration)
    dt = np.diff(t, prepend=t[0])
    phis = {}
    for r, n in enumerate(names):
        p = poses[n]
        Rw, L = world.robots[r].wheel_radius, world.robots[r].half_track
        v, w = p["v"].to_numpy(), p["omega"].to_numpy()
        phis[n] = (np.cumsum((v + w * L) * dt) / Rw, np.cumsum((v - w * L) * dt) / Rw)
    writer = _writer(Path(out), fps)
    try:
        for k in idx:
            for r, n in enumerate(names):
                p = poses[n]
                x, y, th = float(p["x"][k]), float(p["y"][k]), float(p["theta"][k])
                a = mw.qadr[r]
                h = float(bump_height(np.array(x), np.array(y), world.bumps))
                d.qpos[a : a + 7] = (
                    x,
                    y,
                    world.robots[r].wheel_radius + h,
                    math.cos(th / 2),
                    0,
                    0,
                    math.sin(th / 2),
                )
                d.qpos[mw.wheel_qadr[r, 0]] = phis[n][0][k]
                d.qpos[mw.wheel_qadr[r, 1]] = phis[n][1][k]
            mujoco.mj_kinematics(m, d)
            if follow is not None:
                p = poses[follow]
                cam.lookat[:] = (p["x"][k], p["y"][k], 0.05)
                cam.distance, cam.elevation = 2.2, -22.0
                cam.azimuth = math.degrees(float(p["theta"][k])) + 180.0
            elif arena:
                cam.lookat[:] = (float(world.path.x.mean()), float(world.path.y.mean()), 0.0)
                extent = max(np.ptp(world.path.x) / (width / height), np.ptp(world.path.y)) / 2 + 2.0
                cam.distance, cam.elevation, cam.azimuth = extent / math.tan(math.radians(22.5)), -70.0, 90.0
            else:
                cx, cy, hx, hy = platoon_box(poses, int(k))
                extent = max(hx / (width / height), hy)
                cam.lookat[:] = (cx, cy, 0.05)
                cam.distance = max(extent / math.tan(math.radians(22.5)), 2.0)
                cam.elevation, cam.azimuth = -55.0, 90.0
            renderer.update_scene(d, camera=cam)
            writer.append_data(renderer.render())
    finally:
        writer.close()
        renderer.close()
    return len(idx)


def _mpl_frames(
    world: CompiledScenario,
    poses: dict[str, pd.DataFrame],
    idx: np.ndarray,
    follow: str | None,
    width: int,
    height: int,
    arena: bool = False,
) -> Iterator[np.ndarray]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon, Rectangle

    fig, ax = plt.subplots(figsize=(width / 100, height / 100), dpi=100)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    aspect = width / height
    lo = world.surface0[0]
    for z, name in zip(world.zones, world.zone_names, strict=True):
        alpha = 0.12 + 0.8 * (z[4] - lo)
        ax.add_patch(Rectangle((z[0], z[2]), z[1] - z[0], z[3] - z[2], alpha=alpha, color="tab:brown", lw=0))
        ax.text(
            (z[0] + z[1]) / 2, (z[2] + z[3]) / 2, f"{name} μ={z[4]:g}", ha="center", alpha=0.5, clip_on=True
        )
    for b in world.bumps:
        cx, cy, axx, ayy, rad, h, half = b
        w2 = math.sqrt(max(rad * rad - (rad - h) ** 2, 0.0))
        nx, ny = -ayy, axx
        corners = [
            (cx + s * half * axx + q * w2 * nx, cy + s * half * ayy + q * w2 * ny)
            for s, q in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
        ax.add_patch(Polygon(corners, color="gold", alpha=0.9))
    ax.plot(world.path.x, world.path.y, "k--", lw=0.7, alpha=0.6)
    names = list(world.names)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    tri = np.array([[0.25, 0.0], [-0.15, 0.15], [-0.15, -0.15]])
    patches = [
        ax.add_patch(Polygon(tri, color=colors[i % len(colors)], label=n)) for i, n in enumerate(names)
    ]
    trails = [ax.plot([], [], color=colors[i % len(colors)], lw=1)[0] for i in range(len(names))]
    title = ax.set_title("")
    ax.legend(loc="upper right")
    x0, x1 = world.path.x.min() - 2, world.path.x.max() + 2
    y0, y1 = world.path.y.min() - 2, world.path.y.max() + 2
    for k in idx:
        for i, n in enumerate(names):
            p = poses[n]
            th = p["theta"][k]
            rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            patches[i].set_xy(tri @ rot.T + (p["x"][k], p["y"][k]))
            lo_k = max(0, k - 300)
            trails[i].set_data(p["x"][lo_k : k + 1], p["y"][lo_k : k + 1])
        if follow is not None:
            p = poses[follow]
            ax.set_xlim(p["x"][k] - 4, p["x"][k] + 4)
            ax.set_ylim(p["y"][k] - 2.25, p["y"][k] + 2.25)
        elif arena:
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
        else:
            cx, cy, hx, hy = platoon_box(poses, int(k))
            hx = max(hx, hy * aspect)
            ax.set_xlim(cx - hx, cx + hx)
            ax.set_ylim(cy - hx / aspect, cy + hx / aspect)
        title.set_text(f"{world.scenario.name}   t = {poses[names[0]]['t'][k]:6.2f} s")
        fig.canvas.draw()
        yield np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    plt.close(fig)


def render_matplotlib(
    world: CompiledScenario,
    poses: dict[str, pd.DataFrame],
    out: Path,
    *,
    follow: str | None = None,
    fps: float = 30.0,
    duration: float | None = None,
    width: int = 960,
    height: int = 540,
    arena: bool = False,
) -> int:
    """A top-down matplotlib animation of the run (for runs of the embedded engine).

    The view follows ``follow`` (a robot name); without it, it frames the whole platoon
    at each frame, or the whole arena with ``arena=True``. Axes in metres.

    Parameters
    ----------
    world : CompiledScenario
        The run's scenario (arena, bumps, robots), compiled from the run folder's
        ``scenario.toml``.
    poses : dict of str to pandas.DataFrame
        Robot name -> its pose table, as :func:`load_poses` returns it; every robot of
        ``world`` must have one, all on the same time samples.
    out : Path
        The video file: ``.mp4`` (needs ``imageio-ffmpeg``) or ``.gif``.
    follow : str, optional
        Name of the robot the view (8 m × 4.5 m) follows; ``None``: the whole platoon or arena.
    fps : float
        Frames per second of the video; frames are taken every 1/fps s of simulated
        time (the nearest logged sample at or after it), so the video plays in real time.
    duration : float, optional
        Simulated time (s) rendered from the start of the run; ``None``: all of it.
    width, height : int
        Frame size in pixels.
    arena : bool
        Without ``follow``: frame the whole path (plus 2 m) instead of the platoon.

    Returns
    -------
    int
        The number of frames written.

    Raises
    ------
    ScenarioError
        When ``follow`` is not a robot of ``world`` or ``out`` is neither ``.mp4`` nor
        ``.gif``.
    MissingExtra
        When ``imageio`` (or, for ``.mp4``, ``imageio-ffmpeg``) is not installed.
    """
    names = list(world.names)
    if follow is not None and follow not in names:
        raise ScenarioError(f"--follow: {follow!r} is not a robot; robots: {', '.join(names)}")
    idx = _frame_indices(poses[names[0]]["t"].to_numpy(), fps, duration)
    writer = _writer(Path(out), fps)
    try:
        for frame in _mpl_frames(world, poses, idx, follow, width, height, arena):
            writer.append_data(frame)
    finally:
        writer.close()
    return len(idx)
