"""Sliding-mode fractions and chattering figures, on cases whose values are known."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import scenario_dict, straight_world, world_from

from platoonlab.analysis.sliding import lumped_uncertainty, sliding_metrics, total_variation_rate
from platoonlab.engine import embedded
from platoonlab.engine.layout import CH


def test_constant_law_has_no_variation_and_no_sliding_variable() -> None:
    world = straight_world(duration=3.0, force=2.0, torque=0.05)
    res = embedded.run(world, "open")
    m = sliding_metrics(res, world)["robots"][0]
    # open loop: F and τ are the constants from t = 0 on (no wheel saturates)
    assert res.channel("F")[0] == pytest.approx(2.0, rel=1e-12)
    assert (m["tv_F"], m["tv_tau"], m["tv_tau_r"], m["tv_tau_l"]) == (0.0, 0.0, 0.0, 0.0)
    assert m["in_layer_v"] is None and m["reaching_w_steady"] is None


def test_total_variation_of_a_square_wave() -> None:
    world = straight_world(duration=3.0, force=2.0)
    res = embedded.run(world, "open")
    log = res.log.copy()
    K = log.shape[1]
    a = 0.7
    log[0, :, CH["tau_r"]] = a * (-1.0) ** np.arange(K)  # flips sign every sample
    log[0, :, CH["F"]] = np.linspace(0.0, 5.0, K)  # a ramp: TV = its rise
    m = sliding_metrics(dataclasses.replace(res, log=log), world)["robots"][0]
    assert m["tv_tau_r"] == pytest.approx(2 * a * (K - 1) / 3.0, rel=1e-12)
    assert m["tv_F"] == pytest.approx(5.0 / 3.0, rel=1e-12)
    assert m["tv_tau_l"] == 0.0
    assert total_variation_rate(np.array([[0.0, 1.0, -1.0]]), 2.0)[0] == pytest.approx(1.5)


def _short(**ctrl: object) -> object:
    data = scenario_dict("paper-short", timing__duration=3.0, timing__steady_after=1.0)
    data["controllers"] = {"p": {"type": "proposed_asmc", **ctrl}}
    return world_from(data)


def test_a_run_forced_inside_the_boundary_layer() -> None:
    wide = _short(eps_v=1e4, eps_w=1e4)
    m = sliding_metrics(embedded.run(wide, "p"), wide)["robots"]
    assert all(r["in_layer_v"] == 1.0 and r["in_layer_w"] == 1.0 for r in m)
    thin = _short(eps_v=1e-9, eps_w=1e-9, switching="sign")
    m = sliding_metrics(embedded.run(thin, "p"), thin)["robots"]
    assert all(r["in_layer_v_steady"] == 0.0 for r in m)


def test_reaching_compares_the_gain_with_the_true_uncertainty() -> None:
    world = _short()
    res = embedded.run(world, "p")
    eps_v, eps_w = lumped_uncertainty(res, world, "p")
    log = res.log.copy()
    log[:, :, CH["rho_v"]] = np.abs(eps_v) + 1e-9  # just enough everywhere
    log[:, :, CH["rho_w"]] = 0.5 * np.abs(eps_w)  # never enough where ε ≠ 0
    m = sliding_metrics(dataclasses.replace(res, log=log), world)["robots"]
    assert all(r["reaching_v"] == 1.0 for r in m)
    assert all(r["reaching_w"] == pytest.approx(np.mean(eps_w[i] == 0.0)) for i, r in enumerate(m))


def test_true_uncertainty_closes_the_sliding_dynamics() -> None:
    """m ṡ_v = F + ε_v along a run (paper eq. msvdot), up to sample-and-hold error."""
    world = world_from(scenario_dict("circle", timing__duration=10.0))
    res = embedded.run(world, "standard")
    eps_v, _ = lumped_uncertainty(res, world, "standard")
    m = world.robots[0].mass
    lhs = m * np.gradient(res.channel("s_v"), world.scenario.timing.control_period, axis=-1)
    rhs = res.channel("F") + eps_v
    after = slice(300, None)  # past the start-up transient
    assert np.abs(lhs - rhs)[:, after].max() < 0.05 * np.abs(eps_v[:, after]).max()


def test_paper_force_channel_is_not_in_sliding_mode(paper_world) -> None:
    """The finding the report states: after 5 s no ASMC keeps s_v inside its layer."""
    for c in ("standard", "proposed"):
        rows = sliding_metrics(embedded.run(paper_world, c), paper_world)["robots"]
        assert max(r["in_layer_v_steady"] for r in rows) < 0.01
        assert max(r["reaching_v_steady"] for r in rows) < 0.15
    tv = rows[0]
    # the proposed law's yaw torque chatters: its TV far exceeds the wheel torques' sum
    assert tv["tv_tau"] > 300.0 and 60.0 < tv["tv_tau_r"] + tv["tv_tau_l"] < 120.0
