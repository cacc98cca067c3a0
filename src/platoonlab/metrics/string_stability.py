"""String stability of a platoon from its per-pair gap errors (docs/model.md §9.9).

For pair i = (i−1, i) with gap-error series e_i, the gains of pair i+1 over pair i are

    ℓ2 gain = ‖e_{i+1}‖₂ / ‖e_i‖₂,    ℓ∞ gain = max_k |e_{i+1,k}| / max_k |e_{i,k}|.

Every pair has the same samples, so the ℓ2 gain is the ratio of the RMS gap errors.
The verdict: ``string stable`` when every ℓ2 gain is ≤ 1; ``holds together`` when
every ℓ2 gain is ≤ 1.05 and the last pair's RMS gap error is at most twice the first's
(the test on the arena, where every robot meets the zones and bumps itself);
``string unstable`` otherwise.
"""

from __future__ import annotations

import math
from typing import Any

#: The arena test of docs/model.md §9.9: worst ℓ2 gain and growth from first pair to last.
ARENA_GAIN, ARENA_GROWTH = 1.05, 2.0
STABLE, HOLDS, UNSTABLE = "string stable", "holds together", "string unstable"


def _ratios(vals: list[float]) -> list[float]:
    out = []
    for k in range(1, len(vals)):
        prev, cur = vals[k - 1], vals[k]
        out.append(cur / prev if prev > 0 else (math.inf if cur > 0 else math.nan))
    return out


def _worst(vals: list[float]) -> tuple[float | None, int | None]:
    finite = [(v, i) for i, v in enumerate(vals) if not math.isnan(v)]
    if not finite:
        return None, None
    v, i = max(finite)
    return v, i


def verdict(worst_l2: float | None, growth: float | None) -> str | None:
    """The verdict of a platoon from its worst ℓ2 gain and last-over-first RMS growth.

    Parameters
    ----------
    worst_l2 : float or None
        Largest per-follower ℓ2 gain (None: fewer than 3 robots).
    growth : float or None
        RMS gap error of the last pair over the first's.
    """
    if worst_l2 is None:
        return None
    if worst_l2 <= 1.0:
        return STABLE
    if worst_l2 <= ARENA_GAIN and growth is not None and growth <= ARENA_GROWTH:
        return HOLDS
    return UNSTABLE


def string_stability(summary: dict[str, Any]) -> dict[str, Any]:
    """Per-follower ℓ2 and ℓ∞ gains of one run's metrics (:func:`~platoonlab.metrics.summarize`).

    Parameters
    ----------
    summary : dict
        The output of :func:`platoonlab.metrics.summarize` (its ``pairs`` block).

    Returns
    -------
    dict
        ``rms_gap`` / ``rms_gap_steady`` / ``max_gap``: per pair (k−1, k), k = 1 … R−1;
        ``followers``: for k ≥ 2, name, position k, ``l2_gain``, ``l2_gain_steady`` and
        ``linf_gain`` (``ratio`` and ``ratio_steady`` are the ℓ2 gains under their older
        names); ``worst_l2_gain`` (also ``worst_ratio``), ``worst_follower``,
        ``worst_l2_gain_steady`` (also ``worst_ratio_steady``), ``worst_linf_gain``;
        ``growth``: last pair's RMS gap error over the first's; ``verdict`` (see the
        module) and ``string_stable`` (every ℓ2 gain ≤ 1), ``string_stable_steady``.
        Fewer than 3 robots give no gains (and ``None``).
    """
    pairs = summary["pairs"]
    rms = [float(p["rms_gap"]) for p in pairs]
    rms_s = [float(p["rms_gap_steady"]) for p in pairs]
    peak = [float(p["max_gap"]) for p in pairs]
    l2, l2_s, linf = _ratios(rms), _ratios(rms_s), _ratios(peak)
    names = [p["name"].split("-")[-1] for p in pairs]
    followers = [
        {
            "name": names[k],
            "position": k + 1,
            "l2_gain": l2[k - 1],
            "l2_gain_steady": l2_s[k - 1],
            "linf_gain": linf[k - 1],
            "ratio": l2[k - 1],
            "ratio_steady": l2_s[k - 1],
        }
        for k in range(1, len(pairs))
    ]
    w, iw = _worst(l2)
    ws, _ = _worst(l2_s)
    wi, _ = _worst(linf)
    growth = None
    if len(rms) >= 2 and rms[0] > 0:
        growth = rms[-1] / rms[0]
    return {
        "rms_gap": rms,
        "rms_gap_steady": rms_s,
        "max_gap": peak,
        "followers": followers,
        "worst_l2_gain": w,
        "worst_ratio": w,
        "worst_follower": followers[iw]["name"] if iw is not None else None,
        "worst_l2_gain_steady": ws,
        "worst_ratio_steady": ws,
        "worst_linf_gain": wi,
        "growth": growth,
        "verdict": verdict(w, growth),
        "string_stable": None if w is None else bool(w <= 1.0),
        "string_stable_steady": None if ws is None else bool(ws <= 1.0),
    }
