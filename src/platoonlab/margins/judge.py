"""Run a batch of points of one axis and judge each: completes, and holds the accuracy.

A point passes when every replica of its world completes (no divergence, docs/model.md
§9.10) and the worst robot's RMS position error over the steady window stays within
the stated accuracy (docs/model.md §13.1). Points of one timing run as one batch of
worlds on the embedded engine.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.analysis.variants import apply_overrides
from platoonlab.control.base import build_controller
from platoonlab.engine import embedded
from platoonlab.engine.layout import STATUS_SAMPLE
from platoonlab.engine.result import RunResult
from platoonlab.ensemble.replicas import ensemble_config, replicas, shifted
from platoonlab.margins.axes import START_OFFSET, Axis, with_optional_tables
from platoonlab.margins.search import Verdict
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import validate
from platoonlab.scenario.schema import Scenario

#: A point of the search: the value on each axis it sets (empty: the nominal).
Point = tuple[tuple[Axis, float], ...]


@dataclass(frozen=True)
class LawVariant:
    """A controller of the scenario, as given or changed by a fix candidate.

    Attributes
    ----------
    controller : str
        The scenario's controller name.
    name : str
        ``"as given"`` or the fix candidate's name (``"lyapunov cross adaptation"``).
    overrides : dict
        Dotted overrides of the scenario that make the variant (empty as given).
    """

    controller: str
    name: str = "as given"
    overrides: dict[str, Any] = field(default_factory=dict)


def start_offset(world: CompiledScenario, offset: float) -> CompiledScenario:
    """``world`` with every robot's start moved ``offset`` m to its left (docs/model.md §13.1).

    Parameters
    ----------
    world : CompiledScenario
        The world.
    offset : float
        Sideways displacement (m); negative moves right.
    """
    th = world.state0[:, 2]
    return shifted(world, offset * np.column_stack([-np.sin(th), np.cos(th)]))


def worst_rms(result: RunResult) -> tuple[str, float]:
    """The robot with the largest RMS position error over the steady window, and that error (m).

    Parameters
    ----------
    result : RunResult
        A run (possibly cut at its divergence).
    """
    robots = summarize(result)["robots"]
    errs = [float(np.hypot(r["rms_x"], r["rms_y"])) for r in robots]
    i = int(np.nanargmax(errs)) if np.isfinite(errs).any() else 0
    return robots[i]["name"], errs[i]


def _batch_key(world: CompiledScenario, controller: Any) -> str:
    """What worlds of one kernel call share: timing, path, robot count, modes and law."""
    sc = world.scenario.model_dump(mode="json")
    pl = sc["platoon"]
    parts = [sc["timing"], sc["path"], pl["n_robots"], pl["reference"], pl["algorithm"], id(controller.law)]
    return json.dumps(parts, sort_keys=True)


class Judge:
    """Judges points of the scenario: one compiled world per point, batches per timing.

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario.
    base_dir : Path or None
        Folder its relative files are resolved against.
    accuracy : float
        Largest RMS position error (m) a passing run may have on any robot.
    replicas : int
        Worlds per point (replicas of docs/model.md §12.2); all must pass.
    """

    def __init__(self, scenario: Scenario, base_dir: Path | None, accuracy: float, replicas: int = 1) -> None:
        self.base = scenario.model_dump(mode="json")
        self.base_dir = base_dir
        self.accuracy = float(accuracy)
        self.replicas = int(replicas)
        self.runs = 0

    def world(self, law: LawVariant, point: Point = ()) -> tuple[CompiledScenario, Any]:
        """The compiled world and controller of one point.

        Parameters
        ----------
        law : LawVariant
            The law variant.
        point : tuple of (Axis, float)
            The value on each axis set; empty: the nominal.

        Raises
        ------
        ScenarioError
            When the point is not a valid scenario (the message names the field).
        """
        data = json.loads(json.dumps(self.base))
        over = dict(law.overrides)
        for axis, value in point:
            with_optional_tables(data, axis.path)
            over.update(axis.overrides(value, data))
        source = " ".join([f"margins {law.name}", *(f"{a.path}={v:g}" for a, v in point)])
        scen = validate(apply_overrides(data, over, source=source), source=source)
        world = compile_scenario(scen, self.base_dir)
        for axis, value in point:
            if axis.path == START_OFFSET and value:
                world = start_offset(world, float(value))
        return world, build_controller(law.controller, scen.controllers[law.controller])

    def run(
        self, law: LawVariant, points: Sequence[Point], log: bool = False
    ) -> list[list[tuple[CompiledScenario, RunResult]]]:
        """Run every point (its replicas) -> per point, (world, result) of each replica.

        Parameters
        ----------
        law : LawVariant
            The law variant.
        points : sequence of Point
            The points.
        log : bool
            Keep the time series.
        """
        jobs: dict[str, list[tuple[int, CompiledScenario, Any]]] = {}
        for i, point in enumerate(points):
            world, ctrl = self.world(law, point)
            cfg = ensemble_config(world, self.replicas)
            for w in replicas(world, cfg) if self.replicas > 1 else [world]:
                key = _batch_key(w, ctrl)
                jobs.setdefault(key, []).append((i, w, ctrl))
        out: list[list[tuple[CompiledScenario, RunResult]]] = [[] for _ in points]
        for items in jobs.values():
            results = embedded.run_batch(
                [w for _, w, _ in items], [c for _, _, c in items], log=log, raise_on_divergence=False
            )
            self.runs += len(items)
            for (i, w, _), res in zip(items, results, strict=True):
                out[i].append((w, res))
        return out

    def verdict(self, results: list[tuple[CompiledScenario, RunResult]]) -> Verdict:
        """Pass, or what failed first, for the replicas of one point.

        Parameters
        ----------
        results : list of (CompiledScenario, RunResult)
            The point's replicas (from :meth:`run`).
        """
        failed = []
        worst = 0.0
        for w, res in results:
            div = res.extra.get("diverged")
            if div is not None:
                period = w.scenario.timing.control_period
                err = embedded.diverged_error(w, np.asarray(div), period)
                cut = res.head(int(div[STATUS_SAMPLE]))
                robot, rms = worst_rms(cut) if int(div[STATUS_SAMPLE]) > 1 else (err.robot, float("nan"))
                failed.append(
                    Verdict(
                        False,
                        f"{err.robot} lost at t = {err.time:.2f} s: {err.cause}",
                        {
                            "kind": "diverged",
                            "robot": err.robot,
                            "time_s": err.time,
                            "cause": err.cause,
                            "worst_robot": robot,
                            "worst_rms_pos": rms,
                        },
                    )
                )
                continue
            robot, rms = worst_rms(res)
            detail = {"kind": "accuracy", "robot": robot, "worst_robot": robot, "worst_rms_pos": rms}
            worst = max(worst, rms)
            if not rms <= self.accuracy:
                failed.append(
                    Verdict(
                        False,
                        f"{robot}'s RMS position error {rms:.3f} m exceeds the accuracy {self.accuracy:g} m",
                        detail,
                    )
                )
        if not failed:
            return Verdict(True, "", {"kind": "passed", "worst_rms_pos": worst})
        first = failed[0]
        if len(results) > 1:
            first = Verdict(
                False,
                f"{first.reason} ({len(failed)} of {len(results)} replicas fail)",
                {**first.detail, "failed_replicas": len(failed)},
            )
        return first

    def evaluate(self, law: LawVariant, points: Sequence[Point]) -> list[Verdict]:
        """The verdict of each point.

        Parameters
        ----------
        law : LawVariant
            The law variant.
        points : sequence of Point
            The points.
        """
        return [self.verdict(r) for r in self.run(law, points)]

    def along(self, law: LawVariant, axis: Axis, values: Sequence[float]) -> list[Verdict]:
        """The verdicts of ``values`` on one axis, the others at the scenario's values.

        Parameters
        ----------
        law : LawVariant
            The law variant.
        axis : Axis
            The axis.
        values : sequence of float
            Its values.
        """
        return self.evaluate(law, [((axis, float(v)),) for v in values])
