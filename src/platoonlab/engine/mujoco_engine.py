"""The MuJoCo engine: the scenario on contact physics, the controllers in the loop.

The model comes from :func:`platoonlab.engine.mjcf.build_mjcf`. The control loop is the
embedded kernel's (:func:`platoonlab.engine.kernel._run_world_py`), step for step: at
each control instant t_k = k·T_c and for each robot, leader first, the pose and body
velocities are read from MuJoCo, the robot is projected on the path, its reference is
built by Algorithm 1 (DESIGN.md §3), the kinematic law (paper §Kinematic Control
Design) and the dynamic law give (F, τ), and paper eq. wheeltorque turns them into
saturated wheel torques that the ``<motor>`` actuators hold for the control period.
The same compiled functions are called (numba dispatchers are callable from Python).

Friction: Coulomb friction is the contacts' (a traction limit, not a drag); the
viscous term of DESIGN.md §1 is the hinge damping ``c·R²`` of each wheel, with c from the
zone under the wheel, updated at each control instant, so that the ground force is
``c·φ̇R`` (= c·v_j while the wheel rolls).

Beyond the 31 channels of :data:`platoonlab.engine.kernel.CHANNELS`, the result's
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
from platoonlab.control.kinematic import kinematic_control, posture_error, velocity_inputs
from platoonlab.engine import extensions as xt
from platoonlab.engine.kernel import (
    BUMPWIN,
    CH,
    MAXE,
    MAXV,
    MAXW,
    NCH,
    NZ,
    _comm_receive,
    _path_point,
    _project,
    comm_seed,
    disturbance_at,
    measure,
    sensing_seed,
)
from platoonlab.engine.mjcf import build_mjcf
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.metrics.tracking import acc_from_log
from platoonlab.model.robot import wheel_torques
from platoonlab.model.terrain import zone_index
from platoonlab.platoon.reference import clamp_arc, follower_reference, leader_progress
from platoonlab.scenario.compile import ALG_INDEX, REF_TARGET, CompiledScenario

EXTRA = ("lateral_slip", "wheel_slip_r", "wheel_slip_l", "pitch", "z")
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
    model, data : mujoco.MjModel, mujoco.MjData
    qadr, vadr : ndarray of int
        Free-joint qpos / qvel addresses of each robot's chassis.
    wheel_qadr, wheel_dof : ndarray of int, shape (R, 2)
        Right and left hinge qpos / dof addresses.
    act : ndarray of int, shape (R, 2)
        Right and left actuator indices.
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
        """Step with wheels and planar motion held until the contacts carry the weight."""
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
        """(x, y, yaw, v, ω, lateral velocity, pitch, z) of robot r (world yaw rate ω)."""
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


def unsupported_features(world: CompiledScenario) -> list[str]:
    """Scenario fields set to something the MuJoCo engine does not model (yet)."""
    sc = world.scenario
    ar = sc.arena
    found = {
        "arena.slopes": bool(ar.slopes), "arena.ramps": bool(ar.ramps),
        "arena.rough": ar.rough is not None, "arena.wear": ar.wear is not None,
        "arena.wet_patches": bool(ar.wet_patches),
        "arena.friction_model": ar.friction_model != "coulomb_viscous",
    }  # fmt: skip
    return [k for k, v in found.items() if v]


def run(
    world: CompiledScenario, controller: DynamicController | str, *, log: bool = True
) -> RunResult:
    """Run one scenario with one controller on MuJoCo (same loop as the embedded kernel).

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
        its reference.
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
    n_ctrl, n_sub = tm.n_control, tm.substeps
    Tc = tm.control_period
    R = world.n_robots
    path = world.path
    px, py, pth, pk = path.x, path.y, path.heading, path.curvature
    ds, length, closed = float(path.ds), float(path.length), bool(path.closed)
    turn = float(2 * np.pi * np.round((pth[-1] - pth[0]) / (2 * np.pi)))
    n_pts = px.shape[0]
    k1, k2, k3, vd = (float(v) for v in world.kin_p)
    gap, start, ramp = (float(v) for v in world.plat_p[:3])
    env = world.env_p
    maxv, maxw, maxe = float(env[MAXV]), float(env[MAXW]), float(env[MAXE])
    zones, surf0 = world.zones, world.surface0
    law = controller.law
    z = np.zeros((R, NZ))
    nz = controller.state0.size
    z[:, :nz] = controller.state0
    zr = [np.ascontiguousarray(z[r, :nz]) for r in range(R)]
    p = [np.ascontiguousarray(controller.params, dtype=float) for _ in range(R)]
    inp = np.zeros(8)
    out = np.zeros(6)
    K = n_ctrl + 1
    logs = np.zeros((R, K, NCH))
    extra = {name: np.zeros((R, K)) for name in EXTRA}
    s_ref = np.zeros(R)
    s_proj = np.zeros(R)
    hint = np.array([int(round(s / ds)) % n_pts if closed else int(round(s / ds)) for s in world.s0])
    ref_idx = np.zeros(R, dtype=np.int64)
    vc_prev = np.zeros(R)
    wc_prev = np.zeros(R)
    th_prev = world.state0[:, 2].copy()
    window = int(1.0 / ds) + 2
    rp = [(r_.wheel_radius, r_.half_track, r_.torque_limit) for r_ in world.robots]
    wdof, act = mw.wheel_dof, mw.act
    ref_target = world.ref_mode == REF_TARGET
    alg_index = world.alg_mode == ALG_INDEX
    ch_x, ch_z0 = CH["x"], CH["z0"]
    dof_damping = m.dof_damping
    ctrl = d.ctrl
    qvel = d.qvel

    k_steady = int(np.ceil(tm.steady_after / Tc - 1e-9))

    def result(n: int) -> RunResult:
        lg = logs[:, :n]
        acc = acc_from_log(
            lg, gap=gap, steady_from=k_steady, zones=zones, bumps=world.bumps,
            bump_window=float(env[BUMPWIN]), path_length=length if closed else None,
        )  # fmt: skip
        return RunResult(
            scenario=world.scenario.name, controller=controller.name, engine="mujoco",
            robots=list(world.names), t=np.arange(n) * Tc, log=lg, acc=acc,
            zone_names=list(world.zone_names), n_bumps=world.bumps.shape[0],
            state_names=controller.state_names[:nz], gap=gap, duration=(n - 1) * Tc,
            extra={key: a[:, :n] for key, a in extra.items()},
        )  # fmt: skip

    def diverged(r: int, k: int, cause: str) -> SimulationDiverged:
        err = SimulationDiverged(world.names[r], k * Tc, cause)
        # The samples before the divergence, for reports of what went wrong.
        err.result = result(k)  # type: ignore[attr-defined]
        return err

    disturbed = bool(np.any(world.dist_p != 0.0))
    # Issue 6 on contact physics: sensing noise and payload events (mass and yaw inertia
    # of the chassis change when an event fires; the controllers are not told).
    xpw, xiw = world.xp, world.xi
    sense = bool(xiw[xt.XI_SENSE])
    sseed = sensing_seed(np.uint64(world.scenario.seed), xiw)
    s_meas = np.zeros(R)
    comm = bool(xiw[xt.XI_COMM])
    cseed = comm_seed(np.uint64(world.scenario.seed), xiw)
    hist = np.zeros((R, (xiw[xt.XI_DELAY] if comm else 0) + 1, 3))
    held = np.zeros((R, 3))
    events = world.payload
    fired = np.zeros((events.shape[0], R), dtype=np.bool_)
    mass = np.array([r_.mass for r_ in world.robots])
    inertia = np.array([r_.inertia for r_ in world.robots])
    body, xfrc = mw.body, d.xfrc_applied
    seed = np.uint64(world.scenario.seed)
    for k in range(K):
        t = k * Tc
        s_lead, vd_t = leader_progress(t, vd, ramp)
        for r in range(R):
            x, y, yaw, v, om, vlat, pitch, zh = mw.pose(r)
            # Continuous heading, as the embedded engine integrates it.
            th = yaw + 2.0 * math.pi * round((th_prev[r] - yaw) / (2.0 * math.pi))
            th_prev[r] = th
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)
                    and math.isfinite(v) and math.isfinite(om)):  # fmt: skip
                raise diverged(r, k, "state became non-finite (NaN or infinity)")
            if abs(v) > maxv:
                raise diverged(r, k, f"speed exceeds the runaway limit limits.max_speed = {maxv:g} m/s")
            if abs(om) > maxw:
                raise diverged(
                    r, k, f"yaw rate exceeds the runaway limit limits.max_yaw_rate = {maxw:g} rad/s"
                )
            sp, hint[r] = _project(x, y, hint[r], px, py, ds, closed, window)
            s_proj[r] = sp
            # What the controller measures (seeded [sensing] noise; exact when off).
            xm, ym, thm, vm, omm = x, y, th, v, om
            s_meas[r] = sp
            if sense:
                xm, ym, thm, vm, omm = measure(x, y, th, v, om, r, k, sseed, xpw)
                s_meas[r], _ = _project(xm, ym, hint[r], px, py, ds, closed, window)
            snap = False
            if r == 0:
                sr = start + s_lead
                ref_idx[0] = int(math.floor((sr % length if closed else sr) / ds))
                sr = clamp_arc(sr, length, closed, n_pts, ds)
            else:
                # The predecessor's information, through the channel when there is one.
                ps, pp, pi = s_ref[r - 1], s_meas[r - 1], int(ref_idx[r - 1])
                if comm:
                    ps, pp, pi = _comm_receive(hist, held, r, k, ps, pp, pi, xiw, xpw[xt.XP_LOSS],
                                               cseed)  # fmt: skip
                base = ps if ref_target else pp
                i_pred = pi if ref_target else int(math.floor(base / ds))
                sr, idx, snap = follower_reference(base, i_pred, gap, ds, n_pts, length, closed,
                                                   alg_index)  # fmt: skip
                if snap:
                    ref_idx[r] = idx
            s_ref[r] = sr
            xr, yr, thr, kap = _path_point(sr, px, py, pth, pk, ds, length, closed, turn, snap)
            e1, e2, e3 = posture_error(xm, ym, thm, xr, yr, thr)
            if math.hypot(xr - x, yr - y) > maxe:
                raise diverged(
                    r, k, f"distance to its reference exceeds limits.max_tracking_error = {maxe:g} m"
                )
            # On an open path a reference that reached the end stops there.
            vd_r = vd_t if closed or sr < (px.shape[0] - 1) * ds - 1e-12 else 0.0
            vc, wc = kinematic_control(e1, e2, e3, vd_r, vd_r * kap, k1, k2, k3)
            velocity_inputs(inp, vm, omm, vc, wc, vc_prev[r], wc_prev[r], Tc, k == 0)
            vc_prev[r] = vc
            wc_prev[r] = wc
            law(p[r], zr[r], inp, Tc, out)
            Rw, L, tmax = rp[r]
            tq_r, tq_l = wheel_torques(out[0], out[1], Rw, L, tmax)
            ctrl[act[r, 0]] = tq_r
            ctrl[act[r, 1]] = tq_l
            if disturbed:
                # m v' = F - d_v, J w' = tau - d_w: d_v against the heading, d_w about z,
                # held over the period (the embedded engine evaluates the sine per stage).
                dv, dw = disturbance_at(world.dist_p[r], seed, r, k, t)
                xfrc[body[r], 0] = -dv * math.cos(th)
                xfrc[body[r], 1] = -dv * math.sin(th)
                xfrc[body[r], 5] = -dw
            # Viscous wheel friction c·R² from the zone under each wheel (DESIGN.md §1).
            cth, sth = math.cos(th), math.sin(th)
            for j, sgn in ((0, 1.0), (1, -1.0)):
                zi = zone_index(x + sgn * L * sth, y - sgn * L * cth, zones)
                c = zones[zi, 5] if zi >= 0 else surf0[1]
                dof_damping[wdof[r, j]] = c * Rw * Rw
            zone = zone_index(x, y, zones)
            row = logs[r, k]
            row[ch_x:ch_x + 5] = (x, y, th, v, om)
            row[5:12] = (xr, yr, thr, vc, wc, inp[0], inp[1])
            row[12:19] = ((tq_r + tq_l) / Rw, (tq_r - tq_l) * L / Rw, tq_r, tq_l, sp, sr, zone)
            row[19:23] = out[2:6]
            row[ch_z0:ch_z0 + nz] = zr[r]
            extra["lateral_slip"][r, k] = vlat
            extra["wheel_slip_r"][r, k] = qvel[wdof[r, 0]] * Rw - (v + om * L)
            extra["wheel_slip_l"][r, k] = qvel[wdof[r, 1]] * Rw - (v - om * L)
            extra["pitch"][r, k] = math.degrees(pitch)
            extra["z"][r, k] = zh - Rw
        if k == n_ctrl:
            break
        for r in range(R if events.shape[0] else 0):
            m0, j0 = mass[r], inertia[r]
            xt.apply_payload(events, fired, r, t, logs[r, k, ch_x], logs[r, k, ch_x + 1], mass,
                             inertia)  # fmt: skip
            if mass[r] != m0 or inertia[r] != j0:
                m.body_mass[body[r]] += mass[r] - m0
                m.body_inertia[body[r], 2] += inertia[r] - j0
        mujoco.mj_step(m, d, nstep=n_sub)
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            raise diverged(0, k + 1, "MuJoCo reported a non-finite acceleration (mjWARN_BADQACC)")
    res = result(K)
    res.duration = tm.duration
    return res
