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
from platoonlab.engine import get_engine
from platoonlab.engine.result import RunResult
from platoonlab.io import atomic_dir
from platoonlab.metrics import summarize
from platoonlab.metrics.sliding import sliding_metrics
from platoonlab.metrics.string_stability import string_stability
from platoonlab.report import tables
from platoonlab.report.timeseries import write_timeseries
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.load import to_toml


@dataclass
class Experiment:
    """The runs of one scenario, their metrics and tables."""

    world: CompiledScenario
    engine: str
    results: dict[str, RunResult]
    metrics: dict[str, Any]
    tables: dict[str, pd.DataFrame]


def run_experiment(
    world: CompiledScenario,
    controllers: Sequence[str] | None = None,
    *,
    engine: str = "embedded",
    progress: Callable[[str], None] | None = None,
) -> Experiment:
    """Run ``controllers`` (default: all of the scenario's) on one engine."""
    names = list(controllers) if controllers else list(world.scenario.controllers)
    ctrls = [world.controller(n) for n in names]  # validates the names first
    run = get_engine(engine)
    results: dict[str, RunResult] = {}
    for c in ctrls:
        if progress:
            progress(c.name)
        results[c.name] = run(world, c, log=True)
    return experiment(world, engine, results)


def experiment(world: CompiledScenario, engine: str, results: dict[str, RunResult]) -> Experiment:
    """The metrics and tables of finished runs (one per controller) of one scenario."""
    metrics = {
        "scenario": world.scenario.name,
        "engine": engine,
        "platoonlab": __version__,
        "duration_s": world.scenario.timing.duration,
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
    return Experiment(world, engine, results, metrics, tbl)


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


def write_outputs(exp: Experiment, out: Path, *, figures: bool = True, figure_format: str = "png",
                  dpi: float | None = None) -> Path:  # fmt: skip
    """Write metrics.json, tables (CSV), time series (Parquet), figures and report.html.

    The folder is written completely or not at all (see :func:`platoonlab.io.atomic_dir`).
    ``figure_format`` (png, svg or pdf) and ``dpi`` apply to the figures.
    """
    from platoonlab.report.figstyle import DPI, check_format

    dpi = DPI if dpi is None else dpi
    check_format(figure_format, dpi)
    with atomic_dir(Path(out)) as tmp:
        (tmp / "metrics.json").write_text(json.dumps(_json_safe(exp.metrics), indent=2, allow_nan=False))
        for name, df in exp.tables.items():
            df.to_csv(tmp / f"{name}.csv", index=False)
        write_timeseries(exp.results, exp.world, tmp / "timeseries.parquet")
        scenario_toml = to_toml(exp.world.scenario)
        (tmp / "scenario.toml").write_text(scenario_toml)
        if figures:
            from platoonlab.report.html import write_report
            from platoonlab.report.plots import write_figures

            figs = write_figures(exp.results, exp.world, tmp / "figures", fmt=figure_format, dpi=dpi)
            if "string_stability" in exp.metrics:
                from platoonlab.report.string_stability import write_string_stability_figure

                figs["string_stability"] = write_string_stability_figure(
                    exp.metrics["string_stability"], tmp / "figures", fmt=figure_format, dpi=dpi)  # fmt: skip
            notes = [
                f"Engine: {exp.engine}. Generated by platoonlab {__version__} on "
                f"{_dt.datetime.now().isoformat(timespec='seconds')}.",
                "RMS errors are sampled at the control instants over the whole run; "
                "'steady' columns start at timing.steady_after.",
            ]
            # The page shows the compact region tables; the long ones are in the CSVs.
            shown = {k: v for k, v in exp.tables.items() if k not in ("zones", "bumps")}
            write_report(
                tmp, f"{exp.world.scenario.name} — {exp.engine} engine", exp.metrics,
                shown, figs, scenario_toml, notes,
            )  # fmt: skip
    return Path(out)
