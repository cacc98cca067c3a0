"""The paper's Table I (RMS tracking error) and Table II (RMS gap error)."""

from __future__ import annotations

from typing import Any

import pandas as pd

#: Paper numbers (Gazebo, RMS in m): (standard, proposed), DESIGN.md §4.
PAPER_TABLE1 = {
    ("robot1", "x"): (0.081, 0.076), ("robot1", "y"): (0.063, 0.056),
    ("robot2", "x"): (0.079, 0.076), ("robot2", "y"): (0.062, 0.058),
    ("robot3", "x"): (0.080, 0.070), ("robot3", "y"): (0.060, 0.056),
}  # fmt: skip
PAPER_TABLE2 = {"robot1-robot2": (0.026, 0.014), "robot2-robot3": (0.050, 0.036)}
PAPER_COLUMNS = {"standard": 0, "proposed": 1}


def table1(metrics: dict[str, Any], with_paper: bool = True) -> pd.DataFrame:
    """Table I: RMS x and y tracking error per robot (rows) and controller (columns)."""
    rows = []
    ctrls = list(metrics["controllers"])
    names = [r["name"] for r in metrics["controllers"][ctrls[0]]["robots"]]
    for i, robot in enumerate(names):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": robot, "position": axis}
            for c in ctrls:
                row[c] = metrics["controllers"][c]["robots"][i][f"rms_{axis}"]
            if with_paper:
                for c, col in PAPER_COLUMNS.items():
                    ref = PAPER_TABLE1.get((robot, axis))
                    row[f"paper {c}"] = ref[col] if ref else None
            rows.append(row)
    return pd.DataFrame(rows)


def table2(metrics: dict[str, Any], with_paper: bool = True) -> pd.DataFrame:
    """Table II: RMS gap error per pair and controller, along the path and (line) straight."""
    rows = []
    ctrls = list(metrics["controllers"])
    for i, pair in enumerate(metrics["controllers"][ctrls[0]]["pairs"]):
        row: dict[str, Any] = {"pair": pair["name"]}
        for c in ctrls:
            row[c] = metrics["controllers"][c]["pairs"][i]["rms_gap"]
        for c in ctrls:
            row[f"{c} (line)"] = metrics["controllers"][c]["pairs"][i]["rms_gap_euclid"]
        if with_paper:
            for c, col in PAPER_COLUMNS.items():
                ref = PAPER_TABLE2.get(pair["name"])
                row[f"paper {c}"] = ref[col] if ref else None
        rows.append(row)
    return pd.DataFrame(rows)


def region_table(metrics: dict[str, Any], kind: str) -> pd.DataFrame:
    """Long table of the per-zone (``kind="zones"``) or per-bump metrics."""
    rows = []
    for c, m in metrics["controllers"].items():
        for region, block in m[kind].items():
            for r in block["robots"]:
                rows.append({"controller": c, "region": region, "robot": r["name"],
                             "samples": r["n"], "rms_x": r["rms_x"], "rms_y": r["rms_y"]})
            for p in block["pairs"]:
                rows.append({"controller": c, "region": region, "pair": p["name"],
                             "samples": p["n"], "rms_gap": p["rms_gap"]})  # fmt: skip
    return pd.DataFrame(rows)


def summary_table(metrics: dict[str, Any]) -> pd.DataFrame:
    """Per robot and controller: steady RMS, max error, effort and chattering."""
    rows = []
    for c, m in metrics["controllers"].items():
        for r in m["robots"]:
            rows.append({"controller": c, **r})
    return pd.DataFrame(rows)


def region_summary(metrics: dict[str, Any], kind: str) -> pd.DataFrame:
    """Compact per-region table: RMS x, y (pooled over robots) and gap (over pairs).

    One row per zone (``kind="zones"``) or bump that some robot entered, one column
    per metric and controller; RMS values are pooled by sample count.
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
            rows.append({"region": region, "robot-samples": n_total} | {
                k: v for k, v in row.items() if k != "region"})  # fmt: skip
    return pd.DataFrame(rows)


def _pooled(items: list[dict[str, Any]], key: str) -> float:
    n = sum(i["n"] for i in items)
    if n == 0:
        return float("nan")
    return float((sum(i["n"] * i[key] ** 2 for i in items if i["n"]) / n) ** 0.5)
