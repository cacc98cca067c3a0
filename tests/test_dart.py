"""The DART engine on real dartpy: closed-form contact checks, the paper scenario, determinism."""

from __future__ import annotations

import copy
import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest

dartpy = pytest.importorskip("dartpy")

from platoonlab.engine import get_engine  # noqa: E402
from platoonlab.engine.dart_engine import DartWorld, run  # noqa: E402
from platoonlab.engine.mjcf import CASTER_ARM, CASTER_LOAD, COM_HEIGHT, WHEEL_ARMATURE, WHEEL_MASS  # noqa: E402
from platoonlab.errors import ScenarioError, SimulationDiverged  # noqa: E402
from platoonlab.metrics import summarize  # noqa: E402
from platoonlab.scenario.builtins import BUILTINS  # noqa: E402
from platoonlab.scenario.compile import compile_scenario  # noqa: E402
from platoonlab.scenario.load import builtin, validate  # noqa: E402


def _world(name: str = "paper", **changes):
    """A built-in scenario with top-level sections updated (a dict per section)."""
    data = copy.deepcopy(BUILTINS[name][0]())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    return compile_scenario(validate(data))


def _straight_world(zones=(), bumps=(), duration=10.0, heading=0.0):
    c, s = math.cos(heading), math.sin(heading)
    return _world(
        path={
            "kind": "points",
            "points": [[-5.0 * c, -5.0 * s], [30.0 * c, 30.0 * s]],
            "closed": False,
            "spacing": 0.05,
        },
        platoon={"n_robots": 1, "start_s": 2.0, "speed": 0.5},
        arena={"zones": list(zones), "bumps": list(bumps)},
        timing={"duration": duration},
    )


def _drive(dw: DartWorld, tau: float, c: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Speed and right-wheel slip every 10 steps under equal held torques and damping c·R²."""
    rb = dw.robots[0]
    R = dw.world.robots[0].wheel_radius
    for j in rb.wheels:
        j.setForce(0, tau)
        j.setDampingCoefficient(0, c * R * R)
    v, slip = [], []
    for _ in range(steps // 10):
        dw.step(10)
        vk = rb.pose()[3]
        v.append(vk)
        slip.append(rb.wheels[0].getVelocity(0) * R - vk)
    return np.array(v), np.array(slip)


def _paper_robot():
    p = compile_scenario(builtin("paper")).robots[0]
    spin = 0.5 * WHEEL_MASS * p.wheel_radius**2 + WHEEL_ARMATURE
    m_eff = p.mass + 2 * spin / p.wheel_radius**2  # wheels' spin inertia seen at the rim
    h = p.wheel_radius + COM_HEIGHT * (p.mass - 2 * WHEEL_MASS) / p.mass  # COM height above the road
    return p, spin, m_eff, h


def test_equal_torques_roll_at_rim_speed_as_newton_predicts():
    # Rolling, (m + 2I/R²) v' = 2τ/R - 2c·v: v = v∞(1 - exp(-t/T)), v∞ = τ/(R c), T = m_eff/(2c).
    # Measured: within 0.25 % over 2 s, slip at the rim 1e-8 m/s.
    p, _, m_eff, _ = _paper_robot()
    tau, c = 0.01, 0.3
    v, slip = _drive(DartWorld(_straight_world()), tau, c, 2000)
    t = np.arange(1, v.size + 1) * 0.01
    pred = tau / (p.wheel_radius * c) * (1.0 - np.exp(-t * 2 * c / m_eff))
    assert np.max(np.abs(v - pred) / pred) < 0.005
    assert np.abs(slip).max() < 1e-5


def _traction_threshold(mu: float) -> float:
    """Wheel torque at which rolling needs μ·N_w, N_w lightened by the pitch moments of a and I·α."""
    p, spin, m_eff, h = _paper_robot()
    g, R = 9.81, p.wheel_radius
    lighter = mu * (p.mass * h + 2 * spin / R) / CASTER_ARM
    return mu * p.mass * g * (1 - CASTER_LOAD) * R * m_eff / (2 * (p.mass + lighter))


def test_traction_limit_where_mu_n_r_predicts():
    # τ* = μ N_w R / 2 with N_w the wheels' share of the weight less the load moved to the
    # caster by the acceleration and the wheels' spin-up: 0.0278 N·m at μ 0.1 (measured
    # switch between 0.027 and 0.028).
    tau_star = _traction_threshold(0.1)
    assert 0.027 < tau_star < 0.029
    _, slip_below = _drive(DartWorld(_straight_world()), 0.95 * tau_star, 0.0, 500)
    _, slip_above = _drive(DartWorld(_straight_world()), 1.05 * tau_star, 0.0, 500)
    assert abs(slip_below[-1]) < 1e-4
    assert slip_above[-1] > 0.005


def _slip_acceleration(
    cone: str = "pyramid", heading: float = 0.0, mu: float | None = None, tau: float = 0.1
) -> float:
    zones = [] if mu is None else [{"name": "Z", "x": [-40, 40], "y": [-40, 40], "mu": mu, "c": 0.3}]
    dw = DartWorld(_straight_world(zones=zones, heading=heading), cone=cone)
    rb = dw.robots[0]
    for j in rb.wheels:
        j.setForce(0, tau)
    dw.step(100)
    v0 = rb.pose()[3]
    dw.step(500)
    return (rb.pose()[3] - v0) / 0.5


def test_slipping_wheels_accelerate_at_mu_n_over_m_and_scale_with_the_zone_mu():
    # Spinning wheels (τ = 0.1 N·m, 4x the limit) push with μ N_w: a = μ N_w/m, N_w from
    # the pitch balance N_w (arm + μ (h - R)) = m g (1 - caster load) arm - 2τ.
    # Measured 0.830 m/s² (pyramid) against 0.827 predicted; the μ 0.13 zone 1.300x.
    p, _, _, h = _paper_robot()
    tau, R, g = 0.1, p.wheel_radius, 9.81

    def pred(mu: float) -> float:
        n_w = (p.mass * g * (1 - CASTER_LOAD) * CASTER_ARM - 2 * tau) / (CASTER_ARM + mu * (h - R))
        return mu * n_w / p.mass

    a10, a13 = _slip_acceleration(mu=0.1), _slip_acceleration(mu=0.13)
    assert a10 == pytest.approx(pred(0.1), rel=0.01)
    assert a13 == pytest.approx(pred(0.13), rel=0.01)
    assert a13 / a10 == pytest.approx(1.3, rel=0.01)


def test_pyramid_cone_grips_sqrt2_more_at_45_degrees_round_cone_does_not():
    # DART's default boxed LCP bounds each of two world-aligned friction directions by μN:
    # at a 45° heading the slip acceleration is √2 higher (measured 1.414x). FBF's round
    # cone gives the same at any heading (measured equal to 1e-4, 13-16x slower).
    pyr = _slip_acceleration("pyramid", math.pi / 4) / _slip_acceleration("pyramid")
    rnd = _slip_acceleration("round", math.pi / 4) / _slip_acceleration("round")
    assert pyr == pytest.approx(math.sqrt(2.0), rel=0.01)
    assert rnd == pytest.approx(1.0, abs=1e-3)


def test_bump_lifts_the_axle_by_its_height():
    # A 15 mm bump across the path: the axle rises 14.99 mm as the wheels cross it.
    bump = {"center": [4.0, 0.0], "axis": [0.0, 1.0], "radius": 1.0, "height": 0.015, "length": 3.0}
    res = run(_straight_world(bumps=[bump], duration=16.0), "proposed")
    z, x = res.extra["z"][0], res.channel("x")[0]
    assert z.max() == pytest.approx(0.015, abs=5e-4)
    assert abs(x[z.argmax()] - 4.0) < 0.2
    assert np.abs(z[x < 2.0]).max() < 1e-4  # flat road before it


def test_paper_short_step_start_is_grip_limited_on_dart():
    # As on MuJoCo (docs/model.md §10.5): the first command asks ~8x the grip, DART
    # accelerates at < μg with the wheels spinning; both laws then lose robot1 (measured:
    # standard at 9.52 s, proposed at 7.20 s), the samples before it kept.
    w = compile_scenario(builtin("paper-short"))
    first = run(_world(timing={"duration": 0.02, "steady_after": 0.01}), "proposed")
    mu_g = 0.10 * w.scenario.arena.gravity
    assert (first.channel("v")[:, 1] / w.scenario.timing.control_period < 1.05 * mu_g).all()
    assert (first.extra["wheel_slip_r"][:, 1] > 0.1).all()
    with pytest.raises(SimulationDiverged) as info:
        run(w, "proposed")
    err = info.value
    assert err.robot == "robot1" and 5.0 < err.time < 10.0 and err.cause
    assert err.result.engine == "dart" and err.result.log.shape[1] == round(err.time / 0.01)


def test_soft_start_rms_of_the_same_order_as_the_embedded_engine():
    # Once the references respect the grip (soft-start, 10 s) both laws complete on DART;
    # measured DART/embedded RMS x, y ratios 0.45-1.09 (DART's y smaller: no Coulomb drag).
    w = _world("soft-start", timing={"duration": 10.0})
    for law in ("standard", "proposed"):
        emb = summarize(get_engine("embedded")(w, law))
        drt = summarize(get_engine("dart")(w, law))
        for re_, rd in zip(emb["robots"], drt["robots"], strict=True):
            for key in ("rms_x", "rms_y"):
                assert re_[key] / 3 < rd[key] < 3 * re_[key], (law, re_["name"], key)


_RUN = """
import hashlib, sys
from platoonlab.engine import get_engine
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.load import builtin, validate
data = builtin("soft-start").model_dump(mode="json")
data["timing"].update(duration=2.0, steady_after=1.0)
res = get_engine("dart")(compile_scenario(validate(data)), "proposed")
h = hashlib.sha256(res.log.tobytes())
for k in sorted(res.extra):
    h.update(res.extra[k].tobytes())
print(h.hexdigest())
"""


def test_bit_identical_across_processes():
    digests = {
        subprocess.run(
            [sys.executable, "-c", _RUN], capture_output=True, text=True, check=True, timeout=300
        ).stdout.strip()
        for _ in range(2)
    }
    assert len(digests) == 1 and len(next(iter(digests))) == 64
    w = _world("soft-start", timing={"duration": 2.0, "steady_after": 1.0})
    res = run(w, "proposed")
    h = hashlib.sha256(res.log.tobytes())
    for k in sorted(res.extra):
        h.update(res.extra[k].tobytes())
    assert digests == {h.hexdigest()}  # and the same in this process


def test_constant_disturbance_force_lowers_the_open_loop_speed_by_d_over_2c():
    # No Coulomb drag on contact physics: steady v = (F - d) / (2c) with the c·R² damping.
    def steady_speed(d: float) -> float:
        w = _world(
            path={"kind": "points", "points": [[-5.0, 0.0], [60.0, 0.0]], "closed": False, "spacing": 0.05},
            platoon={"n_robots": 1, "start_s": 2.0},
            arena={"zones": [], "bumps": []},
            timing={"duration": 15.0},
            disturbance={"force": d},
            limits={"max_tracking_error": 1e6},
            controllers={"open": {"type": "constant", "force": 0.6}},
        )
        return float(run(w, "open").channel("v")[0, -1])

    free, pushed = steady_speed(0.0), steady_speed(0.3)
    assert free == pytest.approx(0.6 / (2 * 0.3), rel=0.02)
    assert free - pushed == pytest.approx(0.3 / (2 * 0.3), rel=0.02)


def test_payload_event_changes_the_chassis_mass_on_dart():
    # +1 kg at t = 1 s: the steady speed F/(2c) stays (no Coulomb drag), the rise (time
    # constant m_eff/(2c)) slows down.
    def speeds(events: list) -> np.ndarray:
        w = _world(
            path={"kind": "points", "points": [[-5.0, 0.0], [60.0, 0.0]], "closed": False, "spacing": 0.05},
            platoon={"n_robots": 1, "start_s": 2.0, "payload_events": events},
            arena={"zones": [], "bumps": []},
            timing={"duration": 20.0},
            limits={"max_tracking_error": 1e6},
            controllers={"open": {"type": "constant", "force": 0.6}},
        )
        return run(w, "open").channel("v")[0]

    light = speeds([])
    heavy = speeds([{"robot": "all", "at": 1.0, "delta_mass": 1.0, "delta_inertia": 0.01}])
    assert light[:100] == pytest.approx(heavy[:100], abs=1e-12)  # identical before the event
    assert heavy[300] < light[300] - 0.02
    assert heavy[-1] == pytest.approx(light[-1], rel=0.03)


@pytest.mark.parametrize(
    ("name", "field"),
    [
        ("slope", "arena.ramps"),
        ("wet-patch", "arena.wet_patches"),
        ("lugre", "arena.friction_model"),
        ("rough-road", "arena.rough"),
    ],
)
def test_features_the_dart_engine_does_not_model_are_refused_in_one_line(name: str, field: str) -> None:
    with pytest.raises(ScenarioError, match="engine dart: the scenario sets .* --engine embedded") as info:
        get_engine("dart")(compile_scenario(builtin(name)), "proposed")
    assert field in str(info.value) and "\n" not in str(info.value)


def test_unknown_cone_is_refused():
    with pytest.raises(ScenarioError, match="friction cone 'elliptic' unknown"):
        DartWorld(_straight_world(), cone="elliptic")


def test_pl_run_on_dart():
    import platoonlab as pl

    data = builtin("soft-start").model_dump(mode="json")
    data["timing"].update(duration=1.0, steady_after=0.5)
    res = pl.run(data, ["proposed"], engine="dart")
    assert res.engine == "dart" and not res.diverged
    assert res.runs["proposed"].engine == "dart"


def test_cli_run_on_dart_writes_a_run_folder(tmp_path):
    import json

    from platoonlab.scenario import to_toml

    data = builtin("soft-start").model_dump(mode="json")
    data["timing"].update(duration=1.0, steady_after=0.5)
    toml = tmp_path / "short.toml"
    toml.write_text(to_toml(validate(data)))
    out = tmp_path / "dart"
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            "from platoonlab.cli import main; main()",
            "run",
            str(toml),
            "--engine",
            "dart",
            "--no-figures",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    # The files of an embedded run of paper-short with --no-figures, as measured.
    assert sorted(f.name for f in out.iterdir() if not f.name.startswith(".")) == [
        "bumps.csv",
        "bumps_summary.csv",
        "claims.csv",
        "metrics.json",
        "scenario.toml",
        "sensitivity.csv",
        "sliding.csv",
        "summary.csv",
        "table1_tracking.csv",
        "table2_gap.csv",
        "timeseries.parquet",
        "zones.csv",
        "zones_summary.csv",
    ]
    assert json.loads((out / "metrics.json").read_text())["engine"] == "dart"
