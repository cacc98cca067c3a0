"""The MuJoCo engine: the scenario on contact physics, the controllers in the loop.

The model comes from :func:`platoonlab.engine.mjcf.build_mjcf`. MuJoCo supplies only the
plant: :class:`MujocoWorld` implements the plant protocol of
:class:`platoonlab.engine.contact_loop.Physics`, and the period loop shared with DART
(:func:`platoonlab.engine.contact_loop.run_periods`) reads the pose and body velocities of
every robot from MuJoCo into a one-world batch at each control instant t_k = k·T_c, runs
the embedded engine's compiled control step on it (:mod:`platoonlab.engine.control_step`:
sensing, Algorithm 1, the kinematic and dynamic laws, saturated wheel torques, the time
series and the running metric sums), and the ``<motor>`` actuators hold the wheel torques
while MuJoCo advances T_c.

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
from platoonlab.engine.contact import EXTRA, disturbance_at, unsupported_features
from platoonlab.engine.contact_loop import Physics, Reading, refuse_unsupported, run_periods
from platoonlab.engine.mjcf import build_mjcf
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario

_SETTLE_STEPS = 600


class MujocoWorld(Physics):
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
        # Bound once for pose() and the plant protocol: MuJoCo makes a new array view at each
        # attribute access, a cost the loop would pay several times per robot and period.
        self._wheel_dof, self._act = self.wheel_dof.tolist(), self.act.tolist()
        self._body, self._qadr, self._vadr = self.body.tolist(), self.qadr.tolist(), self.vadr.tolist()
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._xfrc = d.qpos, d.qvel, d.ctrl, d.xfrc_applied
        self._dof_damping = m.dof_damping
        self._badqacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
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
        q, u = self._qpos, self._qvel
        a = self._qadr[r]
        b = self._vadr[r]
        qw, qx, qy, qz = q[a + 3], q[a + 4], q[a + 5], q[a + 6]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx))))
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = u[b], u[b + 1]
        # Free joint: angular velocity in the body frame; world z row of the rotation.
        wz = (
            2.0 * (qx * qz - qw * qy) * u[b + 3]
            + 2.0 * (qy * qz + qw * qx) * u[b + 4]
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * u[b + 5]
        )
        return q[a], q[a + 1], yaw, c * vx + s * vy, wz, -s * vx + c * vy, pitch, q[a + 2]

    # The plant protocol (platoonlab.engine.contact_loop.Physics, whose docstrings these
    # inherit) on MuJoCo: the motors' ctrl, the hinges' dof_damping, xfrc_applied on the
    # chassis body, its body_mass and yaw body_inertia, mj_step, mjWARN_BADQACC as the fault.

    def read(self, r: int) -> Reading:
        u, (dr, dl) = self._qvel, self._wheel_dof[r]
        return (*self.pose(r), u[dr], u[dl])

    def set_wheel_torques(self, r: int, tau_r: float, tau_l: float) -> None:
        ctrl, (ar, al) = self._ctrl, self._act[r]
        ctrl[ar] = tau_r
        ctrl[al] = tau_l

    def set_wheel_damping(self, r: int, side: int, damping: float) -> None:
        self._dof_damping[self._wheel_dof[r][side]] = damping

    def push(self, r: int, fx: float, fy: float, tz: float) -> None:
        xfrc, b = self._xfrc, self._body[r]
        xfrc[b, 0] = fx
        xfrc[b, 1] = fy
        xfrc[b, 5] = tz

    def add_payload(self, r: int, dm: float, dj: float) -> None:
        self.model.body_mass[self.body[r]] += dm
        self.model.body_inertia[self.body[r], 2] += dj

    def advance(self, n: int) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def fault(self) -> str | None:
        if self._badqacc.number > 0:
            return "MuJoCo reported a non-finite acceleration (mjWARN_BADQACC)"
        return None


def run(world: CompiledScenario, controller: DynamicController | str, *, log: bool = True) -> RunResult:
    """Run one scenario with one controller on MuJoCo, with the shared control step.

    The period loop is :func:`platoonlab.engine.contact_loop.run_periods`, on a
    :class:`MujocoWorld`.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    log : bool
        Kept for the engine interface; the MuJoCo engine always records the time series
        (its metrics are the control step's running sums, as the embedded engine's).

    Raises
    ------
    ScenarioError
        For a scenario feature the MuJoCo engine does not model, naming the field.
    SimulationDiverged
        When a robot's state becomes non-finite, exceeds ``limits.max_speed`` or
        ``limits.max_yaw_rate``, or strays more than ``limits.max_tracking_error`` from
        its reference, or MuJoCo reports a non-finite acceleration; its ``result`` holds
        the samples before the divergence.
    """
    refuse_unsupported(world, "mujoco", "MuJoCo")
    return run_periods(world, controller, MujocoWorld, "mujoco")


__all__ = ["EXTRA", "MujocoWorld", "disturbance_at", "run", "unsupported_features"]
