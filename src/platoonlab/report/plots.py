"""The paper's result figures (arena, trajectories, errors, gaps, gains, torques).

Builders return a :class:`matplotlib.figure.Figure` in the shared style of
:mod:`platoonlab.report.figstyle`; :func:`write_figures` saves them as PNG, SVG or PDF.
Time plots show the whole run beside a zoom from ``timing.steady_after`` on (the
start-up transient is decimetres, the steady error millimetres) and shade the time in
distinct-μ zones and near bumps. All shaded intervals and limits come from the logs and
the compiled scenario, never from the paper (docs/model.md §9).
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
from platoonlab.report.figstyle import (
    _ZONE_CMAP,
    DPI,
    FIGURE_FORMATS,
    bump_footprint,
    colours,
    distinct_zones,
    draw_arena,
    mask_intervals,
    new_figure,
    save_figure,
    shade_regions,
    steady_limits,
    styled,
    zone_intervals,
)  # fmt: skip
from platoonlab.scenario.compile import CompiledScenario

__all__ = [
    "DPI", "FIGURE_FORMATS", "adaptive_gains_figure", "arena_figure", "bump_footprint",
    "distinct_zones", "gap_error_figure", "gap_error_series", "mask_intervals", "near_bump_mask",
    "pooled_region_rms", "straight_gap_error_series", "tracking_error_figure", "trajectory_figure",
    "wheel_torques_figure", "wrap_arc", "write_figures", "zone_intervals", "zone_rms_figure",
]  # fmt: skip

#: Smallest half-width (m) of the trajectory zoom panel.
ZOOM_MIN_HALF = 0.25
#: Units of the adaptive gains (ξ_v = ‖(e_v, ∫e_v)‖, ξ_ω likewise; docs/model.md §7.3).
GAIN_UNITS = {
    "K_v": "N", "K_v0": "N", "K_v1": "N per unit ξ_v", "K_w2": "N per unit ξ_ω",
    "K_w": "N·m", "K_w0": "N·m", "K_w1": "N·m per unit ξ_ω", "K_v2": "N·m per unit ξ_v",
}  # fmt: skip
#: Window (s) of the moving mean drawn over the raw wheel torques.
TORQUE_MEAN_WINDOW = 0.25


# --------------------------------------------------------------------------- series


def gap_error_series(result: RunResult, world: CompiledScenario) -> np.ndarray:
    """Gap error along the path of every pair, shape (R − 1, K).

    Row k − 1 is pair (k − 1, k): ``gap − wrap(s_path[k−1] − s_path[k])`` (docs/model.md §9.4),
    wrapped to half the path length on a closed path.
    """
    s = result.channel("s_path")
    length = world.path.length if world.path.closed else None
    return result.gap - wrap_arc(s[:-1] - s[1:], length)


def straight_gap_error_series(result: RunResult) -> np.ndarray:
    """Straight-line gap error of every pair, shape (R − 1, K)."""
    x, y = result.channel("x"), result.channel("y")
    return result.gap - np.hypot(x[:-1] - x[1:], y[:-1] - y[1:])


def _first(results: dict[str, RunResult]) -> RunResult:
    return next(iter(results.values()))


def _steady_after(world: CompiledScenario) -> float:
    return float(world.scenario.timing.steady_after)


def _legend_below(fig: Figure, ax: Axes, ncols: int = 4) -> None:
    """One legend for the figure, below the panels (never over a trace)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(ncols, len(handles)))


def _zoom_time(ax: Axes, full: Axes, t: np.ndarray, series: list[np.ndarray], t0: float) -> None:
    """Limit ``ax`` to t ≥ t0 and the range of ``series`` there; note it in the title."""
    lim = steady_limits(t, series, t0)
    if lim is None or t0 >= t[-1]:
        ax.set_visible(False)
        return
    ax.set_xlim(t0, float(t[-1]))
    ax.set_ylim(*lim)
    full.axvline(t0, color="0.3", lw=0.6, ls="--")


# --------------------------------------------------------------------------- figures


@styled
def arena_figure(world: CompiledScenario) -> Figure:
    """The arena: friction zones coloured by μ, bump footprints and the path."""
    fig = new_figure(9.0, 5.0)
    ax = fig.add_subplot()
    norm = draw_arena(ax, world, alpha=0.7)
    ax.grid(False)
    fig.colorbar(ScalarMappable(norm, colormaps[_ZONE_CMAP]), ax=ax, label="Coulomb μ (–)",
                 shrink=0.8)  # fmt: skip
    ax.legend(loc="lower right")
    ax.set_title(f"Arena of scenario {world.scenario.name!r}")
    return fig


def _zoom_window(results: dict[str, RunResult], i: int) -> tuple[float, float, float]:
    """Centre (x, y) and half-width of a zoom on robot i's worst tracking error."""
    first = _first(results)
    err = np.hypot(first.channel("x_ref")[i] - first.channel("x")[i],
                   first.channel("y_ref")[i] - first.channel("y")[i])  # fmt: skip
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
    ax.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="k",
                           lw=0.8, zorder=6))  # fmt: skip
    ax.set_title(f"Trajectory tracking, {first.robots[i]}")
    _legend_below(fig, ax)
    return fig


@styled
def tracking_error_figure(results: dict[str, RunResult], world: CompiledScenario,
                          i: int) -> Figure:  # fmt: skip
    """x and y tracking errors (x_ref − x, y_ref − y) of robot i against time.

    Left: the whole run; right: from ``timing.steady_after`` on, with its own y-range.
    Shaded: time in zones whose μ differs from the default surface, and near bumps,
    both from the first controller's log of that robot.
    """
    fig = new_figure(11.0, 6.0)
    axes = fig.subplots(2, 2, sharex="col", width_ratios=[1.4, 1])
    first = _first(results)
    t0 = _steady_after(world)
    x, y, zone = first.channel("x")[i], first.channel("y")[i], first.channel("zone")[i]
    for row, axis in zip(axes, ("x", "y"), strict=True):
        errs = []
        for ax in row:
            shade_regions(ax, first.t, x, y, zone, world, legend=ax is axes[0, 0])
        for name, c in colours(results).items():
            r = results[name]
            err = r.channel(f"{axis}_ref")[i] - r.channel(axis)[i]
            errs.append(err)
            for ax in row:
                ax.plot(r.t, err, color=c, lw=0.9, label=name)
        for ax in row:
            ax.axhline(0.0, color="0.5", lw=0.5)
        row[0].set_ylabel(f"{axis}_ref − {axis} (m)")
        n = min(e.size for e in errs)  # a diverged run is shorter
        _zoom_time(row[1], row[0], first.t[:n], [e[:n] for e in errs], t0)
    axes[0, 0].set_title(f"Position tracking error, {first.robots[i]}: whole run")
    axes[0, 1].set_title(f"steady state, t ≥ {t0:g} s (zoomed)")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    _legend_below(fig, axes[0, 0])
    return fig


@styled
def gap_error_figure(results: dict[str, RunResult], world: CompiledScenario,
                     pairs: list[int] | None = None) -> Figure:  # fmt: skip
    """Gap error along the path (solid) and in a straight line (dotted) of each pair.

    One row per pair (``pairs``: indices k of pair (k, k+1), default all), leader's pair
    first; left the whole run, right from ``timing.steady_after`` on. Shaded: the
    follower's time in distinct-μ zones and near bumps (first controller's log). The
    first line of each controller in a panel is the along-path gap error of
    :func:`gap_error_series`.
    """
    first = _first(results)
    shown = list(range(len(first.robots) - 1)) if pairs is None else list(pairs)
    fig = new_figure(11.0, 2.4 * len(shown) + 1.0)
    axes = fig.subplots(len(shown), 2, sharex="col", squeeze=False, width_ratios=[1.4, 1])
    series = {n: (gap_error_series(r, world), straight_gap_error_series(r))
              for n, r in results.items()}  # fmt: skip
    t0 = _steady_after(world)
    for k, row in zip(shown, axes, strict=True):
        f = k + 1
        for ax in row:
            shade_regions(ax, first.t, first.channel("x")[f], first.channel("y")[f],
                          first.channel("zone")[f], world, legend=ax is axes[0, 0])  # fmt: skip
        lines = []
        for name, c in colours(results).items():
            along, straight = series[name]
            lines += [along[k], straight[k]]
            for ax in row:
                ax.plot(results[name].t, along[k], color=c, lw=0.9, label=f"{name}, along the path")
                ax.plot(results[name].t, straight[k], color=c, lw=0.8, ls=":",
                        label=f"{name}, straight line")  # fmt: skip
        for ax in row:
            ax.axhline(0.0, color="0.5", lw=0.5)
        row[0].set_ylabel("gap error (m)")
        row[0].set_title(f"Gap error {first.robots[k]} – {first.robots[k + 1]}: whole run")
        row[1].set_title(f"steady state, t ≥ {t0:g} s (zoomed)")
        _zoom_time(row[1], row[0], first.t, lines, t0)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    _legend_below(fig, axes[0, 0])
    return fig


def _gain_grid(r: RunResult) -> list[list[str | None]]:
    """Gain names of a controller as rows × (force channel, torque channel)."""
    gains = [s for s in r.state_names if s.startswith("K_")]
    force = [g for g in gains if GAIN_UNITS.get(g, "").startswith("N ") or GAIN_UNITS.get(g) == "N"]
    torque = [g for g in gains if g not in force]
    n = max(len(force), len(torque), 1)
    return [[force[j] if j < len(force) else None, torque[j] if j < len(torque) else None]
            for j in range(n)]  # fmt: skip


@styled
def adaptive_gains_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Adaptive gains (controller states ``K_…``) of robot i: one panel per gain.

    Per controller a block of panels, the gains of the force law (ρ_v, in N) on the
    left and of the torque law (ρ_ω, in N·m) on the right, each with its own unit.
    """
    grids = {n: _gain_grid(r) for n, r in results.items()}
    heights = [len(g) for g in grids.values()]
    fig = new_figure(10.0, 1.9 * sum(heights) + 0.8 * len(results) + 0.4)
    subs = np.atleast_1d(fig.subfigures(len(results), 1, height_ratios=heights))
    robot = _first(results).robots[i]
    for sub, (name, r) in zip(subs, results.items(), strict=True):
        grid = grids[name]
        axes = sub.subplots(len(grid), 2, sharex=True, squeeze=False)
        for row, names in zip(axes, grid, strict=True):
            for ax, g in zip(row, names, strict=True):
                if g is None:
                    ax.set_visible(False)
                    continue
                ax.plot(r.t, r.channel(g)[i], lw=0.9, color="C0")
                ax.set_ylabel(f"{g} ({GAIN_UNITS.get(g, '?')})")
        if not any(g for row in grid for g in row):
            axes[0, 0].set_visible(True)
            axes[0, 0].text(0.5, 0.5, "no adaptive gains", transform=axes[0, 0].transAxes, ha="center")
        for ax in axes[-1]:
            ax.set_xlabel("t (s)")
        sub.suptitle(f"Adaptive gains of {robot}, {name}: force law (left), torque law (right)")
    return fig


def moving_mean(v: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over ``n`` samples (shorter windows at the ends)."""
    v = np.asarray(v, dtype=float)
    n = min(n, v.size)  # np.convolve "same" returns the longer of the two
    if n <= 1:
        return v.copy()
    kernel = np.ones(n)
    return np.convolve(v, kernel, "same") / np.convolve(np.ones_like(v), kernel, "same")


@styled
def wheel_torques_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Right and left wheel torques of robot i, per controller, each in its own panel.

    The raw torque is drawn light (switching makes it a band) under its moving mean
    over :data:`TORQUE_MEAN_WINDOW` seconds; both wheels share the y-range.
    """
    fig = new_figure(11.0, 2.4 * len(results) + 0.8)
    axes = fig.subplots(len(results), 2, sharex=True, sharey=True, squeeze=False)
    robot = _first(results).robots[i]
    for j, (row, (name, r)) in enumerate(zip(axes, results.items(), strict=True)):
        dt = float(np.median(np.diff(r.t))) if r.t.size > 1 else 1.0
        n = max(int(round(TORQUE_MEAN_WINDOW / dt)), 1)
        for ax, ch, side, c in zip(row, ("tau_r", "tau_l"), ("right", "left"), ("C0", "C3"),
                                   strict=True):  # fmt: skip
            tau = r.channel(ch)[i]
            first_row = j == 0
            ax.plot(r.t, tau, color=c, lw=0.5, alpha=0.35, label="raw" if first_row else None)
            ax.plot(r.t, moving_mean(tau, n), color=c, lw=1.2,
                    label=f"mean over {TORQUE_MEAN_WINDOW:g} s" if first_row else None)  # fmt: skip
            ax.set_title(f"{side} wheel τ_{side[0]}, {name}")
            if first_row:
                ax.legend(loc="upper right")
        row[0].set_ylabel("torque (N·m)")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(f"Wheel torques of {robot}")
    return fig


def pooled_region_rms(summary: dict, axis: str) -> dict[str, float]:
    """RMS ``axis`` error per zone and bump, pooled over robots (sample-weighted).

    Regions with no samples are left out.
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


@styled
def zone_rms_figure(results: dict[str, RunResult]) -> Figure:
    """Grouped bars of RMS x and y error per zone and bump, one bar per controller."""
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
            ax.bar(pos + (j - 0.5 * (len(results) - 1)) * width, vals, width, label=name,
                   color=cols[name])  # fmt: skip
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


def write_figures(results: dict[str, RunResult], world: CompiledScenario, fig_dir: Path, *,
                  fmt: str = "png", dpi: float = DPI) -> dict[str, Path]:  # fmt: skip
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
