"""String stability of a platoon from its per-pair RMS gap errors (docs/model.md §9.9).

A platoon is (empirically, in the RMS sense) string stable when gap errors do not grow
down the platoon: for follower k ≥ 2 (robot index, leader 0) the ratio
``rms_gap(k−1, k) / rms_gap(k−2, k−1)`` is at most 1.
"""

from __future__ import annotations

import math
from typing import Any


def _ratios(rms: list[float]) -> list[float]:
    out = []
    for k in range(1, len(rms)):
        prev, cur = rms[k - 1], rms[k]
        out.append(cur / prev if prev > 0 else (math.inf if cur > 0 else math.nan))
    return out


def string_stability(summary: dict[str, Any]) -> dict[str, Any]:
    """Per-follower gap-error ratios of one run's metrics (:func:`~platoonlab.metrics.summarize`).

    Parameters
    ----------
    summary : dict
        The output of :func:`platoonlab.metrics.summarize` (its ``pairs`` block).

    Returns
    -------
    dict
        ``rms_gap``: RMS gap error of each pair (k−1, k), k = 1 … R−1 (whole run);
        ``followers``: for k ≥ 2, name, position k, ``ratio`` and ``ratio_steady``
        (from t ≥ steady_after); ``worst_ratio`` / ``worst_follower`` and
        ``worst_ratio_steady``; ``string_stable`` (all ratios ≤ 1) and
        ``string_stable_steady``. Fewer than 3 robots give no ratios (and ``None``).
    """
    pairs = summary["pairs"]
    rms = [float(p["rms_gap"]) for p in pairs]
    rms_s = [float(p["rms_gap_steady"]) for p in pairs]
    ratios, ratios_s = _ratios(rms), _ratios(rms_s)
    names = [p["name"].split("-")[-1] for p in pairs]
    followers = [
        {"name": names[k], "position": k + 1, "ratio": ratios[k - 1], "ratio_steady": ratios_s[k - 1]}
        for k in range(1, len(pairs))
    ]

    def worst(vals: list[float]) -> tuple[float | None, int | None]:
        finite = [(v, i) for i, v in enumerate(vals) if not math.isnan(v)]
        if not finite:
            return None, None
        v, i = max(finite)
        return v, i

    w, iw = worst(ratios)
    ws, _ = worst(ratios_s)
    return {
        "rms_gap": rms,
        "rms_gap_steady": rms_s,
        "followers": followers,
        "worst_ratio": w,
        "worst_follower": followers[iw]["name"] if iw is not None else None,
        "worst_ratio_steady": ws,
        "string_stable": None if w is None else bool(w <= 1.0),
        "string_stable_steady": None if ws is None else bool(ws <= 1.0),
    }
