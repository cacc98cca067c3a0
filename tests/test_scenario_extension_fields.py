"""Scenario fields of the optional features: bad input names the field; a full example round-trips."""

from __future__ import annotations

import tomllib

import pytest
from conftest import scenario_dict

from platoonlab.errors import ScenarioError
from platoonlab.scenario import to_toml, validate
from platoonlab.scenario.compile import compile_scenario

BAD = [
    ({"communication": {"delay": -1}}, r"communication\.delay"),
    ({"communication": {"period": 0}}, r"communication\.period"),
    ({"communication": {"loss": 1.5}}, r"communication\.loss"),
    ({"communication": {"loss": -0.1}}, r"communication\.loss"),
    ({"communication": {"lag": 2}}, r"communication\.lag: unknown key"),
    ({"sensing": {"position": -0.01}}, r"sensing\.position"),
    ({"sensing": {"heading": float("nan")}}, r"sensing\.heading"),
    ({"arena__slopes": [{"angle_deg": 90.0}]}, r"arena\.slopes\.0\.angle_deg"),
    ({"arena__slopes": [{"angle_deg": -5.0}]}, r"arena\.slopes\.0\.angle_deg"),
    ({"arena__slopes": [{"angle_deg": 5.0, "direction": [0, 0]}]}, r"arena\.slopes\.0: direction"),
    ({"arena__ramps": [{"center": [0, 0], "angle_deg": 95.0, "height": 0.1}]}, r"arena\.ramps\.0\.angle_deg"),
    ({"arena__ramps": [{"center": [0, 0], "angle_deg": 5.0, "height": -0.1}]}, r"arena\.ramps\.0\.height"),
    ({"arena__friction_model": "dahl"}, r"arena\.friction_model"),
    ({"arena__stribeck": {"static_ratio": 0.5}}, r"arena\.stribeck\.static_ratio"),
    ({"arena__stribeck": {"speed": 0.0}}, r"arena\.stribeck\.speed"),
    ({"arena__lugre": {"sigma0": -1.0}}, r"arena\.lugre\.sigma0"),
    ({"arena__rough": {"amplitude": 0.0}}, r"arena\.rough\.amplitude"),
    ({"arena__rough": {"amplitude": 0.01, "wavelength": [3.0, 1.0]}}, r"arena\.rough: wavelength"),
    ({"arena__wear": {"mu_rate": -0.1}}, r"arena\.wear\.mu_rate"),
    ({"arena__wear": {"floor": 0.0}}, r"arena\.wear\.floor"),
    (
        {"arena__wet_patches": [{"x": [0, 1], "y": [0, 1], "mu_scale": 0.0}]},
        r"arena\.wet_patches\.0\.mu_scale",
    ),
    ({"arena__wet_patches": [{"x": [1, 0], "y": [0, 1]}]}, r"arena\.wet_patches\.0: x must be"),
    (
        {"arena__wet_patches": [{"x": [0, 1], "y": [0, 1], "t_start": 5.0, "t_end": 1.0}]},
        r"arena\.wet_patches\.0: t_end",
    ),
    ({"platoon__payload_events": [{"delta_mass": 0.5}]}, r"platoon\.payload_events\.0: give exactly one"),
    (
        {"platoon__payload_events": [{"at": 1.0, "delta_mass": 0.5, "robot": 7}]},
        r"platoon\.payload_events\.0\.robot",
    ),
    (
        {"platoon__payload_events": [{"at": 1.0, "delta_mass": 0.5, "robot": -1}]},
        r"platoon\.payload_events\.0\.robot",
    ),
    ({"platoon__payload_events": [{"at": -1.0, "delta_mass": 0.5}]}, r"platoon\.payload_events\.0\.at"),
]


@pytest.mark.parametrize(("change", "field"), BAD)
def test_bad_extension_input_names_the_field(change: dict, field: str) -> None:
    with pytest.raises(ScenarioError, match=field) as info:
        data = scenario_dict("paper-short")
        for k, v in change.items():
            node = data
            *parents, leaf = k.split("__")
            for p in parents:
                node = node[p]
            node[leaf] = v
        compile_scenario(validate(data))
    assert "\n" not in str(info.value)


def test_payload_that_leaves_no_mass_is_refused() -> None:
    data = scenario_dict(
        "paper-short",
        platoon__payload_events=[
            {"at": 1.0, "delta_mass": -1.0},
            {"at": 2.0, "delta_mass": -1.0, "robot": 2},
        ],
    )
    with pytest.raises(ScenarioError, match=r"platoon\.payload_events\.1\.delta_mass"):
        compile_scenario(validate(data))


def test_every_extension_round_trips_through_toml() -> None:
    data = scenario_dict(
        "paper-short",
        arena__slopes=[{"center": [0, 0], "direction": [0, 1], "length": 4, "width": 4, "angle_deg": 3}],
        arena__ramps=[
            {
                "center": [5, 0],
                "direction": [1, 0],
                "angle_deg": 5,
                "height": 0.1,
                "top_length": 1.0,
                "width": 3,
            }
        ],
        arena__rough={"amplitude": 0.005, "wavelength": [0.5, 4.0], "n_waves": 8, "seed": 2},
        arena__friction_model="lugre",
        arena__stribeck={"static_ratio": 1.4, "speed": 0.05},
        arena__lugre={"sigma0": 5000.0, "sigma1": 50.0},
        arena__wear={"mu_rate": 0.001, "c_rate": 0.0, "floor": 0.7},
        arena__wet_patches=[
            {
                "name": "puddle",
                "x": [-3, 3],
                "y": [-3, 3],
                "mu_scale": 0.5,
                "c_scale": 0.9,
                "t_start": 5,
                "t_end": 15,
            }
        ],
        platoon__payload_events=[
            {"robot": 1, "at": 3.0, "delta_mass": 0.3, "delta_inertia": 0.002},
            {"robot": "all", "region": {"x": [0, 2], "y": [-1, 1]}, "delta_mass": -0.1},
        ],
    )
    data["sensing"] = {"position": 0.01, "heading": 0.002, "speed": 0.01, "yaw_rate": 0.01, "seed": 1}
    data["communication"] = {"delay": 2, "period": 3, "loss": 0.1, "seed": 4}
    sc = validate(data)
    assert validate(tomllib.loads(to_toml(sc))) == sc
    w = compile_scenario(sc)
    assert w.slopes.shape == (3, 8) and w.rough.shape == (8, 4) and w.payload.shape == (2, 9)
