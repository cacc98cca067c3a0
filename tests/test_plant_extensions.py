"""Optional plant features against closed-form steady states (open-loop constant force).

With the ``constant`` law F = 3 N (or 4 N), τ = 0 on a straight line, a robot of mass m
reaches the speed where the held force balances friction and gravity:
``F = 2 μ N + m g sin β + 2 c v`` with N = (m g / 2) cos β per wheel (docs/model.md §3.1, §4.1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, straight_world, world_from
from scipy.optimize import brentq

from platoonlab.engine import embedded
from platoonlab.model.friction import lugre_advance, lugre_force, stribeck_friction, wheel_friction
from platoonlab.model.terrain import rough_components, rough_height, terrain_gradient

M, G, MU = 1.64, 9.81, 0.1
NO_BUMPS = np.zeros((0, 7))
NO_ROUGH = np.zeros((0, 4))


def _speed(world, t: float | None = None) -> float:
    res = embedded.run(world, "open")
    v = res.channel("v")[0]
    return float(v[-1] if t is None else v[int(round(t / 0.01))])


@pytest.mark.parametrize(("angle", "direction"), [(3.0, [1.0, 0.0]), (2.0, [-1.0, 0.0])])
def test_constant_slope_steady_speed(angle: float, direction: list[float]) -> None:
    """v_ss = (F − μ m g cos β ∓ m g sin β) / (2c): uphill slows, downhill speeds up."""
    w = straight_world(duration=40.0, arena__slopes=[{"angle_deg": angle, "direction": direction}])
    b = math.radians(angle)
    sign = 1.0 if direction[0] > 0 else -1.0
    want = (3.0 - MU * M * G * math.cos(b) - sign * M * G * math.sin(b)) / (2 * 0.3)
    assert _speed(w) == pytest.approx(want, abs=1e-5)
    flat = (3.0 - MU * M * G) / 0.6
    assert (_speed(w) < flat) == (sign > 0)


def test_ramp_gradient_and_continuous_height() -> None:
    """A ramp compiles to up and down slopes; integrating ∇h gives 0 → height → 0."""
    ramp = {
        "center": [20.0, 0.0],
        "direction": [1.0, 0.0],
        "angle_deg": 4.0,
        "height": 0.3,
        "top_length": 2.0,
        "width": 3.0,
    }
    w = straight_world(duration=1.0, arena__ramps=[ramp])
    tb = math.tan(math.radians(4.0))
    run = 0.3 / tb
    assert w.slopes.shape == (2, 8)
    xs = np.linspace(0.0, 40.0, 40_001)
    mid = 0.5 * (xs[1:] + xs[:-1])
    gx = np.array([terrain_gradient(x, 0.0, NO_BUMPS, w.slopes, NO_ROUGH)[0] for x in mid])
    h = np.concatenate([[0.0], np.cumsum(gx * np.diff(xs))])  # midpoint rule, dx = 1 mm
    top = (xs > 20.0 - 0.9) & (xs < 20.0 + 0.9)
    assert np.allclose(h[top], 0.3, atol=1e-4)
    assert abs(h[-1]) < 1e-4
    assert gx[np.searchsorted(mid, 20.0 - 1.0 - run / 2)] == pytest.approx(tb)
    assert gx[np.searchsorted(mid, 20.0 + 1.0 + run / 2)] == pytest.approx(-tb)
    # off the ramp's width: flat
    assert terrain_gradient(20.0 - 1.0 - run / 2, 1.6, NO_BUMPS, w.slopes, NO_ROUGH) == (0.0, 0.0)


def test_rough_road_gradient_is_the_analytic_derivative() -> None:
    rough = rough_components(0.01, (0.5, 3.0), 12, seed=4)
    assert np.sqrt(np.mean(rough_height(np.linspace(0, 500, 200_001), 0.3, rough) ** 2)) == (
        pytest.approx(0.01, rel=0.2)
    )
    for x, y in [(0.3, -1.2), (5.0, 2.0), (-7.5, 0.1)]:
        gx, gy = terrain_gradient(x, y, NO_BUMPS, np.zeros((0, 8)), rough)
        h = 1e-6
        fx = (rough_height(x + h, y, rough) - rough_height(x - h, y, rough)) / (2 * h)
        fy = (rough_height(x, y + h, rough) - rough_height(x, y - h, rough)) / (2 * h)
        assert (gx, gy) == pytest.approx((float(fx), float(fy)), rel=1e-6, abs=1e-9)
    assert not np.array_equal(rough, rough_components(0.01, (0.5, 3.0), 12, seed=5))


def test_rough_road_changes_the_run_and_is_seeded() -> None:
    def v_end(seed: int) -> float:
        return _speed(straight_world(duration=5.0, arena__rough={"amplitude": 0.01, "seed": seed}))

    flat = _speed(straight_world(duration=5.0))
    assert v_end(1) == v_end(1)
    assert len({v_end(1), v_end(2), flat}) == 3


@pytest.mark.parametrize("trigger", [{"at": 15.0}, {"region": {"x": [6.0, 7.0], "y": [-1.0, 1.0]}}])
def test_payload_step_shifts_the_steady_speed(trigger: dict) -> None:
    """+0.5 kg: v_ss goes from (F − μ m g)/(2c) to (F − μ (m + 0.5) g)/(2c)."""
    ev = {"robot": 0, "delta_mass": 0.5, "delta_inertia": 0.01} | trigger
    w = straight_world(duration=30.0, c=1.0, platoon__payload_events=[ev])
    before = (3.0 - MU * M * G) / 2.0
    after = (3.0 - MU * (M + 0.5) * G) / 2.0
    res = embedded.run(w, "open")
    v, x = res.channel("v")[0], res.channel("x")[0]
    assert v[-1] == pytest.approx(after, abs=1e-6)
    if "at" in trigger:
        assert v[1499] == pytest.approx(before, abs=1e-5)  # t = 14.99 s, before the event
    else:
        k = int(np.argmax(x >= 6.0))  # the first sample inside the region
        assert v[k] > after + 0.2  # still light when it enters: F − friction accelerated it


def test_payload_drop_and_invalid_mass() -> None:
    w = straight_world(duration=20.0, c=1.0, platoon__payload_events=[{"at": 1.0, "delta_mass": -0.64}])
    assert _speed(w) == pytest.approx((3.0 - MU * 1.0 * G) / 2.0, abs=1e-6)
    from platoonlab.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"platoon\.payload_events\.0\.delta_mass"):
        straight_world(platoon__payload_events=[{"at": 1.0, "delta_mass": -2.0}])


def test_tyre_wear_reaches_its_floor() -> None:
    """μ and c scale by max(floor, 1 − rate·distance): at the floor v = (F − f μ m g)/(2 f c)."""
    wear = {"mu_rate": 0.05, "c_rate": 0.05, "floor": 0.5}
    w = straight_world(duration=40.0, c=1.0, arena__wear=wear)
    res = embedded.run(w, "open")
    assert res.channel("x")[0, -1] > 40.0  # well past the 10 m it takes to reach the floor
    assert res.channel("v")[0, -1] == pytest.approx((3.0 - 0.5 * MU * M * G) / (2 * 0.5), abs=1e-5)


def test_wet_patch_ramps_in_time() -> None:
    wet = {
        "x": [-1.0, 300.0],
        "y": [-5.0, 5.0],
        "mu_scale": 0.5,
        "c_scale": 0.8,
        "t_start": 2.0,
        "t_end": 10.0,
    }
    w = straight_world(duration=30.0, c=1.0, arena__wet_patches=[wet])
    res = embedded.run(w, "open")
    v = res.channel("v")[0]
    assert v[199] == pytest.approx(_speed(straight_world(duration=1.99, c=1.0)), abs=1e-12)
    assert v[-1] == pytest.approx((3.0 - 0.5 * MU * M * G) / (2 * 0.8), abs=1e-5)


def test_stribeck_reduces_to_coulomb_viscous_bit_for_bit() -> None:
    base = scenario_dict("paper-short", timing__duration=2.0, timing__steady_after=0.5)
    strib = scenario_dict(
        "paper-short",
        timing__duration=2.0,
        timing__steady_after=0.5,
        arena__friction_model="stribeck",
        arena__stribeck={"static_ratio": 1.0, "speed": 0.1},
    )
    a = embedded.run(world_from(base), "proposed")
    b = embedded.run(world_from(strib), "proposed")
    assert np.array_equal(a.log, b.log)
    for v in (-0.3, 0.0, 0.004, 0.5):
        assert stribeck_friction(v, 0.1, 0.1, 0.1, 0.3, 8.0, 0.01) == wheel_friction(v, 0.1, 0.3, 8.0, 0.01)


def _stribeck_root(force: float, mu_c: float, mu_s: float, vs: float, c: float) -> float:
    n = M * G / 2
    return brentq(
        lambda v: (mu_c + (mu_s - mu_c) * math.exp(-((v / vs) ** 2))) * n + c * v - force / 2,
        1e-3,
        10.0,
        xtol=1e-14,
    )


@pytest.mark.parametrize("model", ["stribeck", "lugre"])
def test_stribeck_and_lugre_steady_speed(model: str) -> None:
    """Both settle where (μ_c + (μ_s − μ_c) e^{−(v/v_s)²}) N + c v = F/2 (LuGre: ż = 0)."""
    w = straight_world(
        duration=40.0,
        force=4.0,
        c=1.0,
        arena__friction_model=model,
        arena__stribeck={"static_ratio": 2.0, "speed": 1.0},
    )
    want = _stribeck_root(4.0, MU, 2 * MU, 1.0, 1.0)
    assert 0.5 < want < 1.5
    assert _speed(w) == pytest.approx(want, abs=1e-6)


def test_lugre_steady_sliding_force_is_the_stribeck_curve() -> None:
    fc, fs, vs, s0, s1, c = 0.8, 1.2, 0.1, 1e4, 100.0, 0.3
    for v in (0.05, 0.1, 0.3, 2.0, -0.2):
        z = 0.0
        for _ in range(200):
            z = lugre_advance(z, v, fc, fs, vs, s0, 1e-3)
        strib = stribeck_friction(v, fc, fs, vs, c, 1.0, 1e-9)
        assert lugre_force(v, z, fc, fs, vs, s0, s1, c) == pytest.approx(strib, rel=1e-12)
