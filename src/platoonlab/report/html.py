"""The run report (``platoonlab paper`` / ``run``): tables, figures, scenario and notes.

Built on the shared page of :mod:`platoonlab.report.page`: self-contained (inline CSS,
figures as ``data:`` URIs, no JavaScript), human titles and units in every heading.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.report.figstyle import embeddable
from platoonlab.report.labels import PAPER_MARK, TABLES, table_title
from platoonlab.report.page import (
    Section,
    data_uri,
    figure_block,
    render_page,
    table_block,
    write_page,
)
from platoonlab.report.verdict import ENSEMBLE_LABELS

__all__ = ["PAPER_MARK", "caption_for", "data_uri", "figure_title", "render_report", "write_report"]

_FIGURES = {
    "arena": ("Arena", "Friction zones shaded by Coulomb μ, speed-bump footprints and the path."),
    "trajectory": (
        "Trajectory of {robot}",
        "Reference (dashed) and actual path per controller over the arena; the right"
        " panel zooms on the sample of the largest error.",
    ),
    "tracking_error": (
        "Tracking error of {robot}",
        "Position tracking error (x_ref − x, y_ref − y) over the whole run (left) and from"
        " timing.steady_after on (right, zoomed); shaded: time in zones whose μ differs from the"
        " default surface, hatched: within the arena's bump window of a speed bump.",
    ),
    "gap_error": (
        "Gap error",
        "Desired − actual gap per pair (the spacing policy's desired gap, as in Table II), along the"
        " path (solid) and in a straight line (dotted);"
        " right: from timing.steady_after on, zoomed; shading as in the tracking-error figure.",
    ),
    "adaptive_gains": (
        "Adaptive gains of the leader",
        "The adaptive switching gains per controller, each on its own axis with its unit.",
    ),
    "wheel_torques": (
        "Wheel torques of the leader",
        "Right and left wheel torque per controller, each in its own panel.",
    ),
    "zone_rms": (
        "Error per zone and bump",
        "RMS tracking error per friction zone and near each bump (robots pooled).",
    ),
    "sensitivity": (
        "Sensitivity to the start",
        "Separation of each twin run (start moved by δ) from the nominal run, over δ; "
        "a ratio that grows by orders of magnitude marks a hypersensitive closed loop "
        "whose single-run tables are one sample of a distribution.",
    ),
    "string_stability": (
        "String stability",
        "RMS gap error of each pair against the follower's position in the platoon.",
    ),
}


def _lookup(key: str) -> tuple[str, str] | None:
    if key in _FIGURES:
        return _FIGURES[key]
    for prefix in ("tracking_error", "trajectory"):
        if key.startswith(prefix + "_"):
            robot = key[len(prefix) + 1 :]
            title, cap = _FIGURES[prefix]
            return title.format(robot=robot), cap.format(robot=robot)
    return None


def caption_for(key: str) -> str:
    """Caption of a figure key of :func:`platoonlab.report.plots.write_figures`.

    Parameters
    ----------
    key : str
        Figure key (``arena``, ``trajectory_<robot>``, ...); unknown keys give the key
        with spaces for underscores.
    """
    found = _lookup(key)
    return found[1] if found else key.replace("_", " ")


def figure_title(key: str) -> str:
    """Human title of a figure key (unknown keys: underscores become spaces).

    Parameters
    ----------
    key : str
        Figure key, as :func:`caption_for`; ``trajectory_robot2`` gives "Trajectory of
        robot2".
    """
    found = _lookup(key)
    return found[0] if found else key.replace("_", " ").capitalize()


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def report_sections(
    metrics: dict[str, Any],
    tables: dict[str, pd.DataFrame],
    figures: dict[str, Path],
    scenario_toml: str,
    notes: list[str] | None = None,
    lead: list[Section] | None = None,
) -> list[Section]:
    """The sections of the run report: Tables, Figures, Scenario and metrics, Notes.

    Parameters
    ----------
    metrics, tables, figures, scenario_toml, notes, lead
        As :func:`write_report`.

    Returns
    -------
    list of Section
        For :func:`platoonlab.report.page.render_page`.
    """
    tsec = Section("Tables")
    if any(any(str(c).startswith("paper ") for c in df.columns) for df in tables.values()):
        tsec.paragraphs.append(
            f"Columns marked “{PAPER_MARK}” (grey, italic) are the paper's"
            " published numbers, for comparison; all other numbers come from this run."
        )
    for key, df in tables.items():
        _, unit, note = TABLES.get(key, ("", "", ""))
        labels = ENSEMBLE_LABELS if key.startswith("ensemble_") else None
        tsec.tables.append(table_block(df, table_title(key), unit=unit, note=note, labels=labels))
    fsec = Section(
        "Figures",
        paragraphs=[
            "Each controller keeps one colour in every figure (and in"
            " every run and page); robots are told apart by panel or"
            " line style."
        ]
        if figures
        else [],
    )
    for key, path in figures.items():
        fsec.figures.append(figure_block(figure_title(key), caption_for(key), embeddable(path)))
    scen = Section(
        "Scenario and metrics",
        details=[
            ("Scenario (TOML)", scenario_toml),
            ("All metrics (JSON)", json.dumps(metrics, indent=1, default=_json_default)),
        ],
    )
    return [*(lead or []), tsec, fsec, scen, Section("Notes", items=list(notes or []))]


def _meta(metrics: dict[str, Any]) -> dict[str, Any]:
    return {
        "scenario": metrics.get("scenario"),
        "engine": metrics.get("engine"),
        "controllers": ", ".join(metrics.get("controllers", {})) or None,
    }


def render_report(
    title: str,
    metrics: dict[str, Any],
    tables: dict[str, pd.DataFrame],
    figures: dict[str, Path],
    scenario_toml: str,
    notes: list[str] | None = None,
    lead: list[Section] | None = None,
) -> str:
    """The report page as a string (see :func:`write_report`).

    Parameters
    ----------
    title, metrics, tables, figures, scenario_toml, notes, lead
        As :func:`write_report`.
    """
    return render_page(
        title, report_sections(metrics, tables, figures, scenario_toml, notes, lead), meta=_meta(metrics)
    )


def write_report(
    out_dir: Path,
    title: str,
    metrics: dict[str, Any],
    tables: dict[str, pd.DataFrame],
    figures: dict[str, Path],
    scenario_toml: str,
    notes: list[str] | None = None,
    lead: list[Section] | None = None,
) -> Path:
    """Write a self-contained ``out_dir/report.html``.

    Parameters
    ----------
    out_dir : Path
        Output folder (created if missing).
    title : str
        Page title.
    metrics : dict
        ``{"scenario", "engine", "controllers": {label: summarize(result)}}``; shown in
        the header and in full in a collapsible block.
    tables : dict of str to DataFrame
        Tables by short name (``table1_tracking``, ...) or title; floats are printed to
        4 decimals and ``paper …`` columns are marked as the paper's numbers.
    figures : dict of str to Path
        Figure key -> image file (PNG, SVG or JPEG), embedded as data URIs in order.
    scenario_toml : str
        The scenario as TOML, shown escaped in a collapsible block.
    notes : list of str, optional
        Free-text remarks, listed at the end.
    lead : list of Section, optional
        Sections shown before the tables (the verdict, :mod:`platoonlab.report.verdict`).

    Returns
    -------
    Path
        The written file, replaced atomically.
    """
    sections = report_sections(metrics, tables, figures, scenario_toml, notes, lead)
    return write_page(Path(out_dir) / "report.html", title, sections, meta=_meta(metrics))
