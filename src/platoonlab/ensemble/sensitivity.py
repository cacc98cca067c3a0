"""How much a run's answer depends on its start: the sensitivity probe (docs/model.md §12.1).

Twin runs start every robot δ to the side of its nominal start (:func:`replicas.twins`). The
probe measures the separation of each twin from the nominal run,
d(t) = max over robots of ‖p_twin(t) − p(t)‖, its finite-time growth rate
λ_T = ln(d(T)/δ) / T (a finite-time Lyapunov exponent of the closed loop), and the largest
relative change of any value of Tables I and II between a twin and the nominal run. A
run is flagged sensitive when that change exceeds the threshold, or when a twin's
divergence status differs from the nominal run's: its tables are then one sample of a
distribution, to be read as an ensemble (``--ensemble N``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine.outcome import run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.ensemble.replicas import twins
from platoonlab.ensemble.values import table_values
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.ensemble import EnsembleConfig

#: A nominal table value smaller than this (m) is compared absolutely, not relatively.
VALUE_FLOOR = 1e-9


@dataclass
class Sensitivity:
    """The probe's findings for one controller.

    Attributes
    ----------
    delta : float
        δ, the twins' start shift (m).
    threshold : float
        Relative change of a table value above which the run is flagged.
    t : ndarray, shape (K,)
        Sample times of the separation curves (s).
    separation : list of ndarray, shape (K_j,)
        d(t) of each twin (–), as long as both runs lasted, over its own shift (twin j is
        shifted by (j // 2 + 1)·δ), so every curve starts at 1.
    max_relative_change : float
        Largest relative change of a table value over the twins.
    worst : str
        The value that moved most (its label), "" without twins.
    status_changed : bool
        Whether a twin diverged where the nominal run did not, or the other way round,
        or at another time.
    changes : dict of str to float
        Every table value's largest relative change over the twins, by label.
    """

    delta: float
    threshold: float
    t: np.ndarray
    separation: list[np.ndarray] = field(default_factory=list)
    max_relative_change: float = 0.0
    worst: str = ""
    status_changed: bool = False
    changes: dict[str, float] = field(default_factory=dict)

    @property
    def sensitive(self) -> bool:
        """Whether the run's tables move by more than the threshold under a δ change."""
        return self.status_changed or self.max_relative_change > self.threshold

    def exponent(self) -> float:
        """λ_T = ln(d(T)/shift)/T of the twin that separated most (1/s); NaN without twins."""
        rates = [
            math.log(max(d[-1], 1e-300) / self.delta) / self.t[d.size - 1]
            for d in self.separation
            if d.size > 1 and self.t[d.size - 1] > 0
        ]
        return max(rates) if rates else math.nan

    def message(self) -> str:
        """One sentence for a page: what a δ change of the start does to the tables."""
        if not self.separation:
            return "no sensitivity probe (ensemble.sensitivity_twins = 0)"
        head = f"a {self.delta:.0e} m change of the start"
        if self.status_changed:
            return f"{head} changes whether or when the run diverges"
        return f"{head} moves {self.worst} by {100 * self.max_relative_change:.2g} %"

    def as_dict(self) -> dict[str, Any]:
        """What metrics.json keeps: the scalars and the verdict, not the curves."""
        amp = max((float(d.max()) for d in self.separation if d.size), default=math.nan)
        return {
            "delta_m": self.delta,
            "twins": len(self.separation),
            "threshold": self.threshold,
            "max_relative_change": self.max_relative_change,
            "worst_value": self.worst,
            "status_changed": self.status_changed,
            "sensitive": self.sensitive,
            "finite_time_exponent_per_s": self.exponent(),
            "max_amplification": amp,
            "message": self.message(),
        }


def separation(a: RunResult, b: RunResult) -> np.ndarray:
    """d(t): the largest distance between the robots of two runs at each common sample (m).

    Parameters
    ----------
    a, b : RunResult
        Two runs of the same scenario with time series.
    """
    n = min(a.t.size, b.t.size)
    dx = a.channel("x")[:, :n] - b.channel("x")[:, :n]
    dy = a.channel("y")[:, :n] - b.channel("y")[:, :n]
    return np.hypot(dx, dy).max(axis=0)


def relative_changes(nominal: dict[str, Any], other: dict[str, Any]) -> dict[str, float]:
    """|other − nominal| / |nominal| of every table value (absolute below VALUE_FLOOR).

    Parameters
    ----------
    nominal, other : dict
        Summaries (:func:`platoonlab.metrics.summarize`) of two runs.

    Returns
    -------
    dict of str to float
        Value label → relative change; values NaN in either run are left out.
    """
    a, b = table_values(nominal), table_values(other)
    out = {}
    for key, v in a.items():
        w = b.get(key, math.nan)
        if math.isfinite(v) and math.isfinite(w):
            out[key.label()] = abs(w - v) / max(abs(v), VALUE_FLOOR)
    return out


def probe(
    world: CompiledScenario,
    controller: DynamicController,
    nominal: RunResult,
    nominal_time: float | None,
    cfg: EnsembleConfig,
    engine: str = "embedded",
) -> Sensitivity:
    """Run the twins of ``world`` with ``controller`` and compare them with the nominal run.

    Parameters
    ----------
    world : CompiledScenario
        The nominal world.
    controller : DynamicController
        The controller of the nominal run.
    nominal : RunResult
        The nominal run with its time series (cut at its divergence).
    nominal_time : float or None
        When the nominal run diverged (s); None if it completed.
    cfg : EnsembleConfig
        δ, the number of twins and the threshold.
    engine : str
        The engine of the nominal run.
    """
    out = Sensitivity(cfg.sensitivity_offset, cfg.sensitivity_threshold, nominal.t)
    base = summarize(nominal)
    for twin in twins(world, cfg.sensitivity_offset, cfg.sensitivity_twins):
        res, err = run_keeping_divergence(twin, controller, engine)
        shift = (len(out.separation) // 2 + 1) * cfg.sensitivity_offset
        out.separation.append(separation(nominal, res) / shift)
        twin_time = None if err is None else err.time
        if (twin_time is None) != (nominal_time is None) or (
            twin_time is not None and nominal_time is not None and abs(twin_time - nominal_time) > 1e-9
        ):
            out.status_changed = True
        for label, change in relative_changes(base, summarize(res)).items():
            out.changes[label] = max(out.changes.get(label, 0.0), change)
            if change > out.max_relative_change:
                out.max_relative_change, out.worst = change, label
    return out
