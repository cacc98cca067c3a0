"""The embedded engine's compiled kernel: a batch of worlds × robots, one code path.

Each world is a platoon on one path. Robots are coupled only at control instants
(a follower's reference comes from its predecessor), so a world advances as:

1. at t_k = k·T_c, for each robot leader first: project it on the path, build its
   reference (Algorithm 1), run the kinematic law and the dynamic law, convert
   (F, τ) to saturated wheel torques (paper eq. wheeltorque), log and accumulate
   metrics;
2. hold the wheel torques and integrate every robot ``n_sub`` fixed steps (RK4 or
   semi-implicit Euler) of the model of DESIGN.md §1 (:mod:`platoonlab.engine.plant`).

Issue 6's extensions (slopes and rough road, payload events, tyre wear and wet
patches, Stribeck and LuGre friction, sensing noise, a delayed / decimated / lossy
predecessor channel) are packed by :mod:`platoonlab.engine.extensions`; off, each
costs a zero-length loop or a flag test, and the results are bit-identical.

Worlds run in parallel (``prange``); nothing is allocated per step.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numba import njit, prange

from platoonlab.control.asmc import proposed_asmc_law, standard_asmc_law
from platoonlab.control.baselines import constant_law, pid_law
from platoonlab.control.kinematic import kinematic_control, posture_error, velocity_inputs
from platoonlab.engine import extensions as xt
from platoonlab.engine.layout import (  # noqa: F401
    ACC,
    ACC_BASE,
    CH,
    CHANNELS,
    NACC_BASE,
    NCH,
    NONFINITE,
    NZ,
    OK,
    SPEED,
    TRACKING,
    YAW_RATE,
    n_acc,
)

# The plant and the path queries; re-exported: the MuJoCo engine, the analysis and the
# benchmarks use them.
from platoonlab.engine.plant import (  # noqa: F401
    _advance_ext,
    _advance_plain,
    _deriv,
    _deriv_x,
    _rebind,
    _wheel_force,
    _zone_index,
)
from platoonlab.model.robot import wheel_torques
from platoonlab.model.terrain import zone_index
from platoonlab.platoon.query import _path_point, _project, _wrap_gap  # noqa: F401
from platoonlab.platoon.reference import clamp_arc, follower_reference, leader_progress

_Z0 = CH["z0"]

G, EPSF, MAXV, MAXW, MAXE, BUMPWIN = range(6)


@njit(cache=True)
def _hash_uniform(seed: np.uint64, a: np.uint64, b: np.uint64) -> float:
    """Counter-based uniform in [-1, 1): SplitMix64 of (seed, a, b).

    Counter-based so a world's noise does not depend on batching or thread order.
    """
    z = seed ^ (a * np.uint64(0x9E3779B97F4A7C15)) ^ (b * np.uint64(0xBF58476D1CE4E5B9))
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)) * (1.0 / 9007199254740992.0) * 2.0 - 1.0


@njit(cache=True)
def measure(
    x: float, y: float, th: float, v: float, om: float, r: int, k: int, seed: np.uint64,
    xp: np.ndarray,
) -> tuple[float, float, float, float, float]:
    """What robot ``r``'s controller measures at sample k: the state plus seeded noise.

    Gaussian noise of the ``[sensing]`` standard deviations on position, heading, speed
    and yaw rate, counter-based (same draws whatever the batching or the engine).
    """
    nz = np.uint64(k)
    a0 = np.uint64(16 * r + 1)
    return (
        x + xp[xt.XP_SN_POS] * xt.gauss(_hash_uniform(seed, a0, nz), _hash_uniform(seed, a0 + 1, nz)),
        y + xp[xt.XP_SN_POS] * xt.gauss(_hash_uniform(seed, a0 + 2, nz), _hash_uniform(seed, a0 + 3, nz)),
        th + xp[xt.XP_SN_TH] * xt.gauss(_hash_uniform(seed, a0 + 4, nz), _hash_uniform(seed, a0 + 5, nz)),
        v + xp[xt.XP_SN_V] * xt.gauss(_hash_uniform(seed, a0 + 6, nz), _hash_uniform(seed, a0 + 7, nz)),
        om + xp[xt.XP_SN_W] * xt.gauss(_hash_uniform(seed, a0 + 8, nz), _hash_uniform(seed, a0 + 9, nz)),
    )  # fmt: skip


@njit(cache=True)
def sensing_seed(seed: np.uint64, xi: np.ndarray) -> np.uint64:
    """The sensing noise stream of a world (scenario seed and ``[sensing].seed``).

    Compiled: the multiplication wraps modulo 2**64 as intended (numpy would warn).
    """
    return seed ^ (np.uint64(xi[xt.XI_SENSE_SEED]) * np.uint64(0xD1B54A32D192ED03))


@njit(cache=True)
def comm_seed(seed: np.uint64, xi: np.ndarray) -> np.uint64:
    """The message-loss stream of a world (scenario seed and ``[communication].seed``)."""
    return seed ^ (np.uint64(xi[xt.XI_COMM_SEED]) * np.uint64(0x8CB92BA72F3D8DD7))


@njit(cache=True)
def disturbance_at(dp: np.ndarray, seed: np.uint64, r: int, k: int, t: float) -> tuple[float, float]:
    """(d_v, d_ω) of robot ``r`` at time t in control period ``k`` (DESIGN.md §1).

    Constant + sinusoid + seeded noise held over the period, the same counter-based
    noise as the kernel's, for engines that apply disturbances once per period.
    """
    sa = math.sin(2.0 * math.pi * dp[4] * t)
    nv = 0.0
    nw = 0.0
    if dp[5] > 0.0 or dp[6] > 0.0:
        nv = dp[5] * _hash_uniform(seed, np.uint64(2 * r + 1), np.uint64(k))
        nw = dp[6] * _hash_uniform(seed, np.uint64(2 * r + 2), np.uint64(k))
    return dp[0] + dp[2] * sa + nv, dp[1] + dp[3] * sa + nw


@njit(cache=True)
def _region_acc(acc: np.ndarray, base: int, ex: float, ey: float, gap2: float) -> None:
    acc[base] += 1.0
    acc[base + 1] += ex * ex
    acc[base + 2] += ey * ey
    acc[base + 3] += gap2


@njit(cache=True)
def _comm_receive(
    hist: np.ndarray, held: np.ndarray, r: int, k: int, ps: float, pp: float, pi: int,
    xi: np.ndarray, loss: float, seed: np.uint64,
) -> tuple[float, float, int]:  # fmt: skip
    """Follower r's view of its predecessor through the channel (issue 6).

    The predecessor's (reference arc length, measured projection, reference index) at
    instant k enter a ring of ``delay + 1`` slots; the message sent at k − delay
    arrives if it was a broadcast instant ((k − delay) % period == 0) and was not lost
    (probability ``loss``, counter-based draw); otherwise the follower holds the last
    value. Delay 0, period 1, loss 0 returns (ps, pp, pi) unchanged.
    """
    d = xi[xt.XI_DELAY]
    slot = hist[r - 1, k % (d + 1)]
    slot[0] = ps
    slot[1] = pp
    slot[2] = pi
    h = held[r]
    if k == 0:
        h[0] = ps
        h[1] = pp
        h[2] = pi
    ks = k - d
    if ks >= 0 and ks % xi[xt.XI_PERIOD] == 0:
        lost = False
        if loss > 0.0:
            lost = 0.5 * (_hash_uniform(seed, np.uint64(r), np.uint64(ks)) + 1.0) < loss
        if not lost:
            src = hist[r - 1, ks % (d + 1)]
            h[0] = src[0]
            h[1] = src[1]
            h[2] = src[2]
    return h[0], h[1], int(h[2])


@njit(cache=True)
def _law(
    kind: int, p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray
) -> None:
    """Dispatch to a built-in law by kind (see :data:`BUILTIN_LAWS`).

    Built-ins are dispatched by an integer, not passed as functions, because numba
    cannot cache a kernel that takes a function argument; user laws get a kernel of
    their own from :func:`custom_kernel`.
    """
    if kind == 0:
        proposed_asmc_law(p, z, inp, dt, out)
    elif kind == 1:
        standard_asmc_law(p, z, inp, dt, out)
    elif kind == 2:
        pid_law(p, z, inp, dt, out)
    else:
        constant_law(p, z, inp, dt, out)


def _run_world_py(
    kind: int, w: int, state0, robot_p, ctrl_p, z0, kin_p, plat_p, env_p, zones, surf0, bumps,
    dist_p, seeds, px, py, pth, pk, ds, length, closed, turn, s0, ref_mode, alg_mode,
    integrator, dt, n_sub, n_ctrl, k_steady, log, acc, status, slopes, rough, wet, payload, xp,
    xi,
):  # fmt: skip
    R = state0.shape[1]
    Z = zones.shape[1]
    B = bumps.shape[1]
    Tc = dt * n_sub
    st = state0[w].copy()
    z = z0[w].copy()
    inp = np.zeros(8)
    out = np.zeros(6)
    ch = np.zeros((R, 31))
    s_ref = np.zeros(R)
    s_proj = np.zeros(R)
    hint = np.zeros(R, dtype=np.int64)
    ref_idx = np.zeros(R, dtype=np.int64)
    vc_prev = np.zeros(R)
    wc_prev = np.zeros(R)
    hold = np.zeros((R, 2))
    for r in range(R):
        hint[r] = int(round(s0[w, r] / ds)) % px.shape[0] if closed else int(round(s0[w, r] / ds))
    window = int(1.0 / ds) + 2
    k1 = kin_p[w, 0]
    k2 = kin_p[w, 1]
    k3 = kin_p[w, 2]
    vd = kin_p[w, 3]
    gap = plat_p[w, 0]
    start = plat_p[w, 1]
    ramp = plat_p[w, 2]
    grav = env_p[w, G]
    eps = env_p[w, EPSF]
    do_log = log.shape[2] > 0
    zw = zones[w]
    sw = surf0[w]
    bw = bumps[w]
    seed = np.uint64(seeds[w])
    # --- issue 6 extensions (see engine.extensions); all off by default
    xiw = xi[w]
    xpw = xp[w]
    wet_now = np.zeros((wet.shape[1], xt.WET_NP))
    ext = (slopes[w], rough[w], wet_now, xiw, xpw)
    rx = np.zeros((R, xt.NRX))
    rx[:, xt.RX_MU] = 1.0
    rx[:, xt.RX_C] = 1.0
    mass = robot_p[w, :, 0].copy()
    inertia = robot_p[w, :, 1].copy()
    events = payload[w]
    fired = np.zeros((events.shape[0], R), dtype=np.bool_)
    wear = xiw[xt.XI_WEAR] != 0
    travelled = np.zeros(R)
    lugre = xiw[xt.XI_FMODEL] == xt.LUGRE
    # The paper's plant, no plant extension on: the fast right-hand side (see _rhs).
    plain = (xiw[xt.XI_FMODEL] == xt.COULOMB_VISCOUS and not wear and wet.shape[1] == 0
             and slopes.shape[1] == 0 and rough.shape[1] == 0)  # fmt: skip
    sense = xiw[xt.XI_SENSE] != 0
    sseed = sensing_seed(seed, xiw)
    comm = xiw[xt.XI_COMM] != 0
    cseed = comm_seed(seed, xiw)
    hist = np.zeros((R, (xiw[xt.XI_DELAY] if comm else 0) + 1, 3))
    held = np.zeros((R, 3))
    s_meas = np.zeros(R)
    for k in range(n_ctrl + 1):
        t = k * Tc
        s_lead, vd_t = leader_progress(t, vd, ramp)
        steady = k >= k_steady
        if wet.shape[1] > 0:
            xt.wet_factors(wet[w], t, wet_now)
        for r in range(R):
            x = st[r, 0]
            y = st[r, 1]
            th = st[r, 2]
            v = st[r, 3]
            om = st[r, 4]
            # --- divergence guard on the state at this sample
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(th)
                    and np.isfinite(v) and np.isfinite(om)):  # fmt: skip
                status[w, 0] = NONFINITE
            elif abs(v) > env_p[w, MAXV]:
                status[w, 0] = SPEED
            elif abs(om) > env_p[w, MAXW]:
                status[w, 0] = YAW_RATE
            if status[w, 0] != OK:
                status[w, 1] = r
                status[w, 2] = k
                return
            sp, hint[r] = _project(x, y, hint[r], px, py, ds, closed, window)
            s_proj[r] = sp
            # --- what the controller measures (issue 6 sensing noise; exact when off)
            xm, ym, thm, vm, omm = x, y, th, v, om
            spm = sp
            if sense:
                xm, ym, thm, vm, omm = measure(x, y, th, v, om, r, k, sseed, xpw)
                spm, _ = _project(xm, ym, hint[r], px, py, ds, closed, window)
            s_meas[r] = spm
            # --- reference, paper Algorithm 1 (DESIGN.md §3)
            snap = False
            if r == 0:
                sr = start + s_lead
                ref_idx[0] = int(math.floor((sr % length if closed else sr) / ds))
                sr = clamp_arc(sr, length, closed, px.shape[0], ds)
            else:
                # The predecessor's information, through the channel when there is one.
                ps = s_ref[r - 1]
                pp = s_meas[r - 1]
                pi = ref_idx[r - 1]
                if comm:
                    ps, pp, pi = _comm_receive(hist, held, r, k, ps, pp, pi, xiw,
                                               xpw[xt.XP_LOSS], cseed)  # fmt: skip
                base = ps if ref_mode == 0 else pp
                i_pred = pi if ref_mode == 0 else int(math.floor(base / ds))
                sr, idx, snap = follower_reference(base, i_pred, gap, ds, px.shape[0], length,
                                                   closed, alg_mode == 1)  # fmt: skip
                if snap:
                    ref_idx[r] = idx
            s_ref[r] = sr
            xr, yr, thr, kap = _path_point(sr, px, py, pth, pk, ds, length, closed, turn, snap)
            e1, e2, e3 = posture_error(xm, ym, thm, xr, yr, thr)
            ex = xr - x
            ey = yr - y
            epos = math.sqrt(ex * ex + ey * ey)
            if epos > env_p[w, MAXE]:
                status[w, 0] = TRACKING
                status[w, 1] = r
                status[w, 2] = k
                return
            # On an open path a reference that reached the end stops there.
            vd_r = vd_t if closed or sr < (px.shape[0] - 1) * ds - 1e-12 else 0.0
            vc, wc = kinematic_control(e1, e2, e3, vd_r, vd_r * kap, k1, k2, k3)
            velocity_inputs(inp, vm, omm, vc, wc, vc_prev[r], wc_prev[r], Tc, k == 0)
            vc_prev[r] = vc
            wc_prev[r] = wc
            zr = z[r]
            c = ch[r]
            # Log the controller state used at t_k (before the law updates it).
            for q in range(NZ):
                c[_Z0 + q] = zr[q]
            _law(kind, ctrl_p[w, r], zr, inp, Tc, out)
            # --- paper eq. wheeltorque, with the motor's saturation
            Rw = robot_p[w, r, 2]
            L = robot_p[w, r, 3]
            tmax = robot_p[w, r, 4]
            tq_r, tq_l = wheel_torques(out[0], out[1], Rw, L, tmax)
            hold[r, 0] = tq_r
            hold[r, 1] = tq_l
            zone = zone_index(x, y, zw)
            c[0] = x
            c[1] = y
            c[2] = th
            c[3] = v
            c[4] = om
            c[5] = xr
            c[6] = yr
            c[7] = thr
            c[8] = vc
            c[9] = wc
            c[10] = inp[0]
            c[11] = inp[1]
            c[12] = (tq_r + tq_l) / Rw
            c[13] = (tq_r - tq_l) * L / Rw
            c[14] = tq_r
            c[15] = tq_l
            c[16] = sp
            c[17] = sr
            c[18] = zone
            for q in range(4):
                c[19 + q] = out[2 + q]
            if do_log:
                # An element loop, not `log[w, r, k, :] = c`: the slice assignment pulls in
                # numba's shape-mismatch error formatting, ~3 s of the cold compile.
                for q in range(c.shape[0]):
                    log[w, r, k, q] = c[q]
            # --- running metrics (metrics/ reads these; see metrics.tracking)
            a = acc[w, r]
            a[0] += 1.0
            a[1] += ex * ex
            a[2] += ey * ey
            if steady:
                a[3] += 1.0
                a[4] += ex * ex
                a[5] += ey * ey
            a[6] = max(a[6], epos)
            a[7] += 0.5 * (tq_r * tq_r + tq_l * tq_l)
            if k > 0:
                a[8] += abs(tq_r - a[9]) + abs(tq_l - a[10])
            a[9] = tq_r
            a[10] = tq_l
            gap2 = 0.0
            if r > 0:
                g_err = gap - _wrap_gap(s_proj[r - 1] - sp, length, closed)
                e_err = gap - math.sqrt((ch[r - 1, 0] - x) ** 2 + (ch[r - 1, 1] - y) ** 2)
                gap2 = g_err * g_err
                a[11] += gap2
                a[12] += e_err * e_err
                a[13] = max(a[13], abs(g_err))
                if steady:
                    a[14] += gap2
                    a[15] += e_err * e_err
                a[16] = max(a[16], abs(e_err))
            region = zone if zone >= 0 else Z
            _region_acc(a, NACC_BASE + 4 * region, ex, ey, gap2)
            for b in range(B):
                # Near a bump: within bump_window of its axis segment.
                dx = x - bw[b, 0]
                dy = y - bw[b, 1]
                along = dx * bw[b, 2] + dy * bw[b, 3]
                if bw[b, 6] < 0.0:
                    continue
                along = min(max(along, -bw[b, 6]), bw[b, 6])
                qx = dx - along * bw[b, 2]
                qy = dy - along * bw[b, 3]
                if qx * qx + qy * qy <= env_p[w, BUMPWIN] ** 2:
                    _region_acc(a, NACC_BASE + 4 * (Z + 1) + 4 * b, ex, ey, gap2)
        if k == n_ctrl:
            break
        # --- hold the wheel torques and integrate each robot over the period
        for r in range(R):
            if events.shape[0] > 0:
                xt.apply_payload(events, fired, r, t, st[r, 0], st[r, 1], mass, inertia)
            if wear:
                d_tr = travelled[r]
                rx[r, xt.RX_MU] = max(xpw[xt.XP_WEAR_FLOOR], 1.0 - xpw[xt.XP_WEAR_MU] * d_tr)
                rx[r, xt.RX_C] = max(xpw[xt.XP_WEAR_FLOOR], 1.0 - xpw[xt.XP_WEAR_C] * d_tr)
            rxr = rx[r]
            m = mass[r]
            J = inertia[r]
            Rw = robot_p[w, r, 2]
            L = robot_p[w, r, 3]
            force = (hold[r, 0] + hold[r, 1]) / Rw
            torque = (hold[r, 0] - hold[r, 1]) * L / Rw
            half_mg = 0.5 * m * grav
            dp = dist_p[w, r]
            nv = 0.0
            nw = 0.0
            # Skip the sines of a zero-amplitude disturbance (0 · sin = 0, bit for bit).
            periodic = dp[2] != 0.0 or dp[3] != 0.0
            if dp[5] > 0.0 or dp[6] > 0.0:
                nv = dp[5] * _hash_uniform(seed, np.uint64(2 * r + 1), np.uint64(k))
                nw = dp[6] * _hash_uniform(seed, np.uint64(2 * r + 2), np.uint64(k))
            x = st[r, 0]
            y = st[r, 1]
            th = st[r, 2]
            v = st[r, 3]
            om = st[r, 4]
            # Worlds with no plant extension take the fast right-hand side (see _rhs_plain).
            if plain:
                x, y, th, v, om = _advance_plain(
                    x, y, th, v, om, force, torque, m, J, L, half_mg, dp, nv, nw, periodic, t, dt,
                    n_sub, integrator, zw, sw, bw, eps, ext, rxr, lugre)  # fmt: skip
            else:
                x, y, th, v, om = _advance_ext(
                    x, y, th, v, om, force, torque, m, J, L, half_mg, dp, nv, nw, periodic, t, dt,
                    n_sub, integrator, zw, sw, bw, eps, ext, rxr, lugre)  # fmt: skip
            if wear:
                travelled[r] += math.hypot(x - st[r, 0], y - st[r, 1])
            st[r, 0] = x
            st[r, 1] = y
            st[r, 2] = th
            st[r, 3] = v
            st[r, 4] = om




def _simulate_py(
    kind, state0, robot_p, ctrl_p, z0, kin_p, plat_p, env_p, zones, surf0, bumps, dist_p,
    seeds, px, py, pth, pk, ds, length, closed, turn, s0, ref_mode, alg_mode, integrator,
    dt, n_sub, n_ctrl, k_steady, log, acc, status, slopes, rough, wet, payload, xp, xi,
):  # fmt: skip
    """Run a batch of worlds; arrays are (worlds, robots, …). See the module docstring.

    ``log`` has shape (W, R, n_ctrl + 1, NCH), or (W, R, 0, NCH) to skip time series;
    ``acc`` (W, R, n_acc) receives the running metrics; ``status`` (W, 3) receives
    (cause, robot, sample) of a divergence, cause 0 when the run completed. The trailing
    ``slopes, rough, wet, payload, xp, xi`` are issue 6's extensions
    (:mod:`platoonlab.engine.extensions`).
    """
    for w in prange(state0.shape[0]):
        # np.int64: the parfor types its index uint64 while typing `simulate` sees int64;
        # without the cast _run_world compiles twice (~5 s of the cold compile).
        _run_world(kind, np.int64(w), state0, robot_p, ctrl_p, z0, kin_p, plat_p, env_p, zones, surf0,
                   bumps, dist_p, seeds, px, py, pth, pk, ds, length, closed, turn, s0,
                   ref_mode, alg_mode, integrator, dt, n_sub, n_ctrl, k_steady, log, acc,
                   status, slopes, rough, wet, payload, xp, xi)  # fmt: skip


#: Built-in laws and the integer the kernel dispatches them by.
BUILTIN_LAWS = {proposed_asmc_law: 0, standard_asmc_law: 1, pid_law: 2, constant_law: 3}

# Two compiled specialisations of the one source (_run_world_py / _simulate_py), each
# compiled on first use and cached on disk: with or without issue 6's plant extensions
# (the extended plant adds ~8 s to a cold compile that the paper's scenario never needs).
# Both run the worlds with prange: even for one world the parfor build runs ~2x faster
# than a plain loop (measured; the serial build is not kept).
_run_world_plain = njit(cache=True)(
    _rebind(_run_world_py, "_run_world_plain", _advance_ext=_advance_plain)
)
_run_world_ext = njit(cache=True)(_rebind(_run_world_py, "_run_world_ext"))
_run_world = _run_world_ext  # _simulate_py's world; each kernel rebinds it
_KERNELS = {
    ext: njit(cache=True, parallel=True)(_rebind(
        _simulate_py, f"simulate_{'ext' if ext else 'plain'}",
        _run_world=_run_world_ext if ext else _run_world_plain))
    for ext in (False, True)
}  # fmt: skip


def kernel_for(extended: bool) -> Callable[..., None]:
    """The compiled kernel for a batch, with the extended plant or the paper's only.

    Both run the same world code (:func:`_run_world_py`); ``extended`` must be true when
    any world uses a plant extension (see :func:`plant_extended`).
    """
    return _KERNELS[bool(extended)]


def plant_extended(xi: np.ndarray, slopes: np.ndarray, rough: np.ndarray, wet: np.ndarray) -> bool:
    """Whether any world of a batch needs the extended plant (the kernel's ``plain`` test)."""
    return bool(
        np.any(xi[:, xt.XI_FMODEL] != xt.COULOMB_VISCOUS) or np.any(xi[:, xt.XI_WEAR] != 0)
        or wet.shape[1] > 0 or slopes.shape[1] > 0 or rough.shape[1] > 0
    )  # fmt: skip


@functools.cache
def custom_kernel(law: Callable[..., None]) -> Callable[..., None]:
    """A kernel for a user law: the same world code with ``_law`` rebound.

    Not cached on disk (numba cannot cache closures over functions): the first run of
    a process compiles it.
    """

    @njit
    def adapter(kind, p, z, inp, dt, out):  # noqa: ANN001, ANN202
        law(p, z, inp, dt, out)

    world = njit(_rebind(_run_world_py, "_run_world_custom", _law=adapter))
    return njit(parallel=True)(_rebind(_simulate_py, "simulate_custom", _run_world=world))
