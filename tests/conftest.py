"""Shared fixtures: scenarios built from the built-ins with small changes."""

from __future__ import annotations

import copy
import warnings
from typing import Any

import pytest

from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import CompiledScenario, compile_scenario

warnings.filterwarnings("ignore", module="numba")


def scenario_dict(name: str = "paper", **changes: Any) -> dict[str, Any]:
    """A built-in scenario as a dict, with ``section__key=value`` changes applied."""
    data = copy.deepcopy(builtin(name).model_dump(mode="json"))
    for dotted, value in changes.items():
        node = data
        *parents, leaf = dotted.split("__")
        for p in parents:
            node = node[p]
        node[leaf] = value
    return data


def world_from(data: dict[str, Any]) -> CompiledScenario:
    """Validate and compile a scenario dict."""
    return compile_scenario(validate(data))


def straight_world(
    *,
    duration: float = 20.0,
    force: float = 3.0,
    torque: float = 0.0,
    zones: list[dict] | None = None,
    mu: float = 0.1,
    c: float = 0.3,
    **changes: Any,
) -> CompiledScenario:
    """One robot on a 200 m straight line, open-loop constant force/torque."""
    data = scenario_dict(
        "paper",
        timing__duration=duration,
        timing__steady_after=0.0,
        path={"kind": "points", "points": [[0.0, 0.0], [200.0, 0.0]], "closed": False, "spacing": 0.05},
        platoon__n_robots=1,
        arena={"default": {"mu": mu, "c": c}, "zones": zones or [], "bumps": []},
        limits={"max_speed": 50.0, "max_yaw_rate": 100.0, "max_tracking_error": 1e6},
        controllers={"open": {"type": "constant", "force": force, "torque": torque}},
    )
    for dotted, value in changes.items():
        node = data
        *parents, leaf = dotted.split("__")
        for p in parents:
            node = node[p]
        node[leaf] = value
    return world_from(data)


@pytest.fixture(scope="session")
def paper_world() -> CompiledScenario:
    """The paper scenario, compiled."""
    return compile_scenario(builtin("paper"))


def cli_exit(*args: str) -> int:
    """Exit code of ``platoonlab ARGS`` through the console-script entry point (in-process)."""
    import sys

    from platoonlab.cli import main

    argv = sys.argv
    sys.argv = ["platoonlab", *args]
    try:
        main()
    except SystemExit as exc:
        return int(exc.code or 0)
    finally:
        sys.argv = argv
    return 0
