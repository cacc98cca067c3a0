"""The plant at one point: one robot's right-hand side and its fixed-step integrator.

The batch plant (:mod:`platoonlab.engine.plant`) advances blocks of worlds at once; this
module is the same model for one robot at a time, used where a point-wise evaluation is
what is wanted: worlds with plant extensions (slopes, rough road, wear, wet patches,
Stribeck and LuGre friction: :func:`deriv_extended`), the analyses and the tests. Two
right-hand sides: the paper's plant (zone friction and bumps: :func:`deriv`) and the
extended one; :func:`_advance_py` integrates one robot over a control period and is
compiled once for each (:data:`advance_plain`, :data:`advance_extended`). The model is
``docs/model.md`` §1–§3.
"""

from __future__ import annotations

import hashlib
import math
import types
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit

from platoonlab.engine import features as xt
from platoonlab.model.friction import (
    body_friction,
    lugre_advance,
    lugre_force,
    stribeck_friction,
    wheel_friction,
)
from platoonlab.model.terrain import (
    SURF_C,
    SURF_MU,
    ZONE_C,
    ZONE_MU,
    bump_gradient,
    terrain_gradient,
    zone_index,
)
from platoonlab.scenario.compile import (
    DIST_FORCE,
    DIST_FORCE_AMP,
    DIST_FREQ,
    DIST_TORQUE,
    DIST_TORQUE_AMP,
)

# The wheel-force chain (_wheel_force_extended, _wheel_surface and the zone, terrain and
# Coulomb-viscous friction functions) is inlined into deriv_extended at numba-IR level
# (inline="always"): numba compiles them as separate functions that LLVM does not
# inline, and the calls cost ~20% of a step. Same operations in the same order, so
# bit-identical. deriv_extended itself stays a call: inlining its five RK4/Euler call sites
# too gains ~8% more but doubles the cold compile. Stribeck/LuGre stay calls.
_zone_index = njit(cache=True, inline="always")(zone_index.py_func)
_terrain_gradient = njit(cache=True, inline="always")(terrain_gradient.py_func)
_wheel_friction = njit(cache=True, inline="always")(wheel_friction.py_func)
_body_friction = njit(cache=True, inline="always")(body_friction.py_func)
_bump_gradient = njit(cache=True, inline="always")(bump_gradient.py_func)


@njit(cache=True, inline="always")
def _surface(xw: float, yw: float, zones: np.ndarray, surf0: np.ndarray) -> tuple[float, float]:
    """(μ, c) of the first zone containing (xw, yw), else of the default surface."""
    z = _zone_index(xw, yw, zones)
    if z >= 0:
        return zones[z, ZONE_MU], zones[z, ZONE_C]
    return surf0[SURF_MU], surf0[SURF_C]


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
def wheel_force(
    xw: float, yw: float, vw: float, cth: float, sth: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
) -> tuple[float, float]:  # fmt: skip
    """(friction, gravity-along-heading) of one wheel at (xw, yw), no plant extension on.

    The paper's plant: zone friction (paper eq. friction_eq) and bump slopes only. The
    kernel's fast path; equal to :func:`_wheel_force_extended` with every extension off.
    """
    mu, c = _surface(xw, yw, zones, surf0)
    gx, gy = _bump_gradient(xw, yw, bumps)
    inv = _flat_cos(gx, gy)
    return _wheel_friction(vw, mu, c, half_mg * inv, eps), half_mg * (gx * cth + gy * sth) * inv


@njit(cache=True, inline="always")
def _wheel_force_extended(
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
def deriv(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Right-hand side of docs/model.md §1 with no plant extension on (the fast path).

    Kinematics (paper eq. kin) and eq. dyn: ``m v̇ = F − f_v − d_v − g_v``,
    ``J ω̇ = τ − f_ω − d_ω − g_ω``; equal to :func:`deriv_extended` with every extension off.
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = wheel_force(x + L * sth, y - L * cth, v + w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps)  # fmt: skip
    fl, gl = wheel_force(x - L * sth, y + L * cth, v - w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps)  # fmt: skip
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


@njit(cache=True)
def deriv_extended(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float,
    ext: tuple, rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Right-hand side of docs/model.md §1: kinematics (paper eq. kin) and eq. dyn.

    ``m v̇ = F − f_v − d_v − g_v``, ``J ω̇ = τ − f_ω − d_ω − g_ω`` with per-wheel
    friction from the zone under each wheel (right wheel at −L, left at +L laterally).
    ``ext`` = (slopes, rough, wet patches now, xi row, xp row) and ``rx`` the robot's
    friction state (see :mod:`platoonlab.engine.features`).
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = _wheel_force_extended(x + L * sth, y - L * cth, v + w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps, ext, rx, rx[xt.RX_ZR])  # fmt: skip
    fl, gl = _wheel_force_extended(x - L * sth, y + L * cth, v - w * L, cth, sth, half_mg,
                          zones, surf0, bumps, eps, ext, rx, rx[xt.RX_ZL])  # fmt: skip
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


def _advance_py(
    state: tuple, body: tuple, noise: tuple, steps: tuple, surface: tuple, ext: tuple,
    rxr: np.ndarray, lugre: bool,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """Integrate one robot over a control period with its wheel torques held.

    ``n_sub`` fixed steps of RK4 (``integrator`` 0) or semi-implicit Euler of the plant
    ``_RHS`` (docs/model.md §1). Compiled twice, as :func:`advance_plain` and
    :func:`advance_extended`, with ``_RHS`` bound to the fast or the extended right-hand side.

    Parameters
    ----------
    state : tuple
        (x, y, θ, v, ω) at the start of the period.
    body : tuple
        (F, τ, m, J, L, m g / 2): held body force and torque and the robot's constants.
    noise : tuple
        (disturbance vector of :data:`platoonlab.scenario.compile.DIST_FIELDS`, held noise
        of d_v, held noise of d_ω, whether the sinusoid is on).
    steps : tuple
        (t at the start, physics step dt, steps per period, integrator).
    surface : tuple
        (zones (Z, ZONE_NP), default surface (μ, c), bumps (B, BUMP_NP), ε of the sign).
    ext : tuple
        (slopes, rough road, wet patches now, xi row, xp row) of the world.
    rxr : ndarray
        The robot's friction state (wear scales, LuGre bristles).
    lugre : bool
        Whether the LuGre bristle states are advanced.
    """
    x, y, th, v, om = state
    force, torque, m, J, L, half_mg = body
    dp, nv, nw, periodic = noise
    t, dt, n_sub, integrator = steps
    zw, sw, bw, eps = surface
    for j in range(n_sub):
        tj = t + j * dt
        if integrator == 0:
            sa = math.sin(2.0 * math.pi * dp[DIST_FREQ] * tj) if periodic else 0.0
            sm = math.sin(2.0 * math.pi * dp[DIST_FREQ] * (tj + 0.5 * dt)) if periodic else 0.0
            se = math.sin(2.0 * math.pi * dp[DIST_FREQ] * (tj + dt)) if periodic else 0.0
            a1, b1, c1, d1, e1_ = _RHS(
                th, v, om, x, y, force, torque, m, J, L, half_mg,
                dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * sa + nv,
                dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * sa + nw, zw, sw, bw, eps, ext,
                rxr)  # fmt: skip
            h = 0.5 * dt
            a2, b2, c2, d2, e2_ = _RHS(
                th + h * c1, v + h * d1, om + h * e1_, x + h * a1, y + h * b1, force,
                torque, m, J, L, half_mg, dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * sm + nv,
                dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * sm + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            a3, b3, c3, d3, e3_ = _RHS(
                th + h * c2, v + h * d2, om + h * e2_, x + h * a2, y + h * b2, force,
                torque, m, J, L, half_mg, dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * sm + nv,
                dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * sm + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            a4, b4, c4, d4, e4_ = _RHS(
                th + dt * c3, v + dt * d3, om + dt * e3_, x + dt * a3, y + dt * b3,
                force, torque, m, J, L, half_mg, dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * se + nv,
                dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * se + nw, zw, sw, bw, eps, ext, rxr)  # fmt: skip
            if lugre:
                _LUGRE(x, y, th, v, om, L, half_mg, zw, sw, bw, ext, rxr, dt)
            s6 = dt / 6.0
            x += s6 * (a1 + 2 * a2 + 2 * a3 + a4)
            y += s6 * (b1 + 2 * b2 + 2 * b3 + b4)
            th += s6 * (c1 + 2 * c2 + 2 * c3 + c4)
            v += s6 * (d1 + 2 * d2 + 2 * d3 + d4)
            om += s6 * (e1_ + 2 * e2_ + 2 * e3_ + e4_)
        else:
            sa = math.sin(2.0 * math.pi * dp[DIST_FREQ] * tj) if periodic else 0.0
            a1, b1, c1, d1, e1_ = _RHS(
                th, v, om, x, y, force, torque, m, J, L, half_mg,
                dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * sa + nv,
                dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * sa + nw, zw, sw, bw, eps, ext,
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
    """:func:`deriv` with the extension arguments ignored (never read)."""
    return deriv(th, v, w, x, y, force, torque, m, J, L, half_mg, dv, dw, zones, surf0, bumps, eps)


@njit(cache=True, inline="always")
def _rhs_ext(
    th: float, v: float, w: float, x: float, y: float, force: float, torque: float,
    m: float, J: float, L: float, half_mg: float, dv: float, dw: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, eps: float, ext: tuple,
    rx: np.ndarray,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """:func:`deriv_extended`: the plant with plant extensions."""
    return deriv_extended(th, v, w, x, y, force, torque, m, J, L, half_mg, dv, dw, zones, surf0, bumps,
                    eps, ext, rx)  # fmt: skip


@njit(cache=True, inline="always")
def _lugre_off(
    x: float, y: float, th: float, v: float, w: float, L: float, half_mg: float,
    zones: np.ndarray, surf0: np.ndarray, bumps: np.ndarray, ext: tuple, rx: np.ndarray,
    h: float,
) -> None:  # fmt: skip
    """No bristle state on the plain plant."""


def _source_digest() -> str:
    """A short digest of every compiled source of the package (engine, control, model, platoon).

    Compiled loops inline functions of other modules, and numba's disk cache checks only
    the file that defines a function: a loop cached before ``plant.py`` changed would keep
    the old plant. Names carrying this digest make every change a new cache entry.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha1()
    for sub in ("engine", "control", "model", "platoon"):
        for f in sorted((root / sub).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:10]


#: Appended to the name of every re-created function (see :func:`rebind`).
SOURCE_DIGEST = _source_digest()


def rebind(fn: Callable[..., object], name: str, **names: object) -> Callable[..., object]:
    """A copy of ``fn`` named ``name`` whose globals ``names`` are rebound.

    One source, several compiled specialisations: numba cannot cache a kernel that takes a
    function argument. The distinct name, suffixed with :data:`SOURCE_DIGEST`, keeps their
    on-disk caches apart and fresh.

    Parameters
    ----------
    fn : callable
        A plain Python function (not a dispatcher).
    name : str
        Name of the copy (unique per specialisation).
    **names : object
        Globals of the copy that replace those of ``fn``'s module.
    """
    glb = dict(fn.__globals__)
    glb.update(names)
    qualname = f"{name}_{SOURCE_DIGEST}"
    out = types.FunctionType(fn.__code__, glb, qualname, fn.__defaults__)
    out.__qualname__ = qualname
    return out


# _advance_py's plant and bristle step; each compiled copy rebinds them.
_RHS = _rhs_ext
_LUGRE = _lugre_step

# Reading the extension arrays inside every RK4 stage costs ~1.5x, so the plain plant
# gets its own integrator in which they are never touched.
advance_plain = njit(cache=True)(
    rebind(_advance_py, "advance_plain", _RHS=_rhs_plain, _LUGRE=_lugre_off)
)
advance_extended = njit(cache=True)(
    rebind(_advance_py, "advance_extended", _RHS=_rhs_ext, _LUGRE=_lugre_step)
)


