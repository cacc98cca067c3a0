"""The embedded engine: batching, metrics, divergence, noise, plug-in controllers."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, straight_world, world_from
from numba import njit
from pydantic import BaseModel

from platoonlab.control.base import CONTROLLER_TYPES, DynamicController, register_controller
from platoonlab.engine import embedded
from platoonlab.errors import SimulationDiverged
from platoonlab.metrics import acc_from_log, summarize


def test_running_metrics_equal_metrics_from_the_time_series(paper_world) -> None:
    res = embedded.run(paper_world, "proposed")
    w = paper_world
    acc = acc_from_log(
        res.log,
        gap=1.0,
        steady_from=500,
        zones=w.zones,
        bumps=w.bumps,
        bump_window=1.5,
        path_length=w.path.length,
    )
    assert np.allclose(acc, res.acc, rtol=1e-10, atol=1e-12)
    m = summarize(res)
    ex = res.channel("x_ref") - res.channel("x")
    assert m["robots"][1]["rms_x"] == pytest.approx(float(np.sqrt(np.mean(ex[1] ** 2))), rel=1e-12)
    steady = res.t >= 5.0
    assert m["robots"][2]["rms_x_steady"] == pytest.approx(
        float(np.sqrt(np.mean(ex[2, steady] ** 2))), rel=1e-12
    )
    # every sample is in exactly one zone region
    assert sum(z["robots"][0]["n"] for z in m["zones"].values()) == res.t.size


def test_paper_scenario_qualitative_result(paper_world) -> None:
    """On the paper's arena the proposed ASMC tracks better than the standard one over the
    whole run (the start-up transient dominates; steady state: see the README)."""
    prop = summarize(embedded.run(paper_world, "proposed", log=False))
    std = summarize(embedded.run(paper_world, "standard", log=False))
    for p, s in zip(prop["robots"], std["robots"], strict=True):
        assert p["rms_x"] < s["rms_x"]
        assert p["rms_y"] < s["rms_y"]
        assert 0.001 < p["rms_y"] < 0.2  # a real, bounded tracking error
    # both keep the gap within about a decimetre (predecessor_position: 0.05-0.10 m)
    assert all(0.01 < pair["rms_gap"] < 0.15 for pair in prop["pairs"] + std["pairs"])


def test_batch_equals_single_runs() -> None:
    worlds = []
    for mu in (0.13, 0.2):
        # predecessor_target: the proposed law loses robot 3 with mu 0.2 in Q1 otherwise
        data = scenario_dict("paper-short", platoon__reference="predecessor_target")
        data["arena"]["zones"][0]["mu"] = mu
        worlds.append(world_from(data))
    worlds += [
        world_from(
            scenario_dict("paper-short", platoon__robot__payload=0.1, platoon__reference="predecessor_target")
        )
    ]
    ctrls = [w.controller("proposed") for w in worlds]
    batch = embedded.run_batch(worlds, ctrls, log=True)
    for w, b in zip(worlds, batch, strict=True):
        single = embedded.run(w, "proposed")
        assert np.array_equal(single.log, b.log)
        assert np.array_equal(single.acc, b.acc)
    assert not np.array_equal(batch[0].acc, batch[1].acc)


def test_divergence_stops_with_robot_time_and_cause() -> None:
    world = world_from(scenario_dict("paper-short", limits__max_speed=1.0))
    with pytest.raises(SimulationDiverged, match=r"robot\d at t = [\d.]+ s: speed exceeds") as info:
        embedded.run(world, "proposed")
    assert info.value.robot.startswith("robot") and 0 < info.value.time < 10
    # in a batch, diverged worlds are flagged instead
    res = embedded.run_batch([world], [world.controller("proposed")], raise_on_divergence=False)
    assert res[0].extra["diverged"][0] == 2
    # raised from a batch, the error names the world that diverged (the second here)
    calm = world_from(scenario_dict("paper-short"))
    with pytest.raises(SimulationDiverged) as info:
        embedded.run_batch([calm, world], [calm.controller("proposed"), world.controller("proposed")])
    assert info.value.world == 1


def test_runaway_and_non_finite_states_are_reported() -> None:
    world = straight_world(duration=2.0, force=1e308)
    # saturated wheels: a = 2 * 10.5 / 0.033 / 1.64 = 388 m/s^2 passes 50 m/s after ~0.13 s
    with pytest.raises(SimulationDiverged, match="robot1 at t = 0.1[34]0 s: speed exceeds"):
        embedded.run(world, "open")
    world = straight_world(duration=2.0)
    world.state0[0, 3] = np.nan
    with pytest.raises(SimulationDiverged, match="robot1 at t = 0.000 s: state became non-finite"):
        embedded.run(world, "open")


def test_seeded_noise_is_reproducible_and_bounded() -> None:
    def run(seed: int):
        w = world_from(
            scenario_dict(
                "paper-short", seed=seed, disturbance__force_noise=0.5, disturbance__torque_noise=0.05
            )
        )
        return embedded.run(w, "proposed")

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a.log, b.log)
    assert not np.array_equal(a.log, c.log)
    clean = embedded.run(world_from(scenario_dict("paper-short")), "proposed")
    assert not np.array_equal(a.log, clean.log)


def test_constant_disturbance_shifts_steady_speed() -> None:
    base = embedded.run(straight_world(duration=30.0, force=3.0), "open").channel("v")[0, -1]
    pushed = embedded.run(straight_world(duration=30.0, force=3.0, disturbance__force=0.6), "open").channel(
        "v"
    )[0, -1]
    assert base - pushed == pytest.approx(0.6 / (2 * 0.3), rel=1e-4)


def test_semi_implicit_euler_agrees_with_rk4() -> None:
    rk = embedded.run(world_from(scenario_dict("paper-short")), "proposed")
    eu = embedded.run(
        world_from(scenario_dict("paper-short", timing__integrator="semi_implicit_euler")), "proposed"
    )
    assert np.max(np.abs(rk.channel("x") - eu.channel("x"))) < 0.01
    assert not np.array_equal(rk.log, eu.log)


def test_torque_saturation() -> None:
    w = straight_world(duration=1.0, force=1000.0, platoon__robot__torque_limit=0.05)
    res = embedded.run(w, "open")
    assert np.allclose(res.channel("tau_r"), 0.05)
    assert np.allclose(res.channel("F"), 2 * 0.05 / 0.033)


class _BrakeConfig(BaseModel):
    type: str = "brake_test"
    gain: float = 4.0


@njit(cache=False)
def _brake_law(p, z, inp, dt, out):  # noqa: ANN001
    out[0] = -p[0] * inp[0]
    out[1] = -p[0] * inp[1]
    z[0] += 1.0


def test_user_controller_plugs_in() -> None:
    if "brake_test" not in CONTROLLER_TYPES:
        register_controller(
            "brake_test",
            _BrakeConfig,
            lambda name, c: DynamicController(
                name, "brake_test", _brake_law, np.array([c.gain]), np.zeros(1), ("calls",)
            ),
        )
    w = world_from(
        scenario_dict(
            "paper-short",
            timing__duration=2.0,
            timing__steady_after=0.0,
            controllers={"mine": {"type": "brake_test", "gain": 4.0}},
        )
    )
    res = embedded.run(w, "mine")
    assert res.channel("calls")[0, -1] == res.t.size - 1  # once per control instant before t_k
    assert np.all(np.isfinite(res.log))
    # P control of the velocities: F = -gain * e_v exactly
    assert np.allclose(res.channel("F")[0, 1:5], -4.0 * res.channel("e_v")[0, 1:5])
