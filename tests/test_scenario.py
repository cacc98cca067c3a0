"""Scenario files: round trip and bad input, each error naming its field."""

from __future__ import annotations

import tomllib

import pytest
from conftest import scenario_dict

from platoonlab.errors import ScenarioError
from platoonlab.scenario import builtin, load_scenario, to_toml, validate
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario


def test_every_builtin_validates_and_compiles() -> None:
    for name in BUILTINS:
        world = compile_scenario(builtin(name))
        assert world.n_robots >= 1


def test_toml_round_trip(tmp_path) -> None:
    sc = builtin("paper")
    text = to_toml(sc)
    assert validate(tomllib.loads(text)) == sc
    f = tmp_path / "mine.toml"
    f.write_text(text.replace("gap = 1.0", "gap = 1.5"))
    mine, base = load_scenario(f)
    assert mine.platoon.gap == 1.5 and base == tmp_path


def test_paper_numbers() -> None:
    sc = builtin("paper")
    q3 = next(z for z in sc.arena.zones if z.name == "Q3")
    assert (q3.mu, q3.c) == (0.13, 0.39)
    assert [b.center for b in sc.arena.bumps] == [(-2.0, 2.0), (2.0, -2.0)]
    assert sc.controllers["proposed"].alpha_v2 == 1.5
    assert sc.timing.control_period == 0.01 and sc.timing.dt == 0.001


BAD = [
    ({"platoon__robot__mass": -1.0}, "platoon.robot.mass"),
    ({"platoon__robot__inertia": 0.0}, "platoon.robot.inertia"),
    ({"platoon__robot__wheel_radius": 0.0}, "platoon.robot.wheel_radius"),
    ({"platoon__gap": 0.0}, "platoon.gap"),
    ({"timing__dt": -0.001}, "timing.dt"),
    ({"timing__control_period": 0.0105}, "timing.control_period: must be a whole multiple"),
    ({"platoon__robot__mass": float("nan")}, "platoon.robot.mass"),
    ({"platoon__speed": float("inf")}, "platoon.speed"),
    ({"controllers__proposed__alpha_v0": float("nan")}, "controllers.proposed.alpha_v0"),
    ({"controllers__proposed__switching": "tanh"}, "controllers.proposed.switching"),
    ({"arena__default__mu": 2.5}, "arena.default.mu"),
    ({"platoon__reference": "leader"}, "platoon.reference"),
    ({"platoon__robot__preset": "roomba"}, "platoon.robot.preset"),
    ({"timing__duration": "long"}, "timing.duration"),
]


@pytest.mark.parametrize(("changes", "field"), BAD)
def test_bad_values_name_the_field(changes, field) -> None:
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        validate(scenario_dict("paper", **changes))


def test_unknown_key_lists_the_accepted_keys() -> None:
    data = scenario_dict("paper")
    data["platoon"]["robot"]["mas"] = 2.0
    with pytest.raises(ScenarioError, match=r"platoon\.robot\.mas: unknown key; accepted keys: .*mass"):
        validate(data)
    data = scenario_dict("paper")
    data["controllers"]["proposed"]["alpha_v9"] = 1.0
    with pytest.raises(ScenarioError, match=r"controllers\.proposed\.alpha_v9: unknown key"):
        validate(data)


def test_zone_of_zero_size_and_friction_range() -> None:
    data = scenario_dict("paper")
    data["arena"]["zones"][0]["x"] = [1.0, 1.0]
    with pytest.raises(ScenarioError, match=r"zone 'Q1'\.x: must be \[min, max\] with max > min"):
        validate(data)
    data = scenario_dict("paper")
    data["arena"]["zones"][2]["mu"] = -0.1
    with pytest.raises(ScenarioError, match=r"arena\.zones\.2\.mu"):
        validate(data)


def test_bad_paths_in_scenarios() -> None:
    with pytest.raises(ScenarioError, match="at least two points"):
        compile_scenario(
            validate(scenario_dict("paper", path={"kind": "points", "points": [[0, 0]], "closed": False}))
        )
    with pytest.raises(ScenarioError, match="repeats point"):
        compile_scenario(
            validate(
                scenario_dict(
                    "paper",
                    path={"kind": "points", "points": [[0, 0], [0, 0], [5, 0]], "closed": False},
                    platoon__start_s=3.0,
                )
            )
        )
    with pytest.raises(ScenarioError, match=r"path\.file: required"):
        validate(scenario_dict("paper", path={"kind": "csv"}))


def test_unknown_controller_type_and_missing_controllers() -> None:
    with pytest.raises(ScenarioError, match=r"controllers\.x\.type: unknown 'lqr', accepted"):
        validate(scenario_dict("paper", controllers={"x": {"type": "lqr"}}))
    with pytest.raises(ScenarioError, match="at least one"):
        validate(scenario_dict("paper", controllers={}))


def test_bad_toml_and_missing_file(tmp_path) -> None:
    f = tmp_path / "broken.toml"
    f.write_text("[timing\ndt = 1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "none.toml")
    with pytest.raises(ScenarioError, match="neither a scenario file nor a built-in"):
        load_scenario("no-such-scenario")
