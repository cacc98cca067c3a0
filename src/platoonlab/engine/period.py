"""The plant over one control period for a block of worlds, as the kernel runs it.

:func:`plant_period` advances worlds ``lo … lo+LANES−1`` over period k with the held
wheel torques: payload events first, then, robot by robot, the block plant
(:mod:`platoonlab.engine.plant`: load the scratch, the period's disturbances, integrate,
store), or world by world the point-wise plant when a world of the batch has a plant
extension (:func:`point_period`). :func:`near_bumps` tells the block plant when it
may skip the bump terms. The kernel (:mod:`platoonlab.engine.kernel`) compiles one copy
per plant variant, with the variant's functions bound to the upper-case names below.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine import point_advance as pa
from platoonlab.engine.batch import Batch
from platoonlab.engine.features import (
    COULOMB_VISCOUS,
    LUGRE,
    RX_C,
    RX_MU,
    XI_FMODEL,
    XI_WEAR,
    XP_WEAR_C,
    XP_WEAR_FLOOR,
    XP_WEAR_MU,
    ExtendedPlant,
    Payload,
    apply_payload,
    hash_uniform,
    wet_factors,
)
from platoonlab.engine.jitter import jitter_before, jitter_span, keep_applied
from platoonlab.engine.lanes import is_stored, lane
from platoonlab.engine.vecmath import LANES
from platoonlab.model.robot import body_wrench
from platoonlab.scenario.compile import (
    DIST_FORCE,
    DIST_FORCE_AMP,
    DIST_FORCE_NOISE,
    DIST_FREQ,
    DIST_NP,
    DIST_TORQUE,
    DIST_TORQUE_AMP,
    DIST_TORQUE_NOISE,
)

#: Margin (m) added to the distance a wheel can travel in a period when deciding that a
#: block is far from every bump.
BUMP_MARGIN = 0.1


def near_bumps(b: Batch, lo: int, across: int, r: int) -> bool:
    """Whether any wheel of the block's robots can touch a bump during the period.

    Conservative: the reach is twice the distance the robot can travel in a period at its
    current speed plus what its wheel torques, friction and disturbance can add, plus the
    half track and :data:`BUMP_MARGIN`; any non-finite state counts as near. With the
    largest μ of the world's surfaces, the period T_c and the step dt,

        a = (2 τ_max/R + |d_v,0| + |a_v| + n_v,max)/m + 2 μ_max g,
        reach = 2 (|v| + a T_c)(T_c + dt) + L + BUMP_MARGIN,

    the robot is near bump b when its centre's offsets along the bump's axis and across
    it satisfy |along| ≤ ℓ + reach and |d| ≤ √(r² − (r − h_b)²) + reach, the bump's half
    base (``docs/model.md`` §4.2). Called before each robot's
    plant period by the kernel; False lets the plant skip the bump terms.

    Parameters
    ----------
    b : Batch
        The batch; reads the state, robots, arena, disturbances and timing.
    lo : int
        The block's first world.
    across : int
        Whether the block is robots r … r + LANES − 1 of world lo (1) or robot r of worlds
        lo … lo + LANES − 1 (0; :mod:`platoonlab.engine.lanes`).
    r : int
        The block's first robot.

    Returns
    -------
    bool
        Whether any lane of the block may have a wheel on a bump this period.
    """
    st, rob, ar, dist, tm = b.state, b.robots, b.arena, b.dist, b.timing
    tc = tm.period
    for i in range(LANES):
        rr, w = lane(r, lo, i, across, st.x.shape[0])
        m = rob.mass[rr, w]
        mu = ar.default_mu[w]
        for z in range(ar.zone_mu.shape[0]):
            mu = max(mu, ar.zone_mu[z, w])
        drive = 2.0 * rob.torque_limit[rr, w] / rob.wheel_radius[rr, w]
        push = abs(dist.force[rr, w]) + abs(dist.force_amplitude[rr, w]) + abs(dist.force_noise[rr, w])
        a = (drive + push) / m + 2.0 * mu * ar.gravity[w]
        reach = 2.0 * (abs(st.v[rr, w]) + a * tc) * (tc + tm.dt) + rob.half_track[rr, w] + BUMP_MARGIN
        if not np.isfinite(reach + st.x[rr, w] + st.y[rr, w]):
            return True
        for q in range(ar.bump_cx.shape[0]):
            half = ar.bump_half_length[q, w]
            if half < 0.0:
                continue
            dx = st.x[rr, w] - ar.bump_cx[q, w]
            dy = st.y[rr, w] - ar.bump_cy[q, w]
            along = dx * ar.bump_ax[q, w] + dy * ar.bump_ay[q, w]
            perp = -dx * ar.bump_ay[q, w] + dy * ar.bump_ax[q, w]
            rad = ar.bump_radius[q, w]
            sink = rad - ar.bump_height[q, w]
            width = math.sqrt(max(rad * rad - sink * sink, 0.0))
            if abs(along) <= half + reach and abs(perp) <= width + reach:
                return True
    return False


def plant_period(
    b: Batch,
    lo: int,
    across: int,
    k: int,
    scr: np.ndarray,
    payload: Payload | None,
    ext: ExtendedPlant | None,
) -> None:
    """Advance the block's worlds over control period k with the held wheel torques.

    A block is worlds lo … lo + LANES − 1, robot by robot (``across`` = 0), or world lo
    alone, LANES robots at a time (``across`` = 1: a long platoon at the block rate;
    :mod:`platoonlab.engine.lanes`; never with plant extensions).

    Parameters
    ----------
    b : Batch
        The batch; its plant state is advanced in place (``docs/model.md`` §10.1).
    lo : int
        The block's first world.
    across : int
        1: the lanes are robots of world lo; 0: they are worlds.
    k : int
        The control period (from t_k = k·T_c to t_k + T_c).
    scr : ndarray
        The block's scratch (:func:`platoonlab.engine.scratch.layout`).
    payload : Payload or None
        Payload events (``docs/model.md`` §5.2), applied at the start of the period;
        ``None`` when no world has any.
    ext : ExtendedPlant or None
        The plant extensions; when not ``None`` the block runs the point-wise plant
        (:func:`point_period`).
    """
    tm = b.timing
    t = k * tm.period
    if ext is not None:
        _POINT(b, lo, across, k, payload, ext, scr)
        return
    _LOAD_WORLD(scr, lo, across, b.arena)
    n_robots = b.state.x.shape[0]
    for r in range(0, n_robots, LANES if across else 1):
        if payload is not None:
            for i in range(LANES):
                if is_stored(r, i, across, n_robots):
                    q, w = lane(r, lo, i, across, n_robots)
                    apply_payload(payload, w, q, t, b.state, b.robots)
        near = _NEAR(b, lo, across, r)
        _LOAD(scr, r, lo, across, b.state, b.robots, b.mem.tq_r, b.mem.tq_l, b.arena.gravity)
        periodic = _DISTURB(scr, r, lo, across, k, b.dist, b.platoon.seed)
        # Away from bumps and with every wheel rolling fast, tanh(v_j/ε) is exactly ±1: try
        # the period without it, and run it again with it if some wheel was not saturated.
        sharp = tm.shortcut and not near and _SHARP(scr)
        # The period in spans of unchanged torques: one span without jitter (docs/model.md §5.6).
        # ``a`` starts as a run-time 0: a literal 0 would type, and compile, jitter_span twice.
        a = k - k
        while a < tm.n_sub:
            e = jitter_span(
                b.loop, scr, lo, across, LANES, r, k, a, tm.n_sub, _FORCE, _TORQUE, b.mem, b.robots
            )
            _ADVANCE(scr, lo, across, near, sharp, t, tm.dt, a, e, periodic, r, b.dist)
            a = e
        if sharp and _SLOW(scr):
            # ``not sharp`` (False here) is a run-time bool: a literal False would type, and
            # compile, the whole world loop a second time.
            a = k - k
            while a < tm.n_sub:
                e = jitter_span(
                    b.loop, scr, lo, across, LANES, r, k, a, tm.n_sub, _FORCE, _TORQUE, b.mem, b.robots
                )
                _ADVANCE(scr, lo, across, near, not sharp, t, tm.dt, a, e, periodic, r, b.dist)
                a = e
        _STORE(scr, r, lo, across, b.state)
        keep_applied(b.loop, lo, across, LANES, r, b.mem)


def point_period(
    b: Batch, lo: int, across: int, k: int, payload: Payload | None, ext: ExtendedPlant, scr: np.ndarray
) -> None:
    """The point-wise plant, world by world: worlds with plant extensions (and their batch).

    Tyre wear scales μ and c by the distance travelled (``docs/model.md`` §3.7), wet
    patches by their time profile (§3.6); the robot is then integrated by
    :func:`platoonlab.engine.point_advance.advance_robot`.

    Parameters
    ----------
    b : Batch
        The batch; its plant state is advanced in place.
    lo : int
        The block's first world.
    across : int
        0 (a block across worlds: the only kind with plant extensions); passed on as the
        run-time value it is.
    k : int
        The control period.
    payload : Payload or None
        Payload events, applied at the start of the period.
    ext : ExtendedPlant
        The plant extensions' rows per world (surfaces, slopes, rough road, wet patches,
        wear) and per robot (``rx``, the wear factors and LuGre bristle states).
    scr : ndarray
        The block's scratch; its first entries hold the disturbance vector.
    """
    tm, st, rob, dist = b.timing, b.state, b.robots, b.dist
    t = k * tm.period
    dp = scr[:DIST_NP]
    for i in range(LANES):
        w = lo + i
        xi = ext.xi[w]
        xp = ext.xp[w]
        wet_factors(ext.wet[w], t, ext.wet_now[w])
        wear = xi[XI_WEAR] != 0
        lugre = xi[XI_FMODEL] == LUGRE
        plain = (
            xi[XI_FMODEL] == COULOMB_VISCOUS
            and not wear
            and ext.wet.shape[1] == 0
            and ext.slopes.shape[1] == 0
            and ext.rough.shape[1] == 0
        )
        features = (ext.slopes[w], ext.rough[w], ext.wet_now[w], xi, xp)
        seed = b.platoon.seed[w]
        for r in range(st.x.shape[0]):
            if payload is not None:
                apply_payload(payload, w, r, t, st, rob)
            rx = ext.rx[w, r]
            if wear:
                d_tr = ext.travelled[r, w]
                rx[RX_MU] = max(xp[XP_WEAR_FLOOR], 1.0 - xp[XP_WEAR_MU] * d_tr)
                rx[RX_C] = max(xp[XP_WEAR_FLOOR], 1.0 - xp[XP_WEAR_C] * d_tr)
            dp[DIST_FORCE] = dist.force[r, w]
            dp[DIST_TORQUE] = dist.torque[r, w]
            dp[DIST_FORCE_AMP] = dist.force_amplitude[r, w]
            dp[DIST_TORQUE_AMP] = dist.torque_amplitude[r, w]
            dp[DIST_FREQ] = dist.frequency[r, w]
            dp[DIST_FORCE_NOISE] = dist.force_noise[r, w]
            dp[DIST_TORQUE_NOISE] = dist.torque_noise[r, w]
            nv = 0.0
            nw = 0.0
            if dist.force_noise[r, w] > 0.0 or dist.torque_noise[r, w] > 0.0:
                nv = dist.force_noise[r, w] * hash_uniform(seed, np.uint64(2 * r + 1), np.uint64(k))
                nw = dist.torque_noise[r, w] * hash_uniform(seed, np.uint64(2 * r + 2), np.uint64(k))
            periodic = dist.force_amplitude[r, w] != 0.0 or dist.torque_amplitude[r, w] != 0.0
            x0 = st.x[r, w]
            y0 = st.y[r, w]
            m = rob.mass[r, w]
            L = rob.half_track[r, w]
            rw = rob.wheel_radius[r, w]
            force, torque = body_wrench(b.mem.tq_r[r, w], b.mem.tq_l[r, w], rw, L)
            state = (x0, y0, st.theta[r, w], st.v[r, w], st.omega[r, w])
            noise = (dp, nv, nw, periodic)
            surface = (ext.zones[w], ext.surface[w], ext.bumps[w], b.arena.friction_eps[w])
            j, tr0, tl0 = jitter_before(b.loop, w, r, k, b.mem)
            if j > 0:
                # The first j steps with the torques applied before (docs/model.md §5.6).
                body = (
                    (tr0 + tl0) / rw,
                    (tr0 - tl0) * L / rw,
                    m,
                    rob.inertia[r, w],
                    L,
                    0.5 * m * b.arena.gravity[w],
                )
                steps = (t, tm.dt, j, tm.integrator)
                state = pa.advance_robot(plain, state, body, noise, steps, surface, features, rx, lugre)
            body = (force, torque, m, rob.inertia[r, w], L, 0.5 * m * b.arena.gravity[w])
            steps = (t + j * tm.dt, tm.dt, tm.n_sub - j, tm.integrator)
            x, y, th, v, om = pa.advance_robot(plain, state, body, noise, steps, surface, features, rx, lugre)
            if wear:
                ext.travelled[r, w] += math.hypot(x - x0, y - y0)
            st.x[r, w] = x
            st.y[r, w] = y
            st.theta[r, w] = th
            st.v[r, w] = v
            st.omega[r, w] = om
            keep_applied(b.loop, w, across, 1, r, b.mem)


# Bound by the kernel per plant variant: the block plant's functions, near_bumps and the
# point-wise block.
_ADVANCE = _LOAD = _LOAD_WORLD = _STORE = _DISTURB = _NEAR = _POINT = _SHARP = _SLOW = None
# and the scratch offsets of the body force and torque rows (the jitter's spans write them).
_FORCE = _TORQUE = 0
