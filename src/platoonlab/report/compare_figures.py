"""The figures of the ``compare-engines`` report: trajectories, errors and contact physics per engine.

Figures use the shared style (:mod:`platoonlab.report.figstyle`) and shade the same
bump region as the metrics (the arena's bump window, docs/model.md §9.5). Any two or three
engines are drawn side by side: a controller's colour, full on the embedded engine, light
on MuJoCo and dark on DART (:func:`platoonlab.report.palette.engine_colour`); the contact
figure has one band of panels per contact engine (docs/model.md §10.5, §10.6). The page that
shows them is :mod:`platoonlab.report.compare`'s, which re-exports these names.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from platoonlab.engine.result import RunResult
from platoonlab.metrics.engines import CONTACT_ENGINES, ENGINE_LABELS, engine_words, engines_of
from platoonlab.report.arena_drawing import draw_arena, view_box
from platoonlab.report.figstyle import DPI, new_figure, save_figure, shade_regions, styled
from platoonlab.report.palette import ENGINE_SHADE, controller_colour, engine_colour, robot_style
from platoonlab.report.series import gap_error_series
from platoonlab.scenario.compile import CompiledScenario

#: Line widths of the engines (their shades differ too, :func:`engine_colour`).
_WIDTH = {"embedded": 1.1, "mujoco": 0.9, "dart": 1.0}
#: Smallest half-width (m) of the zoom on where the engines' trajectories differ most.
ZOOM_MIN_HALF = 0.3
#: Side of the square zoom panel, as a fraction of the arena panel's smaller side.
ZOOM_SHARE = 0.6


def _shades(engines: list[str]) -> str:
    """``"embedded (full colour), MuJoCo (light) and DART (dark)"``."""
    parts = [f"{ENGINE_LABELS.get(e, e)} ({ENGINE_SHADE.get(e, 'full colour')})" for e in engines]
    return ", ".join(parts[:-1]) + f" and {parts[-1]}" if len(parts) > 1 else "".join(parts)


def captions(engines: list[str]) -> dict[str, tuple[str, str]]:
    """Figure key -> (title, caption) of the comparison figures of these engines.

    Parameters
    ----------
    engines : list of str
        The engines compared, in column order.
    """
    touching = engine_words([e for e in engines if e in CONTACT_ENGINES], " and ")
    return {
        "trajectories": (
            f"Trajectories on {engine_words(engines, ', ')}",
            f"Every robot's path on {_shades(engines)} over the arena, in the controller's"
            " colour, one line style per robot; the right panel zooms on the sample where the"
            " leader's paths on two engines differ most.",
        ),
        "errors": (
            f"Tracking and gap errors on {engine_words(engines, ', ')}",
            "Position error ‖(x_ref − x, y_ref − y)‖ per robot (top) and gap error along the path per"
            f" pair (bottom), {_shades(engines)}, one line style per robot or pair; shaded: the"
            f" leader's time in distinct-μ zones and near bumps ({engines[0]} log).",
        ),
        "contact": (
            f"{touching} contact physics",
            "Lateral slip, wheel slip (rim speed − ground speed; right wheel full colour, left light)"
            f" and forward speed on {touching}, one band of panels per engine, one line style per"
            " robot; shaded as above, from each engine's log.",
        ),
    }


def _divergence_zoom(a: RunResult, b: RunResult) -> tuple[float, float, float]:
    """Centre and half-width of a zoom on where the leader's paths on a and b differ most."""
    k = min(a.t.size, b.t.size)
    d = np.hypot(a.channel("x")[0, :k] - b.channel("x")[0, :k], a.channel("y")[0, :k] - b.channel("y")[0, :k])
    j = int(np.argmax(d))
    return float(a.channel("x")[0, j]), float(a.channel("y")[0, j]), max(3.0 * float(d[j]), ZOOM_MIN_HALF)


def _widest_zoom(runs: list[RunResult]) -> tuple[float, float, float]:
    """:func:`_divergence_zoom` of the pair of runs whose leaders part the most."""
    zooms = [_divergence_zoom(a, b) for i, a in enumerate(runs) for b in runs[i + 1 :]]
    return max(zooms, key=lambda z: z[2])


def _shade_leader(ax: Axes, r: RunResult, world: CompiledScenario, legend: bool) -> None:
    shade_regions(ax, r.t, r.channel("x")[0], r.channel("y")[0], r.channel("zone")[0], world, legend)


def zoom_ratios(world: CompiledScenario) -> tuple[float, float]:
    """Width ratios (arena, zoom) that keep the square zoom panel narrower than the arena.

    Both panels have equal aspect and share the row's height, so the arena panel's
    width is its view's aspect (width / height) times that height; the zoom gets
    :data:`ZOOM_SHARE` of the smaller of the arena's width and height.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario (its :func:`~platoonlab.report.figstyle.view_box`).
    """
    x0, x1, y0, y1 = view_box(world)
    aspect = (x1 - x0) / max(y1 - y0, 1e-9)
    return aspect, ZOOM_SHARE * min(aspect, 1.0)


@styled
def trajectories_figure(
    world: CompiledScenario, results: dict[tuple[str, str], RunResult], controllers: list[str]
) -> Figure:
    """Per controller: the arena with every engine's trajectories and a zoom where they part.

    The zoom is centred on the sample where the leader's paths on two engines are
    farthest apart (the pair of engines that part the most),
    at least :data:`ZOOM_MIN_HALF` wide on each side; its panel is narrower than the
    arena's (:func:`zoom_ratios`).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for two or more engines of
        :data:`platoonlab.metrics.engines.ENGINES` (in the order of the keys) and every
        controller; a diverged run is drawn up to its divergence.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
    engines = engines_of(results)
    aspect, zoom = zoom_ratios(world)
    # At most 10 in of panels across and 6 in high; the figure is as wide as its panels need
    # (a tall arena gives a narrow figure), plus the axis labels.
    row_h = min(10.0 / (aspect + zoom), 6.0)
    fig = new_figure(max(row_h * (aspect + zoom) + 1.2, 4.5), (row_h + 0.7) * len(controllers) + 0.6)
    axes = fig.subplots(len(controllers), 2, squeeze=False, width_ratios=[aspect, zoom])
    for row, c in zip(axes, controllers, strict=True):
        for ax in row:
            draw_arena(ax, world, alpha=0.2, labels=False, path=False)
            ax.grid(False)
            for e in engines:
                r = results[(e, c)]
                for i, n in enumerate(r.robots):
                    ax.plot(
                        r.channel("x")[i],
                        r.channel("y")[i],
                        ls=robot_style(i),
                        color=engine_colour(c, e),
                        lw=_WIDTH.get(e, 1.0),
                        label=f"{n}, {e}",
                    )
        cx, cy, half = _widest_zoom([results[(e, c)] for e in engines])
        row[1].set_xlim(cx - half, cx + half)
        row[1].set_ylim(cy - half, cy + half)
        row[0].add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="k", lw=0.8))
        shades = ", ".join(f"{ENGINE_SHADE.get(e, 'full colour')} {ENGINE_LABELS.get(e, e)}" for e in engines)
        row[0].set_title(f"Trajectories, {c}:\n{shades}")
        row[1].set_title(f"zoom: largest engine difference\n({2 * half:.2g} m wide)")
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(6, len(h)))
    return fig


@styled
def errors_figure(
    world: CompiledScenario, results: dict[tuple[str, str], RunResult], controllers: list[str]
) -> Figure:
    """Position error per robot and gap error along the path per pair, on every engine.

    Top row ‖(x_ref − x, y_ref − y)‖ (m, docs/model.md §9.3); bottom row the gap error
    along the path (m, docs/model.md §9.4); one column per controller, in its colour: full on the
    embedded engine, light on MuJoCo, dark on DART, one line style per robot or pair.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for two or more engines of
        :data:`platoonlab.metrics.engines.ENGINES` (in the order of the keys) and every
        controller; a diverged run is drawn up to its divergence.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
    engines = engines_of(results)
    fig = new_figure(max(10.0, 6.0 * len(controllers) + 1.0), 6.5)
    axes = fig.subplots(2, len(controllers), squeeze=False, sharex=True)
    for j, c in enumerate(controllers):
        for ax in axes[:, j]:
            _shade_leader(ax, results[(engines[0], c)], world, legend=j == 0 and ax is axes[0, 0])
        for e in engines:
            r = results[(e, c)]
            err = np.hypot(r.channel("x_ref") - r.channel("x"), r.channel("y_ref") - r.channel("y"))
            for i, n in enumerate(r.robots):
                axes[0, j].plot(
                    r.t,
                    err[i],
                    ls=robot_style(i),
                    color=engine_colour(c, e),
                    lw=_WIDTH.get(e, 1.0),
                    label=f"{n}, {e}",
                )
            gaps = gap_error_series(r, world)
            for k in range(gaps.shape[0]):
                axes[1, j].plot(
                    r.t,
                    gaps[k],
                    ls=robot_style(k + 1),
                    color=engine_colour(c, e),
                    lw=_WIDTH.get(e, 1.0),
                    label=f"{r.robots[k]}–{r.robots[k + 1]}, {e}",
                )
        axes[0, j].set_title(f"Position tracking error, {c}")
        axes[1, j].set_title(f"Gap error along the path, {c}")
        axes[0, j].set_ylabel("position error (m)")
        axes[1, j].set_ylabel("gap error (m)")
        axes[1, j].set_xlabel("t (s)")
        axes[1, j].legend(loc="upper right", ncols=2)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(6, len(h)))
    return fig


@styled
def contact_figure(
    world: CompiledScenario, results: dict[tuple[str, str], RunResult], controllers: list[str]
) -> Figure:
    """Each contact engine's lateral slip, wheel slip and speed per robot, with bump-window shading.

    Reads the MuJoCo and DART runs' ``lateral_slip``, ``wheel_slip_r`` and
    ``wheel_slip_l`` series (m/s) and the forward speed ``v`` (m/s); one column per
    controller, one band of three rows per contact engine
    (:data:`platoonlab.metrics.engines.CONTACT_ENGINES`, docs/model.md §10.5, §10.6).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series; only the runs of contact
        engines are read.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
    touching = [e for e in engines_of(results) if e in CONTACT_ENGINES]
    fig = new_figure(max(10.0, 6.0 * len(controllers) + 1.0), 7.2 * len(touching) + 0.8)
    axes = fig.subplots(3 * len(touching), len(controllers), squeeze=False, sharex=True)
    for band, e in enumerate(touching):
        rows, word = axes[3 * band : 3 * band + 3], ENGINE_LABELS.get(e, e)
        for j, c in enumerate(controllers):
            r = results[(e, c)]
            for ax in rows[:, j]:
                _shade_leader(ax, r, world, legend=ax is axes[0, 0])
            for i, n in enumerate(r.robots):
                ls, full, light = robot_style(i), controller_colour(c), engine_colour(c, "mujoco")
                rows[0, j].plot(r.t, r.extra["lateral_slip"][i], ls=ls, color=full, lw=0.8, label=n)
                slip_r, slip_l = r.extra["wheel_slip_r"][i], r.extra["wheel_slip_l"][i]
                rows[1, j].plot(r.t, slip_r, ls=ls, color=full, lw=0.8, label=f"{n} right")
                rows[1, j].plot(r.t, slip_l, ls=ls, color=light, lw=0.8, label=f"{n} left")
                rows[2, j].plot(r.t, r.channel("v")[i], ls=ls, color=full, lw=0.8, label=n)
            rows[0, j].set_title(f"{word} lateral slip, {c}")
            rows[1, j].set_title(f"{word} wheel slip, {c}")
            rows[2, j].set_title(f"{word} forward speed, {c}")
            rows[0, j].set_ylabel("lateral slip (m/s)")
            rows[1, j].set_ylabel("rim − ground speed (m/s)")
            rows[2, j].set_ylabel("v (m/s)")
            rows[1, j].legend(loc="upper right", ncols=3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(6, len(h)))
    return fig


def write_comparison_figures(
    world: CompiledScenario,
    results: dict[tuple[str, str], RunResult],
    controllers: list[str],
    folder: Path,
    *,
    fmt: str = "png",
    dpi: float = DPI,
) -> dict[str, Path]:
    """Write ``trajectories``, ``errors`` and ``contact`` into ``folder``; key -> file.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for two or more engines of
        :data:`platoonlab.metrics.engines.ENGINES` (in the order of the keys) and every
        controller; a diverged run is drawn up to its divergence.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    folder : Path
        Output folder (created if missing).
    fmt : {"png", "svg", "pdf"}
        File format; a PDF also gets a PNG beside it for the HTML page.
    dpi : float
        Resolution of raster output (dots per inch).

    Returns
    -------
    dict of str to Path
        Figure key -> file, for :func:`write_comparison_page`.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    builders = {"trajectories": trajectories_figure, "errors": errors_figure, "contact": contact_figure}
    return {k: save_figure(b(world, results, controllers), folder / k, fmt, dpi) for k, b in builders.items()}
