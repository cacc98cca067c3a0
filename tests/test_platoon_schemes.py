"""Platoon information, spacing and feed-forward options and the string-stability gains.

docs/model.md §8.5, §8.6 and §9.9: a time-headway platoon with the predecessor's speed
as feed-forward attenuates a leader speed step down the platoon (every ℓ2 gain ≤ 1),
the paper's scheme on the same case amplifies it; the options live in the shared
control step, so the MuJoCo engine sees them too.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.metrics import summarize
from platoonlab.metrics.string_stability import HOLDS, STABLE, UNSTABLE, string_stability
from platoonlab.pipeline import run_keeping_divergence
from platoonlab.scenario import validate

PAPER_SCHEME = {
    "reference": "predecessor_position",
    "information": "predecessor",
    "spacing": "constant_spacing",
    "feed_forward": "none",
    "gap": 1.0,
}
HEADWAY_SCHEME = {
    "reference": "predecessor_position",
    "information": "predecessor",
    "spacing": "time_headway",
    "gap": 0.5,
    "headway": 0.25,
    "feed_forward": "speed",
}


def straight_platoon(
    n: int, scheme: dict, *, duration: float = 12.0, speed: float = 2.0, **changes: object
) -> dict:
    """n robots on a 120 m straight line on uniform ground; the leader's reference steps to speed."""
    data = scenario_dict(
        "paper",
        timing__duration=duration,
        timing__steady_after=0.0,
        path={"kind": "points", "points": [[0.0, 0.0], [120.0, 0.0]], "closed": False, "spacing": 0.05},
        arena__zones=[],
        arena__bumps=[],
        **changes,
    )
    data["platoon"].update(scheme, n_robots=n, speed=speed, start_s=20.0)
    return data


def gains(data: dict, controller: str = "proposed") -> dict:
    """String stability of a run (a diverged one over its samples before the divergence)."""
    world = world_from(data)
    res, _ = run_keeping_divergence(world, world.controller(controller))
    return string_stability(summarize(res))


@pytest.mark.parametrize("controller", ["standard", "proposed"])
def test_time_headway_attenuates_a_leader_step_the_paper_scheme_amplifies_it(controller: str) -> None:
    # Frictionless ground: the leader's step is the only disturbance (friction acts on
    # every robot and would enter at each of them). Measured: every gain ≈ 0.98 (h = 0.5 s);
    # with h = 0.25 s the gains are 1.01–1.03, the paper's scheme 1.57.
    flat = {"arena__default": {"mu": 0.0, "c": 0.0}}
    ss = gains(straight_platoon(10, dict(HEADWAY_SCHEME, headway=0.5), **flat), controller)
    l2 = [f["l2_gain"] for f in ss["followers"]]
    assert len(l2) == 8
    assert max(l2) <= 1.0, l2
    assert ss["verdict"] == STABLE and ss["string_stable"] is True
    paper = gains(straight_platoon(10, PAPER_SCHEME, **flat), controller)
    assert paper["worst_l2_gain"] > 1.0
    assert paper["verdict"] == UNSTABLE


def test_time_headway_steady_gap_is_d0_plus_h_v() -> None:
    # On a straight line at 1 m/s the gap settles at d0 + h·v = 0.5 + 0.25 = 0.75 m.
    res = embedded.run(world_from(straight_platoon(3, HEADWAY_SCHEME, duration=20.0, speed=1.0)), "proposed")
    s = res.channel("s_path")
    gap = s[:-1, -1] - s[1:, -1]
    assert gap == pytest.approx([0.75, 0.75], abs=5e-3)
    # The recorded gap error is against the policy's d0 + h·v (at the true speed).
    assert summarize(res)["pairs"][1]["rms_gap_steady"] < 0.05


def test_leader_information_through_an_ideal_channel_is_bit_for_bit_the_direct_one() -> None:
    scheme = dict(
        HEADWAY_SCHEME, information="predecessor_leader", leader_weight=0.5, feed_forward="speed_curvature"
    )
    base = straight_platoon(5, scheme, duration=4.0)
    direct = embedded.run(world_from(base), "standard")
    ideal = embedded.run(
        world_from(dict(base, communication={"delay": 0, "period": 1, "loss": 0.0})), "standard"
    )
    np.testing.assert_array_equal(direct.log, ideal.log)
    # A late, lossy channel changes what the followers know, and only the followers.
    late = embedded.run(
        world_from(dict(base, communication={"delay": 5, "period": 1, "loss": 0.1, "seed": 1})), "standard"
    )
    np.testing.assert_array_equal(direct.log[0], late.log[0])
    assert not np.array_equal(direct.log[1:], late.log[1:])


def test_leader_information_changes_the_followers_references() -> None:
    alone = embedded.run(world_from(straight_platoon(4, PAPER_SCHEME, duration=3.0)), "standard")
    lead = embedded.run(
        world_from(straight_platoon(4, dict(PAPER_SCHEME, information="predecessor_leader"), duration=3.0)),
        "standard",
    )
    np.testing.assert_array_equal(alone.log[:2], lead.log[:2])  # robot 1's predecessor is the leader
    assert not np.array_equal(alone.log[2:], lead.log[2:])


def test_gains_of_a_hand_made_summary() -> None:
    pairs = [
        {"name": f"r{i}-r{i + 1}", "rms_gap": r, "rms_gap_steady": r, "max_gap": m}
        for i, (r, m) in enumerate([(0.1, 0.4), (0.104, 0.2), (0.1, 0.3)])
    ]
    ss = string_stability({"pairs": pairs})
    assert [f["l2_gain"] for f in ss["followers"]] == pytest.approx([1.04, 0.1 / 0.104])
    assert [f["linf_gain"] for f in ss["followers"]] == pytest.approx([0.5, 1.5])
    assert ss["worst_l2_gain"] == pytest.approx(1.04) and ss["worst_linf_gain"] == pytest.approx(1.5)
    assert ss["growth"] == pytest.approx(1.0) and ss["verdict"] == HOLDS
    pairs[2]["rms_gap"] = 0.25  # growth 2.5 with a gain above 1: unstable
    assert string_stability({"pairs": pairs})["verdict"] == UNSTABLE


@pytest.mark.parametrize(
    ("field", "value", "accepts"),
    [
        ("spacing", "gap", "constant_spacing"),
        ("information", "leader", "predecessor_leader"),
        ("feed_forward", "yes", "speed_curvature"),
        ("headway", -0.1, "greater than or equal"),
        ("leader_weight", 1.5, "less than or equal"),
    ],
)
def test_bad_platoon_options_name_the_field(field: str, value: object, accepts: str) -> None:
    data = scenario_dict("paper")
    data["platoon"][field] = value
    with pytest.raises(ScenarioError) as exc:
        validate(data)
    msg = str(exc.value)
    assert f"platoon.{field}" in msg and accepts in msg and "\n" not in msg


def test_a_platoon_that_does_not_fit_at_speed_is_refused() -> None:
    data = scenario_dict("long-platoon")
    data["platoon"].update(spacing="time_headway", headway=1.0, gap=0.5)  # 2.5 m · 50 > 74 m
    with pytest.raises(ScenarioError, match="platoon.gap"):
        world_from(data)


def test_the_headway_option_reaches_the_mujoco_engine() -> None:
    pytest.importorskip("mujoco")
    from platoonlab.engine import mujoco_engine

    data = straight_platoon(3, HEADWAY_SCHEME, duration=14.0, speed=0.5, platoon__ramp_up=2.0)
    data["platoon"]["ramp_up"] = 2.0
    world = world_from(data)
    for res in (embedded.run(world, "proposed"), mujoco_engine.run(world, "proposed")):
        s = res.channel("s_path")
        # d0 + h·v = 0.5 + 0.25 · 0.5 m on both engines (constant spacing would give 0.5 m).
        assert s[:-1, -1] - s[1:, -1] == pytest.approx([0.625, 0.625], abs=0.02), res.engine
        assert summarize(res)["pairs"][1]["rms_gap_steady"] < 0.05, res.engine
