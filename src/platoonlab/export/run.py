"""A recorded run as the exporters see it: the compiled scenario and its per-robot series."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from platoonlab.engine.layout import CHANNELS
from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import load_scenario

if TYPE_CHECKING:
    from platoonlab.model.robot import RobotParams

#: Columns every exporter needs from ``timeseries.parquet``: the run's keys and the logged
#: channels from the pose through the wheel torques (:data:`platoonlab.engine.layout.CHANNELS`).
NEEDED = ("controller", "robot", "t", *CHANNELS[: CHANNELS.index("tau_l") + 1])


@dataclass(frozen=True)
class RunData:
    """One run folder: its scenario and, per (controller, robot), the logged samples.

    Attributes
    ----------
    world : CompiledScenario
        The run's ``scenario.toml``, compiled (arena, path, robot parameters).
    series : dict
        ``{(controller, robot): DataFrame}`` sorted by ``t``, with the columns of
        :data:`NEEDED` (SI units: m, rad, m/s, rad/s, N, N·m).
    """

    world: CompiledScenario
    series: dict[tuple[str, str], pd.DataFrame]

    @property
    def controllers(self) -> list[str]:
        """Controllers in the order they were run."""
        return list(dict.fromkeys(c for c, _ in self.series))


def load_run(run_dir: Path, controllers: list[str] | None = None) -> RunData:
    """Read a run folder (``platoonlab run/paper --out``) for export.

    Parameters
    ----------
    run_dir : pathlib.Path
        The run folder: ``scenario.toml`` and ``timeseries.parquet``.
    controllers : list of str, optional
        Controllers to keep (default: every controller of the run).

    Raises
    ------
    ScenarioError
        Not a run folder, columns missing, or an unknown controller; the message
        names the argument.
    """
    run_dir = Path(run_dir)
    scen, ts = run_dir / "scenario.toml", run_dir / "timeseries.parquet"
    for f in (scen, ts):
        if not f.is_file():
            raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} has no {f.name} (not a run folder)")
    scenario, base = load_scenario(str(scen), recorded=True)  # the law is not needed
    world = compile_scenario(scenario, base)
    df = pd.read_parquet(ts)
    missing = [c for c in NEEDED if c not in df.columns]
    if missing:
        raise ScenarioError(f"RUN_DIR: timeseries.parquet lacks the columns {', '.join(missing)}")
    ctrls = list(dict.fromkeys(df["controller"]))
    for c in controllers or []:
        if c not in ctrls:
            raise ScenarioError(f"--controller: {c!r} is not in this run; runs: {', '.join(ctrls)}")
    keep = list(controllers) if controllers else ctrls
    series = {}
    for (c, r), g in df.groupby(["controller", "robot"], sort=False):
        if c in keep:
            series[(str(c), str(r))] = g[list(NEEDED)].sort_values("t").reset_index(drop=True)
    if [r for c, r in series if c == keep[0]] != list(world.names):
        raise ScenarioError("RUN_DIR: the robots of timeseries.parquet do not match scenario.toml")
    return RunData(world=world, series=series)


def derived_fields(df: pd.DataFrame, robot: RobotParams) -> dict[str, np.ndarray]:
    """One robot's series as arrays, with the fields the exporters derive from them.

    Adds ``e_x``, ``e_y``, ``e_pos``, ``e_theta`` (docs/model.md §9.3, §6.1), the
    no-slip wheel speeds ``wheel_speed_r``, ``wheel_speed_l`` (§2.2) and the wheel angles
    ``wheel_angle_r``, ``wheel_angle_l`` integrated from them, each by the formula
    :mod:`platoonlab.columns` gives for it.

    Parameters
    ----------
    df : pandas.DataFrame
        The robot's samples, the columns of :data:`NEEDED` (one of :attr:`RunData.series`).
    robot : RobotParams
        The robot's parameters (wheel radius R and half track L, m).

    Returns
    -------
    dict of str to numpy.ndarray
        Every numeric column of ``df`` and the derived fields, by name, shape (K,).
    """
    col = {k: df[k].to_numpy(dtype=float) for k in df.columns if k not in ("controller", "robot")}
    R, L = robot.wheel_radius, robot.half_track
    col["e_x"] = col["x_ref"] - col["x"]
    col["e_y"] = col["y_ref"] - col["y"]
    col["e_pos"] = np.hypot(col["e_x"], col["e_y"])
    col["e_theta"] = (col["theta_ref"] - col["theta"] + math.pi) % (2 * math.pi) - math.pi
    col["wheel_speed_r"] = (col["v"] + L * col["omega"]) / R
    col["wheel_speed_l"] = (col["v"] - L * col["omega"]) / R
    for side in ("r", "l"):
        col[f"wheel_angle_{side}"] = trapezoid_integral(col[f"wheel_speed_{side}"], col["t"])
    return col


def trapezoid_integral(rate: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The running trapezoidal integral of ``rate`` over the sample times ``t``, 0 at ``t[0]``.

    Parameters
    ----------
    rate : numpy.ndarray
        Samples of a rate, shape (K,) (e.g. a wheel speed, rad/s).
    t : numpy.ndarray
        Their times (s), increasing, shape (K,).

    Returns
    -------
    numpy.ndarray
        Shape (K,): ``Σ_{j<k} (rate[j] + rate[j+1]) (t[j+1] − t[j]) / 2``.
    """
    out = np.zeros(len(rate))
    if len(rate) > 1:
        out[1:] = np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))
    return out


def topic_name(controller: str, robot: str, leaf: str) -> str:
    """``/<controller>/<robot>/<leaf>`` with characters ROS 2 rejects replaced by ``_``.

    Parameters
    ----------
    controller, robot, leaf : str
        The three parts of the topic name.
    """

    def clean(part: str) -> str:
        s = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in part)
        return s if s and not s[0].isdigit() else f"_{s}"

    return "/" + "/".join(clean(p) for p in (controller, robot, leaf))


def stamp_ns(t: float) -> int:
    """Simulation time as integer nanoseconds.

    Parameters
    ----------
    t : float
        Time (s).
    """
    return int(round(t * 1e9))


def yaw_quaternion(theta: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation about +z.

    Parameters
    ----------
    theta : float
        Yaw angle (rad).
    """
    return 0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2)


def zone_boxes(
    world: CompiledScenario, margin: float = 2.0
) -> list[tuple[str, float, float, float, float, float]]:
    """Friction zones as (name, x0, x1, y0, y1, μ), infinite edges cut at the path's box + margin.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario.
    margin : float
        Margin around the path's bounding box (m).
    """
    px, py = world.path.x, world.path.y
    lim = (px.min() - margin, px.max() + margin, py.min() - margin, py.max() + margin)
    out = []
    for z, name in zip(world.zones, world.zone_names, strict=True):
        x0, x1 = np.clip(z[0:2], lim[0], lim[1])
        y0, y1 = np.clip(z[2:4], lim[2], lim[3])
        out.append((name, float(x0), float(x1), float(y0), float(y1), float(z[4])))
    return out


def bump_boxes(world: CompiledScenario) -> list[tuple[float, float, float, float, float, float]]:
    """Bumps as (cx, cy, yaw of the axis, length, width, height) footprints (m, rad).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario.
    """
    out = []
    for cx, cy, ax, ay, rad, h, half in world.bumps:
        width = 2 * math.sqrt(max(rad * rad - (rad - h) ** 2, 0.0))
        out.append((float(cx), float(cy), math.atan2(ay, ax), 2 * float(half), width, float(h)))
    return out
