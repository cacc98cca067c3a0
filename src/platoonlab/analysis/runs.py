"""A run folder read back: its scenario and its time series as (R, K) arrays."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import load_scenario


def load_run(run_dir: Path) -> tuple[CompiledScenario, pd.DataFrame]:
    """The scenario (recompiled from RUN_DIR/scenario.toml) and the time series of a run folder.

    Parameters
    ----------
    run_dir : Path
        A run folder as the pipeline writes it, holding ``scenario.toml`` and
        ``timeseries.parquet``.

    Returns
    -------
    world : CompiledScenario
        The run's scenario, recompiled (relative paths resolved against ``run_dir``); a
        user law that cannot be loaded here is kept as its record
        (:mod:`platoonlab.control.recorded`).
    frame : pandas.DataFrame
        The long time series: one row per controller, robot and control sample.

    Raises
    ------
    ScenarioError
        When ``run_dir`` is not a folder or lacks one of the two files.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} is not a folder")
    for f in ("scenario.toml", "timeseries.parquet"):
        if not (run_dir / f).is_file():
            raise ScenarioError(f"RUN_DIR: {str(run_dir / f)!r} is missing (not a run folder?)")
    scenario, base = load_scenario(run_dir / "scenario.toml", recorded=True)
    return compile_scenario(scenario, base), pd.read_parquet(run_dir / "timeseries.parquet")


def series_from_frame(
    frame: pd.DataFrame, world: CompiledScenario, controller: str
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t, channels as (R, K) arrays in the world's robot order) of one controller's rows.

    Parameters
    ----------
    frame : pandas.DataFrame
        A run's long time series (:func:`load_run`), with ``controller``, ``robot``
        and ``t`` columns and one numeric column per channel.
    world : CompiledScenario
        The run's scenario; its robot names fix the row order of the arrays.
    controller : str
        The controller whose rows are taken.

    Returns
    -------
    t : ndarray, shape (K,)
        The control instants (s).
    series : dict of str to ndarray
        Every numeric channel (logged states, commands, controller states …) as an
        (R, K) array, leader first.

    Raises
    ------
    ScenarioError
        When the run has no rows of ``controller``.
    """
    sub = frame[frame["controller"] == controller]
    if sub.empty:
        have = ", ".join(map(str, frame["controller"].unique()))
        raise ScenarioError(f"controller: {controller!r} is not in this run; run controllers: {have}")
    order = {n: i for i, n in enumerate(world.names)}
    sub = sub.assign(_r=sub["robot"].map(order)).sort_values(["_r", "t"], kind="stable")
    R = len(world.names)
    K = len(sub) // R
    t = sub["t"].to_numpy()[:K]
    skip = {"controller", "robot", "t", "_r"}
    series = {
        c: sub[c].to_numpy(dtype=float).reshape(R, K)
        for c in sub.columns
        if c not in skip and pd.api.types.is_numeric_dtype(sub[c])
    }
    return t, series


def series_from_result(result: Any) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t, channels as (R, K) arrays) of an in-memory :class:`RunResult`.

    Parameters
    ----------
    result : RunResult
        A run that kept its time series (``log=True``).

    Returns
    -------
    t : ndarray, shape (K,)
        The control instants (s).
    series : dict of str to ndarray
        The logged channels before the controller-state slots, and the controller's
        states by name (``int_ev``, ``K_v0``, …), each an (R, K) array.
    """
    from platoonlab.engine.layout import CH, CHANNELS

    names = list(CHANNELS[: CH["z0"]]) + list(result.state_names)
    return np.asarray(result.t), {n: result.channel(n) for n in names}


__all__ = ["load_run", "series_from_frame", "series_from_result"]
