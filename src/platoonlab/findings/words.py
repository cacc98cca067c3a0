"""How the findings' templates write numbers: digits, ranges, percentages, tables.

Every function takes values of the findings document and returns text; none computes an
experiment (:mod:`platoonlab.findings.render` hands them to the templates).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

#: What a value the run does not have reads as.
DASH = "—"


def _finite(values: Iterable[Any]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


def num(x: float | None, d: int = 4) -> str:
    """``x`` with a fixed number of decimals.

    Parameters
    ----------
    x : float or None
        The value; None (a value the run does not have) reads as a dash.
    d : int
        Decimals.
    """
    return DASH if x is None else f"{float(x):.{d}f}"


def sig(x: float | None, n: int = 2) -> str:
    """``x`` to ``n`` significant digits: 373, 0.035, 1.6, and 1.5e-9 for tiny values.

    Parameters
    ----------
    x : float or None
        The value; None reads as a dash.
    n : int
        Significant digits (integers keep all of theirs: 406, not 410).
    """
    if x is None:
        return DASH
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return "0" if x == 0 else str(x)
    if abs(x) < 1e-4:  # 1.5e-9, not 0.0000000015
        mant, exp = f"{x:.{n - 1}e}".split("e")
        return f"{mant}e{int(exp)}"
    d = n - 1 - math.floor(math.log10(abs(x)))
    return f"{round(x):d}" if d <= 0 else f"{x:.{d}f}"


def g(x: float | None) -> str:
    """A scenario's input as it is written: ``2``, ``0.05``, ``4.1``.

    Parameters
    ----------
    x : float or None
        The value; None reads as a dash.
    """
    return DASH if x is None else f"{float(x):g}"


def pct(x: float | None) -> str:
    """A fraction as a percentage: 0 %, 0.03 %, 0.9 %, 1.1 %, 10 %, 99.9 %, 100 %.

    Parameters
    ----------
    x : float or None
        The fraction (0 … 1); a fraction below 1 never reads as 100 %.
    """
    if x is None:
        return DASH
    v = 100 * float(x)
    if v <= 0 or v >= 100:
        return f"{v:.0f} %"
    if v < 1:
        text = sig(v, 1)
    elif v < 10:
        text = sig(v, 2).rstrip("0").rstrip(".")
    elif v < 99.5:
        text = f"{v:.0f}"
    else:
        text = f"{math.floor(v * 10) / 10:.1f}"
    return f"{text} %"


def rng(values: Iterable[Any], fmt: str = "sig", arg: int = 2, sep: str = "–") -> str:
    """The range of ``values`` as ``low–high`` (one number when both ends read the same).

    Parameters
    ----------
    values : iterable of float
        The values (None and non-finite ones are left out).
    fmt : {"sig", "num", "pct", "g"}
        :func:`sig` (``arg`` significant digits), :func:`num` (``arg`` decimals),
        :func:`pct` or :func:`g` (inputs as written).
    arg : int
        Digits for ``fmt``.
    sep : str
        Between the ends.
    """
    vals = _finite(values)
    if not vals:
        return DASH
    if fmt == "pct":
        lo, hi = pct(min(vals)), pct(max(vals))
        return lo if lo == hi else f"{lo[:-2]}{sep}{hi}"
    if fmt == "g":
        lo, hi = g(min(vals)), g(max(vals))
    else:
        f = sig if fmt == "sig" else num
        lo, hi = f(min(vals), arg), f(max(vals), arg)
    return lo if lo == hi else f"{lo}{sep}{hi}"


def mm(x: float | None, n: int = 2) -> str:
    """Metres as millimetres.

    Parameters
    ----------
    x : float or None
        A length (m).
    n : int
        Significant digits.
    """
    return DASH if x is None else sig(1000 * float(x), n)


def pair(name: str) -> str:
    """``robot1-robot2`` as ``1–2``; a growth row ``robot2-robot3 / robot1-robot2`` as ``2–3 / 1–2``.

    Parameters
    ----------
    name : str
        A pair's name (or Table II's growth row).
    """
    return " / ".join(p.replace("robot", "").replace("-", "–") for p in name.split(" / "))


def robot(name: str) -> str:
    """``robot3`` as ``robot 3``.

    Parameters
    ----------
    name : str
        A robot's name.
    """
    return name.replace("robot", "robot ")


def and_list(items: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``.

    Parameters
    ----------
    items : sequence of str
        The phrases.
    """
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def md_table(
    rows: Sequence[dict[str, Any]],
    cols: Sequence[Sequence[Any]],
    bold: Callable[[str, Any], bool] | None = None,
) -> str:
    """A Markdown table: one row per dict, columns ``(key, header, fmt, digits)``.

    Parameters
    ----------
    rows : sequence of dict
        The rows.
    cols : sequence of (str, str, str, int)
        Key of the row, heading, format (``num``, ``sig``, ``pct``, ``pair``, ``text``)
        and its digits; a key missing from a row shows a dash.
    bold : callable, optional
        ``bold(key, value)``: whether a cell is bold.
    """
    fmts: dict[str, Callable[[Any, int], str]] = {
        "num": num,
        "sig": sig,
        "pct": lambda v, _d: pct(v),
        "pair": lambda v, _d: pair(str(v)),
        "text": lambda v, _d: str(v),
    }
    out = [
        "| " + " | ".join(c[1] for c in cols) + " |",
        "|" + "|".join("---" if c[2] in ("text", "pair") else "---:" for c in cols) + "|",
    ]
    for r in rows:
        cells = []
        for key, _, fmt, digits in cols:
            v = r.get(key)
            cell = DASH if v is None else fmts[fmt](v, digits)
            cells.append(f"**{cell}**" if bold is not None and v is not None and bold(key, v) else cell)
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


#: The filters of the templates (``{{ x | sig(2) }}``).
FILTERS: dict[str, Callable[..., Any]] = {
    "num": num,
    "sig": sig,
    "g": g,
    "pct": pct,
    "rng": rng,
    "mm": mm,
    "pair": pair,
    "robot": robot,
    "and_list": and_list,
    "capitalize_first": lambda t: t[:1].upper() + t[1:],
    "multiply_1000": lambda x: g(1000 * float(x)),
}
