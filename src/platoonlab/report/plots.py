"""The paper's result figures of a run, and :func:`write_figures`, which saves them all.

Builders return a :class:`matplotlib.figure.Figure` in the shared style of
:mod:`platoonlab.report.figstyle`; :func:`write_figures` saves them as PNG, SVG or PDF.
This module holds the figures in the plane (arena, trajectories) and the error per
region; the figures against time are in :mod:`platoonlab.report.time_plots`, the
series they draw in :mod:`platoonlab.report.series`, and both are re-exported here.
All shaded intervals and limits come from the logs and the compiled scenario, never
from the paper (docs/model.md §9).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from platoonlab.engine.result import RunResult
from platoonlab.metrics import summarize
from platoonlab.platoon.geometry import near_bump_mask, wrap_arc
from platoonlab.report.arena_drawing import _ZONE_CMAP, bump_footprint, draw_arena
from platoonlab.report.figstyle import (
    DPI,
    FIGURE_FORMATS,
    distinct_zones,
    legend_below,
    mask_intervals,
    new_figure,
    save_figure,
    styled,
    zone_intervals,
)
from platoonlab.report.palette import colours
from platoonlab.report.series import (
    gap_error_series,
    moving_mean,
    pooled_region_rms,
    straight_gap_error_series,
)
from platoonlab.report.time_plots import (
    GAIN_UNITS,
    TORQUE_MEAN_WINDOW,
    adaptive_gains_figure,
    gap_error_figure,
    tracking_error_figure,
    wheel_torques_figure,
)
from platoonlab.scenario.compile import CompiledScenario

__all__ = [
    "DPI",
    "FIGURE_FORMATS",
    "GAIN_UNITS",
    "TORQUE_MEAN_WINDOW",
    "adaptive_gains_figure",
    "arena_figure",
    "bump_footprint",
    "distinct_zones",
    "gap_error_figure",
    "gap_error_series",
    "mask_intervals",
    "moving_mean",
    "near_bump_mask",
    "pooled_region_rms",
    "straight_gap_error_series",
    "tracking_error_figure",
    "trajectory_figure",
    "wheel_torques_figure",
    "wrap_arc",
    "write_figures",
    "zone_intervals",
    "zone_rms_figure",
]

#: Smallest half-width (m) of the trajectory zoom panel.
ZOOM_MIN_HALF = 0.25


def _first(results: dict[str, RunResult]) -> RunResult:
    return next(iter(results.values()))


@styled
def arena_figure(world: CompiledScenario) -> Figure:
    """The arena: friction zones coloured by μ, bump footprints and the path.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario (zones, bumps, path; docs/model.md §3.3, §4.2).
    """
    fig = new_figure(9.0, 5.0)
    ax = fig.add_subplot()
    norm = draw_arena(ax, world, alpha=0.7)
    ax.grid(False)
    fig.colorbar(ScalarMappable(norm, colormaps[_ZONE_CMAP]), ax=ax, label="Coulomb μ (–)", shrink=0.8)
    ax.legend(loc="lower right")
    ax.set_title(f"Arena of scenario {world.scenario.name!r}")
    return fig


def _zoom_window(results: dict[str, RunResult], i: int) -> tuple[float, float, float]:
    """Centre (x, y) and half-width of a zoom on robot i's worst tracking error."""
    first = _first(results)
    err = np.hypot(
        first.channel("x_ref")[i] - first.channel("x")[i], first.channel("y_ref")[i] - first.channel("y")[i]
    )
    k = int(np.argmax(err))
    half = max(2.5 * float(err[k]), ZOOM_MIN_HALF)
    return float(first.channel("x")[i, k]), float(first.channel("y")[i, k]), half


def _draw_tracks(ax: Axes, results: dict[str, RunResult], i: int) -> None:
    """Reference (dashed) and actual trajectories of robot i, one colour per controller."""
    first = _first(results)
    xr, yr = first.channel("x_ref")[i], first.channel("y_ref")[i]
    for name, c in colours(results).items():
        r = results[name]
        ax.plot(r.channel("x")[i], r.channel("y")[i], color=c, lw=1.2, label=name, zorder=4)
        oxr, oyr = r.channel("x_ref")[i], r.channel("y_ref")[i]
        n = min(oxr.size, xr.size)  # a diverged run is shorter
        if r is not first and not (np.allclose(oxr[:n], xr[:n]) and np.allclose(oyr[:n], yr[:n])):
            ax.plot(oxr, oyr, color=c, ls="--", lw=0.8, label=f"reference ({name})", zorder=5)
    ax.plot(xr, yr, color="k", ls="--", lw=0.9, label="reference", zorder=5)


@styled
def trajectory_figure(results: dict[str, RunResult], world: CompiledScenario, i: int) -> Figure:
    """Reference and actual trajectory of robot i for every controller over the arena.

    The left panel is the whole arena, the right one zooms on the sample of the largest
    position error of the first controller (tracking errors are centimetres on a
    metres-wide arena). The reference is drawn from the first controller's log, and again
    for any controller whose reference differs (followers tracking their predecessor's
    actual position).

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario with their time series, controller label -> run, in
        legend order.
    world : CompiledScenario
        The compiled scenario of the runs (the arena drawn underneath).
    i : int
        Index of the robot (0: the leader).
    """
    fig = new_figure(11.0, 5.0)
    ax, zoom = fig.subplots(1, 2, width_ratios=[3, 1.3])
    first = _first(results)
    for a in (ax, zoom):
        draw_arena(a, world, alpha=0.25, labels=False, path=False)
        _draw_tracks(a, results, i)
        a.grid(False)
    cx, cy, half = _zoom_window(results, i)
    zoom.set_xlim(cx - half, cx + half)
    zoom.set_ylim(cy - half, cy + half)
    zoom.set_title(f"zoom on the largest error ({2 * half:.2g} m wide)")
    ax.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="k", lw=0.8, zorder=6))
    ax.set_title(f"Trajectory tracking, {first.robots[i]}")
    legend_below(fig, ax)
    return fig


@styled
def zone_rms_figure(results: dict[str, RunResult]) -> Figure:
    """Grouped bars of RMS x and y error per zone and bump, one bar per controller.

    The errors are pooled over robots by :func:`~platoonlab.report.series.pooled_region_rms`.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario, controller label -> run, in legend order; only their
        metric sums are read (:func:`platoonlab.metrics.summarize`).
    """
    summaries = {n: summarize(r) for n, r in results.items()}
    cols = colours(results)
    fig = new_figure(9.0, 6.0)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, axis in zip(axes, ("x", "y"), strict=True):
        data = {n: pooled_region_rms(s, axis) for n, s in summaries.items()}
        regions = list(dict.fromkeys(reg for d in data.values() for reg in d))
        pos = np.arange(len(regions))
        width = 0.8 / max(len(results), 1)
        for j, (name, d) in enumerate(data.items()):
            vals = [d.get(reg, np.nan) for reg in regions]
            ax.bar(pos + (j - 0.5 * (len(results) - 1)) * width, vals, width, label=name, color=cols[name])
        ax.set_xticks(pos, regions)
        ax.set_ylabel(f"RMS {axis} error (m)")
        ax.grid(axis="x", visible=False)
    axes[0].legend()
    axes[0].set_title("Tracking error by zone and near bumps (all robots pooled)")
    axes[1].set_xlabel("region")
    return fig


# --------------------------------------------------------------------------- writing

#: Up to this many robots every robot gets its own figures; beyond, the head and the tail.
MAX_ROBOT_FIGURES = 6


def write_figures(
    results: dict[str, RunResult],
    world: CompiledScenario,
    fig_dir: Path,
    *,
    fmt: str = "png",
    dpi: float = DPI,
) -> dict[str, Path]:
    """Write the paper's result figures into ``fig_dir``.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of the same scenario with logs, one per controller (label -> result).
    world : CompiledScenario
        The compiled scenario the runs came from.
    fig_dir : Path
        Output folder (created if missing).
    fmt : {"png", "svg", "pdf"}
        File format; a PDF also gets a PNG beside it for the HTML report.
    dpi : float
        Resolution of raster output (PNG, and images inside PDF/SVG).

    Returns
    -------
    dict of str to Path
        Figure key -> file: ``arena``, ``trajectory_<robot>``, ``tracking_error_<robot>``,
        ``gap_error`` (with two robots or more), ``adaptive_gains``, ``wheel_torques``,
        ``zone_rms``.
    """
    if not results:
        raise ValueError("write_figures needs at least one run")
    from platoonlab.report.figstyle import check_format

    check_format(fmt, dpi)
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    robots = _first(results).robots
    # Long platoons: per-robot figures for the head (3 robots) and the tail (last robot).
    shown = list(range(len(robots))) if len(robots) <= MAX_ROBOT_FIGURES else [0, 1, 2, len(robots) - 1]
    builders: dict[str, Callable[[], Figure]] = {"arena": lambda: arena_figure(world)}
    for i in shown:
        builders[f"trajectory_{robots[i]}"] = lambda i=i: trajectory_figure(results, world, i)
    for i in shown:
        builders[f"tracking_error_{robots[i]}"] = lambda i=i: tracking_error_figure(results, world, i)
    if len(robots) > 1:
        pairs = [i for i in shown if i < len(robots) - 1] if len(robots) > MAX_ROBOT_FIGURES else None
        if pairs is not None and len(robots) - 2 not in pairs:
            pairs.append(len(robots) - 2)
        builders["gap_error"] = lambda: gap_error_figure(results, world, pairs)
    builders["adaptive_gains"] = lambda: adaptive_gains_figure(results)
    builders["wheel_torques"] = lambda: wheel_torques_figure(results)
    builders["zone_rms"] = lambda: zone_rms_figure(results)
    return {key: save_figure(build(), fig_dir / key, fmt, dpi) for key, build in builders.items()}
