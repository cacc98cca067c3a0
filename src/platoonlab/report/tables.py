"""The paper's Table I (RMS tracking error) and Table II (RMS gap error)."""

from __future__ import annotations

from typing import Any

import pandas as pd

#: Paper numbers (Gazebo, RMS in m): (standard, proposed), on the scenario of docs/model.md §11.
PAPER_TABLE1 = {
    ("robot1", "x"): (0.081, 0.076),
    ("robot1", "y"): (0.063, 0.056),
    ("robot2", "x"): (0.079, 0.076),
    ("robot2", "y"): (0.062, 0.058),
    ("robot3", "x"): (0.080, 0.070),
    ("robot3", "y"): (0.060, 0.056),
}
PAPER_TABLE2 = {"robot1-robot2": (0.026, 0.014), "robot2-robot3": (0.050, 0.036)}
PAPER_COLUMNS = {"standard": 0, "proposed": 1}
#: The paper's comparison: this controller's error over that one's, per row.
RATIO = ("proposed", "standard")
RATIO_COL = f"{RATIO[0]}/{RATIO[1]}"
#: Scenario name, duration (s) and robot count of the paper's own experiment.
PAPER_SCENARIO = ("paper", 75.0, 3)


def paper_comparable(name: str, duration: float, n_robots: int) -> bool:
    """Whether a run is the paper's own experiment, so that its numbers may stand beside it.

    Only the built-in ``paper`` (its name, its 75 s, its three robots) qualifies: a cut,
    a variant or a longer platoon measures something the paper did not (docs/model.md §11).

    Parameters
    ----------
    name : str
        Scenario name.
    duration : float
        Simulated time (s), ``timing.duration``.
    n_robots : int
        Number of robots in the platoon.
    """
    return (name, float(duration), int(n_robots)) == PAPER_SCENARIO


def _ratio(num: float | None, den: float | None) -> float:
    if num is None or den is None or not den or num != num or den != den:
        return float("nan")
    return float(num) / float(den)


def _add_ratios(row: dict[str, Any], ctrls: list[str], with_paper: bool) -> None:
    """Add ``proposed/standard`` (whole run, steady, paper) to a row that has both."""
    num, den = RATIO
    if num in ctrls and den in ctrls:
        row[RATIO_COL] = _ratio(row[num], row[den])
        row[f"{RATIO_COL} steady"] = _ratio(row[f"{num} steady"], row[f"{den} steady"])
    if with_paper:
        row[f"paper {RATIO_COL}"] = _ratio(row[f"paper {num}"], row[f"paper {den}"])


def _order(row: dict[str, Any], keys: list[str], ctrls: list[str]) -> dict[str, Any]:
    """Columns: keys, whole run, ratio, steady, ratio steady, straight line, paper."""
    cols = keys + ctrls + [RATIO_COL] + [f"{c} steady" for c in ctrls] + [f"{RATIO_COL} steady"]
    cols += [f"{c} (line)" for c in ctrls] + [f"{c} (line) steady" for c in ctrls]
    cols += [f"paper {c}" for c in PAPER_COLUMNS] + [f"paper {RATIO_COL}"]
    return {c: row[c] for c in cols if c in row}


def table1(metrics: dict[str, Any], with_paper: bool = True) -> pd.DataFrame:
    """Table I: RMS x and y tracking error per robot (rows) and controller (columns).

    Whole run and steady (from ``timing.steady_after``), each with the paper's
    comparison ``proposed/standard`` when both controllers ran; with ``with_paper`` the
    paper's numbers and their ratio beside them. The errors are x_r − x and y_r − y
    (m, docs/model.md §9.3).

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots.
    with_paper : bool
        Add the paper's Gazebo numbers (:data:`PAPER_TABLE1`; None where the paper has
        none) and their ratio; only for the paper's own experiment (:func:`paper_comparable`).

    Returns
    -------
    pandas.DataFrame
        Two rows per robot (``position`` x, y); columns ``robot``, ``position``, one per
        controller, ``proposed/standard``, the ``<controller> steady`` columns and their
        ratio, then the ``paper …`` columns.
    """
    rows = []
    ctrls = list(metrics["controllers"])
    names = [r["name"] for r in metrics["controllers"][ctrls[0]]["robots"]]
    for i, robot in enumerate(names):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": robot, "position": axis}
            for c in ctrls:
                rob = metrics["controllers"][c]["robots"][i]
                row[c] = rob[f"rms_{axis}"]
                row[f"{c} steady"] = rob[f"rms_{axis}_steady"]
            if with_paper:
                for c, col in PAPER_COLUMNS.items():
                    ref = PAPER_TABLE1.get((robot, axis))
                    row[f"paper {c}"] = ref[col] if ref else None
            _add_ratios(row, ctrls, with_paper)
            rows.append(_order(row, ["robot", "position"], ctrls))
    return pd.DataFrame(rows)


def table2(metrics: dict[str, Any], with_paper: bool = True) -> pd.DataFrame:
    """Table II: RMS gap error per pair and controller, along the path and (line) straight.

    Columns as :func:`table1`, plus ``<controller> (line)`` and ``<controller> (line)
    steady`` for the straight-line gap error. The gap error is d − wrap(s_{i−1} − s_i)
    along the path and d − |p_{i−1} − p_i| straight (m, docs/model.md §9.4). With three
    or more robots a last row ``"<last pair> / <first pair>"`` holds every column's
    growth down the platoon (the paper's pair 2–3 over pair 1–2); its ratio columns are
    then ratios of growths.

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots.
    with_paper : bool
        Add the paper's Gazebo numbers (:data:`PAPER_TABLE2`; None where the paper has
        none) and their ratio; only for the paper's own experiment (:func:`paper_comparable`).

    Returns
    -------
    pandas.DataFrame
        One row per pair ``pair`` (``"robot1-robot2"``, ...), then the growth row.
    """
    rows = []
    ctrls = list(metrics["controllers"])
    for i, pair in enumerate(metrics["controllers"][ctrls[0]]["pairs"]):
        row: dict[str, Any] = {"pair": pair["name"]}
        for c in ctrls:
            p = metrics["controllers"][c]["pairs"][i]
            row[c] = p["rms_gap"]
            row[f"{c} steady"] = p["rms_gap_steady"]
            row[f"{c} (line)"] = p["rms_gap_euclid"]
            row[f"{c} (line) steady"] = p["rms_gap_euclid_steady"]
        if with_paper:
            for c, col in PAPER_COLUMNS.items():
                ref = PAPER_TABLE2.get(pair["name"])
                row[f"paper {c}"] = ref[col] if ref else None
        rows.append(row)
    if len(rows) >= 2:
        first, last = rows[0], rows[-1]
        growth: dict[str, Any] = {"pair": f"{last['pair']} / {first['pair']}"}
        growth |= {k: _ratio(last[k], first[k]) for k in first if k != "pair"}
        rows.append(growth)
    for row in rows:
        _add_ratios(row, ctrls, with_paper)
    return pd.DataFrame([_order(r, ["pair"], ctrls) for r in rows])


def region_table(metrics: dict[str, Any], kind: str) -> pd.DataFrame:
    """Long table of the per-zone (``kind="zones"``) or per-bump metrics.

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots.
    kind : {"zones", "bumps"}
        Per friction zone (and the default surface) or per bump (docs/model.md §9.5).

    Returns
    -------
    pandas.DataFrame
        One row per controller, region and robot (``samples``, ``rms_x``, ``rms_y``, m),
        then per controller, region and pair (``samples``, ``rms_gap``, m).
    """
    rows = []
    for c, m in metrics["controllers"].items():
        for region, block in m[kind].items():
            for r in block["robots"]:
                rows.append(
                    {
                        "controller": c,
                        "region": region,
                        "robot": r["name"],
                        "samples": r["n"],
                        "rms_x": r["rms_x"],
                        "rms_y": r["rms_y"],
                    }
                )
            for p in block["pairs"]:
                rows.append(
                    {
                        "controller": c,
                        "region": region,
                        "pair": p["name"],
                        "samples": p["n"],
                        "rms_gap": p["rms_gap"],
                    }
                )
    return pd.DataFrame(rows)


def summary_table(metrics: dict[str, Any]) -> pd.DataFrame:
    """Per robot and controller: every per-robot metric of :func:`platoonlab.metrics.summarize`.

    RMS x, y errors whole run and steady, max position error, effort and chattering.

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots.
    """
    rows = []
    for c, m in metrics["controllers"].items():
        for r in m["robots"]:
            rows.append({"controller": c, **r})
    return pd.DataFrame(rows)


def sliding_table(metrics: dict[str, Any]) -> pd.DataFrame:
    """Per controller and robot: boundary-layer and reaching fractions, chattering.

    Fractions of control samples (whole run and steady) with ``|s| ≤ ε`` and with
    ``ρ ≥ |ε_true|`` per channel (v, ω), and total variation per second of F, τ and each
    wheel torque (docs/model.md §9.7, §9.8; :mod:`platoonlab.analysis.sliding`).

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots. Reads each controller's ``sliding`` block
        (:func:`platoonlab.analysis.sliding.sliding_metrics`, added by the pipeline); a
        controller without one adds no rows.
    """
    rows = []
    for c, m in metrics["controllers"].items():
        for r in m.get("sliding", {}).get("robots", []):
            rows.append({"controller": c, "robot": r["name"]} | {k: v for k, v in r.items() if k != "name"})
    return pd.DataFrame(rows)


def region_summary(metrics: dict[str, Any], kind: str) -> pd.DataFrame:
    """Compact per-region table: RMS x, y (pooled over robots) and gap (over pairs).

    One row per zone (``kind="zones"``) or bump that some robot entered, one column
    per metric and controller; RMS values are pooled by sample count,
    √(Σ n_i rms_i² / Σ n_i).

    Parameters
    ----------
    metrics : dict
        A run's metrics, ``{"controllers": {label: summarize(result)}}`` as in
        ``metrics.json`` (:func:`platoonlab.metrics.summarize`); every controller ran the
        same robots.
    kind : {"zones", "bumps"}
        Per friction zone (and the default surface) or per bump (docs/model.md §9.5).

    Returns
    -------
    pandas.DataFrame
        Columns ``region``, ``robot-samples`` (the most robot-samples of any
        controller), then ``rms_x <controller>``, ``rms_y <controller>`` and
        ``rms_gap <controller>`` (m; NaN with no samples).
    """
    rows = []
    ctrls = list(metrics["controllers"])
    for region in metrics["controllers"][ctrls[0]][kind]:
        row: dict[str, Any] = {"region": region}
        n_total = 0
        for c in ctrls:
            block = metrics["controllers"][c][kind][region]
            n = sum(r["n"] for r in block["robots"])
            n_total = max(n_total, n)
            for axis in ("x", "y"):
                row[f"rms_{axis} {c}"] = _pooled(block["robots"], f"rms_{axis}")
            row[f"rms_gap {c}"] = _pooled(block["pairs"], "rms_gap")
        if n_total:
            rows.append(
                {"region": region, "robot-samples": n_total} | {k: v for k, v in row.items() if k != "region"}
            )
    return pd.DataFrame(rows)


def _pooled(items: list[dict[str, Any]], key: str) -> float:
    n = sum(i["n"] for i in items)
    if n == 0:
        return float("nan")
    return float((sum(i["n"] * i[key] ** 2 for i in items if i["n"]) / n) ** 0.5)
