"""Margins of every law along every axis, the fix candidates' margins, and a 2-D map.

See docs/model.md §13. One :class:`~platoonlab.margins.judge.Judge` runs every point;
the search (:func:`~platoonlab.margins.search.k_section`) starts at each law's nominal
run, which is evaluated once and shared by its axes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.errors import ScenarioError
from platoonlab.margins.axes import Axis
from platoonlab.margins.judge import Judge, LawVariant
from platoonlab.margins.search import FAILS_AT_NOMINAL, MARGIN, Margin, Verdict, k_section
from platoonlab.scenario.schema import Scenario

#: The adaptive gains' leakage rates of each ASMC type (scaled together by a fix candidate).
_ALPHAS = {
    "proposed_asmc": ("alpha_v0", "alpha_v1", "alpha_w2", "alpha_w0", "alpha_w1", "alpha_v2"),
    "standard_asmc": ("alpha_v", "alpha_w"),
}
#: The gain ceiling of the projection candidate, about the largest gain of the paper's nominal
#: runs (2.2; N, N·m and their per-ξ units alike; docs/model.md §7.5, §13.4).
CEILING = 2.0


def fix_candidates(scenario: Scenario, controller: str) -> list[LawVariant]:
    """The fix candidates of one controller (docs/model.md §13.4); none for laws other than the ASMCs.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    controller : str
        Its controller name.

    Returns
    -------
    list of LawVariant
        Lyapunov-consistent cross adaptation (proposed law only), leakage α × 4, a gain
        ceiling K̂ ≤ :data:`CEILING`, a boundary layer ε = 0.2 and Λ × 2.
    """
    cfg = scenario.controllers[controller]
    kind = getattr(cfg, "type", "")
    if kind not in _ALPHAS:
        return []
    pre = f"controllers.{controller}."
    out = []
    if kind == "proposed_asmc":
        out.append(
            LawVariant(controller, "lyapunov cross adaptation", {pre + "cross_adaptation": "lyapunov"})
        )
    out += [
        LawVariant(controller, "leakage α × 4", {pre + a: 4.0 * getattr(cfg, a) for a in _ALPHAS[kind]}),
        LawVariant(controller, f"gain ceiling K̂ ≤ {CEILING:g}", {pre + "gain_ceiling": CEILING}),
        LawVariant(controller, "boundary layer ε = 0.2", {pre + "eps_v": 0.2, pre + "eps_w": 0.2}),
        LawVariant(
            controller, "Λ × 2", {pre + "lambda_v": 2.0 * cfg.lambda_v, pre + "lambda_w": 2.0 * cfg.lambda_w}
        ),
    ]
    return out


@dataclass
class MarginStudy:
    """Everything a margins run found.

    Attributes
    ----------
    rows : list of dict
        One per law variant, axis and direction (the columns of ``margins.csv``).
    margins : list of (LawVariant, Axis, Margin)
        The searches behind the rows, in their order.
    nominal : dict of str to Verdict
        Each law variant's nominal verdict, by ``controller / variant``.
    grid : pandas.DataFrame or None
        The 2-D map (one row per point), when asked for.
    runs : int
        Runs spent.
    elapsed : float
        Wall time (s).
    """

    rows: list[dict[str, Any]] = field(default_factory=list)
    margins: list[tuple[LawVariant, Axis, Margin]] = field(default_factory=list)
    nominal: dict[str, Verdict] = field(default_factory=dict)
    grid: pd.DataFrame | None = None
    runs: int = 0
    elapsed: float = 0.0

    def table(self) -> pd.DataFrame:
        """The rows as ``margins.csv`` has them."""
        return pd.DataFrame(self.rows)


def _key(law: LawVariant) -> str:
    return f"{law.controller} / {law.name}"


def row(law: LawVariant, axis: Axis, direction: str, m: Margin, nominal: Verdict) -> dict[str, Any]:
    """One row of ``margins.csv``.

    Parameters
    ----------
    law : LawVariant
        The law variant.
    axis : Axis
        The axis.
    direction : str
        ``"up"`` or ``"down"``.
    m : Margin
        The search's outcome.
    nominal : Verdict
        The nominal run's verdict (its worst RMS position error is the variant's price).
    """
    bracketed = m.status == MARGIN and m.margin is not None
    ratio = m.margin / axis.nominal if bracketed and axis.nominal else float("nan")
    return {
        "controller": law.controller,
        "variant": law.name,
        "axis": axis.label,
        "direction": direction,
        "nominal": axis.nominal,
        "bound": m.bound,
        "status": m.status,
        "margin": np.nan if m.margin is None or m.status != MARGIN else m.margin,
        "first_failure": np.nan if m.first_failure is None else m.first_failure,
        "resolution": m.resolution,
        "margin_over_nominal": ratio,
        "failed_first": m.failure.reason if m.failure else "",
        "nominal_worst_rms_pos": nominal.detail.get("worst_rms_pos", np.nan),
        "runs": m.evaluations,
    }


def check_range(judge: Judge, laws: list[LawVariant], axes: list[Axis]) -> None:
    """Compile every law at both ends of every axis: a bad range is one line before any run.

    Parameters
    ----------
    judge : Judge
        The judge whose worlds are compiled.
    laws : list of LawVariant
        The law variants.
    axes : list of Axis
        The axes.

    Raises
    ------
    ScenarioError
        Naming the axis, the end and the scenario field that refuses it.
    """
    for axis in axes:
        for end in (axis.lo, axis.hi):
            for law in laws:
                try:
                    judge.world(law, ((axis, axis.snap(end)),))
                except ScenarioError as exc:
                    exc = str(exc).split(": ", 1)[-1] if str(exc).startswith("margins ") else exc
                    raise ScenarioError(
                        f"--axis {axis.path}: the range end {end:g} is refused: {exc}"
                    ) from None


def run_margins(
    judge: Judge,
    laws: list[LawVariant],
    axes: list[Axis],
    resolution: float = 0.01,
    k: int = 8,
    progress: Callable[[str], None] | None = None,
) -> MarginStudy:
    """Search the margin of every law variant along every axis, each direction beyond its nominal.

    Parameters
    ----------
    judge : Judge
        Runs and judges the points.
    laws : list of LawVariant
        The law variants (the scenario's controllers and their fix candidates).
    axes : list of Axis
        The axes.
    resolution : float
        The bracket's final width, a fraction of the searched range |bound − nominal|
        (at least one snapping step).
    k : int
        Points per round (worlds per batch).
    progress : callable, optional
        Called with a line of progress per search.
    """
    t0 = time.perf_counter()
    study = MarginStudy()
    for law in laws:
        nominal = judge.evaluate(law, [()])[0]
        study.nominal[_key(law)] = nominal
        for axis in axes:
            for direction, bound in axis.directions():
                res = max(resolution * abs(bound - axis.nominal), axis.step)
                m = k_section(
                    lambda vals, a=axis, lw=law: judge.along(lw, a, vals),
                    axis.nominal,
                    bound,
                    res,
                    k=k,
                    snap=axis.snap,
                    nominal_verdict=nominal,
                )
                study.margins.append((law, axis, m))
                study.rows.append(row(law, axis, direction, m, nominal))
                if progress:
                    progress(f"{_key(law)}: {axis.label} {direction}: {describe(m)}")
    study.runs, study.elapsed = judge.runs, time.perf_counter() - t0
    return study


def describe(m: Margin) -> str:
    """A margin in words: ``0.0625 (first failure 0.0703)``, or its status.

    Parameters
    ----------
    m : Margin
        The search's outcome.
    """
    if m.status == MARGIN:
        return f"{m.margin:.4g} (first failure at {m.first_failure:.4g})"
    if m.status == FAILS_AT_NOMINAL:
        return f"fails at the nominal: {m.failure.reason if m.failure else ''}"
    return f"no failure up to the bound {m.bound:g}"


def margin_map(
    judge: Judge, laws: list[LawVariant], axes: tuple[Axis, Axis], points: int = 9
) -> pd.DataFrame:
    """Pass/fail over a grid of two axes, each law (docs/model.md §13.2).

    Parameters
    ----------
    judge : Judge
        Runs and judges the points.
    laws : list of LawVariant
        The law variants mapped.
    axes : (Axis, Axis)
        The two axes; each spans its whole range.
    points : int
        Points per axis.

    Returns
    -------
    pandas.DataFrame
        One row per law and point: ``controller``, ``variant``, the two axes' values,
        ``passed``, ``worst_rms_pos`` (m) and ``failed_first``.
    """
    a, b = axes
    va = sorted({a.snap(v) for v in np.linspace(a.lo, a.hi, points)})
    vb = sorted({b.snap(v) for v in np.linspace(b.lo, b.hi, points)})
    rows = []
    points = [((a, x), (b, y)) for x in va for y in vb]
    for law in laws:
        for ((_, x), (_, y)), verdict in zip(points, judge.evaluate(law, points), strict=True):
            rows.append(
                {
                    "controller": law.controller,
                    "variant": law.name,
                    a.label: x,
                    b.label: y,
                    "passed": verdict.passed,
                    "worst_rms_pos": verdict.detail.get("worst_rms_pos"),
                    "failed_first": verdict.reason,
                }
            )
    return pd.DataFrame(rows)
