"""The embedded plant over a block of worlds: the model's right-hand side, once, and its RK4 step.

For one robot and a block of ``LANES`` consecutive worlds ``lo … lo+LANES−1`` of a
:class:`~platoonlab.engine.batch.Batch`, :func:`advance` integrates the model of
``docs/model.md`` §2–§4 over one control period with the wheel torques held
(``docs/model.md`` §10.1):

    ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω,
    m v̇ = F − f_v − d_v − g_v,  J ω̇ = τ − f_ω − d_ω − g_ω,

with per-wheel Coulomb + viscous friction ``f_j = μ_j N_j tanh(v_j/ε) + c_j v_j`` from the
zone under each wheel (``docs/model.md`` §3.1, §3.3) and the bumps' slope along the heading
(§4.1–§4.2). The arithmetic is, operation for operation, that of the point-wise plant
(:func:`platoonlab.engine.plant_point.deriv`), so with scalar math both give the same bits.

How it is fast: a whole integration step of one world is the body of a loop over the
block's worlds, written as plain scalar code (:func:`derivative`, :func:`wheel_forces`,
inlined), which the compiler vectorizes, worlds across the vector lanes; sin, cos and
tanh are the vectorizable functions of :mod:`platoonlab.engine.vecmath`. Everything the
loop reads lives in one scratch vector per block at offsets known when it is compiled
(:func:`layout`): the robot's state and constants, the worlds' friction zones and bumps,
the period's disturbances. The zone and bump counts are part of the compiled variant
(:func:`~platoonlab.engine.plant_variant.variant`), so their loops unroll and nothing in
the body is a loop. The loop exists three times (:func:`step`): with the bump terms,
without them for blocks far from every bump, and without them and with tanh(v_j/ε) as its
sign where every wheel rolls fast enough for tanh to be exactly ±1 (checked as it runs;
``docs/model.md`` §10.4).
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine import vecmath
from platoonlab.engine.batch import Disturbance
from platoonlab.engine.jit import inner
from platoonlab.engine.scratch import (  # noqa: F401  (the layout names the helpers use)
    B_AX,
    B_AY,
    B_CX,
    B_CY,
    B_HALF,
    B_R2,
    B_SINK2,
    BUMPS,
    C0,
    DV1,
    DV4,
    DVM,
    DW1,
    DW4,
    DWM,
    EPS,
    FORCE,
    HALF_MG,
    HALF_TRACK,
    INERTIA,
    LANES,
    MASS,
    MU0,
    NB,
    NBR,
    NOISE_V,
    NOISE_W,
    NSCRATCH,
    NZ,
    NZR,
    OMEGA,
    SATURATED,
    SLOW_WHEEL,
    THETA,
    TORQUE,
    Z_C,
    Z_MU,
    Z_X0,
    Z_X1,
    Z_Y0,
    Z_Y1,
    ZONES,
    Q,
    V,
    X,
    Y,
    copy_state,
    disturbances,
    layout,
    load_robot,
    load_world,
    periodic_disturbances,
    restore_if_slow,
    start_sharp,
    store_robot,
)
from platoonlab.model.friction import coulomb_viscous
from platoonlab.model.integration import State, rk4_step

#: The math functions of the world loops; plant_variant.variant() binds libm or libmvec.
SIN, COS, TANH = vecmath.vsin, vecmath.vcos, vecmath.vtanh


@inner(error_model="numpy", forceinline=True)
def wheel_forces(
    s: np.ndarray, i: int, xq: float, yq: float, vq: float, c: float, sn: float, near: bool, sharp: bool
) -> tuple[float, float, bool]:
    """Friction and slope force (N) of one wheel of world ``lo + i``.

    ``f = μ (N/n) tanh(v_j/ε) + c v_j`` with μ, c of the first zone containing the wheel
    (the default surface outside all zones) and ``N = m g/2`` reduced by the slope's normal
    ``n = √(1 + |∇h|²)``; ``g = N (∇h · (cos θ, sin θ))/n`` (``docs/model.md`` §3.1, §3.3,
    §4.1–§4.2). Bumps are cylinders across the road: ``h = √(r² − p²) − (r − height)`` within
    the half length, ``p`` the distance from the axis.

    Parameters
    ----------
    s : ndarray
        The block's scratch (read).
    i : int
        Lane (world ``lo + i``).
    xq, yq : float
        Wheel contact point (m).
    vq : float
        Rim speed v ± ωL (m/s).
    c, sn : float
        cos θ and sin θ of the heading.
    near : bool
        Whether any bump can be reached in the period; false skips the (then zero) bump terms.
    sharp : bool
        Take tanh(v_j/ε) as sign(v_j/ε), which it is exactly for |v_j/ε| ≥ ``SATURATED``;
        the third value returned says whether that held.

    Returns
    -------
    tuple of (float, float, bool)
        The friction f and slope force g (N), and whether tanh was saturated (always true
        without ``sharp``).
    """
    mu = s[MU0 + i]
    cc = s[C0 + i]
    for z in range(NZ - 1, -1, -1):
        o = ZONES + NZR * Q * z + i
        inside = (
            (s[o + Z_X0 * Q] <= xq)
            & (xq < s[o + Z_X1 * Q])
            & (s[o + Z_Y0 * Q] <= yq)
            & (yq < s[o + Z_Y1 * Q])
        )
        # Loaded unconditionally: a load under the condition would stop the vectorizer.
        zone_mu = s[o + Z_MU * Q]
        zone_c = s[o + Z_C * Q]
        mu = zone_mu if inside else mu
        cc = zone_c if inside else cc
    gx = 0.0
    gy = 0.0
    if near:
        for b in range(NB):
            o = BUMPS + NBR * Q * b + i
            ax = s[o + B_AX * Q]
            ay = s[o + B_AY * Q]
            dx = xq - s[o + B_CX * Q]
            dy = yq - s[o + B_CY * Q]
            along = dx * ax + dy * ay
            perp = -dx * ay + dy * ax
            root2 = s[o + B_R2 * Q] - perp * perp
            on = (abs(along) <= s[o + B_HALF * Q]) & (root2 > s[o + B_SINK2 * Q])
            slope = -perp / math.sqrt(root2 if on else 1.0)
            gx = gx + slope * -ay if on else gx
            gy = gy + slope * ax if on else gy
    inv = 1.0 if (gx == 0.0) & (gy == 0.0) else 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
    hmg = s[HALF_MG + i]
    u = vq / s[EPS + i]
    saturated = True
    if sharp:
        th = 1.0 if u > 0.0 else -1.0
        saturated = abs(u) >= SATURATED
    else:
        th = TANH(u)
    f = coulomb_viscous(mu, hmg * inv, th, cc, vq)
    g = hmg * (gx * c + gy * sn) * inv
    return f, g, saturated


@inner(error_model="numpy", forceinline=True)
def derivative(
    s: np.ndarray,
    i: int,
    x: float,
    y: float,
    th: float,
    v: float,
    om: float,
    dv: float,
    dw: float,
    near: bool,
    sharp: bool,
) -> tuple[float, float, float, float, float, bool]:
    """The right-hand side (ẋ, ẏ, θ̇, v̇, ω̇) of world ``lo + i`` (``docs/model.md`` §2.1, §2.3),
    and whether both wheels' tanh was saturated (see :func:`wheel_forces`).

    Parameters
    ----------
    s : ndarray
        The block's scratch (robot constants, surface, zones, bumps; read).
    i : int
        Lane (world ``lo + i``).
    x, y, th, v, om : float
        The state: position (m), heading (rad), speed (m/s), turn rate (rad/s).
    dv, dw : float
        Disturbance force (N) and torque (N·m) at this stage.
    near, sharp : bool
        Whether the bump terms are evaluated, and tanh taken as a sign (see
        :func:`wheel_forces`).
    """
    c = COS(th)
    sn = SIN(th)
    L = s[HALF_TRACK + i]
    fr, gr, ok_r = wheel_forces(s, i, x + L * sn, y - L * c, v + om * L, c, sn, near, sharp)
    fl, gl, ok_l = wheel_forces(s, i, x - L * sn, y + L * c, v - om * L, c, sn, near, sharp)
    fv = fr + fl
    fw = (fr - fl) * L
    gv = gr + gl
    gw = (gr - gl) * L
    return (
        v * c,
        v * sn,
        om,
        (s[FORCE + i] - fv - dv - gv) / s[MASS + i],
        (s[TORQUE + i] - fw - dw - gw) / s[INERTIA + i],
        ok_r & ok_l,
    )


@inner(error_model="numpy", forceinline=True)
def stage(q: State, ctx: tuple, d: tuple[float, float]) -> tuple[State, bool]:
    """:func:`derivative` of one lane, as :func:`~platoonlab.model.integration.rk4_step` calls it.

    Parameters
    ----------
    q : tuple of float
        The stage's state (x, y, θ, v, ω) (m, m, rad, m/s, rad/s).
    ctx : tuple
        (scratch, lane, near, sharp), held over the step (see :func:`derivative`).
    d : tuple of float
        The stage's disturbance force (N) and torque (N·m).
    """
    s, i, near, sharp = ctx
    a, b, c, dv, dw, ok = derivative(s, i, q[0], q[1], q[2], q[3], q[4], d[0], d[1], near, sharp)
    return (a, b, c, dv, dw), ok


@inner(error_model="numpy", forceinline=True)
def _rk4_lanes(s: np.ndarray, dt: float, near: bool, sharp: bool) -> None:
    """One classical RK4 step of every world of the block (``docs/model.md`` §10.1); with
    ``sharp``, flags ``SLOW_WHEEL`` where tanh was not saturated."""
    vecmath.wide_vectors()
    for i in range(LANES):
        q = (s[X + i], s[Y + i], s[THETA + i], s[V + i], s[OMEGA + i])
        start, mid, end = (s[DV1 + i], s[DW1 + i]), (s[DVM + i], s[DWM + i]), (s[DV4 + i], s[DW4 + i])
        q, ok = rk4_step(stage, q, dt, (s, i, near, sharp), start, mid, end)
        s[X + i], s[Y + i], s[THETA + i], s[V + i], s[OMEGA + i] = q
        if sharp:
            s[SLOW_WHEEL + i] = s[SLOW_WHEEL + i] if ok else 1.0


@inner(error_model="numpy", forceinline=True)
def _euler_lanes(s: np.ndarray, dt: float, near: bool, sharp: bool) -> None:
    """One semi-implicit Euler step of every world of the block: velocities first, then the
    pose with the new heading (``docs/model.md`` §10.2)."""
    vecmath.wide_vectors()
    for i in range(LANES):
        x, y, th, v, om = s[X + i], s[Y + i], s[THETA + i], s[V + i], s[OMEGA + i]
        _, _, _, dvdt, dwdt, ok = derivative(s, i, x, y, th, v, om, s[DV1 + i], s[DW1 + i], near, sharp)
        v = v + dt * dvdt
        om = om + dt * dwdt
        th = th + dt * om
        s[V + i] = v
        s[OMEGA + i] = om
        s[THETA + i] = th
        s[X + i] = x + dt * v * COS(th)
        s[Y + i] = y + dt * v * SIN(th)
        if sharp:
            s[SLOW_WHEEL + i] = s[SLOW_WHEEL + i] if ok else 1.0


@inner(error_model="numpy")
def step(s: np.ndarray, dt: float, near: bool, sharp: bool) -> None:
    """One integration step of every world of the block, by the variant's integrator.

    Three copies of its world loop (:func:`_rk4_lanes` or :func:`_euler_lanes`): with the
    bump terms; without them; without them and with tanh taken as a sign (see
    :func:`wheel_forces`). The flags are constants in each, so a loop has only the
    arithmetic it needs.

    Parameters
    ----------
    s : ndarray
        The block's scratch; its state rows are advanced in place.
    dt : float
        Integration step (s).
    near, sharp : bool
        As in :func:`advance`.
    """
    vecmath.wide_vectors()
    if near:
        _LANES(s, dt, near, sharp)
    elif sharp:
        _LANES(s, dt, near, sharp)
    else:
        _LANES(s, dt, near, sharp)


@inner(error_model="numpy")
def advance(
    s: np.ndarray,
    lo: int,
    across: int,
    near: bool,
    sharp: bool,
    t: float,
    dt: float,
    j0: int,
    n_sub: int,
    periodic: bool,
    r: int,
    dist: Disturbance,
) -> None:
    """Steps ``j0 … n_sub − 1`` of the period of the block's state rows in ``s``, by the variant's integrator.

    The whole period is ``j0 = 0``; a later ``j0`` continues a period split where the
    wheel torques change within it (the jitter, ``docs/model.md`` §5.6), step j at
    t + j·dt as in one call.

    The integrator (RK4 or semi-implicit Euler) is part of the variant
    (:func:`~platoonlab.engine.plant_variant.variant`): only its step is compiled. The
    robots' constants, the worlds' surface and the period's disturbances are already in
    ``s`` (:func:`load_robot`, :func:`load_world`, :func:`disturbances`).

    Parameters
    ----------
    s : ndarray
        The block's scratch; its state rows are advanced in place.
    lo, across : int
        The block's first world, and whether its lanes are robots (:mod:`~platoonlab.engine.lanes`).
    near : bool
        Whether any wheel of the block can reach a bump in the period.
    sharp : bool
        Take tanh(v_j/ε) as its sign (exact where saturated; ``SLOW_WHEEL`` flags the worlds
        where it was not, :func:`~platoonlab.engine.scratch.restore_if_slow`); only
        without ``near``.
    t : float
        Start of the period (s).
    dt : float
        Integration step (s).
    j0 : int
        The first step (0: the start of the period).
    n_sub : int
        The step after the last (the period has ``timing.n_sub`` steps).
    periodic : bool
        Whether some world's disturbance has a sinusoid (then it is evaluated per step).
    r : int
        The block's first robot.
    dist : Disturbance
        Disturbance parameters per robot (R, Wp).
    """
    vecmath.wide_vectors()
    for j in range(j0, n_sub):
        if periodic:
            periodic_disturbances(s, r, lo, across, t + j * dt, dt, dist)
        step(s, dt, near, sharp)


#: The world loop step() runs; plant_variant.variant() binds the one of its integrator.
_LANES = _rk4_lanes
