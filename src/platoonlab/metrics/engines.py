"""Sim-to-sim metrics: the paper's tables per engine and what only contact physics shows.

The bump region is the one of every other metric: within ``arena.bump_window`` of a
bump's axis segment (docs/model.md §9.5).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from platoonlab.engine.result import RunResult
from platoonlab.platoon.geometry import near_any_bump
from platoonlab.scenario.compile import CompiledScenario

#: The engines compared, in column order.
ENGINES = ("embedded", "mujoco")


def bump_region(x: np.ndarray, y: np.ndarray, world: CompiledScenario) -> np.ndarray:
    """Samples within the arena's bump window of any bump (the metrics' bump region).

    Parameters
    ----------
    x, y : numpy.ndarray
        Positions (m), any matching shapes.
    world : CompiledScenario
        The compiled scenario (bumps and ``arena.bump_window``).

    Returns
    -------
    numpy.ndarray of bool
    """
    return near_any_bump(x, y, world.bumps, world.scenario.arena.bump_window)


def comparison_tables(
    metrics: dict[tuple[str, str], dict[str, Any]], controllers: list[str]
) -> dict[str, pd.DataFrame]:
    """Table I and II with one column ``"<controller> <engine>"`` per pair.

    Parameters
    ----------
    metrics : dict
        ``(engine, controller) -> summarize(result)``.
    controllers : list of str
        Controller labels, in column order.

    Returns
    -------
    dict of str to DataFrame
        ``table1_tracking`` (RMS x, y error per robot, m) and ``table2_gap`` (RMS gap
        error along the path per pair, m).
    """
    first = metrics[(ENGINES[0], controllers[0])]
    t1, t2 = [], []
    for i, rb in enumerate(first["robots"]):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": rb["name"], "position": axis}
            for c in controllers:
                for e in ENGINES:
                    row[f"{c} {e}"] = metrics[(e, c)]["robots"][i][f"rms_{axis}"]
            t1.append(row)
    for i, pr in enumerate(first["pairs"]):
        row = {"pair": pr["name"]}
        for c in controllers:
            for e in ENGINES:
                row[f"{c} {e}"] = metrics[(e, c)]["pairs"][i]["rms_gap"]
        t2.append(row)
    return {"table1_tracking": pd.DataFrame(t1), "table2_gap": pd.DataFrame(t2)}


def contact_summary(res: RunResult, world: CompiledScenario) -> list[dict[str, Any]]:
    """What only contact physics shows, per robot: slip speeds and bump transients.

    Parameters
    ----------
    res : RunResult
        A MuJoCo run (its ``extra`` holds ``lateral_slip``, ``wheel_slip_r/l``, ``pitch``).
    world : CompiledScenario
        The compiled scenario of the run.

    Returns
    -------
    list of dict
        Per robot: RMS and max lateral and wheel slip (m/s), max pitch (deg) and the
        largest |v − v_c| (m/s) in the bump region (NaN when the robot never got there).
    """
    out = []
    v = res.channel("v")
    near = bump_region(res.channel("x"), res.channel("y"), world)
    for i, name in enumerate(res.robots):
        lat = res.extra["lateral_slip"][i]
        ws = np.maximum(np.abs(res.extra["wheel_slip_r"][i]), np.abs(res.extra["wheel_slip_l"][i]))
        vc = res.channel("v_c")[i]
        rec = {"robot": name, "lateral_slip_rms": float(np.sqrt(np.mean(lat**2))),
               "lateral_slip_max": float(np.abs(lat).max()),
               "wheel_slip_rms": float(np.sqrt(np.mean(ws**2))), "wheel_slip_max": float(ws.max()),
               "pitch_max_deg": float(np.abs(res.extra["pitch"][i]).max())}  # fmt: skip
        rec["bump_speed_transient"] = (float(np.abs(v[i] - vc)[near[i]].max()) if near[i].any()
                                       else float("nan"))  # fmt: skip
        out.append(rec)
    return out
