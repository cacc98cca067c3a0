"""The documented top-level API: ``import platoonlab as pl``.

- :func:`load_scenario` — a built-in name or a scenario TOML file, validated;
- :func:`run` — run a scenario's controllers, controller objects or Python policies on
  an engine; the :class:`Result` has metrics, tables and a tidy DataFrame, and can be
  written as a run folder (the same files as ``platoonlab run``);
- :func:`load_run` — any output folder read back (run, paper, sweep, compare-engines);
- :func:`register_controller` — a controller type for scenarios; compiled plugins can
  also be named by ``type = "package.module:Name"`` (:mod:`platoonlab.control.plugins`).

A *Python policy* is any callable ``policy(obs) -> (F, τ)`` that receives a
:class:`PolicyInput` (the law inputs and the observation of every robot at the
instant, ``docs/model.md`` §4–§8, never the true friction) and returns two arrays of
shape (R,) (or a dict with ``"tau_r"``, ``"tau_l"`` for wheel torques). It runs on the
embedded engine through the step API (:mod:`platoonlab.engine.stepping`) at Python
speed; metrics, tables, figures and reports are the same as for a compiled law.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.control.base import DynamicController, register_controller
from platoonlab.engine import get_engine
from platoonlab.engine.batch import LAW_INPUTS, OBSERVATION
from platoonlab.engine.embedded import diverged_error
from platoonlab.engine.layout import STATUS_SAMPLE
from platoonlab.engine.result import RunResult
from platoonlab.engine.stepping import StepBatch
from platoonlab.errors import DivergedWarning, ScenarioError, SimulationDiverged
from platoonlab.io import MARKER
from platoonlab.outputs import write_outputs
from platoonlab.pipeline import Experiment, experiment, run_experiment, run_keeping_divergence
from platoonlab.report.timeseries import run_frame
from platoonlab.scenario import load as _load
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.schema import Scenario

Policy = Callable[["PolicyInput"], Any]


def load_scenario(spec: str | Path | Mapping[str, Any] | Scenario) -> CompiledScenario:
    """A scenario compiled for the engines: built-in name, TOML path, mapping or model.

    Parameters
    ----------
    spec : str, Path, mapping or Scenario
        ``"paper"``, ``"paper-short"``, …, a ``.toml`` file (relative paths in it are
        resolved against its folder), a scenario mapping or a validated model.

    Raises
    ------
    ScenarioError
        The scenario is unknown or invalid (the message names the field).
    """
    if isinstance(spec, CompiledScenario):
        return spec
    if isinstance(spec, Scenario):
        return compile_scenario(spec)
    if isinstance(spec, Mapping):
        return compile_scenario(_load.validate(dict(spec)))
    sc, base = _load.load_scenario(spec)
    return compile_scenario(sc, base)


@dataclass(frozen=True)
class PolicyInput:
    """What a Python policy sees at a control instant (one world, R robots).

    Attributes
    ----------
    k : int
        Control sample; ``t = k · period``.
    t, period : float
        Time and control period T_c (s).
    inp : ndarray, shape (R, 8)
        Law inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` per robot.
    obs : ndarray, shape (R, NOBS)
        Observation per robot, columns :data:`platoonlab.engine.batch.OBSERVATION`.
    """

    k: int
    t: float
    period: float
    inp: np.ndarray
    obs: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        """A named column for every robot: ``x["e_v"]``, ``x["gap_error"]``, …"""
        if name in LAW_INPUTS:
            return self.inp[:, LAW_INPUTS.index(name)]
        if name in OBSERVATION:
            return self.obs[:, OBSERVATION.index(name)]
        raise KeyError(f"{name!r}: accepted: {', '.join(LAW_INPUTS + OBSERVATION)}")


def run_policy(
    world: CompiledScenario, policy: Policy, *, name: str = "python", log: bool = True
) -> RunResult:
    """Run a Python policy (see the module) through the step API on one world.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    policy : callable
        ``policy(PolicyInput) -> (F, τ)`` (arrays of shape (R,)), or a dict with
        ``"tau_r"``, ``"tau_l"`` (wheel torques, N·m).
    name : str
        The controller label of the result.
    log : bool
        Keep the time series.
    """
    sb = StepBatch([world], name=name, log=log)
    R = world.n_robots
    while not sb.done:
        x = PolicyInput(sb.k, sb.k * sb.period, sb.period, sb.inp[0].copy(), sb.obs[0].copy())
        u = policy(x)
        if isinstance(u, Mapping):
            sb.step(np.reshape(u["tau_r"], (1, R)), np.reshape(u["tau_l"], (1, R)), wheels=True)
        else:
            f, tau = u
            sb.step(np.reshape(f, (1, R)), np.reshape(tau, (1, R)))
        if not sb.alive[0]:
            break
    return sb.results(raise_on_divergence=False)[0]


@dataclass
class Result:
    """A run of one scenario with one or more controllers.

    Attributes
    ----------
    world : CompiledScenario
        The scenario as run.
    engine : str
        ``"embedded"`` or ``"mujoco"``.
    runs : dict of str to RunResult
        One per controller (time series and metric sums).
    metrics : dict
        What ``metrics.json`` holds (per controller, per robot, per zone and bump).
    tables : dict of str to DataFrame
        Tables I and II, per region, the summary (the run folder's CSVs).
    diverged : dict of str to SimulationDiverged
        The runs that diverged (their results hold the samples before).
    """

    world: CompiledScenario
    engine: str
    runs: dict[str, RunResult]
    metrics: dict[str, Any]
    tables: dict[str, pd.DataFrame]
    diverged: dict[str, SimulationDiverged] = field(default_factory=dict)

    @property
    def frame(self) -> pd.DataFrame:
        """Tidy time series: one row per controller, robot and control sample.

        The columns of the run folder's ``timeseries.parquet`` (the same table, before it
        is written): the logged channels, ``zone_name`` and the gap errors
        (docs/model.md §9.4); what each holds is in :mod:`platoonlab.columns`.
        """
        return pd.concat([run_frame(r, self.world) for r in self.runs.values()], ignore_index=True)

    def write(self, out: str | Path, *, figures: bool = True) -> Path:
        """Write the run folder ``platoonlab run`` writes (metrics, tables, report).

        Parameters
        ----------
        out : str or Path
            The folder (written completely or not at all).
        figures : bool
            Also write the figures and ``report.html``.
        """
        exp = Experiment(self.world, self.engine, self.runs, self.metrics, self.tables, self.diverged)
        return write_outputs(exp, Path(out), figures=figures)


def run(scenario: Any, controllers: Any = None, *, engine: str = "embedded") -> Result:
    """Run controllers on a scenario and measure them.

    Parameters
    ----------
    scenario : str, Path, mapping, Scenario or CompiledScenario
        Anything :func:`load_scenario` takes.
    controllers : str, DynamicController, callable, or a sequence / mapping of them
        Names of the scenario's controllers, built controllers, or Python policies
        (embedded engine only); a mapping gives the labels. Default: all of the
        scenario's.
    engine : {"embedded", "mujoco"}
        The physics engine.
    """
    world = load_scenario(scenario)
    if controllers is None:
        items: list[tuple[str | None, Any]] = [(None, n) for n in world.scenario.controllers]
    elif isinstance(controllers, Mapping):
        items = list(controllers.items())
    elif isinstance(controllers, str | DynamicController) or callable(controllers):
        items = [(None, controllers)]
    else:
        items = [(None, c) for c in controllers]
    if all(isinstance(c, str) and label is None for label, c in items):
        exp = run_experiment(world, [c for _, c in items], engine=engine)
        _warn_diverged(exp.diverged)
        return Result(world, engine, exp.results, exp.metrics, exp.tables, exp.diverged)
    get_engine(engine)  # a clear error for an engine that is not installed, before any run
    runs: dict[str, RunResult] = {}
    diverged: dict[str, SimulationDiverged] = {}
    for i, (label, c) in enumerate(items):
        if isinstance(c, str):
            c = world.controller(c)
        if isinstance(c, DynamicController):
            res, err = run_keeping_divergence(world, c, engine)
            res.controller = label or c.name
        elif callable(c):
            if engine != "embedded":
                raise ScenarioError(f"engine {engine!r}: Python policies run on the embedded engine only")
            res = run_policy(world, c, name=label or getattr(c, "__name__", f"policy{i}"))
            err = None
            status = res.extra.pop("diverged", None)
            if status is not None:
                err = diverged_error(world, status, world.scenario.timing.control_period)
                res = res.head(int(status[STATUS_SAMPLE]))
        else:
            raise ScenarioError(f"controllers: {c!r} is not a controller name, controller or callable")
        runs[res.controller] = res
        if err is not None:
            diverged[res.controller] = err
    exp = experiment(world, engine, runs, diverged)
    _warn_diverged(diverged)
    return Result(world, engine, runs, exp.metrics, exp.tables, diverged)


def _warn_diverged(diverged: dict[str, SimulationDiverged]) -> None:
    """A result that holds a diverged run says so (its metrics stop at the divergence)."""
    for name, err in diverged.items():
        warnings.warn(
            f"{name}: {err} (its series and metrics cover t < {err.time:.2f} s; Result.diverged holds it)",
            DivergedWarning,
            stacklevel=3,
        )


@dataclass
class LoadedRun:
    """An output folder read back (see :func:`load_run`).

    Attributes
    ----------
    folder : Path
    kind : str
        What wrote it: ``run``, ``sweep``, ``compare-engines``, … (the folder's marker).
    metrics : dict
        ``metrics.json`` (run, paper), ``compare.json`` (compare-engines) or
        ``margins.json`` (margins); {} if absent.
    tables : dict of str to DataFrame
        Every CSV of the folder by file stem.
    frame : DataFrame or None
        The time series (run, paper) or every stored run (sweep).
    scenario : Scenario or None
        ``scenario.toml`` when the folder has one.
    """

    folder: Path
    kind: str
    metrics: dict[str, Any]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    frame: pd.DataFrame | None = None
    scenario: Scenario | None = None


def _read_csv(path: Path) -> pd.DataFrame:
    """A CSV table; an empty file (a table with no rows, e.g. bumps of a flat arena) is empty."""
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def load_run(folder: str | Path) -> LoadedRun:
    """Read any platoonlab output folder back: run, paper, sweep, compare-engines or margins.

    Parameters
    ----------
    folder : str or Path
        The output folder.

    Raises
    ------
    ScenarioError
        Not a folder, or no platoonlab output in it.
    """
    from platoonlab.sweep.store import SPEC_FILE, load_results

    d = Path(folder)
    if not d.is_dir():
        raise ScenarioError(f"folder: {str(d)!r} is not a folder")
    kind = ""
    if (d / MARKER).is_file():
        try:
            kind = str(json.loads((d / MARKER).read_text()).get("kind", ""))
        except (ValueError, OSError):
            kind = ""
    metrics: dict[str, Any] = {}
    for name in ("metrics.json", "compare.json", "margins.json"):
        if (d / name).is_file():
            metrics = json.loads((d / name).read_text())
            kind = kind or ("compare-engines" if name == "compare.json" else "run")
    tables = {p.stem: _read_csv(p) for p in sorted(d.glob("*.csv"))}
    frame = None
    if (d / "timeseries.parquet").is_file():
        frame = pd.read_parquet(d / "timeseries.parquet")
    elif (d / SPEC_FILE).is_file():
        frame = load_results(d)
        kind = kind or "sweep"
    if not (kind or tables or frame is not None):
        raise ScenarioError(f"folder: {str(d)!r} holds no platoonlab output")
    scen = d / "scenario.toml"
    scenario = _load.load_scenario(scen, recorded=True)[0] if scen.is_file() else None
    return LoadedRun(d, kind or "unknown", metrics, tables, frame, scenario)


__all__ = [
    "LoadedRun",
    "PolicyInput",
    "Result",
    "load_run",
    "load_scenario",
    "register_controller",
    "run",
    "run_policy",
]
