"""The plant at one point: one robot's right-hand side, wheel by wheel.

The batch plant (:mod:`platoonlab.engine.plant`) advances blocks of worlds at once; this
module is the same model for one robot at a time, used where a point-wise evaluation is
what is wanted: worlds with plant extensions (slopes, rough road, wear, wet patches,
Stribeck and LuGre friction: :func:`deriv_extended`), the analyses and the tests. Two
right-hand sides: the paper's plant (zone friction and bumps: :func:`deriv`) and the
extended one, built from the forces of each wheel (:func:`wheel_force`), plus the LuGre
bristle step (:func:`lugre_step`); :mod:`platoonlab.engine.point_advance` integrates
one robot over a control period with them. The model is ``docs/model.md`` §2–§4
(robot, friction, terrain). :func:`rebind`, the one-source, many-specialisations tool
the engines compile their kernels with, lives here too.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine import features as xt
from platoonlab.engine.jit import copy_for, njit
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

# The wheel-force chain (_wheel_force_extended, _wheel_surface and the zone, terrain and
# Coulomb-viscous friction functions) is inlined into deriv_extended at numba-IR level
# (inline="always"): numba compiles them as separate functions that LLVM does not
# inline, and the calls cost ~20% of a step. Same operations in the same order, so
# bit-identical. deriv_extended itself stays a call: inlining its five RK4/Euler call sites
# too gains ~8% more but doubles the cold compile. Stribeck/LuGre stay calls.
# (The copies are made below rebind(), under names of their own: see rebind.)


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
    xw: float,
    yw: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    ext: tuple,
    rx: np.ndarray,
) -> tuple[float, float, float, float, float]:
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
    xw: float,
    yw: float,
    vw: float,
    cth: float,
    sth: float,
    half_mg: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    eps: float,
) -> tuple[float, float]:
    """(friction, gravity-along-heading) of one wheel at (xw, yw), no plant extension on.

    The paper's plant: zone friction (paper eq. friction_eq) and bump slopes only. The
    kernel's fast path; equal to :func:`_wheel_force_extended` with every extension off.
    With (μ, c) of the surface under the wheel (§3.3) and ∇h of the bumps there (§4.2),
    ``docs/model.md`` §3.1 and §4.1:

        cos β = 1/√(1 + |∇h|²),   N = (m g/2) cos β,
        f = μ N tanh(v_w/ε) + c v_w,   g = (m g/2) (∇h · (cos θ, sin θ)) cos β.

    Parameters
    ----------
    xw, yw : float
        The wheel's contact point (m).
    vw : float
        The wheel's rim speed v ± ωL (m/s).
    cth, sth : float
        cos θ and sin θ of the robot's heading.
    half_mg : float
        The wheel's share of the weight on flat ground, m g/2 (N).
    zones : ndarray
        The world's friction zones, ``(Z, ZONE_NP)`` rows ``(x0, x1, y0, y1, μ, c)``
        (:mod:`platoonlab.model.terrain`).
    surf0 : ndarray
        The default surface ``(μ, c)``, ``(2,)``.
    bumps : ndarray
        The world's bumps, ``(B, BUMP_NP)`` rows ``(cx, cy, ax, ay, radius, height,
        half_length)``.
    eps : float
        The smoothing speed ε of the friction sign (m/s).

    Returns
    -------
    tuple of float
        (f, g): the wheel's friction force and its gravity force along the heading (N).
    """
    mu, c = _surface(xw, yw, zones, surf0)
    gx, gy = _bump_gradient(xw, yw, bumps)
    inv = _flat_cos(gx, gy)
    return _wheel_friction(vw, mu, c, half_mg * inv, eps), half_mg * (gx * cth + gy * sth) * inv


@njit(cache=True, inline="always")
def _wheel_force_extended(
    xw: float,
    yw: float,
    vw: float,
    cth: float,
    sth: float,
    half_mg: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    eps: float,
    ext: tuple,
    rx: np.ndarray,
    zb: float,
) -> tuple[float, float]:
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
            f = lugre_force(vw, zb, mu * n, mu_s * n, xp[xt.XP_VS], xp[xt.XP_SIGMA0], xp[xt.XP_SIGMA1], c)
    return f, half_mg * (gx * cth + gy * sth) * inv


@njit(cache=True)
def lugre_step(
    x: float,
    y: float,
    th: float,
    v: float,
    w: float,
    L: float,
    half_mg: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    ext: tuple,
    rx: np.ndarray,
    h: float,
) -> None:
    """Advance both wheels' LuGre bristle states (``rx``) over one physics step h.

    The exact solution of the bristle ODE with the rim speed v_j frozen at the step's
    start (``docs/model.md`` §3.5, through :func:`platoonlab.model.friction.lugre_advance`):

        z ← z_ss + (z − z_ss) e^{−a h},   a = σ0 |v_j| / g(v_j),   z_ss = v_j / a,

    with F_c = μ N and F_s = μ_s N of the surface under each wheel (wear and wet
    patches applied).

    Parameters
    ----------
    x, y, th, v, w : float
        The robot's state at the step's start: x, y (m), θ (rad), v (m/s), ω (rad/s).
    L, half_mg : float
        Half track (m) and m g/2 (N).
    zones, surf0, bumps : ndarray
        The world's zones, default surface and bumps (see :func:`wheel_force`).
    ext, rx
        The world's extensions and the robot's friction state (see
        :func:`deriv_extended`); the bristle entries ``rx[RX_ZR]``, ``rx[RX_ZL]`` (m) are
        advanced in place.
    h : float
        The physics step (s).
    """
    cth = math.cos(th)
    sth = math.sin(th)
    xp = ext[4]
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        mu, _c, _gx, _gy, inv = _wheel_surface(
            x + sgn * L * sth, y - sgn * L * cth, zones, surf0, bumps, ext, rx
        )
        n = half_mg * inv
        q = xt.RX_ZR + side
        rx[q] = lugre_advance(
            rx[q], v + sgn * w * L, mu * n, xp[xt.XP_SRATIO] * mu * n, xp[xt.XP_VS], xp[xt.XP_SIGMA0], h
        )


@njit(cache=True)
def deriv(
    th: float,
    v: float,
    w: float,
    x: float,
    y: float,
    force: float,
    torque: float,
    m: float,
    J: float,
    L: float,
    half_mg: float,
    dv: float,
    dw: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    eps: float,
) -> tuple[float, float, float, float, float]:
    """Right-hand side of the model with no plant extension on (the fast path).

    Kinematics (paper eq. kin) and eq. dyn (``docs/model.md`` §2.1, §2.3), with the wheels
    at (x ± L sin θ, y ∓ L cos θ) and rim speeds v ± ωL (right, left; §2.2):

        ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω,
        m v̇ = F − f_v − d_v − g_v,   J ω̇ = τ − f_ω − d_ω − g_ω,
        f_v = f_r + f_l,  f_ω = (f_r − f_l) L  (and g alike, §3.2, §4.1),

    each wheel's f and g from :func:`wheel_force`. Equal to :func:`deriv_extended` with
    every extension off.

    Parameters
    ----------
    th, v, w : float
        Heading θ (rad), forward speed v (m/s) and yaw rate ω (rad/s).
    x, y : float
        Position of the axle centre (m).
    force, torque : float
        The held body force F (N) and yaw torque τ (N·m) of the wheel torques.
    m, J : float
        Mass (kg) and yaw inertia about the axle centre (kg·m²).
    L : float
        Half track: axle centre to a wheel's contact point (m).
    half_mg : float
        m g/2 (N), each wheel's share of the weight on flat ground.
    dv, dw : float
        The disturbances d_v (N) and d_ω (N·m) at this time (§5.1).
    zones, surf0, bumps, eps
        The world's zones, default surface, bumps and ε (see :func:`wheel_force`).

    Returns
    -------
    tuple of float
        (ẋ, ẏ, θ̇, v̇, ω̇) in m/s, m/s, rad/s, m/s², rad/s².
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = wheel_force(x + L * sth, y - L * cth, v + w * L, cth, sth, half_mg, zones, surf0, bumps, eps)
    fl, gl = wheel_force(x - L * sth, y + L * cth, v - w * L, cth, sth, half_mg, zones, surf0, bumps, eps)
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


@njit(cache=True)
def deriv_extended(
    th: float,
    v: float,
    w: float,
    x: float,
    y: float,
    force: float,
    torque: float,
    m: float,
    J: float,
    L: float,
    half_mg: float,
    dv: float,
    dw: float,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    eps: float,
    ext: tuple,
    rx: np.ndarray,
) -> tuple[float, float, float, float, float]:
    """Right-hand side of the model with the plant extensions: kinematics and eq. dyn.

    The equations of :func:`deriv` (``docs/model.md`` §2.1, §2.3), each wheel's force
    from the zone under it scaled by tyre wear and wet patches (§3.6, §3.7), the
    friction model of the world (Coulomb + viscous §3.1, Stribeck §3.4 or LuGre §3.5)
    and the gradient of bumps, slopes and rough road (§4).

    Parameters
    ----------
    th, v, w, x, y, force, torque, m, J, L, half_mg, dv, dw, zones, surf0, bumps, eps
        As for :func:`deriv`.
    ext : tuple
        The world's extensions ``(slopes, rough, wet_now, xi, xp)``: slopes
        ``(S, SLOPE_NP)`` and rough-road waves ``(M, ROUGH_NP)``
        (:mod:`platoonlab.model.terrain`), the wet patches with their current scales
        ``(P, WET_NP)``, and the world's ``xi`` and ``xp`` parameter rows
        (:mod:`platoonlab.engine.features`: friction model, Stribeck and LuGre constants).
    rx : ndarray
        The robot's friction state ``(NRX,)``: wear scales of μ and c, then the right
        and left LuGre bristle deflections (m).

    Returns
    -------
    tuple of float
        (ẋ, ẏ, θ̇, v̇, ω̇), as :func:`deriv`.
    """
    cth = math.cos(th)
    sth = math.sin(th)
    fr, gr = _wheel_force_extended(
        x + L * sth,
        y - L * cth,
        v + w * L,
        cth,
        sth,
        half_mg,
        zones,
        surf0,
        bumps,
        eps,
        ext,
        rx,
        rx[xt.RX_ZR],
    )
    fl, gl = _wheel_force_extended(
        x - L * sth,
        y + L * cth,
        v - w * L,
        cth,
        sth,
        half_mg,
        zones,
        surf0,
        bumps,
        eps,
        ext,
        rx,
        rx[xt.RX_ZL],
    )
    fv, fw = _body_friction(fr, fl, L)
    gv, gw = _body_friction(gr, gl, L)
    return v * cth, v * sth, w, (force - fv - dv - gv) / m, (torque - fw - dw - gw) / J


# The point plant's copies of the terrain and friction helpers, inlined in numba's IR.
_IR = njit(cache=True, inline="always")
_zone_index = copy_for(zone_index, "in_point", compiler=_IR)
_terrain_gradient = copy_for(terrain_gradient, "in_point", compiler=_IR)
_wheel_friction = copy_for(wheel_friction, "in_point", compiler=_IR)
_body_friction = copy_for(body_friction, "in_point", compiler=_IR)
_bump_gradient = copy_for(bump_gradient, "in_point", compiler=_IR)
