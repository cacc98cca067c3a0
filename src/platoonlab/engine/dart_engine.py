"""The DART engine: the scenario on DART's rigid-contact physics, the controllers in the loop.

DART (the Dynamic Animation and Robotics Toolkit, through ``dartpy``) is modern Gazebo's
default physics engine. The world comes from :func:`platoonlab.engine.dart_model.dart_world`.
As on MuJoCo, DART supplies only the plant (docs/model.md §10.6): at each control instant
t_k = k·T_c the pose and velocities of every robot are read from DART into a one-world
batch, the embedded engine's compiled control step runs on it
(:mod:`platoonlab.engine.control_step`), and the wheel joints hold the saturated wheel
torques while DART advances T_c in steps of ``timing.dt``.

Friction: Coulomb friction is the contacts' (a traction limit μN per wheel, μ the tile's);
the viscous term of docs/model.md §3.1 is the joint damping ``c·R²`` of each wheel, c from
the zone under the wheel, updated at each control instant. Beyond the 31 channels of
:data:`platoonlab.engine.layout.CHANNELS`, the result's ``extra`` holds the contact
diagnostics of :data:`platoonlab.engine.contact.EXTRA`.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine import batch as bt
from platoonlab.engine import law_guard
from platoonlab.engine.contact import (
    EXTRA,
    contact_result,
    disturbance_at,
    split_period,
    unsupported_features,
)
from platoonlab.engine.dart_model import RobotBody, dart_world
from platoonlab.engine.features import apply_payload
from platoonlab.engine.kernel import control_for
from platoonlab.engine.layout import OK, STATUS_CAUSE, STATUS_ROBOT
from platoonlab.engine.recording import zone_at
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.scenario.compile import CompiledScenario

_SETTLE_STEPS = 100


class DartWorld:
    """A scenario's DART world and its robots.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    cone : {"pyramid", "round"} or None
        The friction cone (:func:`platoonlab.engine.dart_model.dart_world`); None: the
        scenario's ``contact.cone``.
    settle : bool
        Let the robots settle on their contacts (wheels and planar motion held) before
        t = 0, so that a run starts at rest on the road.

    Attributes
    ----------
    world : CompiledScenario
        The scenario.
    sim : dartpy.simulation.World
        The DART world (time step ``timing.dt``).
    robots : list of RobotBody
        The robots' skeletons and handles, in scenario order.
    """

    def __init__(self, world: CompiledScenario, *, cone: str | None = None, settle: bool = True) -> None:
        self.world = world
        self.sim, self.robots = dart_world(world, cone)
        if settle:
            self.settle()

    def settle(self, steps: int = _SETTLE_STEPS) -> None:
        """Step with wheels and planar motion held until the contacts carry the weight.

        The x, y and yaw velocities and the wheel speeds are zeroed after every step;
        afterwards x and y are put back to the initial pose, all velocities zeroed and
        the time reset to 0.

        Parameters
        ----------
        steps : int
            DART steps of ``timing.dt`` to take (default 100: 0.1 s at 1 ms).
        """
        for rb in self.robots:
            for j in rb.wheels:
                j.setForce(0, 0.0)
        for _ in range(steps):
            self.sim.step(False)
            for rb in self.robots:
                v = rb.chassis.getLinearVelocity()
                w = rb.chassis.getAngularVelocity()
                v[0] = v[1] = 0.0
                w[2] = 0.0
                rb.root.setLinearVelocity(v)
                rb.root.setAngularVelocity(w)
                for j in rb.wheels:
                    j.setVelocity(0, 0.0)
        for r, rb in enumerate(self.robots):
            q = rb.root.getPositions()
            q[3], q[4] = (float(v) for v in self.world.state0[r, :2])
            rb.root.setPositions(q)
            rb.skeleton.setVelocities(np.zeros(rb.skeleton.getNumDofs()))
        self.sim.setTime(0.0)

    def pose(self, r: int) -> tuple[float, float, float, float, float, float, float, float]:
        """(x, y, yaw, v, ω, lateral velocity, pitch, z) of robot r.

        Parameters
        ----------
        r : int
            Robot index (0: the leader).

        Returns
        -------
        tuple of float
            As :meth:`platoonlab.engine.dart_model.RobotBody.pose`.
        """
        return self.robots[r].pose()

    def step(self, n: int) -> None:
        """Advance n DART steps with the joint forces and external forces held.

        Parameters
        ----------
        n : int
            Steps of ``timing.dt``.
        """
        sim = self.sim
        for _ in range(n):
            sim.step(False)


def _set_payload(rb: RobotBody, dm: float, dj: float) -> None:
    """Add dm (kg) and dj (kg·m², yaw) to the chassis body, as a payload event does."""
    rb.chassis_mass += dm
    rb.chassis_izz += dj
    inertia = rb.chassis.getInertia()
    mom = inertia.getMoment()
    mom[2, 2] = rb.chassis_izz
    inertia.setMass(rb.chassis_mass)
    inertia.setMoment(mom)
    rb.chassis.setInertia(inertia)


def run(world: CompiledScenario, controller: DynamicController | str, *, log: bool = True) -> RunResult:
    """Run one scenario with one controller on DART, with the shared control step.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    log : bool
        Kept for the engine interface; the DART engine always records the time series.
        The friction cone and the wheels' μ come from the scenario's ``[contact]`` table
        (docs/model.md §10.6, §10.7).

    Raises
    ------
    ScenarioError
        For a scenario feature the DART engine does not model, naming the field.
    SimulationDiverged
        When a robot's state becomes non-finite, exceeds ``limits.max_speed`` or
        ``limits.max_yaw_rate``, or strays more than ``limits.max_tracking_error`` from
        its reference; its ``result`` holds the samples before the divergence.
    """
    missing = unsupported_features(world)
    if missing:
        raise ScenarioError(
            f"engine dart: the scenario sets {', '.join(missing)}, which the DART engine does"
            " not model; run it with --engine embedded"
        )
    if isinstance(controller, str):
        controller = world.controller(controller)
    if not isinstance(controller, DynamicController):
        raise ScenarioError(f"not a controller: {controller!r}")
    dw = DartWorld(world)
    tm = world.scenario.timing
    n_ctrl, n_sub, Tc = tm.n_control, tm.substeps, tm.control_period
    R, K = world.n_robots, tm.n_control + 1
    b, feats = bt.pack([world], [controller], log=True)
    control = control_for(controller.law)
    st, rob, mem, arena, rec = b.state, b.robots, b.mem, b.arena, b.rec
    logs = rec.log[0]
    extra = {name: np.zeros((R, K)) for name in EXTRA}
    th_prev = world.state0[:, 2].copy()
    disturbed = bool(np.any(world.dist_p != 0.0))
    seed = np.uint64(world.scenario.seed)
    names = controller.state_names[: controller.state0.size]
    bump_window = float(arena.bump_window[0])

    def result(n: int) -> RunResult:
        return contact_result(world, controller.name, names, "dart", logs, extra, n, b.timing.k_steady,
                              bump_window)  # fmt: skip

    def wheels(r: int, tau_r: float, tau_l: float) -> None:
        dw.robots[r].wheels[0].setForce(0, tau_r)
        dw.robots[r].wheels[1].setForce(0, tau_l)

    for k in range(K):
        t = k * Tc
        for r in range(R):
            rb = dw.robots[r]
            x, y, yaw, v, om, vlat, pitch, zh = rb.pose()
            # Continuous heading, as the embedded engine integrates it.
            th = yaw
            if math.isfinite(yaw):
                th = yaw + 2.0 * math.pi * round((th_prev[r] - yaw) / (2.0 * math.pi))
                th_prev[r] = th
            st.x[r, 0], st.y[r, 0], st.theta[r, 0], st.v[r, 0], st.omega[r, 0] = x, y, th, v, om
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            extra["lateral_slip"][r, k] = vlat
            extra["wheel_slip_r"][r, k] = rb.wheels[0].getVelocity(0) * rw - (v + om * L)
            extra["wheel_slip_l"][r, k] = rb.wheels[1].getVelocity(0) * rw - (v - om * L)
            extra["pitch"][r, k] = math.degrees(pitch)
            extra["z"][r, k] = zh - rw
        with law_guard.guarded([controller], [world.names], rec.status, Tc):
            control(b, 0, 1, k, feats.sensing, feats.channel)
        if rec.status[0, STATUS_CAUSE] != OK:
            from platoonlab.engine.embedded import diverged_error

            cause = diverged_error(world, rec.status[0], Tc).cause
            err = SimulationDiverged(world.names[int(rec.status[0, STATUS_ROBOT])], k * Tc, cause)
            err.result = result(k)  # type: ignore[attr-defined]
            raise err
        if k == n_ctrl:
            break
        for r in range(R):
            rb = dw.robots[r]
            rb.wheels[0].setForce(0, float(mem.tq_r[r, 0]))
            rb.wheels[1].setForce(0, float(mem.tq_l[r, 0]))
            th = st.theta[r, 0]
            if disturbed:
                # m v' = F - d_v, J w' = tau - d_w: d_v against the heading, d_w about z, held.
                dv, dw_ = disturbance_at(world.dist_p[r], seed, r, k, t)
                com = rb.chassis.getLocalCOM()
                force = np.array([-dv * math.cos(th), -dv * math.sin(th), 0.0])
                rb.chassis.setExtForce(force, com, False, True)
                rb.chassis.setExtTorque(np.array([0.0, 0.0, -dw_]), False)
            # Viscous wheel friction c·R² from the zone under each wheel (docs/model.md §3.1).
            cth, sth = math.cos(th), math.sin(th)
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            for j, sgn in ((0, 1.0), (1, -1.0)):
                zi = zone_at(st.x[r, 0] + sgn * L * sth, st.y[r, 0] - sgn * L * cth, 0, arena)
                c = arena.zone_c[zi, 0] if zi >= 0 else arena.default_c[0]
                rb.wheels[j].setDampingCoefficient(0, float(c * rw * rw))
            if feats.payload is not None:
                m0, j0 = rob.mass[r, 0], rob.inertia[r, 0]
                apply_payload(feats.payload, 0, r, t, st, rob)
                if rob.mass[r, 0] != m0 or rob.inertia[r, 0] != j0:
                    _set_payload(rb, float(rob.mass[r, 0] - m0), float(rob.inertia[r, 0] - j0))
        split_period(b.loop, k, n_sub, wheels, dw.step, mem)
    law_guard.check_state_slots([controller], [world.names], b.ctrl.state)
    res = result(K)
    res.duration = tm.duration
    return res
