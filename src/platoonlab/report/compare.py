"""The sim-to-sim report of ``compare-engines``: figures and the HTML page.

Figures use the shared style (:mod:`platoonlab.report.figstyle`) and shade the same
bump region as the metrics (the arena's bump window, docs/model.md §9.5).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from platoonlab.engine.result import RunResult
from platoonlab.metrics.engines import CONTACT_LIMITS, ENGINES
from platoonlab.report.figstyle import (
    DPI,
    draw_arena,
    embeddable,
    new_figure,
    save_figure,
    shade_regions,
    styled,
    view_box,
)  # fmt: skip
from platoonlab.report.labels import TABLES, column_label
from platoonlab.report.page import Section, figure_block, table_block, write_page
from platoonlab.report.palette import controller_colour, engine_colour, robot_style
from platoonlab.report.series import gap_error_series
from platoonlab.scenario.compile import CompiledScenario

#: Line widths of the engines (MuJoCo's lines are also lighter, :func:`engine_colour`).
_WIDTH = {"embedded": 1.1, "mujoco": 0.9}
#: Headings of the contact table's status columns.
_CONTACT_LABELS = {"status": "run status", "contact": "robot (flipped or lost)",
                   "lost_at_s": "lost at (s)", "flipped_at_s": "flipped at (s)"}  # fmt: skip
#: Smallest half-width (m) of the zoom on where the engines' trajectories differ most.
ZOOM_MIN_HALF = 0.3
#: Side of the square zoom panel, as a fraction of the arena panel's smaller side.
ZOOM_SHARE = 0.6

CAPTIONS = {
    "trajectories": ("Trajectories on both engines",
                     "Every robot's path on the embedded (full colour) and MuJoCo (light) engine over the"
                     " arena, in the controller's colour, one line style per robot; the right panel zooms on"
                     " the sample where the leader's two paths differ most."),
    "errors": ("Tracking and gap errors on both engines",
               "Position error ‖(x_ref − x, y_ref − y)‖ per robot (top) and gap error along the path per"
               " pair (bottom), embedded (full colour) and MuJoCo (light), one line style per robot or pair;"
               " shaded: the leader's time in distinct-μ zones and near bumps (embedded log)."),
    "contact": ("MuJoCo contact physics",
                "Lateral slip, wheel slip (rim speed − ground speed; right wheel full colour, left light)"
                " and forward speed on MuJoCo, one line style per robot; shaded as above, from the MuJoCo"
                " log."),
}  # fmt: skip


def _divergence_zoom(a: RunResult, b: RunResult) -> tuple[float, float, float]:
    """Centre and half-width of a zoom on where the leader's paths on a and b differ most."""
    k = min(a.t.size, b.t.size)
    d = np.hypot(a.channel("x")[0, :k] - b.channel("x")[0, :k], a.channel("y")[0, :k] - b.channel("y")[0, :k])
    j = int(np.argmax(d))
    return float(a.channel("x")[0, j]), float(a.channel("y")[0, j]), max(3.0 * float(d[j]), ZOOM_MIN_HALF)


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
def trajectories_figure(world: CompiledScenario, results: dict[tuple[str, str], RunResult],
                        controllers: list[str]) -> Figure:  # fmt: skip
    """Per controller: the arena with both engines' trajectories and a zoom where they part.

    The zoom is centred on the sample where the leader's two paths are farthest apart,
    at least :data:`ZOOM_MIN_HALF` wide on each side; its panel is narrower than the
    arena's (:func:`zoom_ratios`).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for both engines
        (:data:`platoonlab.metrics.engines.ENGINES`) and every controller; a diverged
        run is drawn up to its divergence.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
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
            for e in ENGINES:
                r = results[(e, c)]
                for i, n in enumerate(r.robots):
                    ax.plot(r.channel("x")[i], r.channel("y")[i], ls=robot_style(i),
                            color=engine_colour(c, e), lw=_WIDTH[e], label=f"{n}, {e}")  # fmt: skip
        cx, cy, half = _divergence_zoom(results[(ENGINES[0], c)], results[(ENGINES[1], c)])
        row[1].set_xlim(cx - half, cx + half)
        row[1].set_ylim(cy - half, cy + half)
        row[0].add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="k", lw=0.8))
        row[0].set_title(f"Trajectories, {c}:\nfull colour embedded, light MuJoCo")
        row[1].set_title(f"zoom: largest engine difference\n({2 * half:.2g} m wide)")
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(6, len(h)))
    return fig


@styled
def errors_figure(world: CompiledScenario, results: dict[tuple[str, str], RunResult],
                  controllers: list[str]) -> Figure:  # fmt: skip
    """Position error per robot and gap error along the path per pair, both engines.

    Top row ‖(x_ref − x, y_ref − y)‖ (m, docs/model.md §9.3); bottom row the gap error
    along the path (m, docs/model.md §9.4); one column per controller, in its colour: full on the
    embedded engine, light on MuJoCo, one line style per robot or pair.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for both engines
        (:data:`platoonlab.metrics.engines.ENGINES`) and every controller; a diverged
        run is drawn up to its divergence.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
    fig = new_figure(max(10.0, 6.0 * len(controllers) + 1.0), 6.5)
    axes = fig.subplots(2, len(controllers), squeeze=False, sharex=True)
    for j, c in enumerate(controllers):
        for ax in axes[:, j]:
            _shade_leader(ax, results[(ENGINES[0], c)], world, legend=j == 0 and ax is axes[0, 0])
        for e in ENGINES:
            r = results[(e, c)]
            err = np.hypot(r.channel("x_ref") - r.channel("x"), r.channel("y_ref") - r.channel("y"))
            for i, n in enumerate(r.robots):
                axes[0, j].plot(r.t, err[i], ls=robot_style(i), color=engine_colour(c, e), lw=_WIDTH[e],
                                label=f"{n}, {e}")  # fmt: skip
            gaps = gap_error_series(r, world)
            for k in range(gaps.shape[0]):
                axes[1, j].plot(r.t, gaps[k], ls=robot_style(k + 1), color=engine_colour(c, e), lw=_WIDTH[e],
                                label=f"{r.robots[k]}–{r.robots[k + 1]}, {e}")  # fmt: skip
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
def contact_figure(world: CompiledScenario, results: dict[tuple[str, str], RunResult],
                   controllers: list[str]) -> Figure:  # fmt: skip
    """MuJoCo's lateral slip, wheel slip and speed per robot, with bump-window shading.

    Reads the MuJoCo runs' ``lateral_slip``, ``wheel_slip_r`` and ``wheel_slip_l``
    series (m/s) and the forward speed ``v`` (m/s); one column per controller.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series; only the
        ``("mujoco", controller)`` runs are read.
    controllers : list of str
        Controller labels, one row (or column) of panels each, in this order.
    """
    fig = new_figure(max(10.0, 6.0 * len(controllers) + 1.0), 8.0)
    axes = fig.subplots(3, len(controllers), squeeze=False, sharex=True)
    for j, c in enumerate(controllers):
        r = results[("mujoco", c)]
        for ax in axes[:, j]:
            _shade_leader(ax, r, world, legend=ax is axes[0, 0])
        for i, n in enumerate(r.robots):
            ls, full, light = robot_style(i), controller_colour(c), engine_colour(c, "mujoco")
            axes[0, j].plot(r.t, r.extra["lateral_slip"][i], ls=ls, color=full, lw=0.8, label=n)
            axes[1, j].plot(r.t, r.extra["wheel_slip_r"][i], ls=ls, color=full, lw=0.8, label=f"{n} right")
            axes[1, j].plot(r.t, r.extra["wheel_slip_l"][i], ls=ls, color=light, lw=0.8, label=f"{n} left")
            axes[2, j].plot(r.t, r.channel("v")[i], ls=ls, color=full, lw=0.8, label=n)
        axes[0, j].set_title(f"MuJoCo lateral slip, {c}")
        axes[1, j].set_title(f"MuJoCo wheel slip, {c}")
        axes[2, j].set_title(f"MuJoCo forward speed, {c}")
        axes[0, j].set_ylabel("lateral slip (m/s)")
        axes[1, j].set_ylabel("rim − ground speed (m/s)")
        axes[2, j].set_ylabel("v (m/s)")
        axes[2, j].set_xlabel("t (s)")
        axes[1, j].legend(loc="upper right", ncols=3)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(6, len(h)))
    return fig


def write_comparison_figures(world: CompiledScenario, results: dict[tuple[str, str], RunResult],
                             controllers: list[str], folder: Path, *, fmt: str = "png",
                             dpi: float = DPI) -> dict[str, Path]:  # fmt: skip
    """Write ``trajectories``, ``errors`` and ``contact`` into ``folder``; key -> file.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario of the runs (arena, zones, bumps).
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> run with its time series, for both engines
        (:data:`platoonlab.metrics.engines.ENGINES`) and every controller; a diverged
        run is drawn up to its divergence.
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


def write_comparison_page(target: Path, title: str, tables: dict[str, pd.DataFrame],
                          contact: pd.DataFrame, runs: pd.DataFrame, figures: dict[str, Path],
                          notes: list[str], meta: dict[str, Any], *, flags: dict[str, str] | None = None,
                          stopped: list[str] | None = None, headline: str = "",
                          lead: list[Section] | None = None) -> Path:  # fmt: skip
    """Write the self-contained sim-to-sim page (runs, Tables I/II, contact table, figures).

    ``headline`` (runs that stopped early, robots lost or flipped) opens the page; the
    runs that stopped early (``stopped``) are named above the tables, and the columns of
    Tables I and II of such a run carry its status in their heading; robots lost or
    flipped (:func:`platoonlab.metrics.engines.robot_flags`) are flagged in the contact
    table, and ``notes`` should name them.

    Parameters
    ----------
    target : Path
        The HTML file (replaced atomically).
    title : str
        Page title.
    tables : dict of str to pandas.DataFrame
        Tables I and II by short name (``table1_tracking``, ``table2_gap``), from
        :func:`platoonlab.metrics.engines.comparison_tables`; values in metres.
    contact : pandas.DataFrame
        MuJoCo contact metrics per controller and robot
        (:func:`platoonlab.metrics.engines.contact_summary`).
    runs : pandas.DataFrame
        One row per engine and controller: ``status`` (``"diverged at 7.90 s"`` or
        ``"completed (75.00 s)"``), wall and simulated time (s), real-time factor, and
        ``diverged`` (the divergence, or ``"no"``).
    figures : dict of str to Path
        Figure key (``trajectories``, ``errors``, ``contact``) -> file, from
        :func:`write_comparison_figures`.
    notes : list of str
        Remarks listed at the end.
    meta : dict
        Key facts under the title (scenario, engines, controllers).
    flags : dict of str to str, optional
        Column of Tables I and II (``"<controller> <engine>"``) -> the status of its run,
        for the runs that stopped early.
    stopped : list of str, optional
        The runs that stopped early, one line each (shown above the tables).
    headline : str
        One line under the title counting what is flagged; empty for none.
    lead : list of Section, optional
        Sections before the runs (the verdict on each engine, :mod:`platoonlab.report.verdict`).

    Returns
    -------
    Path
        ``target``.
    """
    flags, stopped = flags or {}, stopped or []
    runs_sec = Section("Runs", tables=[
        table_block(runs, "Runs on each engine", fmt=lambda v: f"{v:.3f}",
                    note="A diverged run is reported up to its divergence.")])  # fmt: skip
    tsec = Section("Tables", paragraphs=["Columns: controller and engine; values in metres.", *stopped])
    for key, df in tables.items():
        title_, unit, note = TABLES[key]
        heads = {col: f"{column_label(col, unit)} — {flag}" for col, flag in flags.items()
                 if col in df.columns}  # fmt: skip
        if heads:
            note += " Columns marked “diverged at …” cover only the seconds before the divergence."
        tsec.tables.append(table_block(df, f"{title_}, embedded vs MuJoCo", unit=unit, note=note,
                                       labels=heads))  # fmt: skip
    tsec.tables.append(table_block(contact, "Contact physics (MuJoCo only)", labels=_CONTACT_LABELS,
                                   note="Bump transient: within the arena's bump window of a bump. Contact:"
                                   f" a robot is lost once a wheel slips faster than"
                                   f" {CONTACT_LIMITS.slip_speed_factor:g}× the reference speed, flipped once"
                                   f" its pitch exceeds {CONTACT_LIMITS.max_pitch_deg:g}°."))  # fmt: skip
    fsec = Section("Figures", figures=[figure_block(*CAPTIONS[k], embeddable(p)) for k, p in figures.items()])
    sections = [*(lead or []), runs_sec, tsec, fsec, Section("Notes", items=notes)]
    return write_page(target, title, sections, meta=meta, intro=[headline] if headline else [])
