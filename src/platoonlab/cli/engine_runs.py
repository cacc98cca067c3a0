"""The runs of ``compare-engines``: each controller on each engine, and each engine's answer.

:func:`run_engines` runs the scenario's controllers on every engine (a diverged run keeps its
samples up to the divergence), :func:`engine_answers` turns each engine's runs into a
:class:`platoonlab.ensemble.study.Study` (docs/model.md §12) and :func:`ensemble_tables` sets
those studies' Tables I and II side by side. :mod:`platoonlab.cli.compare_cmds` writes the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from platoonlab.engine.result import RunResult
    from platoonlab.scenario.compile import CompiledScenario


def run_engines(
    world: CompiledScenario,
    controllers: list[str],
    engines: Sequence[str],
    update: Callable[[str], None] | None = None,
) -> tuple[dict[tuple[str, str], RunResult], dict[tuple[str, str], dict[str, Any]]]:
    """Run each controller on each engine; a diverged run keeps its samples up to then.

    Parameters
    ----------
    world : CompiledScenario
        The scenario to run.
    controllers : list of str
        Controller labels of the scenario, each run on every engine.
    engines : sequence of str
        Engines of :data:`platoonlab.metrics.engines.ENGINES`, in column order.
    update : callable, optional
        Called with a status line before each run (``update`` of :func:`status`).

    Returns
    -------
    results : dict of (str, str) to RunResult
        ``(engine, controller)`` -> the run, engine by engine; a diverged run is cut at
        its divergence.
    info : dict of (str, str) to dict
        ``(engine, controller)`` -> ``wall_s`` (s), ``simulated_s`` (s),
        ``real_time_factor`` (simulated over wall time, None for a zero wall time),
        ``diverged`` (the divergence message, or None) and ``diverged_at_s`` (the time of
        the divergence, s, or None).

    Raises
    ------
    SimulationDiverged
        When a run diverged before its second sample (nothing to report).
    """
    from platoonlab.engine import get_engine
    from platoonlab.pipeline import run_keeping_divergence

    results: dict[tuple[str, str], RunResult] = {}
    info: dict[tuple[str, str], dict[str, Any]] = {}
    for eng in engines:
        get_engine(eng)
        for c in controllers:
            if update is not None:
                update(f"running {world.scenario.name} with {c} ({eng})")
            t0 = time.perf_counter()
            res, err = run_keeping_divergence(world, world.controller(c), eng)
            diverged = None if err is None else str(err)
            if err is not None and res.t.size < 2:
                raise err
            wall = time.perf_counter() - t0
            results[(eng, c)] = res
            info[(eng, c)] = {
                "wall_s": wall,
                "simulated_s": float(res.t[-1]),
                "real_time_factor": float(res.t[-1]) / wall if wall > 0 else None,
                "diverged": diverged,
                "diverged_at_s": None if err is None else float(err.time),
            }
    return results, info


def engine_answers(
    world: CompiledScenario,
    names: list[str],
    results: dict[tuple[str, str], RunResult],
    info: dict[tuple[str, str], dict[str, Any]],
    ensemble: int | None,
    update: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The sensitivity probe, replicas and claims of each engine's runs (docs/model.md §12).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    names : list of str
        The controllers compared.
    results, info : dict
        As returned by :func:`run_engines`.
    ensemble : int or None
        Replicas per engine and controller (``--ensemble N``); None: the scenario's.
    update : callable, optional
        Called with a status line.

    Returns
    -------
    dict of str to Study
        Engine → :class:`platoonlab.ensemble.study.Study`, in the order of ``results``.
    """
    from platoonlab.ensemble.study import study

    out = {}
    for eng in dict.fromkeys(e for e, _ in results):
        records = {
            c: {
                "status": "diverged" if info[(eng, c)]["diverged"] else "completed",
                "time_s": info[(eng, c)]["diverged_at_s"],
            }
            for c in names
        }
        out[eng] = study(world, {c: results[(eng, c)] for c in names}, records, eng, ensemble, update)
    return out


def ensemble_tables(answers: dict[str, Any], tables: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Tables I and II over each engine's ensemble, side by side: mean ± half-width per cell.

    Parameters
    ----------
    answers : dict of str to Study
        :func:`engine_answers`.
    tables : sequence of str
        Table keys (``table1_tracking``, ``table2_gap``).

    Returns
    -------
    dict of str to pandas.DataFrame
        Table key -> ``row``, ``quantity`` and one ``"<controller> <engine>"`` column per
        controller and engine (whole run, docs/model.md §12.3); empty when every
        ensemble has one replica.
    """
    from platoonlab.report.verdict import ensemble_display

    if all(st.config.size <= 1 for st in answers.values()):
        return {}
    out = {}
    for key in tables:
        merged = None
        for eng, st in answers.items():
            df = ensemble_display(st.values_table(), key, window="whole")
            df = df.rename(columns={c: f"{c} {eng}" for c in df.columns if c not in ("row", "quantity")})
            merged = df if merged is None else merged.merge(df, on=["row", "quantity"], how="outer")
        ctrls = dict.fromkeys(c.rsplit(" ", 1)[0] for c in merged.columns[2:])
        order = [f"{c} {e}" for c in ctrls for e in answers if f"{c} {e}" in merged.columns]
        out[key] = merged[["row", "quantity", *order]]
    return out
