"""The true plant forces evaluated along a logged run, vectorised with numpy.

These are the forces of docs/model.md §2.3, §3.1 and §4.1 (paper eqs. dyn and friction_eq, plus the
terrain term the paper lacks) at arrays of logged states. They mirror the compiled
kernel's ``_wheel_force`` / ``_deriv`` exactly (same zone rule, same bump slope, same
smooth sign) and are tested against them, so the analysis sees the plant the
simulation integrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from platoonlab.engine.features import hash_uniform
from platoonlab.model.terrain import SURF_C, SURF_MU, ZONE_C, ZONE_MU, ZONE_X0, ZONE_X1, ZONE_Y0, ZONE_Y1
from platoonlab.scenario.compile import (
    DIST_FORCE,
    DIST_FORCE_AMP,
    DIST_FORCE_NOISE,
    DIST_FREQ,
    DIST_TORQUE,
    DIST_TORQUE_AMP,
    DIST_TORQUE_NOISE,
    CompiledScenario,
)


def zone_surface(
    x: np.ndarray, y: np.ndarray, zones: np.ndarray, surface0: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coulomb μ, viscous c and zone index under points (x, y).

    Same rule as :func:`platoonlab.model.terrain.zone_index`: the first zone whose
    half-open rectangle ``[xmin, xmax) × [ymin, ymax)`` contains the point wins,
    otherwise the default surface (index −1).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    idx = np.full(x.shape, -1, dtype=np.int64)
    for z in range(zones.shape[0] - 1, -1, -1):  # reverse, so the first match wins
        inside = ((zones[z, ZONE_X0] <= x) & (x < zones[z, ZONE_X1])
                  & (zones[z, ZONE_Y0] <= y) & (y < zones[z, ZONE_Y1]))
        idx = np.where(inside, z, idx)
    mu = np.where(idx >= 0, zones[np.maximum(idx, 0), ZONE_MU] if len(zones) else 0.0, surface0[SURF_MU])
    c = np.where(idx >= 0, zones[np.maximum(idx, 0), ZONE_C] if len(zones) else 0.0, surface0[SURF_C])
    return mu, c, idx


def bump_gradient(x: np.ndarray, y: np.ndarray, bumps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Terrain gradient (∂h/∂x, ∂h/∂y) of the bumps at (x, y) (docs/model.md §4.2).

    Vectorised :func:`platoonlab.model.terrain.bump_gradient`: across a bump of radius r
    protruding h, ``∂h/∂d = −d / sqrt(r² − d²)`` where ``r² − d² > (r − h)²``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    gx = np.zeros(np.broadcast(x, y).shape)
    gy = np.zeros_like(gx)
    for cx, cy, ax, ay, r, height, half in np.asarray(bumps, dtype=float).reshape(-1, 7):
        dx, dy = x - cx, y - cy
        along = dx * ax + dy * ay
        perp = -dx * ay + dy * ax
        sink = r - height
        root2 = r * r - perp * perp
        on = (np.abs(along) <= half) & (root2 > sink * sink)
        slope = np.where(on, -perp / np.sqrt(np.where(on, root2, 1.0)), 0.0)
        gx += slope * -ay
        gy += slope * ax
    return gx, gy


def wheel_force(
    xw: np.ndarray, yw: np.ndarray, vw: np.ndarray, cth: np.ndarray, sth: np.ndarray,
    half_mg: float, zones: np.ndarray, surface0: np.ndarray, bumps: np.ndarray, eps: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Friction and gravity-along-heading of wheels at contact points (xw, yw).

    Vectorised kernel ``_wheel_force``: paper eq. friction_eq per wheel,
    ``f = μ N tanh(v_w/ε) + c v_w`` with ``N = (m g/2)/sqrt(1 + |∇h|²)``, and the
    terrain force ``(m g/2) (∂h/∂s) / sqrt(1 + |∇h|²)``.

    Returns
    -------
    f, g, mu, c : ndarray
        Friction force, gravity force, and the surface's μ and c under each wheel.
    """
    mu, c, _ = zone_surface(xw, yw, zones, surface0)
    gx, gy = bump_gradient(xw, yw, bumps)
    inv = 1.0 / np.sqrt(1.0 + gx * gx + gy * gy)
    f = mu * (half_mg * inv) * np.tanh(vw / eps) + c * vw
    g = half_mg * (gx * cth + gy * sth) * inv
    return f, g, mu, c


@dataclass(frozen=True)
class BodyForces:
    """Plant forces on one robot along a run (arrays of the logged samples' shape).

    ``f_v = f_r + f_l``, ``f_w = (f_r − f_l) L`` (paper eq. friction_eq), ``g_v``, ``g_w``
    the terrain terms, ``mu_r``…``c_l`` the surface under each wheel, ``grad_r``,
    ``grad_l`` the terrain slope |∇h| under each wheel.
    """

    f_v: np.ndarray
    f_w: np.ndarray
    g_v: np.ndarray
    g_w: np.ndarray
    mu_r: np.ndarray
    mu_l: np.ndarray
    c_r: np.ndarray
    c_l: np.ndarray
    grad_r: np.ndarray
    grad_l: np.ndarray


def body_forces(
    x: np.ndarray, y: np.ndarray, th: np.ndarray, v: np.ndarray, w: np.ndarray,
    mass: float | np.ndarray, half_track: float, world: CompiledScenario,
) -> BodyForces:  # fmt: skip
    """Friction and terrain forces on the body at logged states (kernel ``_deriv``).

    The right wheel touches at (x + L sin θ, y − L cos θ) with rim speed v + ωL, the
    left at (x − L sin θ, y + L cos θ) with v − ωL (docs/model.md §2.2). ``mass`` may vary
    along the samples (payload events).
    """
    L = half_track
    cth, sth = np.cos(th), np.sin(th)
    half_mg = 0.5 * np.asarray(mass, dtype=float) * world.scenario.arena.gravity
    eps = world.scenario.arena.friction_smoothing
    args = (half_mg, world.zones, world.surface0, world.bumps, eps)
    xr, yr, xl, yl = x + L * sth, y - L * cth, x - L * sth, y + L * cth
    fr, gr, mur, cr = wheel_force(xr, yr, v + w * L, cth, sth, *args)
    fl, gl, mul, cl = wheel_force(xl, yl, v - w * L, cth, sth, *args)
    grad_r = np.hypot(*bump_gradient(xr, yr, world.bumps))
    grad_l = np.hypot(*bump_gradient(xl, yl, world.bumps))
    return BodyForces(fr + fl, (fr - fl) * L, gr + gl, (gr - gl) * L, mur, mul, cr, cl, grad_r,
                      grad_l)  # fmt: skip


def disturbance(world: CompiledScenario, robot: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Disturbances (d_v, d_ω) on ``robot`` at the control instants ``t``.

    The kernel's law: constant + sinusoid + seeded noise held over each control period
    (the same counter-based hash, so the values are the ones the run felt at t_k).
    """
    dp = world.dist_p[robot]
    k = np.arange(t.size)
    sa = np.sin(2.0 * np.pi * dp[DIST_FREQ] * t)
    nv = np.zeros(t.size)
    nw = np.zeros(t.size)
    if dp[DIST_FORCE_NOISE] > 0.0 or dp[DIST_TORQUE_NOISE] > 0.0:
        seed = np.uint64(world.scenario.seed)
        a_v, a_w = np.uint64(2 * robot + 1), np.uint64(2 * robot + 2)
        nv = dp[DIST_FORCE_NOISE] * np.array([hash_uniform(seed, a_v, np.uint64(i)) for i in k])
        nw = dp[DIST_TORQUE_NOISE] * np.array([hash_uniform(seed, a_w, np.uint64(i)) for i in k])
    return (dp[DIST_FORCE] + dp[DIST_FORCE_AMP] * sa + nv,
            dp[DIST_TORQUE] + dp[DIST_TORQUE_AMP] * sa + nw)


def disturbance_bound(world: CompiledScenario, robot: int) -> tuple[float, float]:
    """A priori bounds (d̄_v, d̄_ω) of the configured disturbances: |const| + amplitude + noise."""
    dp = world.dist_p[robot]
    return abs(dp[0]) + dp[2] + dp[DIST_FORCE_NOISE], abs(dp[1]) + dp[3] + dp[DIST_TORQUE_NOISE]


def arena_surfaces(world: CompiledScenario) -> tuple[np.ndarray, np.ndarray]:
    """Every (μ, c) a wheel can meet: the zones' and the default surface's."""
    mu = np.concatenate([world.zones[:, 4], world.surface0[:1]])
    c = np.concatenate([world.zones[:, 5], world.surface0[1:2]])
    return mu, c
