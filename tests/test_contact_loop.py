"""The contact engines' one period loop (engine/contact_loop.py) on a scripted plant, and the
metric sums the contact engines report (docs/model.md §9, §10.5, §10.6)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, straight_world, world_from

from platoonlab.engine.contact_loop import run_periods
from platoonlab.errors import SimulationDiverged
from platoonlab.metrics import acc_from_log
from platoonlab.scenario.compile import PLAT


class Scripted:
    """A plant whose robots roll at speed v along their start heading while spinning at ω
    about z (wheels at the rim speed v/R), recording every call the loop makes."""

    def __init__(self, world, v: float = 0.5, omega: float = 0.0, fault_at: int | None = None) -> None:
        self.world, self.v, self.omega, self.fault_at = world, v, omega, fault_at
        self.dt = world.scenario.timing.dt
        self.steps = 0
        self.torques: list[tuple] = []
        self.damping: list[tuple] = []
        self.pushes: list[tuple] = []
        self.payloads: list[tuple] = []
        self.advances: list[int] = []

    def read(self, r: int):  # noqa: ANN201
        t = self.steps * self.dt
        x0, y0, th0 = self.world.state0[r, :3]
        th = th0 + self.omega * t
        R = self.world.robots[r].wheel_radius
        s = self.v / R
        return (
            x0 + self.v * t * math.cos(th0),
            y0 + self.v * t * math.sin(th0),
            math.atan2(math.sin(th), math.cos(th)),
            self.v,
            self.omega,
            0.0,
            0.0,
            R,
            s,
            s,
        )

    def set_wheel_torques(self, r: int, tau_r: float, tau_l: float) -> None:
        self.torques.append((self.steps, r, tau_r, tau_l))

    def set_wheel_damping(self, r: int, side: int, damping: float) -> None:
        self.damping.append((self.steps, r, side, damping))

    def push(self, r: int, fx: float, fy: float, tz: float) -> None:
        self.pushes.append((self.steps, r, fx, fy, tz))

    def add_payload(self, r: int, dm: float, dj: float) -> None:
        self.payloads.append((self.steps, r, dm, dj))

    def advance(self, n: int) -> None:
        self.advances.append(n)
        self.steps += n

    def fault(self) -> str | None:
        return "scripted fault" if self.fault_at is not None and self.steps >= self.fault_at else None


def _run(world, **kwargs):  # noqa: ANN001, ANN003, ANN202
    plants = []

    def build(w):  # noqa: ANN001, ANN202
        plants.append(Scripted(w, **kwargs))
        return plants[0]

    return run_periods(world, "open", build, "scripted"), plants[0]


def test_the_loop_holds_the_step_torques_and_unwraps_the_heading() -> None:
    """A robot spinning at 20 rad/s: the read-back yaw wraps every 0.31 s, the logged heading is
    θ_0 + ω t; the slips are the scripted ones (rim speed v, so slip = ∓ωL), and the torques held
    after t_k are the ones the step logged at t_k."""
    world = straight_world(duration=0.5, force=3.0, torque=0.002)
    tm = world.scenario.timing
    res, plant = _run(world, v=0.5, omega=20.0)
    K = tm.n_control + 1
    assert plant.advances == [tm.substeps] * tm.n_control
    t = np.arange(K) * tm.control_period
    np.testing.assert_allclose(res.channel("theta")[0], world.state0[0, 2] + 20.0 * t, rtol=0, atol=1e-9)
    assert res.channel("theta")[0, -1] > 3 * math.pi  # unwrapped past ±π three times
    np.testing.assert_allclose(res.channel("x")[0], world.state0[0, 0] + 0.5 * t, rtol=0, atol=1e-12)
    L = world.robots[0].half_track
    np.testing.assert_allclose(res.extra["wheel_slip_r"][0], -20.0 * L, rtol=1e-9)
    np.testing.assert_allclose(res.extra["wheel_slip_l"][0], 20.0 * L, rtol=1e-9)
    assert not np.any(res.extra["z"]) and not np.any(res.extra["pitch"])
    held = np.array([(tr, tl) for _, _, tr, tl in plant.torques])
    assert [s for s, *_ in plant.torques] == [k * tm.substeps for k in range(tm.n_control)]
    assert np.array_equal(held[:, 0], res.channel("tau_r")[0, :-1])
    assert np.array_equal(held[:, 1], res.channel("tau_l")[0, :-1])
    assert held[0, 0] != held[0, 1]  # a yaw torque: the sides are told apart


def test_the_loop_damps_each_wheel_by_its_zone_and_holds_disturbance_and_payload() -> None:
    """Heading +x on y = 0: the right wheel (y = −L) lies on a zone of c = 0.9, the left on the
    default c = 0.3, so the hinges get c·R² of each (docs/model.md §3.1); d_v = 0.2 N against
    the heading and d_ω = 0.01 N·m are pushed every period; +1 kg at t = 0.2 s is added once."""
    zone = {"name": "right", "x": [-10.0, 300.0], "y": [-5.0, 0.0], "mu": 0.1, "c": 0.9}
    world = straight_world(
        duration=0.4,
        zones=[zone],
        c=0.3,
        disturbance={"force": 0.2, "torque": 0.01},
        platoon__payload_events=[{"robot": 0, "at": 0.2, "delta_mass": 1.0, "delta_inertia": 0.01}],
    )
    tm = world.scenario.timing
    _, plant = _run(world, v=0.5)
    R = world.robots[0].wheel_radius
    right = [d for _, _, side, d in plant.damping if side == 0]
    left = [d for _, _, side, d in plant.damping if side == 1]
    assert len(right) == len(left) == tm.n_control
    assert right == [0.9 * R * R] * tm.n_control
    assert left == [0.3 * R * R] * tm.n_control
    assert [p[2:] for p in plant.pushes] == [(-0.2, -0.0, -0.01)] * tm.n_control
    k_event = round(0.2 / tm.control_period)
    assert plant.payloads == [(k_event * tm.substeps, 0, pytest.approx(1.0), pytest.approx(0.01))]


def test_a_physics_fault_stops_the_run_with_the_samples_before_it() -> None:
    """A fault reported after the third period's steps: diverged at t_3, three samples kept."""
    world = straight_world(duration=0.5)
    tm = world.scenario.timing
    with pytest.raises(SimulationDiverged) as info:
        _run(world, fault_at=3 * tm.substeps)
    err = info.value
    assert err.cause == "scripted fault"
    assert err.time == pytest.approx(3 * tm.control_period)
    assert err.result.log.shape[1] == 3
    assert err.result.acc[0, 0] == 3.0  # the running sums hold the same three samples


@pytest.mark.parametrize(("engine", "needs"), [("mujoco_engine", "mujoco"), ("dart_engine", "dartpy")])
def test_contact_engines_report_the_running_sums_of_their_time_series(engine: str, needs: str) -> None:
    """The metric sums a contact engine reports are the control step's running sums (the embedded
    engine's accumulator), which equal the sums recomputed from its time series."""
    pytest.importorskip(needs)
    eng = pytest.importorskip(f"platoonlab.engine.{engine}")
    world = world_from(scenario_dict("soft-start", timing__duration=1.0, timing__steady_after=0.5))
    res = eng.run(world, "proposed")
    path = world.path
    acc = acc_from_log(
        res.log,
        gap=float(world.plat_p[PLAT["gap"]]),
        steady_from=50,
        zones=world.zones,
        bumps=world.bumps,
        bump_window=world.scenario.arena.bump_window,
        path_length=path.length if path.closed else None,
        headway=float(world.plat_p[PLAT["headway"]]),
    )
    assert res.acc.shape == acc.shape
    np.testing.assert_allclose(res.acc, acc, rtol=1e-12, atol=1e-15)
    assert np.all(res.acc[:, 0] == res.log.shape[1])
