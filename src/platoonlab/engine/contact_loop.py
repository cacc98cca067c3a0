"""The contact engines' control-period loop, written once over a small plant protocol.

MuJoCo and DART supply only the plant (docs/model.md §10.5, §10.6). At each control instant
t_k = k·T_c :func:`run_periods` reads every robot from the physics (:meth:`Physics.read`)
into a one-world batch, with the heading unwrapped to a continuous angle as the embedded
engine integrates it and the contact diagnostics of :data:`~platoonlab.engine.contact.EXTRA`;
runs the embedded engine's compiled control step on it (:mod:`platoonlab.engine.control_step`,
which also feeds the running metric sums of :mod:`platoonlab.engine.recording`, the
accumulator the embedded engine reports); stops with :class:`SimulationDiverged` and the
samples so far where the step marks a divergence; then, per robot, holds the saturated wheel
torques, the disturbance (§5.1, held over the period), the viscous wheel friction c·R² of the
zone under each wheel (§3.1, as the wheel joint's damping) and the payload events (§4.3),
and advances the physics ``timing.substeps`` steps of ``timing.dt``.

An engine implements :class:`Physics` for its world and calls :func:`refuse_unsupported`
and :func:`run_periods`; nothing else of the loop is engine specific.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine import law_guard
from platoonlab.engine.contact import (
    EXTRA,
    contact_result,
    disturbance_at,
    split_period,
    unsupported_features,
)
from platoonlab.engine.features import apply_payload
from platoonlab.engine.kernel import control_for
from platoonlab.engine.layout import OK, STATUS_CAUSE, STATUS_ROBOT
from platoonlab.engine.packing import pack
from platoonlab.engine.recording import zone_at
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.scenario.compile import CompiledScenario

#: What :meth:`Physics.read` returns for one robot: x, y (m), yaw (rad, wrapped), forward
#: speed v (m/s), yaw rate ω (rad/s), lateral velocity (m/s), pitch (rad), axle height z
#: (m), right and left wheel spin rates φ̇ (rad/s).
Reading = tuple[float, float, float, float, float, float, float, float, float, float]


class Physics(ABC):
    """The plant protocol: what a contact engine's world supplies to :func:`run_periods`.

    Robot by robot; every setter holds its value until it is set again, so the loop may
    set them between :meth:`advance` calls that split a control period into segments.
    :func:`run_periods` needs only these methods (any object that has them will do); the
    engines' worlds derive from this class, which checks that they define every one.
    """

    @abstractmethod
    def read(self, r: int) -> Reading:
        """Robot r's pose, velocities and wheel spins (:data:`Reading`).

        Parameters
        ----------
        r : int
            Robot index (0: the leader).
        """
        raise NotImplementedError

    @abstractmethod
    def set_wheel_torques(self, r: int, tau_r: float, tau_l: float) -> None:
        """Hold robot r's right and left wheel torques (N·m).

        Parameters
        ----------
        r : int
            Robot index.
        tau_r, tau_l : float
            Right and left wheel torque (N·m).
        """
        raise NotImplementedError

    @abstractmethod
    def set_wheel_damping(self, r: int, side: int, damping: float) -> None:
        """Hold the viscous damping of one wheel joint (N·m·s/rad, c·R² of docs/model.md §3.1).

        Parameters
        ----------
        r : int
            Robot index.
        side : int
            0: the right wheel, 1: the left.
        damping : float
            Joint damping (N·m·s/rad).
        """
        raise NotImplementedError

    @abstractmethod
    def push(self, r: int, fx: float, fy: float, tz: float) -> None:
        """Hold an external world-frame force (fx, fy) (N) and yaw torque tz (N·m) on the chassis.

        Parameters
        ----------
        r : int
            Robot index.
        fx, fy : float
            Force along world x and y (N), at the chassis' centre of mass.
        tz : float
            Torque about world z (N·m).
        """
        raise NotImplementedError

    @abstractmethod
    def add_payload(self, r: int, dm: float, dj: float) -> None:
        """Add dm (kg) to the chassis' mass and dj (kg·m²) to its yaw inertia.

        Parameters
        ----------
        r : int
            Robot index.
        dm : float
            Mass change (kg).
        dj : float
            Yaw-inertia change (kg·m²).
        """
        raise NotImplementedError

    @abstractmethod
    def advance(self, n: int) -> None:
        """Advance n physics steps of ``timing.dt`` with everything held.

        Parameters
        ----------
        n : int
            Steps.
        """
        raise NotImplementedError

    @abstractmethod
    def fault(self) -> str | None:
        """Why the physics can no longer be trusted (a non-finite acceleration), or None."""
        raise NotImplementedError


def refuse_unsupported(world: CompiledScenario, engine: str, label: str) -> None:
    """Raise one line naming the scenario fields the contact engines do not model.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    engine : str
        The engine's name on the command line (``"mujoco"``, ``"dart"``).
    label : str
        Its name in prose (``"MuJoCo"``, ``"DART"``).

    Raises
    ------
    ScenarioError
        Listing the fields of :func:`platoonlab.engine.contact.unsupported_features`.
    """
    missing = unsupported_features(world)
    if missing:
        raise ScenarioError(
            f"engine {engine}: the scenario sets {', '.join(missing)}, which the {label} engine does"
            " not model; run it with --engine embedded"
        )


def run_periods(
    world: CompiledScenario,
    controller: DynamicController | str,
    physics: Callable[[CompiledScenario], Physics],
    engine: str,
) -> RunResult:
    """Run one scenario with one controller on a contact engine's plant, period by period.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (already checked by :func:`refuse_unsupported`).
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    physics : callable
        Builds the settled plant of the scenario (called once the controller is known).
    engine : str
        The engine's name, recorded in the result.

    Returns
    -------
    RunResult
        The time series, the running metric sums of the control step and the contact
        diagnostics of :data:`~platoonlab.engine.contact.EXTRA`.

    Raises
    ------
    SimulationDiverged
        When a robot's state becomes non-finite, exceeds ``limits.max_speed`` or
        ``limits.max_yaw_rate``, or strays more than ``limits.max_tracking_error`` from
        its reference, or the physics reports a fault; its ``result`` holds the samples
        before the divergence.
    """
    if isinstance(controller, str):
        controller = world.controller(controller)
    if not isinstance(controller, DynamicController):
        raise ScenarioError(f"not a controller: {controller!r}")
    plant = physics(world)
    tm = world.scenario.timing
    n_ctrl, n_sub, Tc = tm.n_control, tm.substeps, tm.control_period
    R, K = world.n_robots, tm.n_control + 1
    b, feats = pack([world], [controller], log=True)
    control = control_for(controller.law)
    st, rob, mem, arena, rec = b.state, b.robots, b.mem, b.arena, b.rec
    extra = {name: np.zeros((R, K)) for name in EXTRA}
    th_prev = world.state0[:, 2].copy()
    disturbed = bool(np.any(world.dist_p != 0.0))
    seed = np.uint64(world.scenario.seed)
    names = controller.state_names[: controller.state0.size]
    lat, slip_r, slip_l, pitch_deg, lift = (extra[k] for k in EXTRA)

    def result(n: int) -> RunResult:
        return contact_result(world, controller.name, names, engine, rec.log[0], rec.acc[0], extra, n)

    def diverged(r: int, k: int, cause: str) -> SimulationDiverged:
        err = SimulationDiverged(world.names[r], k * Tc, cause)
        err.result = result(k)  # type: ignore[attr-defined]
        return err

    for k in range(K):
        t = k * Tc
        for r in range(R):
            x, y, yaw, v, om, vlat, pitch, zh, spin_r, spin_l = plant.read(r)
            # Continuous heading, as the embedded engine integrates it.
            th = yaw
            if math.isfinite(yaw):
                th = yaw + 2.0 * math.pi * round((th_prev[r] - yaw) / (2.0 * math.pi))
                th_prev[r] = th
            st.x[r, 0], st.y[r, 0], st.theta[r, 0], st.v[r, 0], st.omega[r, 0] = x, y, th, v, om
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            lat[r, k] = vlat
            slip_r[r, k] = spin_r * rw - (v + om * L)
            slip_l[r, k] = spin_l * rw - (v - om * L)
            pitch_deg[r, k] = math.degrees(pitch)
            lift[r, k] = zh - rw
        with law_guard.guarded([controller], [world.names], rec.status, Tc):
            control(b, 0, 1, k, feats.sensing, feats.channel)
        if rec.status[0, STATUS_CAUSE] != OK:
            from platoonlab.engine.embedded import diverged_error

            cause = diverged_error(world, rec.status[0], Tc).cause
            raise diverged(int(rec.status[0, STATUS_ROBOT]), k, cause)
        if k == n_ctrl:
            break
        for r in range(R):
            plant.set_wheel_torques(r, mem.tq_r[r, 0], mem.tq_l[r, 0])
            th = st.theta[r, 0]
            if disturbed:
                # m v' = F - d_v, J w' = tau - d_w: d_v against the heading, d_w about z,
                # held over the period (the embedded engine evaluates the sine per stage).
                dv, dw = disturbance_at(world.dist_p[r], seed, r, k, t)
                plant.push(r, -dv * math.cos(th), -dv * math.sin(th), -dw)
            # Viscous wheel friction c·R² from the zone under each wheel (docs/model.md §3.1).
            cth, sth = math.cos(th), math.sin(th)
            rw, L = rob.wheel_radius[r, 0], rob.half_track[r, 0]
            for j, sgn in ((0, 1.0), (1, -1.0)):
                zi = zone_at(st.x[r, 0] + sgn * L * sth, st.y[r, 0] - sgn * L * cth, 0, arena)
                c = arena.zone_c[zi, 0] if zi >= 0 else arena.default_c[0]
                plant.set_wheel_damping(r, j, c * rw * rw)
            if feats.payload is not None:
                m0, j0 = rob.mass[r, 0], rob.inertia[r, 0]
                apply_payload(feats.payload, 0, r, t, st, rob)
                if rob.mass[r, 0] != m0 or rob.inertia[r, 0] != j0:
                    plant.add_payload(r, rob.mass[r, 0] - m0, rob.inertia[r, 0] - j0)
        split_period(b.loop, k, n_sub, plant.set_wheel_torques, plant.advance, mem)
        fault = plant.fault()
        if fault is not None:
            raise diverged(0, k + 1, fault)
    law_guard.check_state_slots([controller], [world.names], b.ctrl.state)
    res = result(K)
    res.duration = tm.duration
    return res
