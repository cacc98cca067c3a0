"""Where a run stops passing along one axis: a k-section search on batches of points.

From the nominal value n (which passes) towards a bound b, each round evaluates ``k``
points as one batch: in the first round n + (b − n)·j/k for j = 1 … k (the bound
included), then ``k`` points evenly inside the bracket. The bracket becomes [the last
point that passes before the first that fails, that first failure], so it shrinks by
k + 1 per round and the search stops once it is no wider than the resolution
(docs/model.md §13.2). Nothing assumes the pass/fail boundary is unique: the search
reports the first failure it meets walking out from the nominal, to that resolution.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Status of a margin: a bracketed failure, none up to the bound, or a failing nominal.
MARGIN, NO_FAILURE, FAILS_AT_NOMINAL = "margin", "no failure up to the bound", "fails at nominal"


@dataclass(frozen=True)
class Verdict:
    """Whether the run at one point passes, and if not, what failed first.

    Attributes
    ----------
    passed : bool
        True when the run completes and holds the stated accuracy.
    reason : str
        What failed (empty when it passed).
    detail : dict
        Anything the caller wants to keep of the run (metrics, the divergence record).
    """

    passed: bool
    reason: str = ""
    detail: dict[str, Any] = field(default_factory=dict)


#: Evaluates a batch of axis values -> one verdict each, in order.
Evaluate = Callable[[Sequence[float]], Sequence[Verdict]]


@dataclass(frozen=True)
class Margin:
    """The outcome of one search.

    Attributes
    ----------
    status : str
        :data:`MARGIN`, :data:`NO_FAILURE` or :data:`FAILS_AT_NOMINAL`.
    nominal, bound : float
        Where the search started and the end of the range it walked to.
    margin : float or None
        The last value found passing before the first failure (the bound when nothing
        failed; None when the nominal fails).
    first_failure : float or None
        The first failing value found (None when nothing failed).
    resolution : float
        The bracket's width: the one asked for, or wider where the axis' snapping
        (whole periods, integers) cannot split the bracket further.
    failure : Verdict or None
        The verdict at ``first_failure``.
    evaluations : int
        Runs spent.
    rounds : int
        Batches spent.
    """

    status: str
    nominal: float
    bound: float
    margin: float | None
    first_failure: float | None
    resolution: float
    failure: Verdict | None = None
    evaluations: int = 0
    rounds: int = 0

    @property
    def width(self) -> float | None:
        """|first_failure − margin|, the bracket's final width (None without a bracket)."""
        if self.margin is None or self.first_failure is None:
            return None
        return abs(self.first_failure - self.margin)


def _dedupe(values: list[float], snap: Callable[[float], float]) -> list[float]:
    out: list[float] = []
    for v in (snap(x) for x in values):
        if v not in out:
            out.append(v)
    return out


def k_section(
    evaluate: Evaluate,
    nominal: float,
    bound: float,
    resolution: float,
    k: int = 8,
    snap: Callable[[float], float] = float,
    nominal_verdict: Verdict | None = None,
    max_rounds: int = 40,
) -> Margin:
    """Search from ``nominal`` towards ``bound`` for the first value that fails.

    Parameters
    ----------
    evaluate : callable
        Values -> verdicts (one batch of runs per call).
    nominal : float
        The starting value; evaluated first unless ``nominal_verdict`` is given.
    bound : float
        The end of the range (above or below the nominal).
    resolution : float
        Stop once the bracket is at most this wide (> 0, in axis units).
    k : int
        Points per round (≥ 1).
    snap : callable
        Maps a point to a value the scenario can hold (a whole number of steps); a
        bracket that snapping cannot split further ends the search.
    nominal_verdict : Verdict, optional
        The nominal's verdict if already known (shared by the axes of one controller).
    max_rounds : int
        A hard stop on the rounds.

    Returns
    -------
    Margin
        The bracket [margin, first_failure], or the status saying there is none.
    """
    if not resolution > 0 or k < 1:
        raise ValueError("resolution must be > 0 and k >= 1")
    runs = 0
    if nominal_verdict is None:
        nominal_verdict = evaluate([nominal])[0]
        runs += 1
    if not nominal_verdict.passed:
        return Margin(FAILS_AT_NOMINAL, nominal, bound, None, nominal, resolution, nominal_verdict, runs, 0)
    lo, hi, fail = nominal, None, None
    span = bound - nominal
    points = _dedupe([nominal + span * j / k for j in range(1, k + 1)], snap)
    rounds = 0
    while points and rounds < max_rounds:
        rounds += 1
        verdicts = evaluate(points)
        runs += len(points)
        first = next((i for i, v in enumerate(verdicts) if not v.passed), None)
        if first is None:
            if hi is None:
                return Margin(NO_FAILURE, nominal, bound, points[-1], None, resolution, None, runs, rounds)
            lo = points[-1]
        else:
            hi, fail = points[first], verdicts[first]
            if first > 0:
                lo = points[first - 1]
        if abs(hi - lo) <= resolution:
            break
        step = (hi - lo) / (k + 1)
        points = [p for p in _dedupe([lo + step * j for j in range(1, k + 1)], snap) if p not in (lo, hi)]
        points = [p for p in points if min(lo, hi) < p < max(lo, hi)]
    # A bracket that snapping cannot split (whole periods, integers) is as fine as it gets.
    return Margin(MARGIN, nominal, bound, lo, hi, max(resolution, abs(hi - lo)), fail, runs, rounds)
