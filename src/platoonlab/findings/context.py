"""What every findings experiment shares: the scenarios it runs, quick mode, progress.

An experiment is a function ``(ctx: Context) -> dict``: the JSON section it returns names
the command that reproduces it (``command``), the scenario and any overrides, and holds
the measured numbers, never prose (the templates of :mod:`platoonlab.findings.render`
turn them into sentences).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.analysis.variants import apply_overrides
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import builtin, validate

#: Simulated time (s) of every run in quick mode (a smoke test of the whole command): a whole
#: number of every control period the runs use (10, 15, 20 ms), past the steady window's start.
QUICK_DURATION = 6.0
#: Replicas of the paper's ensemble, full and quick (docs/model.md §12.2).
ENSEMBLE, QUICK_ENSEMBLE = 32, 4
#: Replicas of the soft start's engine comparison (MuJoCo runs them one after another).
COMPARE_ENSEMBLE = 8


def _silent(_msg: str) -> None:
    """Progress nobody reads."""


@dataclass
class Context:
    """The settings of one ``platoonlab findings`` run, handed to every experiment.

    Attributes
    ----------
    quick : bool
        Cut every run to :data:`QUICK_DURATION` and the ensemble to
        :data:`QUICK_ENSEMBLE` replicas: the numbers are then not the findings.
    work : pathlib.Path
        A scratch folder for what an experiment must write to get its numbers (the
        engine comparison's report).
    say : callable
        Called with a line of what runs now (the CLI's ``status`` update).
    shared : dict
        Results one experiment leaves for a later one (the paper's runs for the bound
        check), by key.
    """

    quick: bool = False
    work: Path = Path(".")
    say: Callable[[str], None] = field(default_factory=lambda: _silent)
    shared: dict[str, Any] = field(default_factory=dict)

    @property
    def ensemble(self) -> int:
        """Replicas of the paper's ensemble in this mode."""
        return QUICK_ENSEMBLE if self.quick else ENSEMBLE

    def scenario_data(self, name: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        """A built-in scenario's mapping with dotted ``overrides``, cut short in quick mode.

        Parameters
        ----------
        name : str
            A built-in scenario (``platoonlab scenario list``).
        overrides : dict, optional
            Dotted path -> value (the paths of sweep files, e.g. ``arena.zones.Q3.mu``).
        """
        data = builtin(name).model_dump(mode="json")
        data = apply_overrides(data, overrides or {}, source=f"findings {name}")
        if self.quick:
            data["timing"]["duration"] = min(float(data["timing"]["duration"]), QUICK_DURATION)
        return data

    def world(self, name: str, overrides: dict[str, Any] | None = None) -> CompiledScenario:
        """:meth:`scenario_data`, validated and compiled (docs/model.md §11 for ``paper``).

        Parameters
        ----------
        name : str
            A built-in scenario.
        overrides : dict, optional
            Dotted path -> value.
        """
        return compile_scenario(validate(self.scenario_data(name, overrides), source=f"findings {name}"))


def source(
    command: str, scenario: str, overrides: dict[str, Any] | None = None, **extra: Any
) -> dict[str, Any]:
    """The head of a section: the command that reproduces it, its scenario and overrides.

    Parameters
    ----------
    command : str
        The ``platoonlab`` command line a reader runs to see the same numbers.
    scenario : str
        The built-in scenario (or sweep file) it runs.
    overrides : dict, optional
        Dotted path -> value changed from that scenario.
    **extra
        Further fields of the head (e.g. ``duration_s``).
    """
    return {"command": command, "scenario": scenario, "overrides": dict(overrides or {}), **extra}


def clean(obj: Any) -> Any:
    """JSON-ready copy: numpy scalars and arrays to Python, NaN and infinity to None.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numbers, strings.
    """
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [clean(v) for v in obj]
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def divergence(err: Any) -> dict[str, Any]:
    """A run's outcome: ``status`` and, when it diverged, ``robot``, ``time_s``, ``cause``.

    Parameters
    ----------
    err : SimulationDiverged or None
        What :func:`platoonlab.engine.outcome.run_keeping_divergence` returned.
    """
    if err is None:
        return {"status": "completed"}
    return {"status": "diverged", "robot": err.robot, "time_s": float(err.time), "cause": err.cause}
