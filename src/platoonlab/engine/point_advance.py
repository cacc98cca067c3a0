"""One robot over a control period: the point-wise plant's fixed-step integrator.

:func:`advance` integrates one robot of one world over a control period with its
wheel torques held, ``n_sub`` fixed steps of RK4 or semi-implicit Euler
(``docs/model.md`` §10.1, §10.2) of the right-hand side it is given: :func:`rhs_plain`,
the paper's plant (:func:`~platoonlab.engine.plant_point.deriv`), or :func:`rhs_extended`,
the plant extensions (:func:`~platoonlab.engine.plant_point.deriv_extended`) with the
LuGre bristle step. The embedded kernel calls :func:`advance_robot` for the worlds of a
batch that use a plant extension (:func:`platoonlab.engine.period.point_period`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from platoonlab.engine.jit import njit
from platoonlab.engine.plant_point import deriv, deriv_extended, lugre_step
from platoonlab.model.disturbance import disturbance_law
from platoonlab.model.integration import State, rk4_step
from platoonlab.scenario.compile import (
    DIST_FORCE,
    DIST_FORCE_AMP,
    DIST_FREQ,
    DIST_TORQUE,
    DIST_TORQUE_AMP,
)


@njit(cache=False, inline="always")
def advance(
    rhs: Callable[..., tuple],
    bristles: Callable[..., None],
    state: tuple,
    body: tuple,
    noise: tuple,
    steps: tuple,
    surface: tuple,
    ext: tuple,
    rxr: np.ndarray,
    lugre: bool,
) -> tuple[float, float, float, float, float]:
    """Integrate one robot over a control period with its wheel torques held.

    ``n_sub`` fixed steps of RK4 (``integrator`` 0,
    :func:`~platoonlab.model.integration.rk4_step`) or semi-implicit Euler of the plant
    ``rhs``, with q = (x, y, θ, v, ω), h = dt and t_j = t + j·dt (``docs/model.md``
    §10.1, §10.2):

        RK4:    the stages at t_j, t_j + h/2 (twice) and t_j + h;
        Euler:  v ← v + h v̇,  ω ← ω + h ω̇,  θ ← θ + h ω,  x ← x + h v cos θ,
                y ← y + h v sin θ  (the new values);

    the time enters f through the disturbance d = d_0 + a sin(2π f t) + n (§5.1). With
    ``lugre`` the bristle states advance once per step
    (:func:`~platoonlab.engine.plant_point.lugre_step`), held through the stages.
    Compiled once per right-hand side it is given, both into :func:`advance_robot`:
    (:func:`rhs_plain`, :func:`no_bristles`) and (:func:`rhs_extended`,
    :func:`~platoonlab.engine.plant_point.lugre_step`): reading the
    extension arrays in every RK4 stage costs ~1.5x, so the plain plant never touches them.
    (Inlined there in numba's IR, so that the functions it is given are no values the
    compiled code keeps, a cached function may not hold one, and so that it and they are
    compiled once, inside it.)

    Parameters
    ----------
    rhs : numba dispatcher
        The right-hand side :func:`rhs_plain` or :func:`rhs_extended`.
    bristles : numba dispatcher
        The bristle step (:func:`~platoonlab.engine.plant_point.lugre_step`, or
        :func:`no_bristles`).
    state : tuple
        (x, y, θ, v, ω) at the start of the period (m, m, rad, m/s, rad/s).
    body : tuple
        (F, τ, m, J, L, m g / 2): held body force (N) and torque (N·m) and the robot's
        constants (kg, kg·m², m, N).
    noise : tuple
        (disturbance vector of :data:`platoonlab.scenario.compile.DIST_FIELDS`, held noise
        of d_v, held noise of d_ω, whether the sinusoid is on).
    steps : tuple
        (t at the start (s), physics step dt (s), steps per period, integrator:
        0 RK4, 1 semi-implicit Euler).
    surface : tuple
        (zones (Z, ZONE_NP), default surface (μ, c), bumps (B, BUMP_NP), ε of the sign
        (m/s)).
    ext : tuple
        (slopes, rough road, wet patches now, xi row, xp row) of the world.
    rxr : ndarray
        The robot's friction state ``(NRX,)`` (wear scales, LuGre bristles); the bristles
        are advanced in place when ``lugre``.
    lugre : bool
        Whether the LuGre bristle states are advanced.

    Returns
    -------
    tuple of float
        (x, y, θ, v, ω) at the end of the period.
    """
    x, y, th, v, om = state
    force, torque, m, J, L, half_mg = body
    dp, nv, nw, periodic = noise
    t, dt, n_sub, integrator = steps
    zw, sw, bw, eps = surface
    d0v, av, d0w, aw = dp[DIST_FORCE], dp[DIST_FORCE_AMP], dp[DIST_TORQUE], dp[DIST_TORQUE_AMP]
    ctx = (force, torque, m, J, L, half_mg, zw, sw, bw, eps, ext, rxr)
    for j in range(n_sub):
        tj = t + j * dt
        if integrator == 0:
            sa = math.sin(2.0 * math.pi * dp[DIST_FREQ] * tj) if periodic else 0.0
            sm = math.sin(2.0 * math.pi * dp[DIST_FREQ] * (tj + 0.5 * dt)) if periodic else 0.0
            se = math.sin(2.0 * math.pi * dp[DIST_FREQ] * (tj + dt)) if periodic else 0.0
            dv1, dw1 = disturbance_law(d0v, av, sa, nv), disturbance_law(d0w, aw, sa, nw)
            dvm, dwm = disturbance_law(d0v, av, sm, nv), disturbance_law(d0w, aw, sm, nw)
            dv4, dw4 = disturbance_law(d0v, av, se, nv), disturbance_law(d0w, aw, se, nw)
            q, _ = rk4_step(rhs, (x, y, th, v, om), dt, ctx, (dv1, dw1), (dvm, dwm), (dv4, dw4))
            if lugre:
                bristles(x, y, th, v, om, L, half_mg, zw, sw, bw, ext, rxr, dt)
            x, y, th, v, om = q
        else:
            sa = math.sin(2.0 * math.pi * dp[DIST_FREQ] * tj) if periodic else 0.0
            dv1, dw1 = disturbance_law(d0v, av, sa, nv), disturbance_law(d0w, aw, sa, nw)
            (_, _, _, d1, e1_), _ = rhs((x, y, th, v, om), ctx, (dv1, dw1))
            if lugre:
                bristles(x, y, th, v, om, L, half_mg, zw, sw, bw, ext, rxr, dt)
            # Semi-implicit (symplectic) Euler: velocities first, then the pose.
            v += dt * d1
            om += dt * e1_
            th += dt * om
            x += dt * v * math.cos(th)
            y += dt * v * math.sin(th)
    return x, y, th, v, om


@njit(cache=True, inline="always")
def rhs_plain(q: State, ctx: tuple, d: tuple[float, float]) -> tuple[State, bool]:
    """:func:`~platoonlab.engine.plant_point.deriv` at a stage, as
    :func:`~platoonlab.model.integration.rk4_step` calls it (the extensions never read).

    Parameters
    ----------
    q : tuple of float
        The stage's state (x, y, θ, v, ω) (m, m, rad, m/s, rad/s).
    ctx : tuple
        Held over the step: (F, τ, m, J, L, m g/2, zones, surface, bumps, ε, ext, rx), as
        :func:`advance` takes them apart.
    d : tuple of float
        The stage's disturbance force (N) and torque (N·m).
    """
    force, torque, m, J, L, half_mg, zones, surf0, bumps, eps, _, _ = ctx
    x, y, th, v, w = q
    k = deriv(th, v, w, x, y, force, torque, m, J, L, half_mg, d[0], d[1], zones, surf0, bumps, eps)
    return k, True


@njit(cache=True, inline="always")
def rhs_extended(q: State, ctx: tuple, d: tuple[float, float]) -> tuple[State, bool]:
    """:func:`~platoonlab.engine.plant_point.deriv_extended` (the plant with its extensions)
    at a stage; as :func:`rhs_plain`.

    Parameters
    ----------
    q : tuple of float
        The stage's state (x, y, θ, v, ω) (m, m, rad, m/s, rad/s).
    ctx : tuple
        Held over the step (see :func:`rhs_plain`); its ext and rx are read.
    d : tuple of float
        The stage's disturbance force (N) and torque (N·m).
    """
    force, torque, m, J, L, half_mg, zones, surf0, bumps, eps, ext, rx = ctx
    x, y, th, v, w = q
    k = deriv_extended(
        th, v, w, x, y, force, torque, m, J, L, half_mg, d[0], d[1], zones, surf0, bumps, eps, ext, rx
    )
    return k, True


@njit(cache=True, inline="always")
def no_bristles(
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
    """No bristle state on the plain plant: its bristle step in :func:`advance_robot`.

    Parameters
    ----------
    x, y, th, v, w, L, half_mg, zones, surf0, bumps, ext, rx, h
        Those of :func:`~platoonlab.engine.plant_point.lugre_step`, never read.
    """


@njit(cache=True)
def advance_robot(
    plain: bool,
    state: tuple,
    body: tuple,
    noise: tuple,
    steps: tuple,
    surface: tuple,
    ext: tuple,
    rxr: np.ndarray,
    lugre: bool,
) -> tuple[float, float, float, float, float]:
    """:func:`advance` of the paper's plant (``plain``: the extension arguments never read)
    or of the plant with its extensions and the LuGre bristle step.

    Parameters
    ----------
    plain : bool
        Whether the world uses no plant extension.
    state, body, noise, steps, surface, ext, rxr, lugre
        As for :func:`advance`.
    """
    if plain:
        return advance(rhs_plain, no_bristles, state, body, noise, steps, surface, ext, rxr, lugre)
    return advance(rhs_extended, lugre_step, state, body, noise, steps, surface, ext, rxr, lugre)
