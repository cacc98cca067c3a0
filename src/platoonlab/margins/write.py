"""A margins folder: ``margins.csv``, ``margins.json``, the figures and ``report.html``.

Files (docs/model.md §13.5):

- ``margins.csv``: one row per law variant, axis and direction (controller, variant,
  axis, direction, nominal, bound, status, margin, first_failure, resolution,
  margin_over_nominal, failed_first, nominal_worst_rms_pos in m, runs);
- ``margins.json``: the settings, the rows, and the mechanism paragraph of each margin;
- ``margins_map.csv`` with ``--map``: the 2-D map's points;
- ``figures/margins.png``, ``figures/edge_N.png`` (the traces at each edge of the
  scenario's own laws), ``figures/map.png``;
- ``report.html``: the answer first, then the tables, paragraphs and figures.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.io import atomic_dir
from platoonlab.margins.figures import edge_figure, map_figure, margins_figure
from platoonlab.margins.mechanism import Diagnosis
from platoonlab.margins.search import FAILS_AT_NOMINAL, MARGIN, NO_FAILURE
from platoonlab.margins.study import MarginStudy
from platoonlab.report.figstyle import save_figure
from platoonlab.report.page import Section, figure_block, table_block, write_page

#: Columns of ``margins.csv`` shown on the page, with their headings.
_SHOWN = {
    "controller": "controller",
    "variant": "law variant",
    "axis": "axis",
    "direction": "direction",
    "nominal": "nominal",
    "margin": "margin",
    "first_failure": "first failure",
    "status": "status",
    "nominal_worst_rms_pos": "nominal worst RMS (m)",
    "failed_first": "what failed first",
}


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, np.generic):
        return v.item()
    return v


def answer(table: pd.DataFrame) -> list[str]:
    """One sentence per axis and direction: each scenario law's margin, as given.

    Parameters
    ----------
    table : pandas.DataFrame
        ``margins.csv``'s rows.
    """
    lines = []
    given = table[table["variant"] == "as given"]
    for (axis, direction), sub in given.groupby(["axis", "direction"], sort=False):
        parts = []
        for _, r in sub.iterrows():
            if r["status"] == MARGIN:
                parts.append(
                    f"{r['controller']} holds up to {r['margin']:.4g} (fails at {r['first_failure']:.4g})"
                )
            elif r["status"] == NO_FAILURE:
                parts.append(f"{r['controller']}: no failure up to the bound {r['bound']:g}")
            else:
                parts.append(f"{r['controller']} fails at the nominal")
        word = "above" if direction == "up" else "below"
        lines.append(f"{axis} {word} {sub['nominal'].iloc[0]:g}: " + "; ".join(parts) + ".")
    return lines


def _reach(r: pd.Series) -> str:
    return f"no failure up to {r['bound']:g}" if r["status"] == NO_FAILURE else f"{r['margin']:.4g}"


def best_fixes(table: pd.DataFrame) -> list[str]:
    """For each scenario law and axis it fails on, the fix candidates that widen its margin.

    Parameters
    ----------
    table : pandas.DataFrame
        ``margins.csv``'s rows.
    """
    lines = []
    for (ctrl, axis, direction), sub in table.groupby(["controller", "axis", "direction"], sort=False):
        given = sub[sub["variant"] == "as given"]
        if given.empty or given["status"].iloc[0] == NO_FAILURE:
            continue
        reach = given["margin"].fillna(given["nominal"]).iloc[0]
        sign = 1.0 if direction == "up" else -1.0
        better = sub[
            (sub["variant"] != "as given")
            & (sub["status"] != FAILS_AT_NOMINAL)
            & (sign * (sub["margin"].fillna(sub["bound"]) - reach) > 0)
        ]
        if better.empty:
            lines.append(f"{ctrl}, {axis} {direction}: no candidate widens the margin.")
            continue
        cands = ", ".join(
            f"{r['variant']} ({_reach(r)}; nominal worst RMS {r['nominal_worst_rms_pos']:.3f} m)"
            for _, r in better.iterrows()
        )
        lines.append(f"{ctrl}, {axis} {direction} (as given {reach:.4g}): {cands}.")
    return lines


def write_margins(
    target: Path,
    study: MarginStudy,
    diagnoses: list[tuple[dict[str, Any], Diagnosis | None]],
    meta: dict[str, Any],
    map_axes: tuple[str, str] | None = None,
    force: bool = False,
) -> Path:
    """Write the margins folder atomically (complete or absent).

    Parameters
    ----------
    target : Path
        The output folder.
    study : MarginStudy
        The study.
    diagnoses : list of (dict, Diagnosis or None)
        For each margin with a failure: its row and its diagnosis (None: paragraph only
        is absent too).
    meta : dict
        Settings (scenario, accuracy, resolution, points per round, replicas …).
    map_axes : (str, str), optional
        The map's two axes, when ``study.grid`` is set.
    force : bool
        Replace a folder platoonlab did not write.
    """
    table = study.table()
    with atomic_dir(Path(target), force=force, kind="margins") as tmp:
        figs = tmp / "figures"
        figs.mkdir()
        table.to_csv(tmp / "margins.csv", index=False)
        paths = {"margins": save_figure(margins_figure(table), figs / "margins")}
        mech = []
        for n, (r, d) in enumerate(diagnoses, start=1):
            entry = {k: _clean(r[k]) for k in ("controller", "variant", "axis", "direction", "first_failure")}
            entry["mechanism"] = d.text if d else ""
            if d is not None and r["variant"] == "as given":
                title = f"{r['controller']}, {r['axis']} = {r['first_failure']:.4g}"
                paths[f"edge_{n}"] = save_figure(edge_figure(d, title), figs / f"edge_{n}")
                entry["figure"] = f"figures/edge_{n}.png"
            mech.append(entry)
        if study.grid is not None:
            study.grid.to_csv(tmp / "margins_map.csv", index=False)
            if map_axes:
                paths["map"] = save_figure(map_figure(study.grid, *map_axes), figs / "map")
        doc = {
            **meta,
            "runs": study.runs,
            "elapsed_s": round(study.elapsed, 2),
            "answer": answer(table),
            "fixes": best_fixes(table),
            "rows": [{k: _clean(v) for k, v in r.items()} for r in study.rows],
            "mechanisms": mech,
        }
        (tmp / "margins.json").write_text(json.dumps(doc, indent=2, ensure_ascii=False))
        _page(tmp, table, doc, paths)
    return Path(target)


def _page(folder: Path, table: pd.DataFrame, doc: dict[str, Any], figures: dict[str, Path]) -> None:
    shown = table[list(_SHOWN)].rename(columns=_SHOWN)
    settings = (
        f"A run passes when it completes and every robot's RMS position error stays within "
        f"{doc['accuracy']:g} m; each margin is bracketed to {100 * doc['resolution']:g} % of its "
        f"searched range, {doc['points']} points per round; {doc['runs']} runs in "
        f"{doc['elapsed_s']:g} s on the embedded engine."
    )
    sections = [
        Section("Answer", paragraphs=[*doc["answer"], settings]),
        Section("Fix candidates", paragraphs=doc["fixes"] or ["No scenario law fails on these axes."]),
        Section(
            "Margins",
            tables=[table_block(shown, "Margins of every law variant", fmt=lambda v: f"{v:.4g}")],
            figures=[
                figure_block(
                    "Margins", "Last passing value of each law variant on each axis", figures["margins"]
                )
            ],
        ),
        Section(
            "Mechanism at the edge",
            paragraphs=[m["mechanism"] for m in doc["mechanisms"] if m["mechanism"]],
            figures=[
                figure_block(
                    f"Edge {k.split('_')[1]}", "Traces of the first failing run against the nominal", p
                )
                for k, p in figures.items()
                if k.startswith("edge_")
            ],
        ),
    ]
    if "map" in figures:
        sections.append(
            Section(
                "2-D margin map",
                figures=[figure_block("Map", "Passing points by their worst RMS; × fails", figures["map"])],
            )
        )
    write_page(
        folder / "report.html",
        f"Margins of {doc['scenario']}",
        sections,
        meta={"scenario": doc["scenario"], "accuracy (m)": doc["accuracy"], "runs": doc["runs"]},
    )
