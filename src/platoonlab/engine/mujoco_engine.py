"""The MuJoCo engine: the scenario on contact physics, the controllers in the loop.

The model comes from :func:`platoonlab.engine.mjcf.build_mjcf`. MuJoCo supplies only the
plant: at each control instant t_k = k·T_c the pose and body velocities of every robot
are read from MuJoCo into a one-world batch, the embedded engine's compiled control step
runs on it (:mod:`platoonlab.engine.control_step`: sensing, Algorithm 1, the kinematic
and dynamic laws, saturated wheel torques, the time series), and the ``<motor>``
actuators hold the wheel torques while MuJoCo advances T_c.

Friction: Coulomb friction is the contacts' (a traction limit, not a drag); the
viscous term of docs/model.md §3.1 is the hinge damping ``c·R²`` of each wheel, with c from the
zone under the wheel, updated at each control instant, so that the ground force is
``c·φ̇R`` (= c·v_j while the wheel rolls).

Beyond the 31 channels of :data:`platoonlab.engine.layout.CHANNELS`, the result's
``extra`` holds what only contact physics shows, as (R, K) arrays: ``lateral_slip``
(body-frame lateral velocity, m/s), ``wheel_slip_r``/``wheel_slip_l`` (rim speed φ̇R
minus the ground speed of the wheel centre along the heading, m/s), ``pitch`` (deg)
and ``z`` (axle height above the road, m).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine import batch as bt
from platoonlab.engine import law_guard
from platoonlab.engine.contact import EXTRA, disturbance_at, split_period, unsupported_features
from platoonlab.engine.features import apply_payload
from platoonlab.engine.kernel import control_for
from platoonlab.engine.layout import OK, STATUS_CAUSE, STATUS_ROBOT
from platoonlab.engine.mjcf import build_mjcf
from platoonlab.engine.recording import zone_at
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.metrics.tracking import acc_from_log
from platoonlab.scenario.compile import PLAT, CompiledScenario

_SETTLE_STEPS = 600


class MujocoWorld:
    """A scenario's MuJoCo model and data with the addresses the engine reads.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    settle : bool
        Let the robots settle on their contacts (wheels and planar motion held) before
        t = 0, so that a run starts at rest rather than from the drop onto the road.

    Attributes
    ----------
    world : CompiledScenario
        The scenario.
    xml : str
        Its MJCF model (:func:`platoonlab.engine.mjcf.build_mjcf`).
    model, data : mujoco.MjModel, mujoco.MjData
        The compiled model and its simulation state.
    qadr, vadr : ndarray of int
        Free-joint qpos / qvel addresses of each robot's chassis.
    wheel_qadr, wheel_dof : ndarray of int, shape (R, 2)
        Right and left hinge qpos / dof addresses.
    act : ndarray of int, shape (R, 2)
        Right and left actuator indices.
    body : ndarray of int, shape (R,)
        Body id of each robot's chassis (where disturbances are applied).
    """

    def __init__(self, world: CompiledScenario, *, settle: bool = True) -> None:
        self.world = world
        self.xml = build_mjcf(world)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:  # pragma: no cover - a generator bug, not user input
            raise ScenarioError(f"arena: the generated MuJoCo model does not load: {exc}") from None
        self.data = mujoco.MjData(self.model)
        m = self.model
        R = world.n_robots

        def jid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

        self.qadr = np.array([m.jnt_qposadr[jid(f"{n}_root")] for n in world.names])
        self.vadr = np.array([m.jnt_dofadr[jid(f"{n}_root")] for n in world.names])
        self.wheel_qadr = np.zeros((R, 2), dtype=int)
        self.wheel_dof = np.zeros((R, 2), dtype=int)
        self.act = np.zeros((R, 2), dtype=int)
        self.body = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in world.names])
        for r, n in enumerate(world.names):
            for j, side in enumerate(("r", "l")):
                h = jid(f"{n}_hinge_{side}")
                self.wheel_qadr[r, j] = m.jnt_qposadr[h]
                self.wheel_dof[r, j] = m.jnt_dofadr[h]
                self.act[r, j] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{n}_motor_{side}")
        if settle:
            self.settle()

    def settle(self, steps: int = _SETTLE_STEPS) -> None:
        """Step with wheels and planar motion held until the contacts carry the weight.

        The x, y and yaw velocities and the wheel speeds are zeroed after every step, so
        the robots only sink onto their wheels and caster; afterwards x and y are put
        back to the initial pose, all velocities zeroed and the time reset to 0.

        Parameters
        ----------
        steps : int
            MuJoCo steps of ``timing.dt`` to take (default 600: 0.6 s at 1 ms).
        """
        m, d = self.model, self.data
        d.ctrl[:] = 0.0
        wd = self.wheel_dof.reshape(-1)
        for _ in range(steps):
            mujoco.mj_step(m, d)
            for a in self.vadr:
                d.qvel[a] = 0.0
                d.qvel[a + 1] = 0.0
                d.qvel[a + 5] = 0.0
            d.qvel[wd] = 0.0
        for r, a in enumerate(self.qadr):
            x, y, th = self.world.state0[r, :3]
            d.qpos[a] = x
            d.qpos[a + 1] = y
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)

    def pose(self, r: int) -> tuple[float, float, float, float, float, float, float, float]:
        """(x, y, yaw, v, ω, lateral velocity, pitch, z) of robot r (world yaw rate ω).

        Parameters
        ----------
        r : int
            Robot index (0: the leader).

        Returns
        -------
        tuple of float
            Position x, y of the axle centre (m); yaw (rad, in (−π, π]); forward speed
            v and lateral velocity (m/s): the world velocity along and across the
            heading; yaw rate ω about world z (rad/s); pitch (rad, positive nose
            down); z, the height of the axle centre above z = 0 (m).
        """
        q = self.data.qpos
        u = self.data.qvel
        a = self.qadr[r]
        b = self.vadr[r]
        qw, qx, qy, qz = q[a + 3], q[a + 4], q[a + 5], q[a + 6]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx))))
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = u[b], u[b + 1]
        # Free joint: angular velocity in the body frame; world z row of the rotation.
        wz = (2.0 * (qx * qz - qw * qy) * u[b + 3] + 2.0 * (qy * qz + qw * qx) * u[b + 4]
              + (1.0 - 2.0 * (qx * qx + qy * qy)) * u[b + 5])  # fmt: skip
        return q[a], q[a + 1], yaw, c * vx + s * vy, wz, -s * vx + c * vy, pitch, q[a + 2]


def run(
    world: CompiledScenario, controller: DynamicController | str, *, log: bool = True
) -> RunResult:
    """Run one scenario with one controller on MuJoCo, with the shared control step.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    log : bool
        Kept for the engine interface; the MuJoCo engine always records the time series
        (its metrics are computed from it by :func:`platoonlab.metrics.tracking.acc_from_log`).

    Raises
    ------
    SimulationDiverged
        When a robot's state becomes non-finite, exceeds ``limits.max_speed`` or
        ``limits.max_yaw_rate``, or strays more than ``limits.max_tracking_error`` from
        its reference; its ``result`` holds the samples before the divergence.
    """
    missing = unsupported_features(world)
    if missing:
        raise ScenarioError(
            f"engine mujoco: the scenario sets {', '.join(missing)}, which the MuJoCo engine does"
            " not model; run it with --engine embedded"
        )
    if isinstance(controller, str):
        controller = world.controller(controller)
    if not isinstance(controller, DynamicController):
        raise ScenarioError(f"not a controller: {controller!r}")
    mw = MujocoWorld(world)
    m, d = mw.model, mw.data
    tm = world.scenario.timing
    n_ctrl, n_sub, Tc = tm.n_control, tm.substeps, tm.control_period
    R, K = world.n_robots, tm.n_control + 1
    b, feats = bt.pack([world], [controller], log=True)
    control = control_for(controller.law)
    st, rob, mem, arena, rec = b.state, b.robots, b.mem, b.arena, b.rec
    logs = rec.log[0]
    extra = {name: np.zeros((R, K)) for name in EXTRA}
    th_prev = world.state0[:, 2].copy()
    wdof, act, body = mw.wheel_dof, mw.act, mw.body
    dof_damping, ctrl, qvel, xfrc = m.dof_damping, d.ctrl, d.qvel, d.xfrc_applied
    disturbed = bool(np.any(world.dist_p != 0.0))
    seed = np.uint64(world.scenario.seed)
    gap = float(world.plat_p[PLAT["gap"]])
    path = world.path

    def result(n: int) -> RunResult:
        lg = logs[:, :n]
        acc = acc_from_log(
            lg, gap=gap, steady_from=b.timing.k_steady, zones=world.zones, bumps=world.bumps,
            bump_window=float(arena.bump_window[0]), path_length=path.length if path.closed else None,
            headway=float(world.plat_p[PLAT["headway"]]),
        )  # fmt: skip
        return RunResult(
            scenario=world.scenario.name, controller=controller.name, engine="mujoco",
            robots=list(world.names), t=np.arange(n) * Tc, log=lg, acc=acc,
            zone_names=list(world.zone_names), n_bumps=world.bumps.shape[0],
            state_names=controller.state_names[: controller.state0.size], gap=gap,
            duration=(n - 1) * Tc, extra={key: a[:, :n] for key, a in extra.items()},
        )  # fmt: skip

    def diverged(r: int, k: int, cause: str) -> SimulationDiverged:
        err = SimulationDiverged(world.names[r], k * Tc, cause)
        err.result = result(k)  # type: ignore[attr-defined]
        return err

    def wheels(r: int, tau_r: float, tau_l: float) -> None:
        ctrl[act[r, 0]], ctrl[act[r, 1]] = tau_r, tau_l

    for k in range(K):
        t = k * Tc
        for r in range(R):
            x, y, yaw, v, om, vlat, pitch, zh = mw.pose(r)
            # Continuous heading, as the embedded engine integrates it.
            th = yaw + 2.0 * math.pi * round((th_prev[r] - yaw) / (2.0 * math.pi))
            th_prev[r] = th
            st.x[r, 0], st.y[r, 0], st.theta[r, 0], st.v[r, 0], st.omega[r, 0] = x, y, th, v, om
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            extra["lateral_slip"][r, k] = vlat
            extra["wheel_slip_r"][r, k] = qvel[wdof[r, 0]] * rw - (v + om * L)
            extra["wheel_slip_l"][r, k] = qvel[wdof[r, 1]] * rw - (v - om * L)
            extra["pitch"][r, k] = math.degrees(pitch)
            extra["z"][r, k] = zh - rw
        with law_guard.guarded([controller], [world.names], rec.status, Tc):
            control(b, 0, 1, k, feats.sensing, feats.channel)
        if rec.status[0, STATUS_CAUSE] != OK:
            from platoonlab.engine.embedded import diverged_error

            err = diverged_error(world, rec.status[0], Tc)
            raise diverged(int(rec.status[0, STATUS_ROBOT]), k, err.cause)
        if k == n_ctrl:
            break
        for r in range(R):
            ctrl[act[r, 0]] = mem.tq_r[r, 0]
            ctrl[act[r, 1]] = mem.tq_l[r, 0]
            th = st.theta[r, 0]
            if disturbed:
                # m v' = F - d_v, J w' = tau - d_w: d_v against the heading, d_w about z,
                # held over the period (the embedded engine evaluates the sine per stage).
                dv, dw = disturbance_at(world.dist_p[r], seed, r, k, t)
                xfrc[body[r], 0] = -dv * math.cos(th)
                xfrc[body[r], 1] = -dv * math.sin(th)
                xfrc[body[r], 5] = -dw
            # Viscous wheel friction c·R² from the zone under each wheel (docs/model.md §3).
            cth, sth = math.cos(th), math.sin(th)
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            for j, sgn in ((0, 1.0), (1, -1.0)):
                zi = zone_at(st.x[r, 0] + sgn * L * sth, st.y[r, 0] - sgn * L * cth, 0, arena)
                c = arena.zone_c[zi, 0] if zi >= 0 else arena.default_c[0]
                dof_damping[wdof[r, j]] = c * rw * rw
            if feats.payload is not None:
                m0, j0 = rob.mass[r, 0], rob.inertia[r, 0]
                apply_payload(feats.payload, 0, r, t, st, rob)
                if rob.mass[r, 0] != m0 or rob.inertia[r, 0] != j0:
                    m.body_mass[body[r]] += rob.mass[r, 0] - m0
                    m.body_inertia[body[r], 2] += rob.inertia[r, 0] - j0
        split_period(b.loop, k, n_sub, wheels, lambda n: mujoco.mj_step(m, d, nstep=n), mem)
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            raise diverged(0, k + 1, "MuJoCo reported a non-finite acceleration (mjWARN_BADQACC)")
    law_guard.check_state_slots([controller], [world.names], b.ctrl.state)
    res = result(K)
    res.duration = tm.duration
    return res


__all__ = ["EXTRA", "MujocoWorld", "disturbance_at", "run", "unsupported_features"]
