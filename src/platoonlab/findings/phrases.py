"""What the findings' templates say about a set of results: where, which, how many.

Each function reads rows of the findings document (Table I and II rows, sweep rows,
ablation rows) and returns a phrase or the rows a sentence needs; none runs anything.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from platoonlab.findings.words import and_list, g, num, pair, rng, robot


def pluck(rows: Iterable[dict[str, Any]], key: str) -> list[Any]:
    """``[row[key] for row in rows]``.

    Parameters
    ----------
    rows : iterable of dict
        The rows.
    key : str
        The field.
    """
    return [r[key] for r in rows]


def flat(lists: Iterable[Iterable[Any]]) -> list[Any]:
    """One list of the items of ``lists``.

    Parameters
    ----------
    lists : iterable of iterables
        The lists.
    """
    return [v for sub in lists for v in sub]


def dig(obj: Any, *keys: Any) -> Any:
    """``obj[k1][k2]…``, or None where a key is missing (a region a short run never reached).

    Parameters
    ----------
    obj : dict or list
        The start.
    *keys
        The keys (or indices), in order.
    """
    for k in keys:
        try:
            obj = obj[k]
        except (KeyError, IndexError, TypeError):
            return None
    return obj


def cells(rows: Iterable[dict[str, Any]], x: str, y: str) -> list[tuple[float, float]]:
    """The (x, y) points of ``rows`` (for :func:`where_grid`).

    Parameters
    ----------
    rows : iterable of dict
        The rows.
    x, y : str
        The fields of the two coordinates.
    """
    return [(r[x], r[y]) for r in rows]


def ratio_above_one(key: str, value: Any) -> bool:
    """Bold rule of Tables I and II: one of our proposed/standard ratios above 1.

    Parameters
    ----------
    key : str
        The column (a ``paper …`` column is never bold).
    value : float
        The cell.
    """
    return "/" in key and not key.startswith("paper") and float(value) > 1.0


def split_growth(rows: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Table II's pair rows and its growth row (``robot2-robot3 / robot1-robot2``).

    Parameters
    ----------
    rows : sequence of dict
        Table II's rows.
    """
    growth = [r for r in rows if " / " in str(r["pair"])]
    return [r for r in rows if r not in growth], growth


def steady_better(table1: Sequence[dict[str, Any]]) -> list[str]:
    """The robots whose proposed/standard steady ratio is below 1 on both axes.

    Parameters
    ----------
    table1 : sequence of dict
        Table I's rows.
    """
    names = dict.fromkeys(r["robot"] for r in table1)
    return [n for n in names if all(r["proposed/standard steady"] < 1 for r in table1 if r["robot"] == n)]


def steady_rows(
    table1: Sequence[dict[str, Any]], pairs: Sequence[dict[str, Any]], skip: Sequence[str]
) -> str:
    """The steady proposed/standard ratios in words: ``robot 2 x 1.08×, y 0.96×; gap 1–2 1.02×``.

    Parameters
    ----------
    table1 : sequence of dict
        Table I's rows.
    pairs : sequence of dict
        Table II's pair rows.
    skip : sequence of str
        Robots left out (those the sentence names already).
    """
    out = []
    for n in dict.fromkeys(r["robot"] for r in table1):
        if n not in skip:
            axes = [
                f"{r['position']} {num(r['proposed/standard steady'], 2)}×" for r in table1 if r["robot"] == n
            ]
            out.append(f"{robot(n)} {', '.join(axes)}")
    gaps = ", ".join(f"gap {pair(r['pair'])} {num(r['proposed/standard steady'], 2)}×" for r in pairs)
    return "; ".join(out + ([gaps] if gaps else []))


def _runs(values: Sequence[float], grid: Sequence[float]) -> str:
    """A set of grid values in words: ``every``, ``≥ 0.25``, ``≤ 0.1`` or a list."""
    vals = sorted(values)
    if vals == sorted(grid):
        return "every"
    idx = [list(grid).index(v) for v in vals]
    if idx == list(range(len(grid) - len(vals), len(grid))):
        return f"≥ {vals[0]:g}"
    if idx == list(range(len(vals))):
        return f"≤ {vals[-1]:g}"
    return ", ".join(f"{v:g}" for v in vals)


def where_grid(
    points: Sequence[Sequence[float]], xs: Sequence[float], ys: Sequence[float], x: str, y: str, y_unit: str
) -> str:
    """Where on an (x, y) grid ``points`` lie, in words: ``at every μ with a payload of
    0.1–0.4 kg and at μ ≥ 0.25 without payload``.

    Parameters
    ----------
    points : sequence of (float, float)
        The (x, y) points (a sweep's divergences).
    xs, ys : sequence of float
        The grid's values.
    x, y : str
        Names of the axes (``μ``, ``payload``).
    y_unit : str
        Unit of ``y``.
    """
    if not points:
        return "nowhere"
    by_y: dict[float, list[float]] = {}
    for px, py in points:
        by_y.setdefault(float(py), []).append(float(px))
    full = sorted(v for v, c in by_y.items() if _runs(c, list(xs)) == "every")
    parts = []
    if full:
        parts.append(f"at every {x} with a {y} of {rng(full, 'g')} {y_unit}")
    for v in sorted(set(by_y) - set(full)):
        at = f"without {y}" if v == 0 else f"with a {y} of {v:g} {y_unit}"
        parts.append(f"at {x} {_runs(by_y[v], list(xs))} {at}")
    return and_list(parts)


#: How an ablation variant reads in a sentence: factor -> format of its value.
VARIANT_WORDS = {
    "control_period": "a {} control period",
    "initial_gains": "K̂(0) = {}",
    "boundary_layer": "ε = {}",
    "switching": "{} switching",
    "cross_adaptation": "the {} cross adaptation",
}


def variant_words(rows: Iterable[dict[str, Any]]) -> str:
    """Ablation rows in words: ``a 20 ms control period and K̂(0) = 10``.

    Parameters
    ----------
    rows : iterable of dict
        Rows of the ablation (``factor``, ``value``).
    """
    return and_list([VARIANT_WORDS.get(r["factor"], r["factor"] + " {}").format(r["value"]) for r in rows])


def where_periods(rows: Sequence[dict[str, Any]], controller: str) -> str:
    """Where in the magnitude sweep a law diverged, in words: ``at a 15 or 20 ms control
    period (every noise and payload level) and with 0.3 kg at 10 ms``.

    Parameters
    ----------
    rows : sequence of dict
        The sweep's rows (``control_period``, ``payload``, ``controller``, ``status``).
    controller : str
        The law.
    """
    mine = [r for r in rows if r["controller"] == controller]
    full, parts = [], []
    for p in sorted({r["control_period"] for r in mine}):
        at = [r for r in mine if r["control_period"] == p]
        bad = [r for r in at if r["status"] == "diverged"]
        pays = sorted({r["payload"] for r in bad})
        if not bad:
            continue
        if len(bad) == len(at):
            full.append(p)
        elif len(bad) == len([r for r in at if r["payload"] in pays]):
            parts.append(f"with {and_list([g(v) for v in pays])} kg at {g(1000 * p)} ms")
        else:
            parts.append(f"in {len(bad)} of {len(at)} runs at {g(1000 * p)} ms")
    periods = " or ".join(g(1000 * p) for p in full)
    head = [f"at a {periods} ms control period (every noise and payload level)"] if full else []
    return and_list(head + parts) or "nowhere"


#: The functions the templates call (``{{ where_grid(...) }}``), and a few builtins.
GLOBALS: dict[str, Any] = {
    "pluck": pluck,
    "flat": flat,
    "dig": dig,
    "cells": cells,
    "ratio_above_one": ratio_above_one,
    "split_growth": split_growth,
    "steady_better": steady_better,
    "steady_rows": steady_rows,
    "where_grid": where_grid,
    "variant_words": variant_words,
    "where_periods": where_periods,
    "rng": rng,
    "min": min,
    "max": max,
    "abs": abs,
    "all": all,
    "any": any,
}
