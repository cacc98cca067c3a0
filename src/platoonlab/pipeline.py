"""One experiment end to end: run a scenario's controllers, measure, write outputs.

This is what ``platoonlab paper`` and ``platoonlab run`` do; it is importable so a
user can script the same thing.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from platoonlab import __version__
from platoonlab.control.recorded import write_laws
from platoonlab.engine import get_engine
from platoonlab.engine.outcome import divergence_record, run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.ensemble.study import Study, study
from platoonlab.errors import SimulationDiverged
from platoonlab.io import atomic_dir
from platoonlab.metrics import summarize
from platoonlab.metrics.sliding import sliding_metrics
from platoonlab.metrics.string_stability import string_stability
from platoonlab.report import tables
from platoonlab.report.timeseries import write_timeseries
from platoonlab.report.verdict import claims_frame
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.load import to_toml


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
    from platoonlab.control.base import ConstantConfig

    ctrls = {**world.scenario.controllers, name: ConstantConfig()}
    sc = world.scenario.model_copy(update={"controllers": ctrls})
    return dataclasses.replace(world, scenario=sc)


def _json_safe(obj: Any) -> Any:
    """NaN and infinity (e.g. RMS over a region no robot entered) become JSON null."""
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_outputs(
    exp: Experiment, out: Path, *, figures: bool = True, figure_format: str = "png", dpi: float | None = None
) -> Path:
    """Write metrics.json, tables (CSV), time series (Parquet), figures and report.html.

    The folder is written completely or not at all (see :func:`platoonlab.io.atomic_dir`),
    and also holds the scenario as scenario.toml.

    Parameters
    ----------
    exp : Experiment
        The finished runs.
    out : pathlib.Path
        The output folder; an existing one is replaced only if platoonlab wrote it.
    figures : bool
        Write the figures and report.html; False: metrics, tables, time series and
        the scenario only.
    figure_format : str
        File format of the figures: ``png``, ``svg`` or ``pdf`` (a PDF also gets a PNG
        for the page).
    dpi : float or None
        Resolution of the figures (dots per inch), 20 … 1200; None:
        :data:`platoonlab.report.figstyle.DPI` (150).

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    from platoonlab.report.figstyle import DPI, check_format

    dpi = DPI if dpi is None else dpi
    check_format(figure_format, dpi)
    with atomic_dir(Path(out)) as tmp:
        (tmp / "metrics.json").write_text(json.dumps(_json_safe(exp.metrics), indent=2, allow_nan=False))
        for name, df in exp.tables.items():
            df.to_csv(tmp / f"{name}.csv", index=False)
        write_timeseries(exp.results, exp.world, tmp / "timeseries.parquet")
        if exp.answer is not None and exp.answer.sensitivity:
            rows = [
                {"controller": c, "value": k, "relative_change": v, "delta_m": p.delta}
                for c, p in exp.answer.sensitivity.items()
                for k, v in p.changes.items()
            ]
            pd.DataFrame(rows).to_csv(tmp / "sensitivity.csv", index=False)
        scenario_toml = to_toml(exp.world.scenario)
        (tmp / "scenario.toml").write_text(scenario_toml)
        write_laws(exp.world, tmp)  # laws.json: what the folder's readers know of a user law
        if figures:
            from platoonlab.report.html import write_report
            from platoonlab.report.plots import write_figures

            figs = write_figures(
                _common_length(exp.results), exp.world, tmp / "figures", fmt=figure_format, dpi=dpi
            )
            if "string_stability" in exp.metrics:
                from platoonlab.report.string_stability import write_string_stability_figure

                figs["string_stability"] = write_string_stability_figure(
                    exp.metrics["string_stability"], tmp / "figures", fmt=figure_format, dpi=dpi
                )
            notes = [
                *_divergence_notes(exp),
                *_scheme_notes(exp),
                f"Engine: {exp.engine}. Generated by platoonlab {__version__} on "
                f"{_dt.datetime.now().isoformat(timespec='seconds')}.",
                "RMS errors are sampled at the control instants over the whole run; "
                "'steady' columns start at timing.steady_after.",
            ]
            if exp.answer is not None and exp.answer.sensitivity:
                from platoonlab.report.sensitivity_plot import write_sensitivity_figure

                figs["sensitivity"] = write_sensitivity_figure(
                    exp.answer.sensitivity, tmp / "figures", fmt=figure_format, dpi=dpi
                )
            lead, shown = _page_tables(exp)
            title = f"{exp.world.scenario.name} — {exp.engine} engine"
            if exp.diverged:
                title = f"DIVERGED ({', '.join(exp.diverged)}) — {title}"
            write_report(
                tmp,
                title,
                exp.metrics,
                shown,
                figs,
                scenario_toml,
                notes,
                lead,
            )
    return Path(out)


def _page_tables(exp: Experiment) -> tuple[list, dict[str, pd.DataFrame]]:
    """The verdict section and the tables the page shows (the long region tables and the
    ensemble's long table stay in the CSVs; the ensemble's Tables I and II are shown)."""
    from platoonlab.report.verdict import ensemble_display, verdict_section

    lead = [verdict_section(exp.metrics, exp.tables["claims"])]
    shown: dict[str, pd.DataFrame] = {}
    if "ensemble_values" in exp.tables:
        values = exp.tables["ensemble_values"]
        shown["ensemble_table1"] = ensemble_display(values, "table1_tracking")
        shown["ensemble_table2"] = ensemble_display(values, "table2_gap")
    hidden = ("zones", "bumps", "claims", "ensemble_values")
    shown.update({k: v for k, v in exp.tables.items() if k not in hidden})
    return lead, shown


def _divergence_notes(exp: Experiment) -> list[str]:
    out = [
        f"DIVERGED: {name}: {err} (its series, tables and metrics cover t < {err.time:.2f} s;"
        " metrics.json status = diverged)"
        for name, err in exp.diverged.items()
    ]
    for name, rows in exp.metrics.get("contact_flags", {}).items():
        artefact = "past this, slip and pitch are the contact model's artefact, not a robot on the road"
        out += [
            f"{name}: {f['robot']} {f['contact']}: {artefact} (docs/model.md §10.5)"
            for f in rows
            if f["contact"] != "ok"
        ]
    return out


def _scheme_notes(exp: Experiment) -> list[str]:
    """The platoon scheme and the string-stability verdict of each controller."""
    pl = exp.world.scenario.platoon
    if pl.n_robots < 3:
        return []
    scheme = describe_scheme(exp.world)
    out = [f"Platoon scheme: {scheme}."]
    for name, ss in exp.metrics.get("string_stability", {}).items():
        if ss["worst_l2_gain"] is None:
            continue
        growth = "—" if ss["growth"] is None else f"{ss['growth']:.2f}"
        out.append(
            f"{name}: {ss['verdict']} (worst l2 gain {ss['worst_l2_gain']:.3f} at"
            f" {ss['worst_follower']}, last/first pair RMS gap {growth},"
            f" {exp.metrics['runs'][name]['status']})"
        )
    return out


def describe_scheme(world: CompiledScenario) -> str:
    """One line naming a scenario's platoon scheme (docs/model.md §8.4–§8.6).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    """
    pl = world.scenario.platoon
    info = pl.information
    if pl.information == "predecessor_leader":
        info += f" (weight {pl.leader_weight:g})"
    spacing = (
        f"time_headway d0 {pl.gap:g} m + {pl.headway:g} s·v"
        if pl.spacing == "time_headway"
        else f"constant_spacing {pl.gap:g} m"
    )
    return f"{pl.reference}, {info}, {spacing}, feed_forward {pl.feed_forward}"


def _common_length(results: dict[str, RunResult]) -> dict[str, RunResult]:
    """The runs cut to the shortest one (a diverged run), for figures that overlay them."""
    n = min(r.t.size for r in results.values())
    return {k: (r if r.t.size == n else r.head(n)) for k, r in results.items()}
