"""The answer at the top of a report: the claims' verdicts, the ensemble, the sensitivity.

Reads what :mod:`platoonlab.ensemble` computed (docs/model.md §12) and lays it out as
CSV tables, a page section and lines for the terminal; it computes nothing itself.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from platoonlab.report.labels import table_title
from platoonlab.report.page import Section, slug, table_block

#: Headings of the claims table (its rows mix units, so each heading says where the unit is).
CLAIM_LABELS = {
    "n": "replicas compared (–)",
    "standard": "standard ASMC, mean ± CI half-width",
    "proposed": "proposed ASMC, mean ± CI half-width",
    "proposed − standard": "proposed − standard, paired",
    "unit": "unit",
    "note": "note",
}
#: Headings of the ensemble's Tables I and II.
ENSEMBLE_LABELS = {"row": "robot or pair", "quantity": "quantity"}
#: Words of each claim window.
WINDOW_WORDS = {"whole": "whole run", "steady": "steady state"}


def _num(v: float | None) -> float:
    return math.nan if v is None else float(v)


def claims_frame(claims: list[dict[str, Any]]) -> pd.DataFrame:
    """The claims as a numeric table (``claims.csv``): one row per claim and window.

    Parameters
    ----------
    claims : list of dict
        :func:`platoonlab.ensemble.claims.evaluate` of each claim.

    Returns
    -------
    pandas.DataFrame
        ``claim``, ``window``, ``verdict``, ``n`` (replicas compared), ``unit``, the
        means and interval ends of ``standard``, ``proposed`` and ``difference``
        (proposed − standard), ``ratio`` (proposed / standard), the replicas only one
        law diverged in, ``note`` and ``table`` (the table behind the claim).
    """
    rows = []
    for c in claims:
        row: dict[str, Any] = {
            "key": c["claim"],
            "claim": c["text"],
            "window": c["window"],
            "verdict": c["verdict"],
            "n": c["n"],
            "unit": c["unit"],
        }
        for who in ("standard", "proposed", "difference"):
            for k in ("mean", "low", "high"):
                row[f"{who} {k}"] = _num(c[who][k])
        row.update(
            {
                "ratio": _num(c["ratio"]),
                "proposed diverged": c["proposed_diverged"],
                "standard diverged": c["standard_diverged"],
                "note": c["note"],
                "table": c["table"],
            }
        )
        rows.append(row)
    return pd.DataFrame(rows)


def _pm(mean: float, low: float, high: float, digits: int = 4, hw_digits: int = 2) -> str:
    if not math.isfinite(mean):
        return "—"
    if not (math.isfinite(low) and math.isfinite(high)):
        return f"{mean:.{digits}g}"
    return f"{mean:.{digits}g} ± {(high - low) / 2:.{hw_digits}g}"


def claims_display(claims: pd.DataFrame) -> pd.DataFrame:
    """The claims table as the page and the terminal show it (mean ± half-width).

    Parameters
    ----------
    claims : pandas.DataFrame
        :func:`claims_frame`.
    """
    out = pd.DataFrame(
        {
            "claim": claims["claim"],
            "window": claims["window"].map(WINDOW_WORDS),
            "verdict": claims["verdict"],
            "n": claims["n"],
            "standard": [
                _pm(r["standard mean"], r["standard low"], r["standard high"]) for _, r in claims.iterrows()
            ],
            "proposed": [
                _pm(r["proposed mean"], r["proposed low"], r["proposed high"]) for _, r in claims.iterrows()
            ],
            "proposed − standard": [
                _pm(r["difference mean"], r["difference low"], r["difference high"], 3)
                for _, r in claims.iterrows()
            ],
            "unit": claims["unit"],
            "note": claims["note"],
        }
    )
    return out


def ensemble_display(
    values: pd.DataFrame, table: str, digits: int = 4, hw_digits: int = 2, window: str | None = None
) -> pd.DataFrame:
    """One of Tables I and II over the ensemble: mean ± half-width per controller and window.

    Parameters
    ----------
    values : pandas.DataFrame
        :meth:`platoonlab.ensemble.study.Study.values_table`.
    table : str
        ``table1_tracking`` or ``table2_gap``.
    digits, hw_digits : int
        Significant digits of the mean and of the half-width.
    window : {"whole", "steady"} or None
        Only that window's columns (without the ``steady`` suffix); None: both.
    """
    v = values[values["table"] == table]
    if window is not None:
        v = v[v["window"] == window]
    rows: dict[tuple[str, str], dict[str, Any]] = {}
    for _, r in v.iterrows():
        row = rows.setdefault((r["row"], r["quantity"]), {"row": r["row"], "quantity": r["quantity"]})
        suffix = "" if r["window"] == "whole" or window else " steady"
        cell = _pm(r["mean"], r["low"], r["high"], digits, hw_digits)
        if r["diverged"]:
            cell += f" (n={r['n']}, {r['diverged']} diverged)"
        row[f"{r['controller']}{suffix}"] = cell
    return pd.DataFrame(list(rows.values()))


def verdict_section(metrics: dict[str, Any], claims: pd.DataFrame, title: str = "Verdict") -> Section:
    """The report's first section: the claims' verdicts and what they rest on.

    Parameters
    ----------
    metrics : dict
        The experiment's metrics (``ensemble``, ``sensitivity``, ``runs``).
    claims : pandas.DataFrame
        :func:`claims_frame`.
    title : str
        The section's title.
    """
    sec = Section(title)
    sec.paragraphs.extend(answer_lines(metrics))
    if len(claims):
        note = (
            "proposed − standard < 0: the proposed law has the lower value. holds: the whole "
            "interval is below 0; does not hold: above 0; inconclusive: it contains 0."
        )
        sec.tables.append(
            table_block(claims_display(claims), "Claims of the paper", note=note, labels=CLAIM_LABELS)
        )
        sec.links = [
            (f"rows behind it: {table_title(t)}", f"#{slug(table_title(t))}")
            for t in dict.fromkeys(claims["table"])
        ]
    return sec


def verdict_summary(claims: list[dict[str, Any]]) -> str:
    """One sentence: which claims hold, which do not, which are inconclusive.

    Parameters
    ----------
    claims : list of dict
        :func:`platoonlab.ensemble.claims.evaluate` of each claim.
    """
    groups: dict[str, list[str]] = {}
    for c in claims:
        word = c["verdict"].replace(" (single run, no CI)", "")
        groups.setdefault(word, []).append(f"{c['claim']} ({WINDOW_WORDS[c['window']]})")
    if not groups:
        return ""
    n = max((c["n"] for c in claims), default=0)
    head = "Verdict on a single run (no CI)" if n <= 1 else f"Verdict over {n} replicas"
    return f"{head}: " + "; ".join(f"{word} — {', '.join(items)}" for word, items in groups.items()) + "."


def answer_lines(metrics: dict[str, Any]) -> list[str]:
    """Plain sentences: the ensemble, the divergences and the sensitivity of each controller.

    Parameters
    ----------
    metrics : dict
        The experiment's metrics.
    """
    out = [summary] if (summary := verdict_summary(metrics.get("claims") or [])) else []
    ens = metrics.get("ensemble") or {}
    size = ens.get("size", 1)
    if size > 1:
        what = [f"starts moved by {ens['start_offset']:g} m"]
        if ens.get("heading_offset"):
            what.append(f"headings by up to ±{ens['heading_offset']:g} rad")
        if ens.get("friction_jitter"):
            what.append(f"μ and c of every surface by up to ±{100 * ens['friction_jitter']:g} %")
        if ens.get("noise_seeds"):
            what.append("own noise seeds")
        out.append(
            f"Ensemble of {size} replicas (seed {ens['seed']}; {', '.join(what)}); "
            f"{100 * ens['confidence']:g} % intervals: {ens['method']}."
        )
        for c, r in ens.get("runs", {}).items():
            if r["diverged"] and not r.get("nominal_diverged", True):
                out.append(
                    f"FRAGILE: {c}'s nominal run completed, but {r['diverged']} of {r['replicas']} "
                    "replicas diverged: the single run's completion is not what the scenario does."
                )
            if r["diverged"]:
                out.append(
                    f"{c}: {r['diverged']} of {r['replicas']} replicas diverged (left out of its means)."
                )
    elif metrics.get("claims"):
        out.append("A single run: the verdicts have no confidence interval (run with --ensemble N for one).")
    for c, s in (metrics.get("sensitivity") or {}).items():
        flag = "SENSITIVE" if s["sensitive"] else "well conditioned"
        out.append(
            f"{c}: {flag}: {s['message']} (threshold {100 * s['threshold']:g} %, "
            f"finite-time growth rate {s['finite_time_exponent_per_s']:.3g} 1/s)."
        )
    return out
