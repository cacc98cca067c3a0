"""One experiment end to end: run a scenario's controllers, measure, write outputs.

This is what ``platoonlab paper`` and ``platoonlab run`` do; it is importable so a
user can script the same thing. The output folder is written by
:func:`platoonlab.outputs.write_outputs`, re-exported here.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from platoonlab import __version__
from platoonlab.analysis.sliding import sliding_metrics
from platoonlab.engine import get_engine
from platoonlab.engine.outcome import divergence_record, run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.ensemble.study import Study, study
from platoonlab.errors import PlatoonlabNote, SimulationDiverged
from platoonlab.metrics import summarize
from platoonlab.metrics.string_stability import string_stability

# The folder's writer lives in platoonlab.outputs; platoonlab.pipeline.write_outputs stays its public path.
from platoonlab.outputs import _scheme_notes as _scheme_notes
from platoonlab.outputs import describe_scheme as describe_scheme
from platoonlab.outputs import write_outputs as write_outputs
from platoonlab.report import tables
from platoonlab.report.verdict import claims_frame
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.contact import embedded_note


@dataclass
class Experiment:
    """The runs of one scenario, their metrics and tables.

    Attributes
    ----------
    world : CompiledScenario
        The scenario the runs used.
    engine : str
        The engine that ran them (``embedded``, ``mujoco``, ``dart``).
    results : dict of str to RunResult
        Controller name → its run (a diverged run holds the samples before).
    metrics : dict
        What metrics.json holds: ``scenario``, ``engine``, ``platoonlab`` (version),
        ``status``, ``duration_s`` (s), ``runs`` (status of each run), ``controllers``
        (the summary of each run, its sliding-mode figures included) and, with 3 or
        more robots, ``string_stability``.
    tables : dict of str to pandas.DataFrame
        The report's tables by file stem: ``claims`` (the verdicts), ``table1_tracking``,
        ``table2_gap``, ``zones``, ``bumps``, ``zones_summary``, ``bumps_summary``,
        ``summary``, ``sliding`` and, for an ensemble, ``ensemble_values`` (every value of
        Tables I and II with its interval).
    diverged : dict of str to SimulationDiverged
        Controller name → how its run diverged; empty when every run completed.
    answer : Study or None
        The sensitivity probe, the ensemble's replicas and the claims' verdicts
        (docs/model.md §12); metrics.json holds them under ``sensitivity``, ``ensemble``
        and ``claims``, the tables under ``claims`` and ``ensemble_*``.
    """

    world: CompiledScenario
    engine: str
    results: dict[str, RunResult]
    metrics: dict[str, Any]
    tables: dict[str, pd.DataFrame]
    diverged: dict[str, SimulationDiverged] = dataclasses.field(default_factory=dict)
    answer: Study | None = None

    @property
    def status(self) -> str:
        """``completed`` when every run completed, else ``diverged``."""
        return "diverged" if self.diverged else "completed"


def run_experiment(
    world: CompiledScenario,
    controllers: Sequence[str] | None = None,
    *,
    engine: str = "embedded",
    progress: Callable[[str], None] | None = None,
    ensemble: int | None = None,
    detail: Callable[[str], None] | None = None,
) -> Experiment:
    """Run ``controllers`` (default: all of the scenario's) on one engine.

    A run that diverges is kept (cut at the divergence, docs/model.md §9.10) and the
    others still run; see :attr:`Experiment.diverged`.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controllers : sequence of str or None
        Names of the scenario's controllers to run, in order; None or empty: all of
        them.
    engine : str
        ``embedded``, ``mujoco`` or ``dart`` (the last two need their extras).
    progress : callable or None
        Called with each controller's name before its run (e.g. to show progress).
    ensemble : int or None
        Replicas of the scenario (docs/model.md §12.2); None: the scenario's
        ``[ensemble]`` size, 1 without that table. Replica 0 is the run with time series;
        the sensitivity probe runs in any case unless ``ensemble.sensitivity_twins = 0``.
    detail : callable or None
        Called with a line of what runs after the nominal runs (probe, replicas).

    Raises
    ------
    ScenarioError
        For a controller the scenario lacks or an engine that is not available,
        before any run.
    """
    names = list(controllers) if controllers else list(world.scenario.controllers)
    ctrls = [world.controller(n) for n in names]  # validates the names first
    get_engine(engine)  # a clear error for an engine that is not installed, before any run
    note = embedded_note(world.scenario.contact) if engine == "embedded" else None
    if note:
        warnings.warn(PlatoonlabNote(note), stacklevel=2)
    results: dict[str, RunResult] = {}
    diverged: dict[str, SimulationDiverged] = {}
    for c in ctrls:
        if progress:
            progress(c.name)
        results[c.name], err = run_keeping_divergence(world, c, engine)
        if err is not None:
            diverged[c.name] = err
    records = {n: divergence_record(diverged.get(n)) for n in results}
    st = study(world, results, records, engine, ensemble, detail)
    return experiment(world, engine, results, diverged, st)


def experiment(
    world: CompiledScenario,
    engine: str,
    results: dict[str, RunResult],
    diverged: dict[str, SimulationDiverged] | None = None,
    answer: Study | None = None,
) -> Experiment:
    """The metrics and tables of finished runs (one per controller) of one scenario.

    Parameters
    ----------
    world : CompiledScenario
        The scenario the runs used.
    engine : str
        The engine that ran them.
    results : dict of str to RunResult
        Controller label -> its run.
    diverged : dict of str to SimulationDiverged, optional
        The runs that diverged (their results hold the samples before).
    answer : Study, optional
        The sensitivity probe, replicas and claims (:func:`platoonlab.ensemble.study.study`);
        None: the claims of these single runs, without a probe.
    """
    diverged = dict(diverged or {})
    runs = {n: divergence_record(diverged.get(n)) for n in results}
    if answer is None:
        answer = study(world, results, runs, engine, 1, sensitivity=False)
    metrics = {
        "scenario": world.scenario.name,
        "engine": engine,
        "platoonlab": __version__,
        "status": "diverged" if diverged else "completed",
        "duration_s": world.scenario.timing.duration,
        "runs": runs,
        "controllers": {n: summarize(r) for n, r in results.items()},
    }
    for n, r in results.items():
        metrics["controllers"][n]["sliding"] = sliding_metrics(r, _with_controller(world, n))
    if world.n_robots >= 3:
        metrics["string_stability"] = {n: string_stability(m) for n, m in metrics["controllers"].items()}
    sc = world.scenario
    paper_like = tables.paper_comparable(sc.name, sc.timing.duration, world.n_robots)
    tbl = {
        "table1_tracking": tables.table1(metrics, with_paper=paper_like),
        "table2_gap": tables.table2(metrics, with_paper=paper_like),
        "zones": tables.region_table(metrics, "zones"),
        "bumps": tables.region_table(metrics, "bumps"),
        "zones_summary": tables.region_summary(metrics, "zones"),
        "bumps_summary": tables.region_summary(metrics, "bumps"),
        "summary": tables.summary_table(metrics),
        "sliding": tables.sliding_table(metrics),
    }
    metrics.update(answer.as_dict())
    _flag_diverged(tbl, diverged)
    contact = _contact_flags(world, results)
    if contact:
        metrics["contact_flags"] = contact
        flags = {(c, f["robot"]): f["contact"] for c, rows in contact.items() for f in rows}
        summary = tbl["summary"]
        summary["contact"] = [
            flags.get((c, r), "") for c, r in zip(summary["controller"], summary["name"], strict=True)
        ]
    tbl = {"claims": claims_frame(answer.claims), **tbl}
    if answer.config.size > 1:
        tbl["ensemble_values"] = answer.values_table()
    return Experiment(world, engine, results, metrics, tbl, diverged, answer)


def _flag_diverged(tbl: dict[str, pd.DataFrame], diverged: dict[str, SimulationDiverged]) -> None:
    """Say in every table of a run that diverged that its values stop early.

    Its values cover only the samples before the divergence (docs/model.md §9.10): a
    ``stopped`` column (tables with a ``controller`` column) or a ``stopped <controller>``
    column (tables with a column per controller) says so, with the time and the robot.
    """
    texts = {
        name: f"diverged at {err.time:.2f} s ({err.robot}): values cover t < {err.time:.2f} s"
        for name, err in diverged.items()
    }
    for df in tbl.values():
        if not texts or not len(df.columns):
            continue
        if "controller" in df.columns:
            df["stopped"] = df["controller"].map(lambda c: texts.get(c, ""))
            continue
        for name, text in texts.items():
            if any(str(c).endswith(name) for c in df.columns):
                df[f"stopped {name}"] = text


def _contact_flags(world: CompiledScenario, results: dict[str, RunResult]) -> dict[str, list[dict[str, Any]]]:
    """Robots of a contact-physics run that were lost (wheel slip) or flipped (pitch), per controller.

    Past :data:`platoonlab.metrics.engines.CONTACT_LIMITS` the slip and pitch are the
    contact model's artefact, not a robot on the road (docs/model.md §10.5).
    """
    from platoonlab.metrics.engines import robot_flags

    return {
        n: [{"robot": name, **f} for name, f in zip(r.robots, robot_flags(r, world), strict=True)]
        for n, r in results.items()
        if "pitch" in r.extra
    }


def _with_controller(world: CompiledScenario, name: str) -> CompiledScenario:
    """``world``, or a copy whose scenario lists ``name`` (a run not configured by the
    scenario: a Python policy) as a law without sliding variables."""
    if name in world.scenario.controllers:
        return world
    from platoonlab.control.configs import ConstantConfig

    ctrls = {**world.scenario.controllers, name: ConstantConfig()}
    sc = world.scenario.model_copy(update={"controllers": ctrls})
    return dataclasses.replace(world, scenario=sc)
