"""The paper's claims as paired comparisons of the two laws (docs/model.md §12.4).

Each claim is "the proposed ASMC has the lower value of a metric than the standard
ASMC", evaluated on the same replicas: the per-replica difference proposed − standard,
its mean and confidence interval (:mod:`platoonlab.ensemble.stats`). A replica in which
one law diverged and the other did not counts against the law that diverged: the claim
does not hold when the proposed law diverged in a replica the standard law completed,
whatever the completed replicas say, and holds when only the standard law diverged and
the completed replicas do not say the opposite.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from platoonlab.ensemble.run import Outcome
from platoonlab.ensemble.stats import FAILS, HOLDS, INCONCLUSIVE, mean_ci, verdict

Metric = Callable[[dict[str, Any]], float]


def _pooled(items: list[dict[str, Any]]) -> float:
    """√(Σ n (rms_x² + rms_y²) / Σ n) over a region's robots (NaN with no samples)."""
    n = sum(i["n"] for i in items)
    if n == 0:
        return math.nan
    return math.sqrt(sum(i["n"] * (i["rms_x"] ** 2 + i["rms_y"] ** 2) for i in items if i["n"]) / n)


def _suffix(window: str) -> str:
    """The summary key suffix of a window: ``""`` (whole run) or ``"_steady"``."""
    return "" if window == "whole" else "_steady"


def tracking(window: str) -> Metric:
    """RMS position error over the platoon, √(mean over robots of rms_x² + rms_y²) (m).

    Parameters
    ----------
    window : {"whole", "steady"}
        The whole run or from timing.steady_after on.
    """
    sfx = _suffix(window)
    return lambda s: math.sqrt(np.mean([r[f"rms_x{sfx}"] ** 2 + r[f"rms_y{sfx}"] ** 2 for r in s["robots"]]))


def gap(window: str) -> Metric:
    """RMS gap error along the path over the pairs, √(mean over pairs of rms_gap²) (m).

    Parameters
    ----------
    window : {"whole", "steady"}
        The whole run or from timing.steady_after on.
    """
    sfx = _suffix(window)
    return lambda s: math.sqrt(np.mean([p[f"rms_gap{sfx}"] ** 2 for p in s["pairs"]]))


def growth(window: str) -> Metric:
    """RMS gap error of the last pair over the first pair (–).

    Parameters
    ----------
    window : {"whole", "steady"}
        The whole run or from timing.steady_after on.
    """
    sfx = _suffix(window)
    return lambda s: s["pairs"][-1][f"rms_gap{sfx}"] / s["pairs"][0][f"rms_gap{sfx}"]


def zone(name: str) -> Metric:
    """RMS position error over the robots' samples inside zone ``name`` (m).

    Parameters
    ----------
    name : str
        The zone (``arena.zones`` name).
    """
    return lambda s: _pooled(s["zones"][name]["robots"])


def bumps(s: dict[str, Any]) -> float:
    """RMS position error over the robots' samples near any bump (m).

    Parameters
    ----------
    s : dict
        A run's summary (:func:`platoonlab.metrics.summarize`).
    """
    return _pooled([r for b in s["bumps"].values() for r in b["robots"]])


def chattering(s: dict[str, Any]) -> float:
    """Mean over robots of the wheel torques' total variation per second (N·m/s).

    Parameters
    ----------
    s : dict
        A run's summary (:func:`platoonlab.metrics.summarize`).
    """
    return float(np.mean([r["chattering"] for r in s["robots"]]))


@dataclass(frozen=True)
class Claim:
    """One claim: its words, the window, the metric and its unit.

    Attributes
    ----------
    key : str
        Short name (``tracking``, ``gap``, ``growth``, the zone's name, ``bumps``, ``chattering``).
    text : str
        The claim in words.
    window : str
        ``whole`` or ``steady``.
    metric : callable
        Summary → the value compared (lower is better).
    unit : str
        The metric's unit.
    table : str
        The report table that holds the rows behind it.
    """

    key: str
    text: str
    window: str
    metric: Metric
    unit: str
    table: str


def paper_claims(summary: dict[str, Any], grippy_zone: str | None) -> list[Claim]:
    """The claims that a scenario's runs can speak to (docs/model.md §12.4).

    Parameters
    ----------
    summary : dict
        A summary of one run of the scenario (which robots, pairs, zones, bumps it has).
    grippy_zone : str or None
        The zone whose friction differs most (Q3 on the paper's arena); None: no zone claim.
    """
    out = []
    for w in ("whole", "steady"):
        out.append(Claim("tracking", "better tracking (Table I)", w, tracking(w), "m", "table1_tracking"))
        if summary["pairs"]:
            out.append(Claim("gap", "better gap keeping (Table II)", w, gap(w), "m", "table2_gap"))
        if len(summary["pairs"]) >= 2:
            out.append(
                Claim(
                    "growth",
                    "less growth of the gap error down the platoon (last/first pair)",
                    w,
                    growth(w),
                    "–",
                    "table2_gap",
                )
            )
    if grippy_zone is not None:
        out.append(
            Claim(
                grippy_zone,
                f"better tracking in {grippy_zone}, where the friction changes",
                "whole",
                zone(grippy_zone),
                "m",
                "zones_summary",
            )
        )
    if summary["bumps"]:
        out.append(
            Claim("bumps", "better tracking over the speed bumps", "whole", bumps, "m", "bumps_summary")
        )
    out.append(
        Claim(
            "chattering",
            "less chattering (wheel-torque variation per second)",
            "whole",
            chattering,
            "N·m/s",
            "summary",
        )
    )
    return out


def _values(outcomes: list[Outcome], metric: Metric) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.array([metric(o.summary) for o in outcomes], dtype=float)


def evaluate(
    claim: Claim, proposed: list[Outcome], standard: list[Outcome], confidence: float = 0.95
) -> dict[str, Any]:
    """A claim's verdict from the two laws' runs on the same replicas.

    Parameters
    ----------
    claim : Claim
        The claim.
    proposed, standard : list of Outcome
        Replica i of each law at index i.
    confidence : float
        Level of the intervals.

    Returns
    -------
    dict
        ``claim``, ``text``, ``window``, ``unit``, ``table``, ``n`` (replicas both laws
        completed), ``proposed``, ``standard`` and ``difference`` (intervals as dicts),
        ``ratio`` (mean proposed / mean standard), ``proposed_diverged``,
        ``standard_diverged`` (replicas in which only that law diverged), ``verdict``
        and ``note``.
    """
    pd_ = np.array([o.diverged for o in proposed])
    sd_ = np.array([o.diverged for o in standard])
    both = ~pd_ & ~sd_
    p, s = _values(proposed, claim.metric), _values(standard, claim.metric)
    ok = both & np.isfinite(p) & np.isfinite(s)
    diff = mean_ci(p[ok] - s[ok], confidence)
    ip, is_ = mean_ci(p[ok], confidence), mean_ci(s[ok], confidence)
    only_p, only_s = int((pd_ & ~sd_).sum()), int((sd_ & ~pd_).sum())
    v, note = verdict(diff), ""
    if only_p:
        v, note = (
            FAILS,
            f"the proposed law diverged in {only_p} of {len(proposed)} replicas the standard completed",
        )
    elif only_s and v != FAILS:
        v, note = (
            HOLDS,
            f"the standard law diverged in {only_s} of {len(standard)} replicas the proposed completed",
        )
    elif only_s:
        v, note = (
            INCONCLUSIVE,
            (
                f"the standard law diverged in {only_s} replicas, but the proposed law is "
                "worse in those both completed"
            ),
        )
    if int((pd_ & sd_).sum()):
        note = (
            note + "; " if note else ""
        ) + f"both diverged in {int((pd_ & sd_).sum())} replicas (left out)"
    ratio = ip.mean / is_.mean if is_.mean and math.isfinite(is_.mean) else math.nan
    return {
        "claim": claim.key,
        "text": claim.text,
        "window": claim.window,
        "unit": claim.unit,
        "table": claim.table,
        "n": diff.n,
        "proposed": ip.as_dict(),
        "standard": is_.as_dict(),
        "difference": diff.as_dict(),
        "ratio": None if not math.isfinite(ratio) else ratio,
        "proposed_diverged": only_p,
        "standard_diverged": only_s,
        "verdict": v,
        "note": note,
    }
