"""The true plant evaluated along a logged run, vectorised with numpy.

These are the forces of docs/model.md §2.3, §3.1 and §4.1 (paper eqs. dyn and friction_eq, plus the
terrain term the paper lacks) at arrays of logged states. They mirror the compiled
kernel's ``_wheel_force`` / ``_deriv`` exactly (same zone rule, same bump slope, same
smooth sign) and are tested against them, so the analysis sees the plant the
simulation integrated. Also here: the disturbances the run felt, and each robot's
mass, inertia and payload along the run with its payload events fired
(docs/model.md §5.1, §5.2).

Only the terrain of bumps is modelled (no slopes, ramps or rough road) and only
Coulomb + viscous friction without wet patches or wear: the bound check refuses the
other features (:func:`platoonlab.analysis.bounds_hypotheses.class_findings`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from platoonlab.engine.features import hash_uniform
from platoonlab.model.disturbance import disturbance_law
from platoonlab.model.friction import coulomb_viscous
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
    otherwise the default surface (index −1) (docs/model.md §3.3).

    Parameters
    ----------
    x, y : ndarray
        Points (m), of one shape.
    zones : ndarray, shape (Z, 6)
        Packed zones ``(xmin, xmax, ymin, ymax, μ, c)`` (``CompiledScenario.zones``).
    surface0 : ndarray, shape (2,)
        The default surface (μ, c).

    Returns
    -------
    mu, c, idx : ndarray
        μ (–), c (N·s/m) and the zone index (−1: default surface) at each point.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    idx = np.full(x.shape, -1, dtype=np.int64)
    for z in range(zones.shape[0] - 1, -1, -1):  # reverse, so the first match wins
        inside = (
            (zones[z, ZONE_X0] <= x)
            & (x < zones[z, ZONE_X1])
            & (zones[z, ZONE_Y0] <= y)
            & (y < zones[z, ZONE_Y1])
        )
        idx = np.where(inside, z, idx)
    mu = np.where(idx >= 0, zones[np.maximum(idx, 0), ZONE_MU] if len(zones) else 0.0, surface0[SURF_MU])
    c = np.where(idx >= 0, zones[np.maximum(idx, 0), ZONE_C] if len(zones) else 0.0, surface0[SURF_C])
    return mu, c, idx


def bump_gradient(x: np.ndarray, y: np.ndarray, bumps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Terrain gradient (∂h/∂x, ∂h/∂y) of the bumps at (x, y) (docs/model.md §4.2).

    Vectorised :func:`platoonlab.model.terrain.bump_gradient`: across a bump of radius r
    protruding h, ``∂h/∂d = −d / sqrt(r² − d²)`` along the normal n = (−a_y, a_x) of its
    axis a, where ``r² − d² > (r − h)²`` and ``|along| ≤ ℓ``; the bumps' gradients add.

    Parameters
    ----------
    x, y : ndarray
        Points (m), broadcast against each other.
    bumps : ndarray, shape (B, 7)
        Packed bumps ``(cx, cy, ax, ay, radius, height, half_length)`` (m, unit axis).

    Returns
    -------
    gx, gy : ndarray
        ∂h/∂x and ∂h/∂y (m/m) at each point.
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
    xw: np.ndarray,
    yw: np.ndarray,
    vw: np.ndarray,
    cth: np.ndarray,
    sth: np.ndarray,
    half_mg: float,
    zones: np.ndarray,
    surface0: np.ndarray,
    bumps: np.ndarray,
    eps: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Friction and gravity-along-heading of wheels at contact points (xw, yw).

    Vectorised kernel ``_wheel_force``: paper eq. friction_eq per wheel (docs/model.md
    §3.1, §4.1),

        f = μ N tanh(v_w/ε) + c v_w,   N = (m g/2)/√(1 + |∇h|²),
        g = (m g/2) (∇h · t̂)/√(1 + |∇h|²),   t̂ = (cos θ, sin θ).

    Parameters
    ----------
    xw, yw : ndarray
        Contact points of the wheels (m).
    vw : ndarray
        Rim speeds of the wheels v_w (m/s).
    cth, sth : ndarray
        cos θ and sin θ of the robot's heading.
    half_mg : float or ndarray
        The weight on one wheel, m g/2 (N); an array when the mass varies along the run.
    zones : ndarray, shape (Z, 6)
        Packed friction zones (see :func:`zone_surface`).
    surface0 : ndarray, shape (2,)
        The default surface (μ, c).
    bumps : ndarray, shape (B, 7)
        Packed bumps (see :func:`bump_gradient`).
    eps : float
        Smoothing speed ε of the Coulomb sign (m/s, ``arena.friction_smoothing``).

    Returns
    -------
    f, g, mu, c : ndarray
        Friction force (N), gravity force along the heading (N), and the surface's μ
        and c (N·s/m) under each wheel.
    """
    mu, c, _ = zone_surface(xw, yw, zones, surface0)
    gx, gy = bump_gradient(xw, yw, bumps)
    inv = 1.0 / np.sqrt(1.0 + gx * gx + gy * gy)
    f = coulomb_viscous.py_func(mu, half_mg * inv, np.tanh(vw / eps), c, vw)
    g = half_mg * (gx * cth + gy * sth) * inv
    return f, g, mu, c


@dataclass(frozen=True)
class BodyForces:
    """Plant forces on one robot along a run (arrays of the logged samples' shape).

    Attributes
    ----------
    f_v, f_w : ndarray
        Friction force f_v = f_r + f_l (N) and torque f_ω = (f_r − f_l) L (N·m)
        (paper eq. friction_eq, docs/model.md §3.2).
    g_v, g_w : ndarray
        Terrain force g_v = g_r + g_l (N) and torque g_ω = (g_r − g_l) L (N·m)
        (docs/model.md §4.1).
    mu_r, mu_l : ndarray
        Coulomb μ of the surface under the right and the left wheel.
    c_r, c_l : ndarray
        Viscous c (N·s/m) of the surface under the right and the left wheel.
    grad_r, grad_l : ndarray
        Terrain slope |∇h| (m/m, the tangent of the inclination) under each wheel.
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
    x: np.ndarray,
    y: np.ndarray,
    th: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    mass: float | np.ndarray,
    half_track: float,
    world: CompiledScenario,
) -> BodyForces:
    """Friction and terrain forces on the body at logged states (kernel ``_deriv``).

    The right wheel touches at (x + L sin θ, y − L cos θ) with rim speed v + ωL, the
    left at (x − L sin θ, y + L cos θ) with v − ωL (docs/model.md §2.2); each carries
    m g/2 and feels :func:`wheel_force`.

    Parameters
    ----------
    x, y, th : ndarray
        Logged pose: axle centre (m) and heading θ (rad), of one shape (K,).
    v, w : ndarray
        Logged forward speed v (m/s) and yaw rate ω (rad/s).
    mass : float or ndarray
        True mass m (kg, payload included); an array along the samples when payload
        events change it (:func:`mass_timeline`).
    half_track : float
        Half track L (m).
    world : CompiledScenario
        The run's compiled scenario: gravity, friction smoothing, zones, default
        surface and bumps.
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
    return BodyForces(fr + fl, (fr - fl) * L, gr + gl, (gr - gl) * L, mur, mul, cr, cl, grad_r, grad_l)


def disturbance(world: CompiledScenario, robot: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Disturbances (d_v, d_ω) on ``robot`` at the control instants ``t``.

    The kernel's law, d(t) = d_0 + a sin(2π f t) + n_k (docs/model.md §5.1): constant +
    sinusoid + seeded noise held over each control period (the same counter-based hash,
    so the values are the ones the run felt at t_k). The sinusoid is evaluated at
    ``t`` only, not at the integrator's stages in between.

    Parameters
    ----------
    world : CompiledScenario
        The run's compiled scenario (disturbance parameters and seed).
    robot : int
        Index of the robot (0 is the leader).
    t : ndarray, shape (K,)
        The control instants t_k = k T_c (s), starting at k = 0: the noise of sample k
        is the k-th draw.

    Returns
    -------
    d_v, d_w : ndarray, shape (K,)
        Disturbance force (N) and torque (N·m).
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
    return (
        disturbance_law.py_func(dp[DIST_FORCE], dp[DIST_FORCE_AMP], sa, nv),
        disturbance_law.py_func(dp[DIST_TORQUE], dp[DIST_TORQUE_AMP], sa, nw),
    )


def disturbance_bound(world: CompiledScenario, robot: int) -> tuple[float, float]:
    """A priori bounds (d̄_v, d̄_ω) of the configured disturbances: |const| + amplitude + noise.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario (its disturbance parameters).
    robot : int
        Index of the robot (0 is the leader).

    Returns
    -------
    dbar_v, dbar_w : float
        Bounds of |d_v| (N) and |d_ω| (N·m).
    """
    dp = world.dist_p[robot]
    return abs(dp[0]) + dp[2] + dp[DIST_FORCE_NOISE], abs(dp[1]) + dp[3] + dp[DIST_TORQUE_NOISE]


def arena_surfaces(world: CompiledScenario) -> tuple[np.ndarray, np.ndarray]:
    """Every (μ, c) a wheel can meet: the zones' and the default surface's.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario (its zones and default surface).

    Returns
    -------
    mu, c : ndarray, shape (Z + 1,)
        μ (–) and c (N·s/m) of each zone, the default surface's last.
    """
    mu = np.concatenate([world.zones[:, 4], world.surface0[:1]])
    c = np.concatenate([world.zones[:, 5], world.surface0[1:2]])
    return mu, c


def static_payload(scenario: Any, robot: int) -> float:
    """The payload robot ``robot`` starts with (the platoon's, or its override's).

    Parameters
    ----------
    scenario : Scenario
        The validated scenario (``platoon.robot.payload`` and ``platoon.overrides``).
    robot : int
        Index of the robot (0 is the leader).

    Returns
    -------
    float
        The payload (kg), already included in the robot's resolved mass.
    """
    pl = scenario.platoon
    payload = pl.robot.payload
    for o in pl.overrides:
        if o.index == robot and "payload" in o.model_fields_set:
            payload = o.payload
    return float(payload)


def mass_timeline(
    world: CompiledScenario, robot: int, t: np.ndarray, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, inertia and payload of ``robot`` at each sample, with its payload events fired.

    An event fires at the first control instant t_k ≥ ``at``, or at the first one whose
    logged position is inside ``region``; the plant carries its Δm, ΔJ from t_k on
    (docs/model.md §5.2).

    Parameters
    ----------
    world : CompiledScenario
        The run's compiled scenario (resolved robot parameters, payload events).
    robot : int
        Index of the robot (0 is the leader).
    t : ndarray, shape (K,)
        The control instants (s).
    x, y : ndarray, shape (K,)
        The robot's logged axle-centre position (m), for events triggered by a region.

    Returns
    -------
    mass, inertia, payload : ndarray, shape (K,)
        m (kg, payload included), J (kg·m²) and the payload carried (kg).
    """
    rp = world.robots[robot]
    m = np.full(t.size, rp.mass)
    J = np.full(t.size, rp.inertia)
    p = np.full(t.size, static_payload(world.scenario, robot))
    for e in world.scenario.platoon.payload_events:
        if e.robot != "all" and e.robot != robot:
            continue
        if e.at is not None:
            due = t >= e.at - 1e-9
        else:
            (x0, x1), (y0, y1) = e.region.x, e.region.y  # type: ignore[union-attr]
            due = (x0 <= x) & (x < x1) & (y0 <= y) & (y < y1)
        hits = np.flatnonzero(due)
        if hits.size:
            k = hits[0]
            m[k:] += e.delta_mass
            J[k:] += e.delta_inertia
            p[k:] += e.delta_mass
    return m, J, p
