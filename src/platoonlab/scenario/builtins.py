"""Built-in scenarios. ``paper`` is docs/model.md §11; others are variants a user may run."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

# Arena extent: the lemniscate spans |x| ≤ 14.2 m, |y| ≤ 5 m.
_EXTENT_X, _EXTENT_Y = 20.0, 10.0


def _quadrants(mu: tuple[float, float, float, float], c: tuple[float, ...]) -> list[dict]:
    ex, ey = _EXTENT_X, _EXTENT_Y
    boxes = {
        "Q1": ([0, ex], [0, ey]),
        "Q2": ([-ex, 0], [0, ey]),
        "Q3": ([-ex, 0], [-ey, 0]),
        "Q4": ([0, ex], [-ey, 0]),
    }
    return [
        {"name": n, "x": bx, "y": by, "mu": mu[i], "c": c[i]} for i, (n, (bx, by)) in enumerate(boxes.items())
    ]


def paper() -> dict[str, Any]:
    """The paper's experiment (docs/model.md §11): figure-eight, friction quadrants, two bumps."""
    return {
        "name": "paper",
        "description": "The paper's experiment: 3 robots on the figure-eight, mu 0.13 in Q3, two bumps",
        "seed": 0,
        "timing": {
            "dt": 0.001,
            "control_period": 0.01,
            "duration": 75.0,
            "steady_after": 5.0,
            "integrator": "rk4",
        },
        "path": {"kind": "lemniscate", "alpha": 10.0, "spacing": 0.05, "closed": True},
        "platoon": {
            "n_robots": 3,
            "gap": 1.0,
            "speed": 2.0,
            "start_s": 0.0,
            "reference": "predecessor_position",
            "algorithm": "interpolated",
            # The paper's scheme (docs/model.md §8.5, §8.6), not the defaults.
            "information": "predecessor",
            "spacing": "constant_spacing",
            "feed_forward": "none",
            "robot": {"preset": "paper", "payload": 0.0},
        },
        "kinematic": {"k1": 5.0, "k2": 3.0, "k3": 2.0},
        "arena": {
            "default": {"mu": 0.10, "c": 0.30},
            "zones": _quadrants((0.10, 0.10, 0.13, 0.10), (0.30, 0.30, 0.39, 0.30)),
            "bumps": [
                {"center": [-2.0, 2.0], "axis": [1.0, 1.0], "radius": 1.0, "height": 0.015, "length": 5.5},
                {"center": [2.0, -2.0], "axis": [1.0, 1.0], "radius": 1.0, "height": 0.015, "length": 5.5},
            ],
            "lateral_mu": 0.1,
            "gravity": 9.81,
            "friction_smoothing": 0.01,
            "bump_window": 1.5,
        },
        "disturbance": {},
        "limits": {"max_speed": 20.0, "max_yaw_rate": 100.0, "max_tracking_error": 10.0},
        "controllers": {
            # The paper's column order: standard, then proposed.
            "standard": {"type": "standard_asmc"},
            "proposed": {"type": "proposed_asmc"},
        },
    }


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


def _ext(name: str, description: str, **changes: Any) -> tuple[Callable[[], dict[str, Any]], str]:
    """A variant of the paper scenario with an optional feature: (builder, one-line description)."""
    return _variant(name=name, description=description, **changes), description


# A scheme that holds a long platoon together (docs/model.md §8.5): followers walk back
# from the predecessor's measured position blended half-and-half with the leader's
# broadcast position shifted by their place; 1 m apart as in the paper. Measured on the
# arena (50 robots): worst l2 gain 1.04 with the standard controller, growth 0.5 from the
# first pair to the last; time headway 0.5 m + 0.25 s·v with speed feed-forward and
# predecessor-only information reaches 1.06-1.08.
_STRING_STABLE = {
    "platoon__reference": "predecessor_position",
    "platoon__information": "predecessor_leader",
    "platoon__leader_weight": 0.5,
}

# Conditions beyond the paper's arena (see docs/model.md §1–§5 and the scenario schema).
_LOADING_BAY = {"x": [-15.5, -12.5], "y": [-1.0, 1.0]}  # around the left tip of the figure-eight
_EXTENSIONS = {
    "slope": _ext(
        "slope",
        "Paper arena plus a 5° ramp, 0.15 m high with a 1 m flat top, across the left tip",
        arena__ramps=[
            {
                "center": [-14.14, 0.0],
                "direction": [0.0, 1.0],
                "angle_deg": 5.0,
                "height": 0.15,
                "top_length": 1.0,
                "width": 3.0,
            }
        ],
    ),
    "payload-start": _ext(
        "payload-start",
        "Paper scenario, every robot carries +0.5 kg from t = 0 (controllers not told)",
        platoon__payload_events=[{"robot": "all", "at": 0.0, "delta_mass": 0.5, "delta_inertia": 0.005}],
    ),
    "payload-pickup": _ext(
        "payload-pickup",
        "Paper scenario, each robot picks up 0.5 kg at the left tip (first pass) and drops it at 55 s",
        platoon__payload_events=[
            {"robot": "all", "region": _LOADING_BAY, "delta_mass": 0.5, "delta_inertia": 0.005},
            {"robot": "all", "at": 55.0, "delta_mass": -0.5, "delta_inertia": -0.005},
        ],
    ),
    "tyre-wear": _ext(
        "tyre-wear",
        "Paper scenario with tyre wear: mu and c fall 0.5 %/m and 0.3 %/m to 40 %",
        arena__wear={"mu_rate": 0.005, "c_rate": 0.003, "floor": 0.4},
    ),
    "wet-patch": _ext(
        "wet-patch",
        "Paper scenario, a puddle in Q3 grows slippery (mu x0.3, c x0.7) from 10 s to 30 s",
        arena__wet_patches=[
            {
                "name": "puddle",
                "x": [-8.0, -2.0],
                "y": [-5.0, 0.0],
                "mu_scale": 0.3,
                "c_scale": 0.7,
                "t_start": 10.0,
                "t_end": 30.0,
            }
        ],
    ),
    "stribeck": _ext(
        "stribeck",
        "Paper scenario with Stribeck friction: mu_s = 1.5 mu_c, Stribeck speed 0.1 m/s",
        arena__friction_model="stribeck",
        arena__stribeck={"static_ratio": 1.5, "speed": 0.1},
    ),
    "lugre": _ext(
        "lugre",
        "Paper scenario with LuGre friction: mu_s = 1.5 mu_c, v_s 0.1 m/s, sigma0 1e4, sigma1 100",
        arena__friction_model="lugre",
        arena__stribeck={"static_ratio": 1.5, "speed": 0.1},
        arena__lugre={"sigma0": 1e4, "sigma1": 100.0},
    ),
    "noisy-sensing": _ext(
        "noisy-sensing",
        "Paper scenario, noisy measurements: 1 cm, 0.01 rad, 0.02 m/s, 0.02 rad/s",
        sensing={"position": 0.01, "heading": 0.01, "speed": 0.02, "yaw_rate": 0.02, "seed": 1},
    ),
    "lossy-comms": _ext(
        "lossy-comms",
        "Paper scenario, neighbour messages 50 ms late, 20 % lost",
        communication={"delay": 5, "period": 1, "loss": 0.2, "seed": 1},
    ),
    "rough-road": _ext(
        "rough-road",
        "Paper scenario on a rough road: 5 mm RMS height, wavelengths 0.5-5 m",
        arena__rough={"amplitude": 0.005, "wavelength": [0.5, 5.0], "n_waves": 16, "seed": 1},
    ),
    "platoon-10": _ext(
        "platoon-10",
        "10 robots 1 m apart, predecessor and leader information, paper arena",
        platoon__n_robots=10,
        **_STRING_STABLE,
    ),
    "long-platoon": _ext(
        "long-platoon",
        "50 robots 1 m apart, predecessor and leader information, paper arena",
        platoon__n_robots=50,
        **_STRING_STABLE,
    ),
    "long-platoon-paper": _ext(
        "long-platoon-paper",
        "50 robots 1 m apart in the paper's scheme (predecessor position): diverges",
        platoon__n_robots=50,
        platoon__reference="predecessor_position",
    ),
    "long-platoon-lossy": _ext(
        "long-platoon-lossy",
        "long-platoon with neighbour messages 50 ms late and 10 % lost",
        platoon__n_robots=50,
        communication={"delay": 5, "period": 1, "loss": 0.1, "seed": 1},
        **_STRING_STABLE,
    ),
    "long-platoon-target": _ext(
        "long-platoon-target",
        "50 robots 1 m apart in predecessor-target mode",
        platoon__n_robots=50,
        platoon__reference="predecessor_target",
    ),
    "soft-start": _ext(
        "soft-start",
        "Paper scenario with references that accelerate from rest over 5 s",
        platoon__ramp_up=5.0,
    ),
}

#: name -> (builder, one-line description)
BUILTINS: dict[str, tuple[Callable[[], dict[str, Any]], str]] = {
    "paper": (paper, "The paper's experiment: 3 robots, figure-eight, mu 0.13 in Q3, two bumps"),
    "paper-short": (
        _variant(
            name="paper-short",
            timing__duration=10.0,
            description="The paper's scenario cut to its first 10 s (quick checks)",
        ),
        "The paper's scenario cut to its first 10 s (quick checks)",
    ),
    "paper-index": (
        _variant(
            name="paper-index",
            platoon__algorithm="index",
            description="The paper's scenario with Algorithm 1's literal index stepping",
        ),
        "The paper's scenario with Algorithm 1's literal index stepping",
    ),
    # Every follower walks back from its predecessor's *reference*: all robots track one
    # reference shifted rigidly in time, so every pair's gap error is the same by
    # construction (the paper's Table II growth cannot appear). Kept to compare with.
    "paper-target": (
        _variant(
            name="paper-target",
            platoon__reference="predecessor_target",
            description="The paper's scenario, followers walk back from the predecessor's "
            "reference (a rigid time shift of the leader's: equal gap errors)",
        ),
        "The paper's scenario, followers track a time shift of the leader's reference "
        "(equal gap errors by construction)",
    ),
    "circle": (_circle, "3 robots on a 5 m circle on uniform ground (mu 0.1)"),
    # On contact physics (MuJoCo) the paper's step start (references at 2 m/s, robots at
    # rest) demands ~4x the mu = 0.1 traction and the wheels spin up: the run diverges.
    # 2 m/s after a soft start (built-in soft-start) is held by both controllers; 0.5 m/s
    # for one lap (150 s) only in predecessor_target mode (robot 3 is lost at 23-30 s in
    # the paper's predecessor_position mode).
    "paper-slow": (
        _variant(
            name="paper-slow",
            platoon__speed=0.5,
            timing__duration=150.0,
            description="The paper's scenario at 0.5 m/s for one lap",
        ),
        "The paper's scenario at 0.5 m/s for one lap",
    ),
    **_EXTENSIONS,
}
