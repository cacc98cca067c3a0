"""Which runs of a sweep completed and which diverged, per controller, and where.

A run that diverges stops at its divergence (docs/model.md §9.10), so statistics of
finished runs describe the survivors only; these counts go first in every sweep report
and beside every statistic, so that a controller that lost most of its runs cannot look
better for it.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from platoonlab.sweep.labels import factor_name_unit, factor_value

#: Statuses of a sweep row (:mod:`platoonlab.sweep.worker`).
STATUSES = ("ok", "diverged", "error")
#: At most this many leftover diverged runs are listed one by one; more are summarised by
#: the value range of each factor.
MAX_LISTED = 4


def _bare(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _value_clause(f: str, chosen: list[Any], values: list[Any]) -> str:
    """``"payload ≥ 0.1 kg"``: the chosen values of ``f`` among its sorted ``values``."""
    name = factor_name_unit(f)[0]
    k = len(chosen)
    if len(chosen) > 1 and chosen == values[-k:]:
        return f"{name} ≥ {factor_value(f, chosen[0])}"
    if len(chosen) > 1 and chosen == values[:k]:
        return f"{name} ≤ {factor_value(f, chosen[-1])}"
    if len(chosen) > 2 and any(chosen == values[i : i + k] for i in range(len(values) - k + 1)):
        return f"{name} {_bare(chosen[0])}–{factor_value(f, chosen[-1])}"
    return f"{name} = {', '.join(factor_value(f, v) for v in chosen)}"


def _range(f: str, values: list[Any]) -> str:
    """``"payload 0.1–0.4 kg"``: the smallest and largest of ``values``."""
    name = factor_name_unit(f)[0]
    if len(values) == 1:
        return f"{name} = {factor_value(f, values[0])}"
    return f"{name} {_bare(values[0])}–{factor_value(f, values[-1])}"


def _sorted_values(col: pd.Series) -> list[Any]:
    vals = list(col.unique())
    try:
        return sorted(vals)
    except TypeError:
        return vals


def _best_set(runs: pd.DataFrame, div: pd.Series, factors: list[str]) -> tuple[str, list[Any]] | None:
    """The factor and values whose runs all diverged, covering the most diverged runs."""
    best: tuple[int, str, list[Any]] | None = None
    for f in factors:
        values = _sorted_values(runs[f])
        if len(values) < 2:
            continue
        full = [v for v in values if div[runs[f] == v].all()]
        if not full or len(full) == len(values):
            continue
        covered = int(runs[f].isin(full).sum())
        if best is None or covered > best[0]:
            best = (covered, f, full)
    return None if best is None else (best[1], best[2])


def diverged_where(runs: pd.DataFrame, factors: list[str]) -> str:
    """Where one controller's runs diverged, as a short generated description.

    Peels off, largest first, the factor values all of whose remaining runs diverged
    (``every run with payload ≥ 0.1 kg``), naming the factors the remaining runs share
    (``Q3 Coulomb μ ≥ 0.25 at payload = 0 kg``); diverged runs no such rule covers are
    listed (up to :data:`MAX_LISTED`) or summarised by each factor's value range.

    Parameters
    ----------
    runs : pandas.DataFrame
        One controller's rows of a sweep (``status`` and the factor columns).
    factors : list of str
        The sweep's factor columns.

    Returns
    -------
    str
        ``""`` when no run diverged, ``"every run"`` when all did.
    """
    div = runs["status"] == "diverged"
    if not div.any():
        return ""
    if div.all():
        return "every run"
    varying = [f for f in factors if runs[f].nunique() > 1]
    clauses = []
    while div.any():
        found = _best_set(runs, div, varying)
        if found is None:
            break
        f, chosen = found
        inside = runs[f].isin(chosen)
        shared = [g for g in varying if g != f and runs[g].nunique() == 1]
        at = f" at {', '.join(_value_clause(g, [runs[g].iloc[0]], [runs[g].iloc[0]]) for g in shared)}"
        clauses.append(
            f"every run with {_value_clause(f, chosen, _sorted_values(runs[f]))}" + (at if shared else "")
        )
        runs, div = runs[~inside], div[~inside]
    rest = runs[div]
    if len(rest) and len(rest) <= MAX_LISTED:
        clauses += [", ".join(_value_clause(g, [r[g]], [r[g]]) for g in varying) for _, r in rest.iterrows()]
    elif len(rest):
        ranges = [_range(g, _sorted_values(rest[g])) for g in varying]
        clauses.append(f"{len(rest)} {'other ' if clauses else ''}runs within {', '.join(ranges)}")
    return "; ".join(clauses)


def survival_table(df: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    """Per controller: runs, completed, diverged, failed to run, and where they diverged.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str
        The sweep's factor columns (:func:`platoonlab.sweep.report.factor_columns`).

    Returns
    -------
    pandas.DataFrame
        Index ``controller`` (in order of appearance); columns ``runs`` (n), ``ok``,
        ``diverged``, ``error`` (counts, 0 where none) and ``diverged_where``
        (:func:`diverged_where`).
    """
    rows = []
    for ctrl, sub in df.groupby("controller", sort=False):
        counts = sub["status"].value_counts()
        rows.append(
            {
                "controller": ctrl,
                "runs": len(sub),
                **{s: int(counts.get(s, 0)) for s in STATUSES},
                "diverged_where": diverged_where(sub, factors),
            }
        )
    return pd.DataFrame(rows).set_index("controller")


def survival_lines(status: pd.DataFrame) -> list[str]:
    """One line per controller: how many runs completed and diverged out of n, and where.

    Parameters
    ----------
    status : pandas.DataFrame
        :func:`survival_table` of the sweep.

    Returns
    -------
    list of str
        E.g. ``"standard: all 35 runs completed"``, ``"proposed: 31 of 35 runs diverged, 4
        completed — every run with payload ≥ 0.1 kg; …"``.
    """
    lines = []
    for ctrl, r in status.iterrows():
        n, ok, dv, err = int(r["runs"]), int(r["ok"]), int(r["diverged"]), int(r["error"])
        if ok == n:
            lines.append(f"{ctrl}: all {n} runs completed")
            continue
        parts = [f"{dv} of {n} runs diverged"] if dv else []
        parts.append(f"{ok} completed")
        if err:
            parts.append(f"{err} failed to run")
        where = f" — {r['diverged_where']}" if dv else ""
        lines.append(f"{ctrl}: {', '.join(parts)}{where}")
    return lines


def group_label(ctrl: str, shown: int, counts: pd.Series) -> str:
    """A legend entry stating n: ``"standard (n=35)"``, ``"proposed (n=4 of 35; 31 diverged)"``.

    Parameters
    ----------
    ctrl : str
        The controller.
    shown : int
        Runs the statistic or plot covers (finished runs with a value).
    counts : pandas.Series
        The controller's row of :func:`survival_table`.
    """
    n = int(counts["runs"])
    if shown == n:
        return f"{ctrl} (n={n})"
    lost = [f"{int(counts[s])} {w}" for s, w in (("diverged", "diverged"), ("error", "failed")) if counts[s]]
    return f"{ctrl} (n={shown} of {n}{'; ' + ', '.join(lost) if lost else ''})"


def coverage(shown: int, counts: pd.Series) -> str:
    """What a statistic covers: ``"all 35 runs"`` or ``"survivors only: 4 of 35"``.

    Parameters
    ----------
    shown : int
        Runs the statistic is computed over.
    counts : pandas.Series
        The controller's row of :func:`survival_table`.
    """
    n = int(counts["runs"])
    return f"all {n} runs" if shown == n else f"survivors only: {shown} of {n}"
