"""The embedded engine's batch: named structure-of-arrays bundles, worlds innermost.

A batch is W worlds of R robots that share a path, a robot count and the timing. Every
per-robot quantity is an ``(R, Wp)`` array and every per-zone or per-bump quantity a
``(Z, Wp)`` / ``(B, Wp)`` array, with the world index innermost and ``Wp`` = W padded to
:data:`platoonlab.engine.vecmath.LANES`: the plant then advances a block of consecutive
worlds with vector instructions (:mod:`platoonlab.engine.plant`). Padding worlds copy
world 0 and are never controlled, recorded or reported.

The bundles are :class:`typing.NamedTuple` s, which numba passes to compiled functions
as records with named fields. :func:`platoonlab.engine.packing.pack` builds them from
compiled scenarios.

The same layout would map to a GPU backend (JAX) unchanged: every bundle is a pytree of
arrays with the world axis last.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from platoonlab.engine.loop import Loop

#: The law's input vector (the documented law signature): velocity errors and commands.
LAW_INPUTS = ("e_v", "e_omega", "v", "omega", "v_c", "omega_c", "dv_c", "domega_c")
NIN = len(LAW_INPUTS)
#: The law's output vector: body force and torque, then its diagnostics.
LAW_OUTPUTS = ("F", "tau", "s_v", "s_w", "rho_v", "rho_w")
NOUT = len(LAW_OUTPUTS)
#: What the control step observes per robot at a control instant, beyond the law inputs.
OBSERVATION = (
    "e1",
    "e2",
    "e3",
    "x_meas",
    "y_meas",
    "theta_meas",
    "v_meas",
    "omega_meas",
    "x_ref",
    "y_ref",
    "theta_ref",
    "v_ref",
    "omega_ref",
    "s_path",
    "s_ref",
    "gap_error",
    "gap_error_euclid",
    "kappa_ref",
)
NOBS = len(OBSERVATION)
OB = {name: i for i, name in enumerate(OBSERVATION)}
OB_E1, OB_E2, OB_E3 = OB["e1"], OB["e2"], OB["e3"]
OB_XM, OB_YM, OB_THM, OB_VM, OB_WM = (
    OB[n] for n in ("x_meas", "y_meas", "theta_meas", "v_meas", "omega_meas")
)
OB_XR, OB_YR, OB_THR, OB_VR, OB_WR = (OB[n] for n in ("x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref"))
OB_SP, OB_SR, OB_GAP, OB_GAPE = OB["s_path"], OB["s_ref"], OB["gap_error"], OB["gap_error_euclid"]
OB_KR = OB["kappa_ref"]

# Reference modes and Algorithm 1 modes (batch-wide): scenario.compile's REF_* and ALG_*.
# Integrators.
RK4, EULER = 0, 1


class PathTable(NamedTuple):
    """The shared path as uniform arc-length tables (see :mod:`platoonlab.platoon.query`)."""

    x: np.ndarray  # (N,) m
    y: np.ndarray  # (N,) m
    heading: np.ndarray  # (N,) rad, unwrapped
    curvature: np.ndarray  # (N,) 1/m
    ds: float  # spacing, m
    length: float  # m
    closed: bool
    turn: float  # heading gained over a closed loop, rad
    window: int  # projection search half-width, points
    reach: np.ndarray  # (2·window + 1,) m: reach[m] ≤ distance of any two waypoints ≥ m steps apart


class PlantState(NamedTuple):
    """Pose and body velocities, each (R, Wp)."""

    x: np.ndarray  # m
    y: np.ndarray  # m
    theta: np.ndarray  # rad, continuous
    v: np.ndarray  # m/s
    omega: np.ndarray  # rad/s


class Robots(NamedTuple):
    """Physical parameters, each (R, Wp); mass and inertia change with payload events."""

    mass: np.ndarray  # kg
    inertia: np.ndarray  # kg·m²
    wheel_radius: np.ndarray  # m
    half_track: np.ndarray  # m
    torque_limit: np.ndarray  # N·m per wheel


class Arena(NamedTuple):
    """Friction zones (Z, Wp), bumps (B, Wp) and per-world constants (Wp,)."""

    zone_x0: np.ndarray
    zone_x1: np.ndarray
    zone_y0: np.ndarray
    zone_y1: np.ndarray
    zone_mu: np.ndarray
    zone_c: np.ndarray  # N·s/m
    default_mu: np.ndarray
    default_c: np.ndarray
    bump_cx: np.ndarray
    bump_cy: np.ndarray
    bump_ax: np.ndarray  # unit axis
    bump_ay: np.ndarray
    bump_radius: np.ndarray
    bump_height: np.ndarray
    bump_half_length: np.ndarray  # < 0 marks a padding bump
    gravity: np.ndarray  # m/s²
    friction_eps: np.ndarray  # smoothing speed of the sign, m/s
    bump_window: np.ndarray  # m


class Disturbance(NamedTuple):
    """d_v, d_ω parameters per robot, each (R, Wp)."""

    force: np.ndarray
    torque: np.ndarray
    force_amplitude: np.ndarray
    torque_amplitude: np.ndarray
    frequency: np.ndarray
    force_noise: np.ndarray
    torque_noise: np.ndarray


class Platoon(NamedTuple):
    """Kinematic gains, platoon geometry and divergence limits per world, each (Wp,)."""

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    speed: np.ndarray  # v_d, m/s
    gap: np.ndarray  # m
    start_s: np.ndarray  # m
    ramp_up: np.ndarray  # s
    headway: np.ndarray  # h of the time-headway policy, s (0: constant spacing)
    leader_weight: np.ndarray  # blend of the leader's broadcast (0: predecessor only)
    feed_forward: np.ndarray  # int64: FF_NONE, FF_SPEED, FF_SPEED_CURVATURE
    max_speed: np.ndarray
    max_yaw_rate: np.ndarray
    max_tracking_error: np.ndarray
    seed: np.ndarray  # uint64
    ref_mode: int
    alg_mode: int


class Timing(NamedTuple):
    """Fixed-step timing shared by the batch."""

    dt: float  # physics step, s
    n_sub: int  # physics steps per control period
    period: float  # T_c, s
    n_ctrl: int  # control periods in the run (samples = n_ctrl + 1)
    k_steady: int  # first sample of the steady window
    integrator: int  # RK4 or EULER
    shortcut: bool  # run a period without tanh where every wheel saturates it (docs/model.md §10.4)


class Controllers(NamedTuple):
    """Law parameters (Wp, R, NP) and states (Wp, R, MAX_STATE); rows are contiguous.

    ``law`` (Wp,) int64 is each world's built-in law number
    (:data:`platoonlab.engine.builtin_laws.BUILTIN_LAWS`; −1 for a user law).
    """

    params: np.ndarray
    state: np.ndarray
    n_state: int
    law: np.ndarray


class Memory(NamedTuple):
    """What the control step keeps between instants, each (R, Wp)."""

    s_ref: np.ndarray  # reference arc length
    s_proj: np.ndarray  # true projection on the path
    s_meas: np.ndarray  # projection of the measured position
    hint: np.ndarray  # int64, nearest waypoint last time
    ref_idx: np.ndarray  # int64, waypoint index of the reference (index stepping)
    vc_prev: np.ndarray
    wc_prev: np.ndarray
    tq_r: np.ndarray  # held wheel torques, N·m
    tq_l: np.ndarray


class Records(NamedTuple):
    """Law buffers, observations and what a run returns."""

    inp: np.ndarray  # (Wp, R, NIN) law inputs
    out: np.ndarray  # (Wp, R, NOUT) law outputs
    obs: np.ndarray  # (Wp, R, NOBS) observations
    log: np.ndarray  # (W, R, K, NCH), K = 0 without time series
    acc: np.ndarray  # (W, R, n_acc) running metric sums
    status: np.ndarray  # (W, NSTATUS) int64: cause, robot, sample


class Batch(NamedTuple):
    """Everything a batch of worlds needs, as the kernel sees it (features aside)."""

    n_worlds: int
    path: PathTable
    timing: Timing
    state: PlantState
    robots: Robots
    arena: Arena
    dist: Disturbance
    platoon: Platoon
    ctrl: Controllers
    mem: Memory
    rec: Records
    loop: Loop | None  # the loop's timing (docs/model.md §5.5, §5.6); None when no world uses it
