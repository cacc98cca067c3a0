"""The paper's result figures (arena, trajectories, errors, gaps, gains, torques).

Every figure is built on a :class:`matplotlib.figure.Figure` directly (Agg canvas,
no pyplot state), so building figures is safe in worker processes and tests. The
builders return the figure; :func:`write_figures` saves them as PNG. All shaded
intervals and limits come from the logs and the compiled scenario, never from the
paper.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from platoonlab.engine.result import RunResult
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import CompiledScenario

DPI = 110
#: Margin (m) around the path's bounding box in arena views.
VIEW_MARGIN = 3.0
#: Smallest half-width (m) of the trajectory zoom panel.
ZOOM_MIN_HALF = 0.25
_ZONE_CMAP = "YlOrBr"
_BUMP_COLOUR = "0.35"


# --------------------------------------------------------------------------- series


def wrap_arc(d: np.ndarray, length: float | None) -> np.ndarray:
    """Wrap arc-length differences to (−L/2, L/2] on a closed path of length L.

    ``length=None`` (open path) returns ``d`` unchanged.
    """
    d = np.asarray(d, dtype=float)
    if length is None:
        return d
    d = np.mod(d, length)
    return np.where(d > 0.5 * length, d - length, d)


def gap_error_series(result: RunResult, world: CompiledScenario) -> np.ndarray:
    """Gap error along the path of every pair, shape (R − 1, K).

    Row k − 1 is pair (k − 1, k): ``gap − wrap(s_path[k−1] − s_path[k])`` (DESIGN.md §3),
    wrapped to half the path length on a closed path.
    """
    s = result.channel("s_path")
    length = world.path.length if world.path.closed else None
    return result.gap - wrap_arc(s[:-1] - s[1:], length)


def straight_gap_error_series(result: RunResult) -> np.ndarray:
    """Straight-line gap error of every pair, shape (R − 1, K)."""
    x, y = result.channel("x"), result.channel("y")
    return result.gap - np.hypot(x[:-1] - x[1:], y[:-1] - y[1:])


def mask_intervals(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals ``[t_first, t_last]`` of the runs of True samples in ``mask``."""
    m = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[False], m, [False]]).astype(np.int8))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


def zone_intervals(t: np.ndarray, zone: np.ndarray, index: int) -> list[tuple[float, float]]:
    """Intervals during which one robot's logged ``zone`` channel equals ``index``."""
    return mask_intervals(t, np.rint(np.asarray(zone)).astype(int) == index)


def near_bump_mask(x: np.ndarray, y: np.ndarray, bump: np.ndarray, window: float) -> np.ndarray:
    """Samples within ``window`` of a bump's axis segment (the metrics' bump region)."""
    cx, cy, ax, ay, _r, _h, half = bump
    dx, dy = np.asarray(x) - cx, np.asarray(y) - cy
    along = np.clip(dx * ax + dy * ay, -half, half)
    return (dx - along * ax) ** 2 + (dy - along * ay) ** 2 <= window**2


def distinct_zones(world: CompiledScenario) -> list[int]:
    """Indices of zones whose Coulomb μ differs from the default surface's."""
    mu0 = float(world.surface0[0])
    return [k for k in range(world.zones.shape[0]) if not math.isclose(world.zones[k, 4], mu0)]


def bump_footprint(bump: np.ndarray) -> np.ndarray:
    """Corners (4, 2) of a bump's ground footprint.

    Across the axis the cylinder of radius r protruding h meets the road at a chord of
    width ``2·sqrt(r² − (r − h)²)``; along the axis it spans its length.
    """
    cx, cy, ax, ay, r, h, half = bump
    w = math.sqrt(max(r * r - (r - h) ** 2, 0.0))
    u, n = np.array([ax, ay]), np.array([-ay, ax])
    c = np.array([cx, cy])
    return np.array([c + su * half * u + sn * w * n for su, sn in
                     ((-1, -1), (1, -1), (1, 1), (-1, 1))])  # fmt: skip


# --------------------------------------------------------------------------- helpers


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI, layout="tight")
    FigureCanvasAgg(fig)  # bind the Agg canvas explicitly: no pyplot, no global backend
    return fig


def _colours(results: dict[str, RunResult]) -> dict[str, str]:
    cycle = colormaps["tab10"].colors
    return {c: cycle[i % len(cycle)] for i, c in enumerate(results)}


def _view(world: CompiledScenario) -> tuple[float, float, float, float]:
    p = world.path
    return (float(p.x.min()) - VIEW_MARGIN, float(p.x.max()) + VIEW_MARGIN,
            float(p.y.min()) - VIEW_MARGIN, float(p.y.max()) + VIEW_MARGIN)  # fmt: skip


def _mu_norm(world: CompiledScenario) -> Normalize:
    mus = np.concatenate([world.zones[:, 4], world.surface0[:1]])
    lo, hi = float(mus.min()), float(mus.max())
    # Uniform ground: widen so the shading is a light, not saturated, colour.
    return Normalize(lo - 0.05, hi + 0.05) if math.isclose(lo, hi) else Normalize(lo, hi)


def _draw_arena(ax: Axes, world: CompiledScenario, *, alpha: float = 0.6,
                labels: bool = True, path: bool = True) -> Normalize:  # fmt: skip
    """Zones shaded by μ, bump footprints and the path on ``ax``; returns the μ scale."""
    x0, x1, y0, y1 = _view(world)
    norm, cmap = _mu_norm(world), colormaps[_ZONE_CMAP]
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=cmap(norm(world.surface0[0])),
                           alpha=alpha * 0.6, lw=0, zorder=0))  # fmt: skip
    for name, (zx0, zx1, zy0, zy1, mu, c) in zip(world.zone_names, world.zones, strict=True):
        ax.add_patch(Rectangle((zx0, zy0), zx1 - zx0, zy1 - zy0, facecolor=cmap(norm(mu)),
                               edgecolor="0.4", lw=0.6, alpha=alpha, zorder=1))  # fmt: skip
        # Label at the centre of the visible part of the zone.
        vx0, vx1, vy0, vy1 = max(zx0, x0), min(zx1, x1), max(zy0, y0), min(zy1, y1)
        if labels and vx0 < vx1 and vy0 < vy1:
            ax.text(0.5 * (vx0 + vx1), 0.5 * (vy0 + vy1) + 0.35 * (vy1 - vy0),
                    f"{name}\nμ={mu:g}, c={c:g} N·s/m", ha="center", va="center", fontsize=8,
                    color="0.2", zorder=5)  # fmt: skip
    for b, bump in enumerate(world.bumps):
        ax.add_patch(Polygon(bump_footprint(bump), closed=True, facecolor=_BUMP_COLOUR,
                             edgecolor="k", lw=0.6, alpha=min(1.0, alpha + 0.3), zorder=3,
                             label="bump" if b == 0 else None))  # fmt: skip
    if path:
        px, py = world.path.x, world.path.y
        if world.path.closed:
            px, py = np.append(px, px[0]), np.append(py, py[0])
        ax.plot(px, py, color="0.3", lw=0.8, ls=":", label="path", zorder=2)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return norm


def _shade_regions(ax: Axes, result: RunResult, world: CompiledScenario, i: int,
                   legend: bool) -> None:  # fmt: skip
    """Shade robot i's time in distinct-μ zones and near bumps, from its log."""
    t = result.t
    cmap, norm = colormaps[_ZONE_CMAP], _mu_norm(world)
    zone = result.channel("zone")[i]
    for k in distinct_zones(world):
        label = f"in {world.zone_names[k]} (μ={world.zones[k, 4]:g})" if legend else None
        for a, b in zone_intervals(t, zone, k):
            ax.axvspan(a, b, color=cmap(norm(world.zones[k, 4])), alpha=0.35, lw=0, label=label)
            label = None
    x, y = result.channel("x")[i], result.channel("y")[i]
    window = world.scenario.arena.bump_window
    label = f"≤ {window:g} m from a bump" if legend else None
    for bump in world.bumps:
        for a, b in mask_intervals(t, near_bump_mask(x, y, bump, window)):
            ax.axvspan(a, b, facecolor="none", edgecolor=_BUMP_COLOUR, hatch="///", lw=0,
                       label=label)  # fmt: skip
            label = None


def _first(results: dict[str, RunResult]) -> RunResult:
    return next(iter(results.values()))


# --------------------------------------------------------------------------- figures


def arena_figure(world: CompiledScenario) -> Figure:
    """The arena: friction zones coloured by μ, bump footprints and the path."""
    fig = _figure(9.0, 5.0)
    ax = fig.add_subplot()
    norm = _draw_arena(ax, world, alpha=0.7)
    fig.colorbar(ScalarMappable(norm, colormaps[_ZONE_CMAP]), ax=ax, label="Coulomb μ",
                 shrink=0.8)  # fmt: skip
    ax.legend(loc="lower right", fontsize=8)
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
    for name, c in _colours(results).items():
        r = results[name]
        ax.plot(r.channel("x")[i], r.channel("y")[i], color=c, lw=1.2, label=name, zorder=4)
        oxr, oyr = r.channel("x_ref")[i], r.channel("y_ref")[i]
        n = min(oxr.size, xr.size)  # a diverged run is shorter
        if r is not first and not (np.allclose(oxr[:n], xr[:n]) and np.allclose(oyr[:n], yr[:n])):
            ax.plot(oxr, oyr, color=c, ls="--", lw=0.8, label=f"reference ({name})", zorder=5)
    ax.plot(xr, yr, color="k", ls="--", lw=0.9, label="reference", zorder=5)


def trajectory_figure(results: dict[str, RunResult], world: CompiledScenario, i: int) -> Figure:
    """Reference and actual trajectory of robot i for every controller over the arena.

    The left panel is the whole arena, the right one zooms on the sample of the largest
    position error of the first controller (tracking errors are centimetres on a
    metres-wide arena). The reference is drawn from the first controller's log, and again
    for any controller whose reference differs (followers tracking their predecessor's
    actual position).
    """
    fig = _figure(11.0, 4.8)
    ax, zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 1.2]})
    first = _first(results)
    for a in (ax, zoom):
        _draw_arena(a, world, alpha=0.25, labels=False, path=False)
        _draw_tracks(a, results, i)
    cx, cy, half = _zoom_window(results, i)
    zoom.set_xlim(cx - half, cx + half)
    zoom.set_ylim(cy - half, cy + half)
    zoom.set_title("zoom on the largest error", fontsize=9)
    ax.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="k",
                           lw=0.8, zorder=6))  # fmt: skip
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, loc="lower right", fontsize=8)
    ax.set_title(f"Trajectory tracking, {first.robots[i]}")
    return fig


def tracking_error_figure(results: dict[str, RunResult], world: CompiledScenario,
                          i: int) -> Figure:  # fmt: skip
    """x and y tracking errors (x_ref − x, y_ref − y) of robot i against time.

    Shaded: time in zones whose μ differs from the default surface, and near bumps,
    both from the first controller's log of that robot.
    """
    fig = _figure(9.0, 5.5)
    axes = fig.subplots(2, 1, sharex=True)
    first = _first(results)
    for ax, axis in zip(axes, ("x", "y"), strict=True):
        _shade_regions(ax, first, world, i, legend=axis == "x")
        for name, c in _colours(results).items():
            r = results[name]
            err = r.channel(f"{axis}_ref")[i] - r.channel(axis)[i]
            ax.plot(r.t, err, color=c, lw=0.9, label=name)
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_ylabel(f"{axis}_ref − {axis} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncols=2)
    axes[0].set_title(f"Position tracking error, {first.robots[i]}")
    axes[1].set_xlabel("t (s)")
    return fig


def gap_error_figure(results: dict[str, RunResult], world: CompiledScenario,
                     pairs: list[int] | None = None) -> Figure:  # fmt: skip
    """Gap error along the path (solid) and in a straight line (dotted) of each pair.

    One subplot per pair (``pairs``: indices k of pair (k, k+1), default all), leader's
    pair first; the first line of each controller in a subplot is the along-path gap
    error of :func:`gap_error_series`.
    """
    first = _first(results)
    shown = list(range(len(first.robots) - 1)) if pairs is None else list(pairs)
    n_pairs = len(shown)
    fig = _figure(9.0, 2.6 * n_pairs + 0.6)
    axes = np.atleast_1d(fig.subplots(n_pairs, 1, sharex=True, squeeze=False)[:, 0])
    colours = _colours(results)
    series = {n: (gap_error_series(r, world), straight_gap_error_series(r))
              for n, r in results.items()}  # fmt: skip
    for k, ax in zip(shown, axes, strict=True):
        for name, c in colours.items():
            along, straight = series[name]
            ax.plot(results[name].t, along[k], color=c, lw=0.9, label=f"{name} (along path)")
        for name, c in colours.items():
            ax.plot(results[name].t, series[name][1][k], color=c, lw=0.8, ls=":",
                    label=f"{name} (straight line)")  # fmt: skip
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_ylabel("gap error (m)")
        ax.set_title(f"Gap error {first.robots[k]} – {first.robots[k + 1]}", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncols=2)
    axes[-1].set_xlabel("t (s)")
    return fig


def _per_controller(results: dict[str, RunResult], title: str,
                    draw: Callable[[Axes, RunResult], None]) -> Figure:  # fmt: skip
    """One stacked subplot per controller, filled by ``draw``."""
    fig = _figure(9.0, 2.6 * len(results) + 0.6)
    axes = fig.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, r) in zip(axes, results.items(), strict=True):
        draw(ax, r)
        ax.set_title(f"{title}, {name}", fontsize=10)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(loc="upper right", fontsize=8, ncols=3)
    axes[-1].set_xlabel("t (s)")
    return fig


def adaptive_gains_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Adaptive gains (controller states named ``K_…``) of robot i, per controller."""

    def draw(ax: Axes, r: RunResult) -> None:
        gains = [s for s in r.state_names if s.startswith("K_")]
        for g in gains:
            ax.plot(r.t, r.channel(g)[i], lw=0.9, label=g)
        if not gains:
            ax.text(0.5, 0.5, "no adaptive gains", transform=ax.transAxes, ha="center")
        ax.set_ylabel("gain (N or N·m)")

    return _per_controller(results, f"Adaptive gains, {_first(results).robots[i]}", draw)


def wheel_torques_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Right and left wheel torques of robot i, per controller."""

    def draw(ax: Axes, r: RunResult) -> None:
        ax.plot(r.t, r.channel("tau_r")[i], lw=0.7, label="τ_r")
        ax.plot(r.t, r.channel("tau_l")[i], lw=0.7, label="τ_l")
        ax.set_ylabel("torque (N·m)")

    return _per_controller(results, f"Wheel torques, {_first(results).robots[i]}", draw)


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


def zone_rms_figure(results: dict[str, RunResult]) -> Figure:
    """Grouped bars of RMS x and y error per zone and bump, one bar per controller."""
    summaries = {n: summarize(r) for n, r in results.items()}
    colours = _colours(results)
    fig = _figure(9.0, 6.0)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, axis in zip(axes, ("x", "y"), strict=True):
        data = {n: pooled_region_rms(s, axis) for n, s in summaries.items()}
        regions = list(dict.fromkeys(reg for d in data.values() for reg in d))
        pos = np.arange(len(regions))
        width = 0.8 / max(len(results), 1)
        for j, (name, d) in enumerate(data.items()):
            vals = [d.get(reg, np.nan) for reg in regions]
            ax.bar(pos + (j - 0.5 * (len(results) - 1)) * width, vals, width, label=name,
                   color=colours[name])  # fmt: skip
        ax.set_xticks(pos, regions)
        ax.set_ylabel(f"RMS {axis} error (m)")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title("Tracking error by zone and near bumps (all robots pooled)")
    axes[1].set_xlabel("region")
    return fig


# --------------------------------------------------------------------------- writing


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    fig.clear()  # free the artists now; the figure is not registered anywhere else
    return path


#: Up to this many robots every robot gets its own figures; beyond, the head and the tail.
MAX_ROBOT_FIGURES = 6


def write_figures(results: dict[str, RunResult], world: CompiledScenario,
                  fig_dir: Path) -> dict[str, Path]:  # fmt: skip
    """Write the paper's result figures as PNG files into ``fig_dir``.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of the same scenario with logs, one per controller (label -> result).
    world : CompiledScenario
        The compiled scenario the runs came from.
    fig_dir : Path
        Output folder (created if missing).

    Returns
    -------
    dict of str to Path
        Figure key -> PNG path: ``arena``, ``trajectory_<robot>``,
        ``tracking_error_<robot>``, ``gap_error`` (with two robots or more),
        ``adaptive_gains``, ``wheel_torques``, ``zone_rms``.
    """
    if not results:
        raise ValueError("write_figures needs at least one run")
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
    return {key: _save(build(), fig_dir / f"{key}.png") for key, build in builders.items()}
