"""Built-in scenarios. ``paper`` is DESIGN.md §4; others are variants a user may run."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

# Arena extent: the lemniscate spans |x| ≤ 14.2 m, |y| ≤ 5 m.
_EXTENT_X, _EXTENT_Y = 20.0, 10.0


def _quadrants(mu: tuple[float, float, float, float], c: tuple[float, ...]) -> list[dict]:
    ex, ey = _EXTENT_X, _EXTENT_Y
    boxes = {"Q1": ([0, ex], [0, ey]), "Q2": ([-ex, 0], [0, ey]),
             "Q3": ([-ex, 0], [-ey, 0]), "Q4": ([0, ex], [-ey, 0])}  # fmt: skip
    return [
        {"name": n, "x": bx, "y": by, "mu": mu[i], "c": c[i]}
        for i, (n, (bx, by)) in enumerate(boxes.items())
    ]


def paper() -> dict[str, Any]:
    """The paper's experiment (DESIGN.md §4): figure-eight, friction quadrants, two bumps."""
    return {
        "name": "paper",
        "description": "The paper's experiment: 3 robots on the figure-eight, mu 0.13 in Q3, two bumps",
        "seed": 0,
        "timing": {"dt": 0.001, "control_period": 0.01, "duration": 75.0, "steady_after": 5.0,
                   "integrator": "rk4"},
        "path": {"kind": "lemniscate", "alpha": 10.0, "spacing": 0.05, "closed": True},
        "platoon": {"n_robots": 3, "gap": 1.0, "speed": 2.0, "start_s": 0.0,
                    "reference": "predecessor_target", "algorithm": "interpolated",
                    "robot": {"preset": "paper", "payload": 0.0}},
        "kinematic": {"k1": 5.0, "k2": 3.0, "k3": 2.0},
        "arena": {
            "default": {"mu": 0.10, "c": 0.30},
            "zones": _quadrants((0.10, 0.10, 0.13, 0.10), (0.30, 0.30, 0.39, 0.30)),
            "bumps": [
                {"center": [-2.0, 2.0], "axis": [1.0, 1.0], "radius": 1.0, "height": 0.015,
                 "length": 5.5},
                {"center": [2.0, -2.0], "axis": [1.0, 1.0], "radius": 1.0, "height": 0.015,
                 "length": 5.5},
            ],
            "lateral_mu": 0.1, "gravity": 9.81, "friction_smoothing": 0.01, "bump_window": 1.5,
        },
        "disturbance": {},
        "limits": {"max_speed": 20.0, "max_yaw_rate": 100.0, "max_tracking_error": 10.0},
        "controllers": {
            # The paper's column order: standard, then proposed.
            "standard": {"type": "standard_asmc"},
            "proposed": {"type": "proposed_asmc"},
        },
    }  # fmt: skip


def _variant(**changes: Any) -> Callable[[], dict[str, Any]]:
    def build() -> dict[str, Any]:
        data = copy.deepcopy(paper())
        for dotted, value in changes.items():
            node = data
            *parents, leaf = dotted.split("__")
            for p in parents:
                node = node.setdefault(p, {})
            node[leaf] = value
        return data

    return build


def _circle() -> dict[str, Any]:
    data = paper()
    data.update(name="circle", description="3 robots on a 5 m circle on uniform ground (mu 0.1)")
    data["path"] = {"kind": "circle", "radius": 5.0, "spacing": 0.05, "closed": True}
    data["arena"]["zones"] = []
    data["arena"]["bumps"] = []
    data["timing"]["duration"] = 30.0
    return data


#: name -> (builder, one-line description)
BUILTINS: dict[str, tuple[Callable[[], dict[str, Any]], str]] = {
    "paper": (paper, "The paper's experiment: 3 robots, figure-eight, mu 0.13 in Q3, two bumps"),
    "paper-short": (
        _variant(name="paper-short", timing__duration=10.0,
                 description="The paper's scenario cut to its first 10 s (quick checks)"),
        "The paper's scenario cut to its first 10 s (quick checks)",
    ),
    "paper-index": (
        _variant(name="paper-index", platoon__algorithm="index",
                 description="The paper's scenario with Algorithm 1's literal index stepping"),
        "The paper's scenario with Algorithm 1's literal index stepping",
    ),
    "paper-position": (
        _variant(name="paper-position", platoon__reference="predecessor_position",
                 description="The paper's scenario, followers track the predecessor's position"),
        "The paper's scenario, followers track the predecessor's actual position",
    ),
    "circle": (_circle, "3 robots on a 5 m circle on uniform ground (mu 0.1)"),
    # On contact physics (MuJoCo) the paper's 2 m/s exceeds what mu = 0.1 wheels can hold
    # under the paper's gains: 0.5 m/s for one lap (150 s) is held by both controllers.
    "paper-slow": (
        _variant(name="paper-slow", platoon__speed=0.5, timing__duration=150.0,
                 description="The paper's scenario at 0.5 m/s for one lap (holds on MuJoCo)"),
        "The paper's scenario at 0.5 m/s for one lap: a speed mu = 0.1 wheels hold on MuJoCo",
    ),
}  # fmt: skip
