"""Human titles and unit-bearing column headings for every table the reports show.

The CSV files keep the short machine names (``rms_x``, ``table1_tracking``); the HTML
pages show these labels. Units follow docs/model.md §9.
"""

from __future__ import annotations

from platoonlab.columns import column as registry_column

#: Column name -> heading with its unit; "–" marks a dimensionless number.
COLUMNS: dict[str, str] = {
    "robot": "robot",
    "name": "robot",
    "position": "axis",
    "pair": "pair",
    "controller": "controller",
    "region": "region",
    "engine": "engine",
    "axis": "axis",
    "samples": "samples (–)",
    "robot-samples": "robot-samples (–)",
    "n": "samples (–)",
    "rms_x": "RMS x error (m)",
    "rms_y": "RMS y error (m)",
    "rms_x_steady": "steady RMS x error (m)",
    "rms_y_steady": "steady RMS y error (m)",
    "max_pos": "max position error (m)",
    "effort": "RMS wheel torque (N·m)",
    "chattering": "torque variation rate (N·m/s)",
    "rms_gap": "RMS gap error along the path (m)",
    "rms_gap_euclid": "RMS straight-line gap error (m)",
    "max_gap": "max gap error along the path (m)",
    "max_gap_euclid": "max straight-line gap error (m)",
    "rms_gap_steady": "steady RMS gap error along the path (m)",
    "rms_gap_euclid_steady": "steady RMS straight-line gap error (m)",
    "lateral_slip_rms": "RMS lateral slip (m/s)",
    "lateral_slip_max": "max lateral slip (m/s)",
    "wheel_slip_rms": "RMS wheel slip (m/s)",
    "wheel_slip_max": "max wheel slip (m/s)",
    "pitch_max_deg": "max pitch (deg)",
    "bump_speed_transient": "max |v − v_c| near a bump (m/s)",
    "wall_s": "wall time (s)",
    "simulated_s": "simulated time (s)",
    "real_time_factor": "real-time factor (–)",
    "diverged": "diverged",
    "metric": "metric",
    "label": "metric",
    "runs_ok": "finished runs (–)",
    "runs_failed": "failed runs (–)",
    "worst_case": "worst case (factor values)",
    "verdict": "verdict",
    "violations": "bound violations (samples)",
}
#: The sliding table's fractions (docs/model.md §9.8): key -> what the fraction counts.
_SLIDING_FRACTIONS = {
    "in_layer_v": "inside the boundary layer |s_v| ≤ ε_v",
    "in_layer_w": "inside the boundary layer |s_ω| ≤ ε_ω",
    "reaching_v": "reaching condition ρ_v ≥ |ε_v|",
    "reaching_w": "reaching condition ρ_ω ≥ |ε_ω|",
}
for _key, _what in _SLIDING_FRACTIONS.items():
    COLUMNS[_key] = f"{_what}, fraction of samples (–)"
    COLUMNS[f"{_key}_steady"] = f"{_what}, fraction of steady samples (–)"
#: The sliding table's chattering columns: key -> logged column, whose unit per second they carry.
_TV_COLUMNS = {"tv_F": "F", "tv_tau": "tau", "tv_tau_r": "tau_r", "tv_tau_l": "tau_l"}
for _key, _col in _TV_COLUMNS.items():
    _sym = {"tau": "τ", "tau_r": "τ_r", "tau_l": "τ_l"}.get(_col, _col)
    COLUMNS[_key] = f"total variation rate of {_sym} ({registry_column(_col).unit}/s)"

#: Short table names of the outputs -> (title, unit of the bare controller columns, note).
TABLES: dict[str, tuple[str, str, str]] = {
    "table1_tracking": (
        "Table I — RMS position tracking error",
        "m",
        "x_ref − x and y_ref − y over the whole run, per robot and controller.",
    ),
    "table2_gap": (
        "Table II — RMS gap error",
        "m",
        "Desired minus actual gap per pair (the spacing policy's desired gap), along the "
        "path; “straight line” columns use the Euclidean distance instead. With three robots "
        "or more the last row, “last pair / first pair”, is the growth down the platoon: "
        "a ratio (–), not metres.",
    ),
    "zones_summary": (
        "Tracking and gap error per friction zone",
        "m",
        "RMS pooled over robots (position) and pairs (gap), by sample count.",
    ),
    "bumps_summary": (
        "Tracking and gap error near each speed bump",
        "m",
        "Samples within the arena's bump window of a bump's axis; pooled as above.",
    ),
    "summary": ("Per-robot summary", "m", "Steady columns start at timing.steady_after."),
    "sliding": (
        "Sliding-mode metrics: boundary layer, reaching condition and chattering",
        "",
        "Per controller and robot: the fraction of control samples inside the boundary layer"
        " and meeting the reaching condition with the true lumped uncertainty (model plant),"
        " over the whole run and from timing.steady_after on (“—”: the law has no sliding"
        " variable), and the total variation per second of the applied force, torque and"
        " wheel torques (docs/model.md §9.7, §9.8).",
    ),
    "zones": ("Error per friction zone, per robot and pair", "m", ""),
    "bumps": ("Error near each bump, per robot and pair", "m", ""),
    "ensemble_table1": (
        "Table I over the ensemble — RMS position tracking error",
        "m",
        "Mean over the replicas ± the half-width of its confidence interval; "
        "diverged replicas are left out and counted.",
    ),
    "ensemble_table2": (
        "Table II over the ensemble — RMS gap error",
        "m",
        "gap: along the path; gap_line: straight line; mean ± CI half-width as above.",
    ),
}

#: Marker of the columns that hold the paper's published numbers, not ours.
PAPER_MARK = "paper (Gazebo)"


def table_title(key: str) -> str:
    """The human title of a table key (unknown keys: underscores become spaces).

    Parameters
    ----------
    key : str
        Short table name, as in the CSV file names.

    Returns
    -------
    str
        The heading shown in reports.
    """
    return TABLES[key][0] if key in TABLES else key.replace("_", " ")


def with_unit(text: str, unit: str | None) -> str:
    """``text (unit)``; unchanged when ``unit`` is None or already present.

    Parameters
    ----------
    text : str
        A heading.
    unit : str or None
        Its unit (``"m"``, ``"N·m"``, ...); None or ``""`` adds nothing, nor does a
        ``text`` that already ends in ``(unit)``.
    """
    if not unit or text.endswith(f"({unit})"):
        return text
    return f"{text} ({unit})"


def column_label(col: str, unit: str | None = None) -> str:
    """The heading of one column, with its unit.

    Known metric names get their label (:data:`COLUMNS`); ``"<metric> <controller>"``
    becomes ``"<label>, <controller>"``; ``"paper <controller>"`` is marked as the
    paper's number; a ratio column (a name with ``/``, e.g. ``proposed/standard``) is
    dimensionless (–); any other column is taken as a controller's value in ``unit``.

    Parameters
    ----------
    col : str
        Column name of the DataFrame.
    unit : str, optional
        Unit of the bare (controller) columns of this table.

    Returns
    -------
    str
        The heading.
    """
    col = str(col)
    if col in COLUMNS:
        return COLUMNS[col]
    if "/" in col:  # a ratio of two controllers' values (``proposed/standard``) has no unit
        unit = "–"
    if col.startswith("paper "):
        return with_unit(f"{col[len('paper ') :]} — {PAPER_MARK}", unit)
    if col.endswith(" (line)"):
        return with_unit(f"{col[: -len(' (line)')]}, straight line", unit)
    head, _, tail = col.partition(" ")
    if tail and head in COLUMNS:
        label = COLUMNS[head]
        base, paren, rest = label.rpartition(" (")
        return f"{base}, {tail} ({rest}" if paren else f"{label}, {tail}"
    return with_unit(col, unit)
