"""The embedded engine's compiled kernel: a batch of worlds × robots, one code path.

Each world is a platoon on one path. Robots are coupled only at control instants
(a follower's reference comes from its predecessor), so a world advances as:

1. at t_k = k·T_c, for each robot leader first: project it on the path, build its
   reference (Algorithm 1), run the kinematic law and the dynamic law, convert
   (F, τ) to saturated wheel torques (paper eq. wheeltorque), log and accumulate
   metrics;
2. hold the wheel torques and integrate every robot ``n_sub`` fixed steps (RK4 or
   semi-implicit Euler) of the model of DESIGN.md §1.

Issue 6's extensions (slopes and rough road, payload events, tyre wear and wet
patches, Stribeck and LuGre friction, sensing noise, a delayed / decimated / lossy
predecessor channel) are packed by :mod:`platoonlab.engine.extensions`; off, each
costs a zero-length loop or a flag test, and the results are bit-identical.

Worlds run in parallel (``prange``); nothing is allocated per step.
"""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Callable

import numpy as np
from numba import njit, prange

from platoonlab.control.asmc import proposed_asmc_law, standard_asmc_law
from platoonlab.control.baselines import constant_law, pid_law
from platoonlab.control.kinematic import kinematic_control, posture_error, velocity_inputs
from platoonlab.engine import extensions as xt
from platoonlab.model.friction import (
    body_friction,
    lugre_advance,
    lugre_force,
    stribeck_friction,
    wheel_friction,
)
from platoonlab.model.robot import wheel_torques
from platoonlab.model.terrain import bump_gradient, terrain_gradient, zone_index
from platoonlab.platoon.reference import clamp_arc, follower_reference, leader_progress

# Logged channels per robot and control sample.
CHANNELS = (
    "x", "y", "theta", "v", "omega", "x_ref", "y_ref", "theta_ref", "v_c", "omega_c",
    "e_v", "e_omega", "F", "tau", "tau_r", "tau_l", "s_path", "s_ref", "zone",
    "s_v", "s_w", "rho_v", "rho_w",
    "z0", "z1", "z2", "z3", "z4", "z5", "z6", "z7",
)  # fmt: skip
NCH = len(CHANNELS)
CH = {name: i for i, name in enumerate(CHANNELS)}
_Z0 = CH["z0"]
NZ = 8

# Accumulator layout per robot: 17 scalars, then 4 per zone (+ default) and per bump:
# (n, Σex², Σey², Σgap²).
ACC_BASE = (
    "n", "ex2", "ey2", "n_steady", "ex2_steady", "ey2_steady", "max_pos",
    "effort2", "tv_torque", "prev_tau_r", "prev_tau_l",
    "gap2", "gap_euclid2", "max_gap", "gap2_steady", "gap_euclid2_steady", "max_gap_euclid",
)  # fmt: skip
NACC_BASE = len(ACC_BASE)
ACC = {name: i for i, name in enumerate(ACC_BASE)}

# Divergence causes (status[w, 0]).
OK, NONFINITE, SPEED, YAW_RATE, TRACKING = 0, 1, 2, 3, 4

G, EPSF, MAXV, MAXW, MAXE, BUMPWIN = range(6)


# The wheel-force chain (_wheel_force_x, _wheel_surface and the zone, terrain and
# Coulomb-viscous friction functions) is inlined into _deriv_x at numba-IR level
# (inline="always"): numba compiles them as separate functions that LLVM does not
# inline, and the calls cost ~20% of a step. Same operations in the same order, so
# bit-identical. _deriv_x itself stays a call: inlining its five RK4/Euler call sites
# too gains ~8% more but doubles the cold compile. Stribeck/LuGre stay calls.
_zone_index = njit(cache=True, inline="always")(zone_index.py_func)
_terrain_gradient = njit(cache=True, inline="always")(terrain_gradient.py_func)
_wheel_friction = njit(cache=True, inline="always")(wheel_friction.py_func)
_body_friction = njit(cache=True, inline="always")(body_friction.py_func)
_bump_gradient = njit(cache=True, inline="always")(bump_gradient.py_func)


def n_acc(n_zones: int, n_bumps: int) -> int:
    """Length of the accumulator row of one robot."""
    return NACC_BASE + 4 * (n_zones + 1) + 4 * n_bumps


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


@njit(cache=True, inline="always")
def _surface(xw: float, yw: float, zones: np.ndarray, surf0: np.ndarray) -> tuple[float, float]:
    """(μ, c) of the first zone containing (xw, yw), else of the default surface."""
    z = _zone_index(xw, yw, zones)
    if z >= 0:
        return zones[z, 4], zones[z, 5]
    return surf0[0], surf0[1]


@njit(cache=True, inline="always")
def _flat_cos(gx: float, gy: float) -> float:
    """cos β of the terrain slope; exactly 1 on flat ground (most of the time), no sqrt."""
    return 1.0 if gx == 0.0 and gy == 0.0 else 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)


@njit(cache=True, inline="always")
def _wheel_surface(
    xw: float, yw: float, zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray,
    ext: tuple, rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """(μ, c, ∂h/∂x, ∂h/∂y, cos β) at a wheel's contact point (xw, yw).

    μ and c of the zone under it, scaled by the robot's tyre wear (``rx``) and by any
    wet patch; the terrain gradient of bumps, slopes and rough road.
    """
    mu, c = _surface(xw, yw, zones, surf0)
    mu *= rx[xt.RX_MU]
    c *= rx[xt.RX_C]
    wet = ext[2]
    for p in range(wet.shape[0]):
        if wet[p, 0] <= xw < wet[p, 1] and wet[p, 2] <= yw < wet[p, 3]:
            mu *= wet[p, 4]
            c *= wet[p, 5]
    gx, gy = _terrain_gradient(xw, yw, bumps, ext[0], ext[1])
    return mu, c, gx, gy, _flat_cos(gx, gy)


@njit(cache=True, inline="always")
def _wheel_force(
    xw: float, yw: float, vw: float, cth: float, sth: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
) -> tuple[float, float]:  # fmt: skip
    """(friction, gravity-along-heading) of one wheel at (xw, yw), issue-6 features off.

    The paper's plant: zone friction (paper eq. friction_eq) and bump slopes only. The
    kernel's fast path; equal to :func:`_wheel_force_x` with every extension off.
    """
    mu, c = _surface(xw, yw, zones, surf0)
    gx, gy = _bump_gradient(xw, yw, bumps)
    inv = _flat_cos(gx, gy)
    return _wheel_friction(vw, mu, c, half_mg * inv, eps), half_mg * (gx * cth + gy * sth) * inv


@njit(cache=True, inline="always")
def _wheel_force_x(
    xw: float, yw: float, vw: float, cth: float, sth: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
    ext: tuple, rx: np.ndarray, zb: float,
) -> tuple[float, float]:  # fmt: skip
    """(friction, gravity-along-heading) of one wheel at contact point (xw, yw).

    The friction model is ``ext[3]`` (``xi`` row): Coulomb + viscous (paper eq.
    friction_eq), Stribeck, or LuGre with bristle deflection ``zb``.
    """
    mu, c, gx, gy, inv = _wheel_surface(xw, yw, zones, surf0, bumps, ext, rx)
    # N = (mg/2) cos β; gravity along the heading (mg/2) sin β for slope ∂h/∂s.
    model = ext[3][xt.XI_FMODEL]
    if model == xt.COULOMB_VISCOUS:
        f = _wheel_friction(vw, mu, c, half_mg * inv, eps)
    else:
        xp = ext[4]
        mu_s = xp[xt.XP_SRATIO] * mu
        if model == xt.STRIBECK:
            f = stribeck_friction(vw, mu, mu_s, xp[xt.XP_VS], c, half_mg * inv, eps)
        else:
            n = half_mg * inv
            f = lugre_force(vw, zb, mu * n, mu_s * n, xp[xt.XP_VS], xp[xt.XP_SIGMA0],
                            xp[xt.XP_SIGMA1], c)  # fmt: skip
    return f, half_mg * (gx * cth + gy * sth) * inv


@njit(cache=True)
def _lugre_step(
    x: float, y: float, th: float, v: float, w: float, L: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, ext: tuple, rx: np.ndarray,
    h: float,
) -> None:  # fmt: skip
    """Advance both wheels' LuGre bristle states (``rx``) over one physics step h."""
    cth = math.cos(th)
    sth = math.sin(th)
    xp = ext[4]
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        mu, _c, _gx, _gy, inv = _wheel_surface(x + sgn * L * sth, y - sgn * L * cth, zones,
                                               surf0, bumps, ext, rx)  # fmt: skip
        n = half_mg * inv
        q = xt.RX_ZR + side
        rx[q] = lugre_advance(rx[q], v + sgn * w * L, mu * n, xp[xt.XP_SRATIO] * mu * n,
                              xp[xt.XP_VS], xp[xt.XP_SIGMA0], h)  # fmt: skip


@njit(cache=True)
def _deriv(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Right-hand side of DESIGN.md §1 with issue 6's features off (the fast path).

    Kinematics (paper eq. kin) and eq. dyn: ``m v̇ = F − f_v − d_v − g_v``,
    ``J ω̇ = τ − f_ω − d_ω − g_ω``; equal to :func:`_deriv_x` with every extension off.
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = _wheel_force(x + L * sth, y - L * cth, v + w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps)  # fmt: skip
    fl, gl = _wheel_force(x - L * sth, y + L * cth, v - w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps)  # fmt: skip
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


@njit(cache=True)
def _deriv_x(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
    ext: tuple, rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Right-hand side of DESIGN.md §1: kinematics (paper eq. kin) and eq. dyn.

    ``m v̇ = F − f_v − d_v − g_v``, ``J ω̇ = τ − f_ω − d_ω − g_ω`` with per-wheel
    friction from the zone under each wheel (right wheel at −L, left at +L laterally).
    ``ext`` = (slopes, rough, wet patches now, xi row, xp row) and ``rx`` the robot's
    friction state (see :mod:`platoonlab.engine.extensions`).
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = _wheel_force_x(x + L * sth, y - L * cth, v + w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps, ext, rx, rx[xt.RX_ZR])  # fmt: skip
    fl, gl = _wheel_force_x(x - L * sth, y + L * cth, v - w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps, ext, rx, rx[xt.RX_ZL])  # fmt: skip
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


@njit(cache=True)
def _path_point(
    s: float, px: np.ndarray, py: np.ndarray, pth: np.ndarray, pk: np.ndarray,
    ds: float, length: float, closed: bool, turn: float, snap: bool,
) -> tuple[float, float, float, float]:  # fmt: skip
    """(x, y, θ, κ) at arc length s: O(1) lookup on the uniform table, linear inside."""
    n = px.shape[0]
    if closed:
        s = s % length
    else:
        s = min(max(s, 0.0), (n - 1) * ds)
    u = s / ds
    i = int(math.floor(u))
    if i >= n:
        i = n - 1
    if snap:
        return px[i], py[i], pth[i], pk[i]
    f = u - i
    j = i + 1
    thj = 0.0
    if j >= n:
        if closed:
            j = 0
            thj = turn
        else:
            j = n - 1
    thj += pth[j]
    return (px[i] + f * (px[j] - px[i]), py[i] + f * (py[j] - py[i]),
            pth[i] + f * (thj - pth[i]), pk[i] + f * (pk[j] - pk[i]))  # fmt: skip


@njit(cache=True)
def _project(
    x: float, y: float, hint: int, px: np.ndarray, py: np.ndarray, ds: float,
    closed: bool, window: int,
) -> tuple[float, int]:  # fmt: skip
    """Arc length of the projection of (x, y) on the path, searched near ``hint``.

    A local search (±window points) keeps the projection on the branch the robot is
    on where the figure-eight crosses itself.
    """
    n = px.shape[0]
    best = hint
    best_d = 1e300
    for off in range(-window, window + 1):
        i = hint + off
        if closed:
            i = i % n
        elif i < 0 or i >= n:
            continue
        d = (px[i] - x) ** 2 + (py[i] - y) ** 2
        if d < best_d:
            best_d = d
            best = i
    # Refine on the two segments around the nearest point.
    s_best = best * ds
    d_best = best_d
    for a_off in (-1, 0):
        a = best + a_off
        b = a + 1
        if closed:
            a = a % n
            b = b % n
        elif a < 0 or b >= n:
            continue
        ex = px[b] - px[a]
        ey = py[b] - py[a]
        seg2 = ex * ex + ey * ey
        t = ((x - px[a]) * ex + (y - py[a]) * ey) / seg2
        t = min(max(t, 0.0), 1.0)
        qx = px[a] + t * ex - x
        qy = py[a] + t * ey - y
        d = qx * qx + qy * qy
        if d < d_best:
            d_best = d
            s_best = (best + a_off + t) * ds
    if closed:
        s_best = s_best % (n * ds)
    return s_best, best


@njit(cache=True)
def _wrap_gap(g: float, length: float, closed: bool) -> float:
    """Wrap an arc-length difference to (−length/2, length/2] on a closed path."""
    if closed:
        g = g % length
        if g > 0.5 * length:
            g -= length
    return g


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


def _advance_py(
    x: float, y: float, th: float, v: float, om: float, force: float, torque: float, m: float,
    J: float, L: float, half_mg: float, dp: np.ndarray, nv: float, nw: float, periodic: bool,
    t: float, dt: float, n_sub: int, integrator: int, zw: np.ndarray, sw: np.ndarray,
    bw: np.ndarray, eps: float, ext: tuple, rxr: np.ndarray, lugre: bool,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Integrate one robot over a control period with its wheel torques held.

    ``n_sub`` fixed steps of RK4 (``integrator`` 0) or semi-implicit Euler of the plant
    ``_RHS`` (DESIGN.md §1). Compiled twice, as :func:`_advance_plain` and
    :func:`_advance_ext`, with ``_RHS`` bound to the fast or the extended right-hand side.
    """
    for j in range(n_sub):
        tj = t + j * dt
        if integrator == 0:
            sa = math.sin(2.0 * math.pi * dp[4] * tj) if periodic else 0.0
            sm = math.sin(2.0 * math.pi * dp[4] * (tj + 0.5 * dt)) if periodic else 0.0
            se = math.sin(2.0 * math.pi * dp[4] * (tj + dt)) if periodic else 0.0
            a1, b1, c1, d1, e1_ = _RHS(
                th, v, om, x, y, force, torque, m, J, L, half_mg,
                dp[0] + dp[2] * sa + nv, dp[1] + dp[3] * sa + nw, zw, sw, bw, eps, ext,
                rxr)  # fmt: skip
            h = 0.5 * dt
            a2, b2, c2, d2, e2_ = _RHS(
                th + h * c1, v + h * d1, om + h * e1_, x + h * a1, y + h * b1, force,
                torque, m, J, L, half_mg, dp[0] + dp[2] * sm + nv,
                dp[1] + dp[3] * sm + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            a3, b3, c3, d3, e3_ = _RHS(
                th + h * c2, v + h * d2, om + h * e2_, x + h * a2, y + h * b2, force,
                torque, m, J, L, half_mg, dp[0] + dp[2] * sm + nv,
                dp[1] + dp[3] * sm + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            a4, b4, c4, d4, e4_ = _RHS(
                th + dt * c3, v + dt * d3, om + dt * e3_, x + dt * a3, y + dt * b3,
                force, torque, m, J, L, half_mg, dp[0] + dp[2] * se + nv,
                dp[1] + dp[3] * se + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            if lugre:
                _LUGRE(x, y, th, v, om, L, half_mg, zw, sw, bw, ext, rxr, dt)
            s6 = dt / 6.0
            x += s6 * (a1 + 2 * a2 + 2 * a3 + a4)
            y += s6 * (b1 + 2 * b2 + 2 * b3 + b4)
            th += s6 * (c1 + 2 * c2 + 2 * c3 + c4)
            v += s6 * (d1 + 2 * d2 + 2 * d3 + d4)
            om += s6 * (e1_ + 2 * e2_ + 2 * e3_ + e4_)
        else:
            sa = math.sin(2.0 * math.pi * dp[4] * tj) if periodic else 0.0
            a1, b1, c1, d1, e1_ = _RHS(
                th, v, om, x, y, force, torque, m, J, L, half_mg,
                dp[0] + dp[2] * sa + nv, dp[1] + dp[3] * sa + nw, zw, sw, bw, eps, ext,
                rxr)  # fmt: skip
            if lugre:
                _LUGRE(x, y, th, v, om, L, half_mg, zw, sw, bw, ext, rxr, dt)
            # Semi-implicit (symplectic) Euler: velocities first, then the pose.
            v += dt * d1
            om += dt * e1_
            th += dt * om
            x += dt * v * math.cos(th)
            y += dt * v * math.sin(th)
    return x, y, th, v, om


@njit(cache=True, inline="always")
def _rhs_plain(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float, ext: tuple,
    rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """:func:`_deriv` with the extension arguments ignored (never read)."""
    return _deriv(th, v, w, x, y, force, torque, m, J, L, half_mg, dv, dw, zones, surf0, bumps, eps)


@njit(cache=True, inline="always")
def _rhs_ext(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float, ext: tuple,
    rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """:func:`_deriv_x`: the plant with issue 6's extensions."""
    return _deriv_x(th, v, w, x, y, force, torque, m, J, L, half_mg, dv, dw, zones, surf0, bumps,
                    eps, ext, rx)  # fmt: skip


@njit(cache=True, inline="always")
def _lugre_off(
    x: float, y: float, th: float, v: float, w: float, L: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, ext: tuple, rx: np.ndarray,
    h: float,
) -> None:  # fmt: skip
    """No bristle state on the plain plant."""


def _rebind(fn: Callable[..., object], name: str, **names: object) -> Callable[..., object]:
    """A copy of ``fn`` named ``name`` whose globals ``names`` are rebound.

    One source, two compiled specialisations: numba cannot cache a kernel that takes a
    function argument. The distinct name keeps their on-disk caches apart.
    """
    glb = dict(fn.__globals__)
    glb.update(names)
    out = types.FunctionType(fn.__code__, glb, name, fn.__defaults__)
    out.__qualname__ = name
    return out


# _advance_py's plant and bristle step; each compiled copy rebinds them.
_RHS = _rhs_ext
_LUGRE = _lugre_step

# Reading the extension arrays inside every RK4 stage costs ~1.5x, so the plain plant
# gets its own integrator in which they are never touched.
_advance_plain = njit(cache=True)(
    _rebind(_advance_py, "_advance_plain", _RHS=_rhs_plain, _LUGRE=_lugre_off)
)
_advance_ext = njit(cache=True)(
    _rebind(_advance_py, "_advance_ext", _RHS=_rhs_ext, _LUGRE=_lugre_step)
)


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
    sseed = seed ^ (np.uint64(xiw[xt.XI_SENSE_SEED]) * np.uint64(0xD1B54A32D192ED03))
    comm = xiw[xt.XI_COMM] != 0
    cseed = seed ^ (np.uint64(xiw[xt.XI_COMM_SEED]) * np.uint64(0x8CB92BA72F3D8DD7))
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
                nz = np.uint64(k)
                a0 = np.uint64(16 * r + 1)
                xm += xpw[xt.XP_SN_POS] * xt.gauss(_hash_uniform(sseed, a0, nz),
                                                    _hash_uniform(sseed, a0 + 1, nz))  # fmt: skip
                ym += xpw[xt.XP_SN_POS] * xt.gauss(_hash_uniform(sseed, a0 + 2, nz),
                                                    _hash_uniform(sseed, a0 + 3, nz))  # fmt: skip
                thm += xpw[xt.XP_SN_TH] * xt.gauss(_hash_uniform(sseed, a0 + 4, nz),
                                                    _hash_uniform(sseed, a0 + 5, nz))  # fmt: skip
                vm += xpw[xt.XP_SN_V] * xt.gauss(_hash_uniform(sseed, a0 + 6, nz),
                                                  _hash_uniform(sseed, a0 + 7, nz))  # fmt: skip
                omm += xpw[xt.XP_SN_W] * xt.gauss(_hash_uniform(sseed, a0 + 8, nz),
                                                   _hash_uniform(sseed, a0 + 9, nz))  # fmt: skip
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


#: The kernel that runs any batch.
simulate = _KERNELS[True]


@functools.cache
def custom_kernel(law: Callable[..., None]) -> Callable[..., None]:
    """A kernel for a user law: the same code as :func:`simulate` with ``_law`` rebound.

    Not cached on disk (numba cannot cache closures over functions): the first run of
    a process compiles it.
    """

    @njit
    def adapter(kind, p, z, inp, dt, out):  # noqa: ANN001, ANN202
        law(p, z, inp, dt, out)

    world = njit(_rebind(_run_world_py, "_run_world_custom", _law=adapter))
    return njit(parallel=True)(_rebind(_simulate_py, "simulate_custom", _run_world=world))
