"""The scratch of a block of worlds: its layout, and what is copied in and out of it.

The block plant (:mod:`platoonlab.engine.plant`) reads everything from one vector per
block, row after row of ``LANES`` values at offsets fixed when it is compiled, so that its
world loop needs no run-time alias checks and vectorizes: the robot's state and constants,
the worlds' surface, friction zones and bumps, and the period's disturbances. This module
names those rows (:func:`layout`) and fills and empties them from the batch's bundles.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.batch import Arena, Disturbance, PlantState, Robots
from platoonlab.engine.features import hash_uniform
from platoonlab.engine.jit import inner
from platoonlab.engine.lanes import is_stored, lane
from platoonlab.engine.vecmath import LANES
from platoonlab.model import terrain as tr
from platoonlab.model.disturbance import disturbance_law
from platoonlab.model.robot import body_wrench

#: Scratch rows of one robot: its state, then its constants over the period.
ROBOT_ROWS = ("x", "y", "theta", "v", "omega", "force", "torque", "mass", "inertia", "half_track", "half_mg")
#: Scratch rows of the block's worlds: the smoothing speed and default surface.
WORLD_ROWS = ("eps", "mu0", "c0")
#: Scratch rows of the period's disturbances: d_v, d_ω at t, t + h/2, t + h, and the noise.
DIST_ROWS = ("dv1", "dw1", "dvm", "dwm", "dv4", "dw4", "noise_v", "noise_w")
#: Scratch rows of a period run without tanh: the state at its start (to run it again) and
#: a flag per world, set where a wheel's tanh argument came within :data:`SATURATED` of zero.
RETRY_ROWS = ("x_start", "y_start", "theta_start", "v_start", "omega_start", "slow_wheel")
#: |u| from which libm's and libmvec's tanh(u) are exactly ±1 (both are from |u| ≈ 19.1 on;
#: ``tests/test_vector_path.py`` checks it on the machine).
SATURATED = 22.0
#: Rows of each friction zone (a rectangle [x0, x1) × [y0, y1) with μ and c).
ZONE_ROWS = ("x0", "x1", "y0", "y1", "mu", "c")
#: Rows of each bump: centre, unit axis, half length, r² and (r − height)².
BUMP_ROWS = ("cx", "cy", "ax", "ay", "half_length", "r2", "sink2")
#: Row of each field within a zone's and a bump's rows (zone z's μ is at
#: ``ZONES + (len(ZONE_ROWS)·z + Z_MU)·Q``).
Z_X0, Z_X1, Z_Y0, Z_Y1, Z_MU, Z_C = range(len(ZONE_ROWS))
B_CX, B_CY, B_AX, B_AY, B_HALF, B_R2, B_SINK2 = range(len(BUMP_ROWS))
NZR, NBR = len(ZONE_ROWS), len(BUMP_ROWS)


def layout(lanes: int, n_zones: int, n_bumps: int) -> dict[str, int]:
    """The scratch layout of a block: the offset of every row and the scratch size.

    Parameters
    ----------
    lanes : int
        Worlds per block (the stride between rows).
    n_zones, n_bumps : int
        Friction zones and bumps per world (padded to the batch's largest).

    Returns
    -------
    dict
        ``X`` … ``HALF_MG``, ``EPS``, ``MU0``, ``C0``, ``DV1`` … ``NOISE_W``, ``X_START`` …
        ``SLOW_WHEEL`` (upper-case row names) → offset; ``ZONES`` and ``BUMPS`` → first row
        of zone 0 and bump 0 (zone z's row q is at ``ZONES + (6 z + q) · Q``); ``Q``
        (= lanes), ``LANES``, ``NZ``, ``NB`` and ``NSCRATCH`` (the scratch length).
    """
    rows = [*ROBOT_ROWS, *WORLD_ROWS, *DIST_ROWS, *RETRY_ROWS]
    out = {name.upper(): i * lanes for i, name in enumerate(rows)}
    out["ZONES"] = len(rows) * lanes
    out["BUMPS"] = out["ZONES"] + len(ZONE_ROWS) * n_zones * lanes
    out["NSCRATCH"] = out["BUMPS"] + len(BUMP_ROWS) * n_bumps * lanes
    out.update(Q=lanes, LANES=lanes, NZ=n_zones, NB=n_bumps)
    return out


#: The fewest zones and bumps a plant variant is built for: the paper arena's 4 and 2, so
#: that every arena with no more (a straight road, one patch of ice) runs the plant the
#: paper's runs compiled and cached. The rows past an arena's own are never-matching pads
#: (a zone of zero area, a bump of negative half length), which change no bit.
MIN_ZONES, MIN_BUMPS = 4, 2


def counts(arena: Arena) -> tuple[int, int]:
    """(zones, bumps) a plant variant is built for: the arena's, at least (MIN_ZONES, MIN_BUMPS).

    Parameters
    ----------
    arena : Arena
        The batch's arena bundle.
    """
    return max(int(arena.zone_mu.shape[0]), MIN_ZONES), max(int(arena.bump_cx.shape[0]), MIN_BUMPS)


# The names the helpers use, bound per variant by plant_variant.variant(); these defaults (blocks of
# LANES worlds, no zones, no bumps) make the module's own functions a valid variant.
_DEFAULT = layout(LANES, 0, 0)
X, Y, THETA, V, OMEGA, FORCE, TORQUE, MASS, INERTIA, HALF_TRACK, HALF_MG = (
    _DEFAULT[n.upper()] for n in ROBOT_ROWS
)
EPS, MU0, C0 = (_DEFAULT[n.upper()] for n in WORLD_ROWS)
DV1, DW1, DVM, DWM, DV4, DW4, NOISE_V, NOISE_W = (_DEFAULT[n.upper()] for n in DIST_ROWS)
X_START, SLOW_WHEEL = _DEFAULT["X_START"], _DEFAULT["SLOW_WHEEL"]
ZONES, BUMPS, NSCRATCH, Q, NZ, NB = (_DEFAULT[n] for n in ("ZONES", "BUMPS", "NSCRATCH", "Q", "NZ", "NB"))


@inner(error_model="numpy")
def load_world(s: np.ndarray, lo: int, across: int, arena: Arena) -> None:
    """Copy the surface, zones and bumps of the block's worlds into the scratch ``s``.

    Parameters
    ----------
    s : ndarray
        The block's scratch (:func:`layout`).
    lo : int
        First world of the block.
    across : int
        1: every lane is a robot of world lo; 0: lane i is world lo + i
        (:mod:`platoonlab.engine.lanes`).
    arena : Arena
        The batch's arena: zones (Z, Wp), bumps (B, Wp), per-world constants (Wp,).
    """
    n_zones, n_bumps = arena.zone_mu.shape[0], arena.bump_cx.shape[0]
    for i in range(LANES):
        w = lo if across else lo + i
        s[EPS + i] = arena.friction_eps[w]
        s[MU0 + i] = arena.default_mu[w]
        s[C0 + i] = arena.default_c[w]
        for z in range(NZ):
            o = ZONES + NZR * Q * z + i
            # Past the arena's zones and bumps: the terrain's inert pad rows (ZONE_PAD, BUMP_PAD).
            real = z < n_zones
            s[o + Z_X0 * Q] = arena.zone_x0[z, w] if real else tr.ZONE_PAD[tr.ZONE_X0]
            s[o + Z_X1 * Q] = arena.zone_x1[z, w] if real else tr.ZONE_PAD[tr.ZONE_X1]
            s[o + Z_Y0 * Q] = arena.zone_y0[z, w] if real else tr.ZONE_PAD[tr.ZONE_Y0]
            s[o + Z_Y1 * Q] = arena.zone_y1[z, w] if real else tr.ZONE_PAD[tr.ZONE_Y1]
            s[o + Z_MU * Q] = arena.zone_mu[z, w] if real else tr.ZONE_PAD[tr.ZONE_MU]
            s[o + Z_C * Q] = arena.zone_c[z, w] if real else tr.ZONE_PAD[tr.ZONE_C]
        for b in range(NB):
            o = BUMPS + NBR * Q * b + i
            real = b < n_bumps
            r = arena.bump_radius[b, w] if real else tr.BUMP_PAD[tr.BUMP_RADIUS]
            sink = r - (arena.bump_height[b, w] if real else tr.BUMP_PAD[tr.BUMP_HEIGHT])
            s[o + B_CX * Q] = arena.bump_cx[b, w] if real else tr.BUMP_PAD[tr.BUMP_CX]
            s[o + B_CY * Q] = arena.bump_cy[b, w] if real else tr.BUMP_PAD[tr.BUMP_CY]
            s[o + B_AX * Q] = arena.bump_ax[b, w] if real else tr.BUMP_PAD[tr.BUMP_AX]
            s[o + B_AY * Q] = arena.bump_ay[b, w] if real else tr.BUMP_PAD[tr.BUMP_AY]
            s[o + B_HALF * Q] = arena.bump_half_length[b, w] if real else tr.BUMP_PAD[tr.BUMP_HALF]
            s[o + B_R2 * Q] = r * r
            s[o + B_SINK2 * Q] = sink * sink


@inner(error_model="numpy")
def load_robot(
    s: np.ndarray,
    r: int,
    lo: int,
    across: int,
    st: PlantState,
    rob: Robots,
    tq_r: np.ndarray,
    tq_l: np.ndarray,
    gravity: np.ndarray,
) -> None:
    """Copy the block's robots' state, held actuation and constants into ``s``.

    The wheel torques become the body force and torque ``F = (τ_r + τ_l)/r_w``,
    ``τ = (τ_r − τ_l) L / r_w`` (``docs/model.md`` §2.4), and the normal load of a wheel
    ``m g / 2``.

    Parameters
    ----------
    s : ndarray
        The block's scratch (:func:`layout`).
    r : int
        The block's first robot (0 is the leader).
    lo : int
        First world of the block.
    across : int
        Whether the block's lanes are robots r, r + 1, … of world lo (1) or robot r of
        worlds lo, lo + 1, … (0; :func:`platoonlab.engine.lanes.lane`).
    st : PlantState
        The batch's plant state (R, Wp) arrays (read).
    rob : Robots
        Mass (kg), inertia (kg·m²), wheel radius and half track (m) per robot (R, Wp).
    tq_r, tq_l : ndarray
        Held right and left wheel torques (N·m), (R, Wp).
    gravity : ndarray
        Gravity per world (m/s², the arena's ``gravity``); only it is passed, not the arena,
        whose eighteen arrays would each be an argument of the compiled call.
    """
    for i in range(LANES):
        q, w = lane(r, lo, i, across, st.x.shape[0])
        s[X + i] = st.x[q, w]
        s[Y + i] = st.y[q, w]
        s[THETA + i] = st.theta[q, w]
        s[V + i] = st.v[q, w]
        s[OMEGA + i] = st.omega[q, w]
        rw = rob.wheel_radius[q, w]
        L = rob.half_track[q, w]
        s[FORCE + i], s[TORQUE + i] = body_wrench(tq_r[q, w], tq_l[q, w], rw, L)
        s[MASS + i] = rob.mass[q, w]
        s[INERTIA + i] = rob.inertia[q, w]
        s[HALF_TRACK + i] = L
        s[HALF_MG + i] = 0.5 * rob.mass[q, w] * gravity[w]


@inner(error_model="numpy")
def store_robot(s: np.ndarray, r: int, lo: int, across: int, st: PlantState) -> None:
    """Write the advanced state of the block's robots back into the batch.

    Parameters
    ----------
    s : ndarray
        The block's scratch (:func:`layout`).
    r : int
        The block's first robot.
    lo : int
        First world of the block.
    across : int
        As in :func:`load_robot` (lanes past the last robot are not written).
    st : PlantState
        The batch's plant state (written).
    """
    n_robots = st.x.shape[0]
    for i in range(LANES):
        if is_stored(r, i, across, n_robots):
            q, w = lane(r, lo, i, across, n_robots)
            st.x[q, w] = s[X + i]
            st.y[q, w] = s[Y + i]
            st.theta[q, w] = s[THETA + i]
            st.v[q, w] = s[V + i]
            st.omega[q, w] = s[OMEGA + i]


@inner(error_model="numpy")
def disturbances(
    s: np.ndarray, r: int, lo: int, across: int, k: int, dist: Disturbance, seed: np.ndarray
) -> bool:
    """Constant part and held noise of d_v, d_ω over period k; whether any is periodic.

    ``d = d₀ + A sin(2π f t) + n_k`` (``docs/model.md`` §5.1): the noise ``n_k`` of robot r in
    period k is a counter-based draw (the same in any batch); the sinusoid is added per
    stage by :func:`periodic_disturbances` when some world has one.

    Parameters
    ----------
    s : ndarray
        The block's scratch (rows DV1 … NOISE_W are written).
    r : int
        The block's first robot.
    lo : int
        First world of the block.
    across : int
        As in :func:`load_robot`.
    k : int
        Control period.
    dist : Disturbance
        Disturbance parameters per robot (R, Wp): constant force (N) and torque (N·m),
        amplitudes, frequency (Hz), noise amplitudes.
    seed : ndarray
        Per-world noise seed (Wp,).
    """
    periodic = False
    for i in range(LANES):
        q, w = lane(r, lo, i, across, dist.force.shape[0])
        nv = 0.0
        nw = 0.0
        if dist.force_noise[q, w] > 0.0 or dist.torque_noise[q, w] > 0.0:
            nv = dist.force_noise[q, w] * hash_uniform(seed[w], np.uint64(2 * q + 1), np.uint64(k))
            nw = dist.torque_noise[q, w] * hash_uniform(seed[w], np.uint64(2 * q + 2), np.uint64(k))
        # The same expression as a zero-amplitude sinusoid: d + A·0 + n.
        s[DV1 + i] = disturbance_law(dist.force[q, w], dist.force_amplitude[q, w], 0.0, nv)
        s[DW1 + i] = disturbance_law(dist.torque[q, w], dist.torque_amplitude[q, w], 0.0, nw)
        s[NOISE_V + i] = nv
        s[NOISE_W + i] = nw
        if dist.force_amplitude[q, w] != 0.0 or dist.torque_amplitude[q, w] != 0.0:
            periodic = True
    if not periodic:
        for i in range(LANES):
            s[DVM + i] = s[DV1 + i]
            s[DWM + i] = s[DW1 + i]
            s[DV4 + i] = s[DV1 + i]
            s[DW4 + i] = s[DW1 + i]
    return periodic


@inner(error_model="numpy")
def periodic_disturbances(
    s: np.ndarray, r: int, lo: int, across: int, tj: float, h: float, dist: Disturbance
) -> None:
    """d_v, d_ω at t_j, t_j + h/2 and t_j + h for a step of length h (sinusoid + held noise).

    Parameters
    ----------
    s : ndarray
        The block's scratch (rows DV1 … DW4 are written, NOISE_V/NOISE_W read).
    r : int
        The block's first robot.
    lo : int
        First world of the block.
    across : int
        As in :func:`load_robot`.
    tj : float
        Start of the step (s).
    h : float
        Step length (s).
    dist : Disturbance
        Disturbance parameters per robot (R, Wp).
    """
    for i in range(LANES):
        q, w = lane(r, lo, i, across, dist.force.shape[0])
        periodic = dist.force_amplitude[q, w] != 0.0 or dist.torque_amplitude[q, w] != 0.0
        f = dist.frequency[q, w]
        sa = math.sin(2.0 * math.pi * f * tj) if periodic else 0.0
        sm = math.sin(2.0 * math.pi * f * (tj + 0.5 * h)) if periodic else 0.0
        se = math.sin(2.0 * math.pi * f * (tj + h)) if periodic else 0.0
        fa = dist.force_amplitude[q, w]
        ta = dist.torque_amplitude[q, w]
        s[DV1 + i] = disturbance_law(dist.force[q, w], fa, sa, s[NOISE_V + i])
        s[DW1 + i] = disturbance_law(dist.torque[q, w], ta, sa, s[NOISE_W + i])
        s[DVM + i] = disturbance_law(dist.force[q, w], fa, sm, s[NOISE_V + i])
        s[DWM + i] = disturbance_law(dist.torque[q, w], ta, sm, s[NOISE_W + i])
        s[DV4 + i] = disturbance_law(dist.force[q, w], fa, se, s[NOISE_V + i])
        s[DW4 + i] = disturbance_law(dist.torque[q, w], ta, se, s[NOISE_W + i])


@inner(error_model="numpy")
def start_sharp(s: np.ndarray) -> bool:
    """Whether to try the period without tanh; if so, keep its start state and clear the flags.

    A guess, checked afterwards (:func:`restore_if_slow`): every world's wheels roll at rim
    speeds |v| − |ω| L of at least twice ``SATURATED · ε``, where tanh(v_j/ε) is ±1.

    Parameters
    ----------
    s : ndarray
        The block's scratch, loaded for the period (:func:`load_robot`, :func:`load_world`).
    """
    fast = True
    for i in range(LANES):
        rim = abs(s[V + i]) - abs(s[OMEGA + i]) * s[HALF_TRACK + i]
        fast = fast & (rim >= 2.0 * SATURATED * s[EPS + i])
    if fast:
        copy_state(s, X_START, X)
        for i in range(LANES):
            s[SLOW_WHEEL + i] = 0.0
    return fast


@inner(error_model="numpy")
def restore_if_slow(s: np.ndarray) -> bool:
    """After a period without tanh: if any wheel's argument was not saturated, undo it.

    Returns whether the period must run again with tanh (its start state is then back in
    the state rows); otherwise every tanh of the period was exactly ±1 and its result stands.

    Parameters
    ----------
    s : ndarray
        The block's scratch after the period.
    """
    slow = False
    for i in range(LANES):
        slow = slow | (s[SLOW_WHEEL + i] != 0.0)
    if slow:
        copy_state(s, X, X_START)
    return slow


@inner(error_model="numpy", forceinline=True)
def copy_state(s: np.ndarray, to: int, frm: int) -> None:
    """Copy the five consecutive state rows (x, y, θ, v, ω) at offset ``frm`` to ``to``.

    Parameters
    ----------
    s : ndarray
        The block's scratch.
    to, frm : int
        Offsets of the first row (``X`` or ``X_START`` of :func:`layout`).
    """
    for j in range(5 * LANES):
        s[to + j] = s[frm + j]
