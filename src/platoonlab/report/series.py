"""The numbers the result figures draw, computed apart from the drawing.

Gap errors of every pair (along the path and straight-line, docs/model.md §9.4), the
moving mean laid over the wheel torques, and RMS errors pooled over robots per region
(docs/model.md §9.5). Plain NumPy on a :class:`~platoonlab.engine.result.RunResult` or
a run's metrics, no matplotlib: the figures of :mod:`platoonlab.report.plots`, the
sim-to-sim figures of :mod:`platoonlab.report.compare` and the ``gap_error`` columns of
:mod:`platoonlab.report.timeseries` share them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.engine.result import RunResult
from platoonlab.platoon.geometry import wrap_arc
from platoonlab.scenario.compile import PLAT, CompiledScenario


def desired_gap_series(result: RunResult, world: CompiledScenario) -> np.ndarray:
    """The spacing policy's desired gap of every pair, shape (R − 1, K).

    Row k − 1 is pair (k − 1, k): ``d + h·v[k]``, with d ``platoon.gap``, h the time
    headway (0 for constant spacing) and v[k] the follower's logged speed: the gap the
    engine's metrics and Table II use (docs/model.md §8.6, §9.4).

    Parameters
    ----------
    result : RunResult
        A run with its time series (``v`` channel, desired gap ``gap``).
    world : CompiledScenario
        The compiled scenario of the run (its platoon's headway).

    Returns
    -------
    numpy.ndarray, shape (R − 1, K)
        Desired gaps (m) per pair and sample.
    """
    headway = float(world.plat_p[PLAT["headway"]])
    v = result.channel("v")[1:]
    return result.gap + headway * v


def gap_error_series(result: RunResult, world: CompiledScenario) -> np.ndarray:
    """Gap error along the path of every pair, shape (R − 1, K).

    Row k − 1 is pair (k − 1, k) (docs/model.md §9.4)::

        e_gap = d_k − wrap(s_path[k−1] − s_path[k])

    with d_k the spacing policy's desired gap (:func:`desired_gap_series`: d, plus h·v[k]
    with time headway) and wrap the arc-length difference wrapped to (−ℓ/2, ℓ/2] on a
    closed path of length ℓ (unchanged on an open path). Positive: the pair is closer
    than d_k. Its RMS over the run is Table II's.

    Parameters
    ----------
    result : RunResult
        A run with its time series (``s_path`` and ``v`` channels, desired gap ``gap``).
    world : CompiledScenario
        The compiled scenario of the run (its path's length and whether it is closed,
        its platoon's headway).

    Returns
    -------
    numpy.ndarray, shape (R − 1, K)
        Gap errors (m) per pair and sample.
    """
    s = result.channel("s_path")
    length = world.path.length if world.path.closed else None
    return desired_gap_series(result, world) - wrap_arc(s[:-1] - s[1:], length)


def straight_gap_error_series(result: RunResult, world: CompiledScenario) -> np.ndarray:
    """Straight-line gap error of every pair, shape (R − 1, K).

    Row k − 1 is pair (k − 1, k): ``d_k − |p[k−1] − p[k]|``, with d_k the desired gap
    of :func:`desired_gap_series` and p the robots' positions (docs/model.md §9.4).

    Parameters
    ----------
    result : RunResult
        A run with its time series (``x``, ``y`` and ``v`` channels, desired gap ``gap``).
    world : CompiledScenario
        The compiled scenario of the run (its platoon's headway).

    Returns
    -------
    numpy.ndarray, shape (R − 1, K)
        Gap errors (m) per pair and sample.
    """
    x, y = result.channel("x"), result.channel("y")
    return desired_gap_series(result, world) - np.hypot(x[:-1] - x[1:], y[:-1] - y[1:])


def moving_mean(v: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over ``n`` samples (shorter windows at the ends).

    Parameters
    ----------
    v : array_like, shape (K,)
        The samples.
    n : int
        Window length in samples, at most K; 1 or less returns a copy of ``v``. An
        even window takes n/2 samples before the sample and n/2 − 1 after it.

    Returns
    -------
    numpy.ndarray, shape (K,)
        The mean of the samples of each window; near the ends the window is cut to the
        samples that exist.
    """
    v = np.asarray(v, dtype=float)
    n = min(n, v.size)  # np.convolve "same" returns the longer of the two
    if n <= 1:
        return v.copy()
    kernel = np.ones(n)
    return np.convolve(v, kernel, "same") / np.convolve(np.ones_like(v), kernel, "same")


def pooled_region_rms(summary: dict[str, Any], axis: str) -> dict[str, float]:
    """RMS ``axis`` error per zone and bump, pooled over robots (sample-weighted).

    For a region with n_i samples and RMS error rms_i of robot i, the pooled RMS is
    √(Σ n_i rms_i² / Σ n_i) (docs/model.md §9.5). Regions with no samples are left out.

    Parameters
    ----------
    summary : dict
        One run's metrics, :func:`platoonlab.metrics.summarize` (its ``zones`` and
        ``bumps`` blocks).
    axis : {"x", "y"}
        Which tracking error, x_r − x or y_r − y.

    Returns
    -------
    dict of str to float
        Region name -> pooled RMS error (m): the zones (and the default surface) first,
        then the bumps.
    """
    out: dict[str, float] = {}
    for kind in ("zones", "bumps"):
        for region, block in summary[kind].items():
            n = np.array([r["n"] for r in block["robots"]], dtype=float)
            if n.sum() <= 0:
                continue
            rms = np.array([r[f"rms_{axis}"] for r in block["robots"]], dtype=float)
            out[region] = float(np.sqrt(np.nansum(n * rms**2) / n.sum()))
    return out
