"""Resource bounds checked before any work starts.

The sizes a validated scenario implies — path points after resampling, logged samples
× robots × channels, worlds in a sweep batch, runs in a sweep — are estimated from the
file alone and refused above a budget, so no input can exhaust memory. The budget is
:data:`DEFAULT_MEMORY` bytes and :data:`DEFAULT_RUNS` sweep runs, overridden by the
environment variables ``PLATOONLAB_MEMORY_BUDGET`` (bytes, or with a unit: ``8GiB``,
``500MB``) and ``PLATOONLAB_MAX_RUNS``, which the CLI's global options
``--memory-budget`` and ``--max-runs`` set.
"""

from __future__ import annotations

import math
import os
import re
from typing import TYPE_CHECKING

from platoonlab.engine.layout import NCH
from platoonlab.errors import ScenarioError

if TYPE_CHECKING:
    from platoonlab.scenario.schema import Scenario
    from platoonlab.sweep.spec import SweepSpec

#: Default estimated peak memory of one command (bytes).
DEFAULT_MEMORY = 4 * 1024**3
#: Default largest number of runs of one sweep.
DEFAULT_RUNS = 200_000
MEMORY_ENV, RUNS_ENV = "PLATOONLAB_MEMORY_BUDGET", "PLATOONLAB_MAX_RUNS"

#: Bytes per resampled path point, with the resampling's temporaries.
PATH_POINT_BYTES = 8 * 12
#: Raw points the built-in shapes are drawn with before resampling.
RAW_POINTS = {"lemniscate": 200_000, "circle": 20_000}
#: Bytes per logged (sample, robot, channel), with the time-series table written from it.
LOG_BYTES = 8 * 3
#: State bytes per robot and world of a run that keeps no log.
WORLD_ROBOT_BYTES = 8 * 256
#: Perimeter of the lemniscate of Bernoulli of parameter α, over α.
LEMNISCATE_LENGTH = 7.4162987


_UNITS = {
    "": 1,
    "b": 1,
    "kb": 1e3,
    "mb": 1e6,
    "gb": 1e9,
    "tb": 1e12,
    "kib": 1024,
    "mib": 1024**2,
    "gib": 1024**3,
    "tib": 1024**4,
}


def parse_bytes(text: str, what: str = "--memory-budget") -> int:
    """A size in bytes from ``"8GiB"``, ``"500MB"`` or a plain number of bytes.

    Parameters
    ----------
    text : str
        The size as the user wrote it.
    what : str
        The option or variable named in the error message.
    """
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([a-zA-Z]*)\s*", text)
    if not m or m.group(2).lower() not in _UNITS:
        raise ScenarioError(f"{what}: a size such as 8GiB, 500MB or 1000000 (bytes), got {text!r}")
    value = float(m.group(1)) * _UNITS[m.group(2).lower()]
    if not 0 < value < 2**62:
        raise ScenarioError(f"{what}: must be a positive size, got {text!r}")
    return int(value)


def memory_budget() -> int:
    """The memory budget in bytes (environment or default)."""
    raw = os.environ.get(MEMORY_ENV)
    return parse_bytes(raw, MEMORY_ENV) if raw else DEFAULT_MEMORY


def max_runs() -> int:
    """The largest sweep accepted (environment or default)."""
    raw = os.environ.get(RUNS_ENV, "")
    if not raw:
        return DEFAULT_RUNS
    if not raw.strip().isdigit() or int(raw) < 1:
        raise ScenarioError(f"{RUNS_ENV}: a whole number ≥ 1, got {raw!r}")
    return int(raw)


def _gib(n: float) -> str:
    return f"{n / 1024**3:.3g} GiB"


def _refuse(what: str, need: float, budget: int) -> None:
    raise ScenarioError(
        f"{what} needs about {_gib(need)} of memory, over the budget of {_gib(budget)};"
        " make it smaller or raise the budget (--memory-budget or PLATOONLAB_MEMORY_BUDGET)"
    )


def path_length(scenario: Scenario) -> float | None:
    """Length (m) of the scenario's path from its configuration (None for a CSV file).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    pc = scenario.path
    if pc.kind == "lemniscate":
        return LEMNISCATE_LENGTH * pc.alpha
    if pc.kind == "circle":
        return 2 * math.pi * pc.radius
    if pc.kind == "points" and pc.points:
        pts = list(pc.points) + ([pc.points[0]] if pc.closed else [])
        return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:], strict=False))
    return None


def check_path_points(length: float, spacing: float, raw: int, field: str = "path") -> None:
    """Refuse a path whose resampling at ``spacing`` would exceed the budget.

    Parameters
    ----------
    length : float
        Path length (m).
    spacing : float
        Resampling step (m).
    raw : int
        Points drawn before resampling.
    field : str
        The field named in the error message.
    """
    points = length / spacing + raw
    need = points * PATH_POINT_BYTES
    if need > memory_budget():
        _refuse(
            f"{field}: a path of {length:.4g} m sampled every {spacing:g} m ({points:.3g} points)",
            need,
            memory_budget(),
        )


def run_bytes(scenario: Scenario, *, log: bool) -> float:
    """Estimated memory (bytes) of one world's run of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    log : bool
        Whether the run keeps its time series.
    """
    n = scenario.platoon.n_robots
    samples = scenario.timing.duration / scenario.timing.control_period + 1
    per_log = samples * n * NCH * LOG_BYTES if log else 0.0
    return per_log + n * WORLD_ROBOT_BYTES


def check_scenario(scenario: Scenario, *, log: bool = True, runs: int = 1) -> None:
    """Refuse a scenario whose path or ``runs`` runs (kept together) exceed the budget.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    log : bool
        Whether the runs keep their time series.
    runs : int
        Runs held in memory at once.
    """
    budget = memory_budget()
    length = path_length(scenario)
    if length is not None:
        check_path_points(length, scenario.path.spacing, RAW_POINTS.get(scenario.path.kind, 0))
    need = runs * run_bytes(scenario, log=log)
    if need > budget:
        t = scenario.timing
        _refuse(
            f"timing.duration: {runs} run(s) of {t.duration:g} s logged every {t.control_period:g} s"
            f" for {scenario.platoon.n_robots} robots",
            need,
            budget,
        )


def check_batch(scenario: Scenario, worlds: int, *, log: bool) -> None:
    """Refuse a sweep batch of ``worlds`` worlds like ``scenario`` that exceeds the budget.

    Parameters
    ----------
    scenario : Scenario
        One variant of the batch.
    worlds : int
        Worlds per batch.
    log : bool
        Whether the runs keep their time series.
    """
    need = worlds * run_bytes(scenario, log=log)
    if need > memory_budget():
        _refuse(
            f"batch_size: a batch of {worlds} worlds of {scenario.platoon.n_robots} robots"
            + (" with time series" if log else ""),
            need,
            memory_budget(),
        )


def check_sweep_size(spec: SweepSpec) -> None:
    """Refuse a sweep whose factor grid has more variants than :func:`max_runs` (before expanding).

    Parameters
    ----------
    spec : SweepSpec
        The validated sweep file.
    """
    sizes: dict[str, int] = {}
    for path, f in spec.factors.items():
        n = len(f.values) if f.values is not None else f.linspace[2] if f.linspace else f.n or 1
        key = f.group if f.group is not None else f"\0{path}"
        sizes[key] = max(sizes.get(key, 1), n)
    total = math.prod(sizes.values()) * spec.replicates
    limit = max_runs()
    if total > limit:
        raise ScenarioError(
            f"factors: the grid has {total:.4g} variants, over the limit of {limit};"
            " make it smaller or raise the limit (--max-runs or PLATOONLAB_MAX_RUNS)"
        )
