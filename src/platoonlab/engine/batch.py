"""The embedded engine's batch: named structure-of-arrays bundles, worlds innermost.

A batch is W worlds of R robots that share a path, a robot count and the timing. Every
per-robot quantity is an ``(R, Wp)`` array and every per-zone or per-bump quantity a
``(Z, Wp)`` / ``(B, Wp)`` array, with the world index innermost and ``Wp`` = W padded to
:data:`platoonlab.engine.vecmath.LANES`: the plant then advances a block of consecutive
worlds with vector instructions (:mod:`platoonlab.engine.plant`). Padding worlds copy
world 0 and are never controlled, recorded or reported.

The bundles are :class:`typing.NamedTuple` s, which numba passes to compiled functions
as records with named fields. :func:`pack` builds them from compiled scenarios; it is
the only code that knows the packed scenario arrays' column order.

The same layout would map to a GPU backend (JAX) unchanged: every bundle is a pytree of
arrays with the world axis last.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from platoonlab.control.base import MAX_STATE, DynamicController
from platoonlab.engine import features as ft
from platoonlab.engine.builtin_laws import law_id
from platoonlab.engine.layout import NCH, NSTATUS, n_acc
from platoonlab.engine.loop import Loop, pack_loop
from platoonlab.engine.vecmath import padded
from platoonlab.model import robot as rb
from platoonlab.model import terrain as tr
from platoonlab.scenario.compile import DIST, ENV, KIN, PLAT, CompiledScenario

#: The law's input vector (the documented law signature): velocity errors and commands.
LAW_INPUTS = ("e_v", "e_omega", "v", "omega", "v_c", "omega_c", "dv_c", "domega_c")
NIN = len(LAW_INPUTS)
#: The law's output vector: body force and torque, then its diagnostics.
LAW_OUTPUTS = ("F", "tau", "s_v", "s_w", "rho_v", "rho_w")
NOUT = len(LAW_OUTPUTS)
#: What the control step observes per robot at a control instant, beyond the law inputs.
OBSERVATION = (
    "e1", "e2", "e3", "x_meas", "y_meas", "theta_meas", "v_meas", "omega_meas",
    "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref", "s_path", "s_ref", "gap_error",
    "gap_error_euclid", "kappa_ref",
)  # fmt: skip
NOBS = len(OBSERVATION)
OB = {name: i for i, name in enumerate(OBSERVATION)}
OB_E1, OB_E2, OB_E3 = OB["e1"], OB["e2"], OB["e3"]
OB_XM, OB_YM, OB_THM, OB_VM, OB_WM = (OB[n] for n in ("x_meas", "y_meas", "theta_meas", "v_meas",
                                                      "omega_meas"))  # fmt: skip
OB_XR, OB_YR, OB_THR, OB_VR, OB_WR = (OB[n] for n in ("x_ref", "y_ref", "theta_ref", "v_ref",
                                                      "omega_ref"))  # fmt: skip
OB_SP, OB_SR, OB_GAP, OB_GAPE = OB["s_path"], OB["s_ref"], OB["gap_error"], OB["gap_error_euclid"]
OB_KR = OB["kappa_ref"]

# Reference modes and Algorithm 1 modes (batch-wide).
REF_TARGET, REF_POSITION = 0, 1
ALG_INTERPOLATED, ALG_INDEX = 0, 1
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


def _world_rows(values: list[np.ndarray], wp: int) -> np.ndarray:
    """Stack per-world arrays along a last world axis, padding with copies of world 0."""
    arr = np.stack(values, axis=-1)
    pad = wp - arr.shape[-1]
    if pad:
        arr = np.concatenate([arr, np.repeat(arr[..., :1], pad, axis=-1)], axis=-1)
    return np.ascontiguousarray(arr)


def _padded_rows(rows: list[np.ndarray], width: int, fill: np.ndarray) -> list[np.ndarray]:
    """Per-world row tables padded to the same count with inert ``fill`` rows."""
    tables = [r.reshape(-1, width) for r in rows]
    n = max([t.shape[0] for t in tables] + [0])
    # Only the short tables are padded (a sweep's worlds mostly share one shape).
    return [t if t.shape[0] == n else np.vstack([t, np.tile(fill, (n - t.shape[0], 1))]) for t in tables]


def path_table(world: CompiledScenario) -> PathTable:
    """The path of a world in the engines' table form.

    Parameters
    ----------
    world : CompiledScenario
        The world; its resampled path (uniform arc-length spacing, ``docs/model.md`` §8.1).
    """
    p = world.path
    turn = float(2 * np.pi * np.round((p.heading[-1] - p.heading[0]) / (2 * np.pi)))
    window = int(1.0 / p.ds) + 2
    return PathTable(p.x, p.y, p.heading, p.curvature, float(p.ds), float(p.length),
                     bool(p.closed), turn, window, chord_reach(p.x, p.y, bool(p.closed), window))  # fmt: skip


def chord_reach(x: np.ndarray, y: np.ndarray, closed: bool, window: int) -> np.ndarray:
    """Lower bounds of the straight distance between waypoints by their steps apart.

    ``reach[m] = min over m ≤ k ≤ 2·window of min_i |p_{i+k} − p_i|`` (indices wrapped on a
    closed path), ``reach[0] = 0``: non-decreasing, it is what lets the projection skip
    waypoints that cannot be nearest (:func:`platoonlab.platoon.query.nearest_waypoint`).

    Parameters
    ----------
    x, y : ndarray
        Waypoints (m), shape (N,).
    closed : bool
        Whether the path is a loop.
    window : int
        The projection's search half-width (points).
    """
    n = x.shape[0]
    steps = 2 * window
    chord = np.full(steps + 1, np.inf)
    chord[0] = 0.0
    for k in range(1, min(steps, n - 1) + 1):
        if closed:
            chord[k] = np.hypot(np.roll(x, -k) - x, np.roll(y, -k) - y).min()
        else:
            chord[k] = np.hypot(x[k:] - x[:-k], y[k:] - y[:-k]).min()
    # Steps the path does not have (k ≥ N) cannot occur: the suffix minimum ignores them.
    return np.minimum.accumulate(chord[::-1])[::-1].copy()


def pack_arena(worlds: Sequence[CompiledScenario], wp: int) -> Arena:
    """The worlds' zones and bumps as (Z, Wp) / (B, Wp) fields.

    Worlds with fewer zones or bumps than the most are padded with inert rows (an empty
    zone, a bump of negative half length), padding worlds copy world 0.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The batch's worlds, in order.
    wp : int
        The padded world count.
    """
    zones = _padded_rows([w.zones for w in worlds], tr.ZONE_NP, tr.ZONE_PAD)
    bumps = _padded_rows([w.bumps for w in worlds], tr.BUMP_NP, tr.BUMP_PAD)
    z = _world_rows(zones, wp)  # (Z, 6, Wp)
    b = _world_rows(bumps, wp)  # (B, 7, Wp)
    env = _world_rows([w.env_p for w in worlds], wp)
    surf = _world_rows([w.surface0 for w in worlds], wp)
    c = np.ascontiguousarray
    return Arena(
        c(z[:, tr.ZONE_X0]), c(z[:, tr.ZONE_X1]), c(z[:, tr.ZONE_Y0]), c(z[:, tr.ZONE_Y1]),
        c(z[:, tr.ZONE_MU]), c(z[:, tr.ZONE_C]), c(surf[tr.SURF_MU]), c(surf[tr.SURF_C]),
        c(b[:, tr.BUMP_CX]), c(b[:, tr.BUMP_CY]), c(b[:, tr.BUMP_AX]), c(b[:, tr.BUMP_AY]),
        c(b[:, tr.BUMP_RADIUS]), c(b[:, tr.BUMP_HEIGHT]), c(b[:, tr.BUMP_HALF]),
        c(env[ENV["gravity"]]), c(env[ENV["friction_eps"]]), c(env[ENV["bump_window"]]),
    )  # fmt: skip


def pack(
    worlds: Sequence[CompiledScenario], controllers: Sequence[DynamicController], *, log: bool
) -> tuple[Batch, ft.Features]:
    """Pack compatible worlds (shared path, robot count, timing, modes) into a batch.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The worlds, world i run with ``controllers[i]``.
    controllers : sequence of DynamicController
        One per world (built-in laws in any mix, or one user law for the whole batch).
    log : bool
        Whether to keep time series (W × R × samples × NCH floats).
    """
    w0 = worlds[0]
    tm = w0.scenario.timing
    W, R = len(worlds), w0.n_robots
    wp = padded(W)
    n_ctrl = tm.n_control
    timing = Timing(tm.dt, tm.substeps, tm.control_period, n_ctrl,
                    int(np.ceil(tm.steady_after / tm.control_period - 1e-9)),
                    RK4 if tm.integrator == "rk4" else EULER, True)  # fmt: skip
    st = _world_rows([w.state0.T for w in worlds], wp)  # (5, R, Wp)
    state = PlantState(*(np.ascontiguousarray(st[i]) for i in range(5)))
    rp = _world_rows([w.robot_p.T for w in worlds], wp)
    robots = Robots(*(np.ascontiguousarray(rp[i]) for i in (rb.MASS, rb.INERTIA, rb.WHEEL_RADIUS,
                                                             rb.HALF_TRACK, rb.TORQUE_LIMIT)))  # fmt: skip
    dp = _world_rows([w.dist_p.T for w in worlds], wp)
    dist = Disturbance(*(np.ascontiguousarray(dp[DIST[n]]) for n in Disturbance._fields))
    kin = _world_rows([w.kin_p for w in worlds], wp)
    plat = _world_rows([w.plat_p for w in worlds], wp)
    env = _world_rows([w.env_p for w in worlds], wp)
    seeds = _world_rows([np.array(w.scenario.seed, dtype=np.int64) for w in worlds], wp)
    platoon = Platoon(
        kin[KIN["k1"]], kin[KIN["k2"]], kin[KIN["k3"]], kin[KIN["speed"]],
        plat[PLAT["gap"]], plat[PLAT["start_s"]], plat[PLAT["ramp_up"]], plat[PLAT["headway"]],
        plat[PLAT["leader_weight"]], np.ascontiguousarray(plat[PLAT["feed_forward"]].astype(np.int64)),
        env[ENV["max_speed"]], env[ENV["max_yaw_rate"]], env[ENV["max_tracking_error"]],
        seeds.astype(np.uint64), int(w0.ref_mode), int(w0.alg_mode),
    )  # fmt: skip
    n_par = max(c.params.size for c in controllers)
    params = np.zeros((wp, R, max(n_par, 1)))
    z = np.zeros((wp, R, MAX_STATE))
    laws = np.zeros(wp, dtype=np.int64)
    for i in range(wp):
        c = controllers[min(i, W - 1)]
        params[i, :, : c.params.size] = c.params
        z[i, :, : c.state0.size] = c.state0
        laws[i] = law_id(c.law)
    path = path_table(w0)
    hint = np.zeros((R, wp), dtype=np.int64)
    s0 = _world_rows([w.s0 for w in worlds], wp)
    for r in range(R):
        for i in range(wp):
            h = int(round(s0[r, i] / path.ds))
            hint[r, i] = h % path.x.shape[0] if path.closed else h
    f = np.zeros((R, wp))
    mem = Memory(f.copy(), f.copy(), f.copy(), hint, np.zeros((R, wp), dtype=np.int64),
                 f.copy(), f.copy(), f.copy(), f.copy())  # fmt: skip
    Z, B = max(w.zones.shape[0] for w in worlds), max(w.bumps.shape[0] for w in worlds)
    rec = Records(
        np.zeros((wp, R, NIN)), np.zeros((wp, R, NOUT)), np.zeros((wp, R, NOBS)),
        np.zeros((W, R, n_ctrl + 1 if log else 0, NCH)), np.zeros((W, R, n_acc(Z, B))),
        np.zeros((W, NSTATUS), dtype=np.int64),
    )  # fmt: skip
    arena = pack_arena(worlds, wp)
    batch = Batch(W, path, timing, state, robots, arena, dist, platoon,
                  Controllers(params, z, max(c.state0.size for c in controllers), laws), mem, rec,
                  pack_loop(worlds, wp, R))  # fmt: skip
    return batch, ft.pack_features(worlds, wp, R)
