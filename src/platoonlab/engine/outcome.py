"""A run that keeps its samples when it diverges, and the record metrics.json keeps of it.

Every engine raises :class:`~platoonlab.errors.SimulationDiverged` (or, on the embedded
engine, flags the world) when a robot runs away (docs/model.md §9.10); the experiment,
the ensembles and the engine comparison keep the samples before it and go on.
"""

from __future__ import annotations

from typing import Any

from platoonlab.control.base import DynamicController
from platoonlab.engine import get_engine
from platoonlab.engine.layout import STATUS_SAMPLE
from platoonlab.engine.result import RunResult
from platoonlab.errors import SimulationDiverged
from platoonlab.scenario.compile import CompiledScenario


def run_keeping_divergence(
    world: CompiledScenario, controller: DynamicController, engine: str = "embedded"
) -> tuple[RunResult, SimulationDiverged | None]:
    """Run one controller; a diverged run returns its samples before the divergence.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController
        The dynamic controller.
    engine : str
        ``embedded``, ``mujoco`` or ``dart``.

    Returns
    -------
    (RunResult, SimulationDiverged or None)
        The result (cut to the samples t < t_divergence when it diverged, docs/model.md
        §9.10) and the divergence, whose ``result`` is that same result.
    """
    if engine == "embedded":
        from platoonlab.engine import embedded

        res = embedded.run_batch([world], [controller], log=True, raise_on_divergence=False)[0]
        status = res.extra.pop("diverged", None)
        if status is None:
            return res, None
        err = embedded.diverged_error(world, status, world.scenario.timing.control_period)
        res = res.head(int(status[STATUS_SAMPLE]))
        err.result = res  # type: ignore[attr-defined]
        return res, err
    try:
        return get_engine(engine)(world, controller, log=True), None
    except SimulationDiverged as err:
        res = getattr(err, "result", None)
        if res is None:
            raise
        return res, err


def divergence_record(err: SimulationDiverged | None) -> dict[str, Any]:
    """The ``runs`` entry of metrics.json: status, and robot, time and cause if it diverged.

    Parameters
    ----------
    err : SimulationDiverged or None
        The run's divergence, if any.
    """
    if err is None:
        return {"status": "completed"}
    return {
        "status": "diverged",
        "robot": err.robot,
        "time_s": err.time,
        "cause": err.cause,
        "message": str(err),
    }
