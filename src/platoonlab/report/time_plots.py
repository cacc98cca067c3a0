"""Result figures against time: tracking error, gap error, adaptive gains, wheel torques.

One figure per robot (or for the platoon's pairs), one line or panel per controller,
each controller in its own colour (:func:`platoonlab.report.palette.controller_colour`),
in the shared style of :mod:`platoonlab.report.figstyle`. The error figures show the
whole run beside a zoom from ``timing.steady_after`` on (the start-up transient is
decimetres, the steady error millimetres) and shade the time in distinct-μ zones and
near bumps, from the logs and the compiled scenario (docs/model.md §9.5).
:func:`platoonlab.report.plots.write_figures` saves them with the other figures.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from platoonlab.engine.result import RunResult
from platoonlab.report.figstyle import legend_below, new_figure, shade_regions, steady_limits, styled
from platoonlab.report.palette import colours, controller_colour
from platoonlab.report.series import gap_error_series, moving_mean, straight_gap_error_series
from platoonlab.scenario.compile import CompiledScenario

#: Units of the adaptive gains (ξ_v = ‖(e_v, ∫e_v)‖, ξ_ω likewise; docs/model.md §7.3).
GAIN_UNITS = {
    "K_v": "N",
    "K_v0": "N",
    "K_v1": "N per unit ξ_v",
    "K_w2": "N per unit ξ_ω",
    "K_w": "N·m",
    "K_w0": "N·m",
    "K_w1": "N·m per unit ξ_ω",
    "K_v2": "N·m per unit ξ_v",
}
#: Window (s) of the moving mean drawn over the raw wheel torques.
TORQUE_MEAN_WINDOW = 0.25


def _first(results: dict[str, RunResult]) -> RunResult:
    return next(iter(results.values()))


def _steady_after(world: CompiledScenario) -> float:
    return float(world.scenario.timing.steady_after)


def _zoom_time(ax: Axes, full: Axes, t: np.ndarray, series: list[np.ndarray], t0: float) -> None:
    """Limit ``ax`` to t ≥ t0 and the range of ``series`` there, and mark t0 on ``full``.

    ``ax`` is hidden when no sample is at t ≥ t0.
    """
    lim = steady_limits(t, series, t0)
    if lim is None or t0 >= t[-1]:
        ax.set_visible(False)
        return
    ax.set_xlim(t0, float(t[-1]))
    ax.set_ylim(*lim)
    full.axvline(t0, color="0.3", lw=0.6, ls="--")


@styled
def tracking_error_figure(results: dict[str, RunResult], world: CompiledScenario, i: int) -> Figure:
    """x and y tracking errors (x_ref − x, y_ref − y) of robot i against time.

    Left: the whole run; right: from ``timing.steady_after`` on, with its own y-range.
    Shaded: time in zones whose μ differs from the default surface, and near bumps,
    both from the first controller's log of that robot.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario with their time series, controller label -> run, in
        legend order; the first one's log gives the shading.
    world : CompiledScenario
        The compiled scenario of the runs (zones, bumps, ``timing.steady_after``).
    i : int
        Index of the robot (0: the leader).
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
    legend_below(fig, axes[0, 0])
    return fig


@styled
def gap_error_figure(
    results: dict[str, RunResult], world: CompiledScenario, pairs: list[int] | None = None
) -> Figure:
    """Gap error along the path (solid) and in a straight line (dotted) of each pair.

    One row per pair (``pairs``: indices k of pair (k, k+1), default all), leader's pair
    first; left the whole run, right from ``timing.steady_after`` on. Shaded: the
    follower's time in distinct-μ zones and near bumps (first controller's log). The
    first line of each controller in a panel is the along-path gap error of
    :func:`~platoonlab.report.series.gap_error_series`, the second the straight-line
    one (docs/model.md §9.4).

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario with their time series, controller label -> run, in
        legend order; the first one's log gives the shading.
    world : CompiledScenario
        The compiled scenario of the runs (zones, bumps, ``timing.steady_after``).
    pairs : list of int, optional
        Which pairs to show, by the index k of the pair's leader (pair k, k+1); None:
        every pair. Needs two robots or more.
    """
    first = _first(results)
    shown = list(range(len(first.robots) - 1)) if pairs is None else list(pairs)
    fig = new_figure(11.0, 2.4 * len(shown) + 1.0)
    axes = fig.subplots(len(shown), 2, sharex="col", squeeze=False, width_ratios=[1.4, 1])
    series = {
        n: (gap_error_series(r, world), straight_gap_error_series(r, world)) for n, r in results.items()
    }
    t0 = _steady_after(world)
    for k, row in zip(shown, axes, strict=True):
        f = k + 1
        for ax in row:
            shade_regions(
                ax,
                first.t,
                first.channel("x")[f],
                first.channel("y")[f],
                first.channel("zone")[f],
                world,
                legend=ax is axes[0, 0],
            )
        lines = []
        for name, c in colours(results).items():
            along, straight = series[name]
            lines += [along[k], straight[k]]
            for ax in row:
                ax.plot(results[name].t, along[k], color=c, lw=0.9, label=f"{name}, along the path")
                ax.plot(results[name].t, straight[k], color=c, lw=0.8, ls=":", label=f"{name}, straight line")
        for ax in row:
            ax.axhline(0.0, color="0.5", lw=0.5)
        row[0].set_ylabel("gap error (m)")
        row[0].set_title(f"Gap error {first.robots[k]} – {first.robots[k + 1]}: whole run")
        row[1].set_title(f"steady state, t ≥ {t0:g} s (zoomed)")
        _zoom_time(row[1], row[0], first.t, lines, t0)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    legend_below(fig, axes[0, 0])
    return fig


def _gain_grid(r: RunResult) -> list[list[str | None]]:
    """Gain names of a controller as rows × (force channel, torque channel)."""
    gains = [s for s in r.state_names if s.startswith("K_")]
    force = [g for g in gains if GAIN_UNITS.get(g, "").startswith("N ") or GAIN_UNITS.get(g) == "N"]
    torque = [g for g in gains if g not in force]
    n = max(len(force), len(torque), 1)
    return [[force[j] if j < len(force) else None, torque[j] if j < len(torque) else None] for j in range(n)]


@styled
def adaptive_gains_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Adaptive gains (controller states ``K_…``) of robot i: one panel per gain.

    Per controller a block of panels, the gains of the force law (ρ_v, in N) on the
    left and of the torque law (ρ_ω, in N·m) on the right, each with its own unit
    (:data:`GAIN_UNITS`; docs/model.md §7.3). A controller with no ``K_…`` states gets
    one panel saying so.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario with their time series, controller label -> run, in
        legend order.
    i : int
        Index of the robot (0: the leader).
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
                ax.plot(r.t, r.channel(g)[i], lw=0.9, color=controller_colour(name), label=name)
                ax.set_ylabel(f"{g} ({GAIN_UNITS.get(g, '?')})")
        if not any(g for row in grid for g in row):
            axes[0, 0].set_visible(True)
            axes[0, 0].text(0.5, 0.5, "no adaptive gains", transform=axes[0, 0].transAxes, ha="center")
        for ax in axes[-1]:
            ax.set_xlabel("t (s)")
        sub.suptitle(f"Adaptive gains of {robot}, {name}: force law (left), torque law (right)")
    return fig


@styled
def wheel_torques_figure(results: dict[str, RunResult], i: int = 0) -> Figure:
    """Right and left wheel torques of robot i, per controller, each in its own panel.

    The raw torque is drawn light (switching makes it a band) under its moving mean
    over :data:`TORQUE_MEAN_WINDOW` seconds; both wheels share the y-range.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs of one scenario with their time series, controller label -> run, in
        legend order.
    i : int
        Index of the robot (0: the leader).
    """
    fig = new_figure(11.0, 2.4 * len(results) + 0.8)
    axes = fig.subplots(len(results), 2, sharex=True, sharey=True, squeeze=False)
    robot = _first(results).robots[i]
    for j, (row, (name, r)) in enumerate(zip(axes, results.items(), strict=True)):
        dt = float(np.median(np.diff(r.t))) if r.t.size > 1 else 1.0
        n = max(int(round(TORQUE_MEAN_WINDOW / dt)), 1)
        c = controller_colour(name)
        for ax, ch, side in zip(row, ("tau_r", "tau_l"), ("right", "left"), strict=True):
            tau = r.channel(ch)[i]
            first_row = j == 0
            ax.plot(r.t, tau, color=c, lw=0.5, alpha=0.35, label="raw" if first_row else None)
            ax.plot(
                r.t,
                moving_mean(tau, n),
                color=c,
                lw=1.2,
                label=f"mean over {TORQUE_MEAN_WINDOW:g} s" if first_row else None,
            )
            ax.set_title(f"{side} wheel τ_{side[0]}, {name}")
            if first_row:
                ax.legend(loc="upper right")
        row[0].set_ylabel("torque (N·m)")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(f"Wheel torques of {robot}")
    return fig
