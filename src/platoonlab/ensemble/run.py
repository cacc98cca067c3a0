"""Running the replicas of one controller: one batch on the embedded engine, a loop on MuJoCo.

A replica keeps only what its metrics need: the summary of its metric sums
(:func:`platoonlab.metrics.summarize`) and its divergence record. Replica 0, the
nominal run with its time series, is the experiment's own run (docs/model.md §12.2).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from platoonlab.control.base import DynamicController
from platoonlab.engine.outcome import divergence_record, run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import CompiledScenario


@dataclass(frozen=True)
class Outcome:
    """What an ensemble keeps of one replica run.

    Attributes
    ----------
    summary : dict
        :func:`platoonlab.metrics.summarize` of the run (over the samples before a
        divergence).
    record : dict
        :func:`platoonlab.engine.outcome.divergence_record` of the run.
    """

    summary: dict[str, Any]
    record: dict[str, Any]

    @property
    def diverged(self) -> bool:
        """Whether the run diverged."""
        return self.record["status"] != "completed"


def outcome(result: RunResult, record: dict[str, Any]) -> Outcome:
    """The :class:`Outcome` of a finished run.

    Parameters
    ----------
    result : RunResult
        The run (cut at its divergence).
    record : dict
        Its divergence record.
    """
    return Outcome(summarize(result), record)


def run_replicas(
    worlds: Sequence[CompiledScenario],
    controller: DynamicController,
    engine: str = "embedded",
    progress: Callable[[int, int], None] | None = None,
) -> list[Outcome]:
    """Run ``controller`` on every world; one kernel call on the embedded engine.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        Replicas of one scenario (:func:`platoonlab.ensemble.replicas.replicas`).
    controller : DynamicController
        The dynamic controller, the same in every replica.
    engine : str
        ``embedded`` (one batch without time series) or another registered engine
        (one run after another).
    progress : callable or None
        Called with (replicas done, replicas in all) on engines that run one at a time.
    """
    if not worlds:
        return []
    if engine == "embedded":
        from platoonlab.engine import embedded

        out = []
        results = embedded.run_batch(
            list(worlds), [controller] * len(worlds), log=False, raise_on_divergence=False
        )
        for i, (w, res) in enumerate(zip(worlds, results, strict=True)):
            status = res.extra.pop("diverged", None)
            err = (
                None
                if status is None
                else embedded.diverged_error(w, status, w.scenario.timing.control_period, i)
            )
            out.append(outcome(res, divergence_record(err)))
        return out
    out = []
    for i, w in enumerate(worlds):
        res, err = run_keeping_divergence(w, controller, engine)
        out.append(outcome(res, divergence_record(err)))
        if progress:
            progress(i + 1, len(worlds))
    return out
