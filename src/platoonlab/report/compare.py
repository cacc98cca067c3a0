"""The sim-to-sim report of ``compare-engines``: the HTML page.

The page shows the runs, Tables I and II of every engine side by side, the contact table
and the figures of :mod:`platoonlab.report.compare_figures` (re-exported here:
:func:`write_comparison_figures`, :func:`trajectories_figure`, :func:`errors_figure`,
:func:`contact_figure`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from platoonlab.metrics.engines import CONTACT_ENGINES, CONTACT_LIMITS, engine_words

# The figures live in platoonlab.report.compare_figures; their names stay importable from here.
from platoonlab.report.compare_figures import ZOOM_MIN_HALF as ZOOM_MIN_HALF
from platoonlab.report.compare_figures import ZOOM_SHARE as ZOOM_SHARE
from platoonlab.report.compare_figures import captions
from platoonlab.report.compare_figures import contact_figure as contact_figure
from platoonlab.report.compare_figures import errors_figure as errors_figure
from platoonlab.report.compare_figures import trajectories_figure as trajectories_figure
from platoonlab.report.compare_figures import write_comparison_figures as write_comparison_figures
from platoonlab.report.compare_figures import zoom_ratios as zoom_ratios
from platoonlab.report.figstyle import embeddable
from platoonlab.report.labels import TABLES, column_label
from platoonlab.report.page import Section, figure_block, table_block, write_page

#: Headings of the contact table's status columns.
_CONTACT_LABELS = {
    "status": "run status",
    "contact": "robot (flipped or lost)",
    "lost_at_s": "lost at (s)",
    "flipped_at_s": "flipped at (s)",
    "bump_lift_max": "lift at bumps (m)",
}


def write_comparison_page(
    target: Path,
    title: str,
    tables: dict[str, pd.DataFrame],
    contact: pd.DataFrame,
    runs: pd.DataFrame,
    figures: dict[str, Path],
    notes: list[str],
    meta: dict[str, Any],
    *,
    flags: dict[str, str] | None = None,
    stopped: list[str] | None = None,
    headline: str = "",
    lead: list[Section] | None = None,
    spread: dict[str, pd.DataFrame] | None = None,
) -> Path:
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
        Contact metrics per contact engine, controller and robot
        (:func:`platoonlab.metrics.engines.build_comparison`'s ``contact``).
    runs : pandas.DataFrame
        One row per engine and controller, in column order (its ``engine`` names the
        engines of the titles and captions): ``status`` (``"diverged at 7.90 s"`` or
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
    spread : dict of str to pandas.DataFrame, optional
        Tables I and II over each engine's ensemble, mean ± half-width per cell
        (:func:`platoonlab.cli.engine_runs.ensemble_tables`), shown after the tables;
        None or empty: no ensemble.

    Returns
    -------
    Path
        ``target``.
    """
    flags, stopped = flags or {}, stopped or []
    engines = list(dict.fromkeys(runs["engine"]))
    touching = [e for e in engines if e in CONTACT_ENGINES]
    words = engine_words(engines)
    runs_sec = Section(
        "Runs",
        tables=[
            table_block(
                runs,
                "Runs on each engine",
                fmt=lambda v: f"{v:.3f}",
                note="A diverged run is reported up to its divergence.",
            )
        ],
    )
    tsec = Section("Tables", paragraphs=["Columns: controller and engine; values in metres.", *stopped])
    for key, df in tables.items():
        title_, unit, note = TABLES[key]
        heads = {
            col: f"{column_label(col, unit)} — {flag}" for col, flag in flags.items() if col in df.columns
        }
        if heads:
            note += " Columns marked “diverged at …” cover only the seconds before the divergence."
        tsec.tables.append(table_block(df, f"{title_}, {words}", unit=unit, note=note, labels=heads))
    for key, df in (spread or {}).items():
        title_, unit, note = TABLES["ensemble_table1" if key == "table1_tracking" else "ensemble_table2"]
        heads = {col: f"{col} ({unit})" for col in df.columns if col not in ("row", "quantity")}
        tsec.tables.append(table_block(df, f"{title_}, {words}", unit=unit, note=note, labels=heads))
    only = " only" if len(touching) == 1 else ""
    tsec.tables.append(
        table_block(
            contact,
            f"Contact physics ({engine_words(touching, ' and ')}{only})",
            labels=_CONTACT_LABELS,
            note="Bump transient and lift: within the arena's bump window of a bump."
            " Contact:"
            f" a robot is lost once a wheel slips faster than"
            f" {CONTACT_LIMITS.slip_speed_factor:g}× the reference speed, flipped once"
            f" its pitch exceeds {CONTACT_LIMITS.max_pitch_deg:g}°.",
        )
    )
    caps = captions(engines)
    fsec = Section("Figures", figures=[figure_block(*caps[k], embeddable(p)) for k, p in figures.items()])
    sections = [*(lead or []), runs_sec, tsec, fsec, Section("Notes", items=notes)]
    return write_page(target, title, sections, meta=meta, intro=[headline] if headline else [])
