"""Analytic cases of the robot model (docs/model.md §2, §3) on the embedded engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import straight_world

from platoonlab.engine import embedded
from platoonlab.engine.plant_point import deriv as _deriv
from platoonlab.model.robot import PRESETS
from platoonlab.model.terrain import bump_gradient, bump_height

G = 9.81


def test_steady_speed_on_flat_ground_matches_friction_balance() -> None:
    # m v' = F - (mu m g tanh(v/eps) + 2 c v): steady v = (F - mu m g) / (2c).
    F, mu, c = 3.0, 0.1, 0.3
    world = straight_world(duration=30.0, force=F, mu=mu, c=c)
    res = embedded.run(world, "open")
    m = PRESETS["paper"].mass
    expected = (F - mu * m * G) / (2 * c)
    v_end = res.channel("v")[0, -1]
    assert expected == pytest.approx(2.318, abs=1e-3)
    assert v_end == pytest.approx(expected, rel=1e-4)


def test_speed_rise_matches_an_independent_ode_solution() -> None:
    # m v' = F - mu m g tanh(v/eps) - 2 c v, solved by scipy to 1e-11: RK4 at 1 ms agrees to 1e-7;
    # the linear solution v_ss (1 - exp(-2ct/m)) agrees to the tanh start-up (< 0.5 %).
    from scipy.integrate import solve_ivp

    F, mu, c, eps = 3.0, 0.1, 0.3, 0.01
    res = embedded.run(straight_world(duration=10.0, force=F, mu=mu, c=c), "open")
    m = PRESETS["paper"].mass
    sol = solve_ivp(
        lambda t, v: [(F - mu * m * G * math.tanh(v[0] / eps) - 2 * c * v[0]) / m],
        (0, 10),
        [0.0],
        t_eval=res.t,
        rtol=1e-11,
        atol=1e-12,
        method="DOP853",
    )
    assert np.max(np.abs(res.channel("v")[0] - sol.y[0])) < 1e-7
    v_ss = (F - mu * m * G) / (2 * c)
    k = np.searchsorted(res.t, 2.0)
    linear = v_ss * (1 - math.exp(-2 * c * res.t[k] / m))
    assert res.channel("v")[0, k] == pytest.approx(linear, rel=5e-3)


def test_straight_command_drives_straight() -> None:
    res = embedded.run(straight_world(duration=20.0, force=3.0), "open")
    assert np.max(np.abs(res.channel("theta"))) < 1e-12
    assert np.max(np.abs(res.channel("y"))) < 1e-12
    assert res.channel("x")[0, -1] > 35.0


def test_robot_straddling_two_zones_gets_the_implied_yaw_torque() -> None:
    # Right wheel (y = -L) on mu 0.13 / c 0.39, left wheel on the default mu 0.10 / c 0.30.
    p = PRESETS["paper"]
    zones = np.array([[-100.0, 100.0, -100.0, 0.0, 0.13, 0.39]])
    surf0 = np.array([0.10, 0.30])
    bumps = np.zeros((0, 7))
    v = 1.5
    half_mg = 0.5 * p.mass * G
    out = _deriv(
        0.0,
        v,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        p.mass,
        p.inertia,
        p.half_track,
        half_mg,
        0.0,
        0.0,
        zones,
        surf0,
        bumps,
        0.01,
    )
    tanh = math.tanh(v / 0.01)
    f_r = 0.13 * half_mg * tanh + 0.39 * v
    f_l = 0.10 * half_mg * tanh + 0.30 * v
    assert out[4] == pytest.approx(-(f_r - f_l) * p.half_track / p.inertia, rel=1e-12)
    assert out[3] == pytest.approx(-(f_r + f_l) / p.mass, rel=1e-12)
    # and in a run the grippier right side turns the robot clockwise
    zone = [{"name": "grip", "x": [-10.0, 300.0], "y": [-5.0, 0.0], "mu": 0.13, "c": 0.39}]
    res = embedded.run(straight_world(duration=3.0, force=3.0, zones=zone), "open")
    assert res.channel("omega")[0, -1] < -0.01
    assert res.channel("theta")[0, -1] < -0.01


def test_bump_gradient_is_the_derivative_of_its_height() -> None:
    bumps = np.array([[-2.0, 2.0, 1 / math.sqrt(2), 1 / math.sqrt(2), 1.0, 0.015, 2.75]])
    rng = np.random.default_rng(0)
    h = 1e-6
    checked = 0
    for _ in range(400):
        x, y = rng.uniform(-2.3, -1.7), rng.uniform(1.7, 2.3)
        gx, gy = bump_gradient(x, y, bumps)
        if abs(gx) + abs(gy) == 0.0:
            continue
        nx = (bump_height(x + h, y, bumps) - bump_height(x - h, y, bumps)) / (2 * h)
        ny = (bump_height(x, y + h, bumps) - bump_height(x, y - h, bumps)) / (2 * h)
        assert gx == pytest.approx(float(nx), abs=1e-5)
        assert gy == pytest.approx(float(ny), abs=1e-5)
        checked += 1
    assert checked > 20
    # the bump protrudes 1.5 cm and is about 0.35 m wide at the base
    assert float(bump_height(-2.0, 2.0, bumps)) == pytest.approx(0.015, abs=1e-12)
    half_width = math.sqrt(1.0 - 0.985**2)
    assert 2 * half_width == pytest.approx(0.345, abs=0.001)


def test_uphill_costs_m_g_sin_beta() -> None:
    # A slope of constant gradient along the heading: the steady force balance gains m g sin(beta).
    p = PRESETS["paper"]
    half_mg = 0.5 * p.mass * G
    # A bump of huge radius approximates a local incline: gradient tan(beta) at perp = d.
    r, d = 1000.0, 10.0
    bumps = np.array([[0.0, -d, 0.0, 1.0, r, r, 1e6]])  # axis along y... robot moves along +x
    bumps[0, 2:4] = [0.0, 1.0]
    gx, gy = bump_gradient(0.0, 0.0, bumps)
    tan_b = abs(gx)
    out = _deriv(
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        p.mass,
        p.inertia,
        p.half_track,
        half_mg,
        0.0,
        0.0,
        np.zeros((0, 6)),
        np.array([0.0, 0.0]),
        bumps,
        0.01,
    )
    sin_b = tan_b / math.sqrt(1 + tan_b**2)
    assert abs(out[3]) == pytest.approx(G * sin_b, rel=1e-12)
