"""Long platoons, the string-stability report and the built-ins of the optional features."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.metrics import summarize
from platoonlab.metrics.string_stability import string_stability
from platoonlab.pipeline import run_experiment, write_outputs
from platoonlab.report.string_stability import string_stability_figure
from platoonlab.scenario import builtin
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario

FEATURE_BUILTINS = [
    "slope",
    "payload-start",
    "payload-pickup",
    "tyre-wear",
    "wet-patch",
    "stribeck",
    "lugre",
    "noisy-sensing",
    "lossy-comms",
    "rough-road",
    "platoon-10",
    "long-platoon",
]


def test_fifty_robot_platoon_runs_and_its_report_comes_from_the_run() -> None:
    data = scenario_dict("long-platoon-paper", timing__duration=4.0, timing__steady_after=1.0)
    world = world_from(data)
    assert world.n_robots == 50
    res = embedded.run(world, "proposed")
    ss = string_stability(summarize(res))
    # Direct numpy computation from the logged arc lengths along the path.
    s = res.channel("s_path")
    d = np.mod(s[:-1] - s[1:], world.path.length)
    d = np.where(d > world.path.length / 2, d - world.path.length, d)
    rms = np.sqrt(np.mean((1.0 - d) ** 2, axis=1))
    ratios = rms[1:] / rms[:-1]
    assert ss["rms_gap"] == pytest.approx(rms.tolist(), rel=1e-9)
    assert [f["ratio"] for f in ss["followers"]] == pytest.approx(ratios.tolist(), rel=1e-9)
    assert len(ss["followers"]) == 48 and ss["followers"][0]["position"] == 2
    assert ss["worst_ratio"] == pytest.approx(float(ratios.max()), rel=1e-9)
    assert ss["worst_follower"] == res.robots[int(np.argmax(ratios)) + 2]
    assert ss["string_stable"] is bool(ratios.max() <= 1.0)
    # predecessor_position mode amplifies the start-up gap error down the platoon's head
    assert ss["string_stable"] is False and ratios[0] > 1.2


def test_string_stability_of_a_hand_made_summary() -> None:
    pairs = [
        {"name": f"r{i}-r{i + 1}", "rms_gap": g, "rms_gap_steady": g / 2, "max_gap": 3 * g}
        for i, g in enumerate([0.1, 0.05, 0.08])
    ]
    ss = string_stability({"pairs": pairs})
    assert [f["ratio"] for f in ss["followers"]] == pytest.approx([0.5, 1.6])
    assert ss["worst_ratio"] == pytest.approx(1.6) and ss["worst_follower"] == "r3"
    assert ss["string_stable"] is False
    assert string_stability({"pairs": pairs[:1]})["string_stable"] is None
    zero = string_stability({"pairs": [dict(pairs[0], rms_gap=0.0), pairs[1]]})
    assert math.isinf(zero["followers"][0]["ratio"])


def test_closed_path_must_fit_the_platoon() -> None:
    with pytest.raises(ScenarioError, match=r"platoon\.gap"):
        world_from(scenario_dict("long-platoon", platoon__n_robots=80))


def test_feature_builtins_listed_and_compile() -> None:
    for name in FEATURE_BUILTINS:
        assert name in BUILTINS and BUILTINS[name][1]
        assert compile_scenario(builtin(name)).scenario.name == name
    assert compile_scenario(builtin("long-platoon")).n_robots == 50


def test_pipeline_adds_string_stability_and_its_figure(tmp_path) -> None:
    world = world_from(
        scenario_dict("platoon-10", timing__duration=2.0, timing__steady_after=0.5, platoon__n_robots=4)
    )
    exp = run_experiment(world)
    ss = exp.metrics["string_stability"]
    assert set(ss) == {"standard", "proposed"}
    assert ss["proposed"] == string_stability(exp.metrics["controllers"]["proposed"])
    fig = string_stability_figure(ss)
    assert len(fig.axes[0].lines) == 2
    out = write_outputs(exp, tmp_path / "out")
    assert (out / "figures" / "string_stability.png").stat().st_size > 1000
    two = run_experiment(
        world_from(
            scenario_dict("paper-short", timing__duration=1.0, timing__steady_after=0.5, platoon__n_robots=2)
        )
    )
    assert "string_stability" not in two.metrics
