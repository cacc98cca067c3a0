"""The embedded plant over a block of worlds: the model's right-hand side and RK4, once.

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
(:func:`variant`), so their loops unroll and nothing in the body is a loop.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from platoonlab.engine import scratch, vecmath
from platoonlab.engine.batch import RK4, Disturbance
from platoonlab.engine.jit import inner, rebind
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
    disturbances,
    layout,
    load_robot,
    load_world,
    periodic_disturbances,
    store_robot,
)  # fmt: skip

#: The math functions of the world loops; variant() binds libm or libmvec.
SIN, COS, TANH = vecmath.vsin, vecmath.vcos, vecmath.vtanh


@inner(error_model="numpy", forceinline=True)
def wheel_forces(s: np.ndarray, i: int, xq: float, yq: float, vq: float, c: float, sn: float,
                 near: bool) -> tuple[float, float]:  # fmt: skip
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
    """
    mu = s[MU0 + i]
    cc = s[C0 + i]
    for z in range(NZ - 1, -1, -1):
        o = ZONES + NZR * Q * z + i
        inside = ((s[o + Z_X0 * Q] <= xq) & (xq < s[o + Z_X1 * Q]) & (s[o + Z_Y0 * Q] <= yq)
                  & (yq < s[o + Z_Y1 * Q]))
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
    f = mu * (hmg * inv) * TANH(vq / s[EPS + i]) + cc * vq
    g = hmg * (gx * c + gy * sn) * inv
    return f, g


@inner(error_model="numpy", forceinline=True)
def derivative(s: np.ndarray, i: int, x: float, y: float, th: float, v: float, om: float, dv: float,
               dw: float, near: bool) -> tuple[float, float, float, float, float]:  # fmt: skip
    """The right-hand side (ẋ, ẏ, θ̇, v̇, ω̇) of world ``lo + i`` (``docs/model.md`` §2.1, §2.3).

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
    near : bool
        Whether the bump terms are evaluated (see :func:`wheel_forces`).
    """
    c = COS(th)
    sn = SIN(th)
    L = s[HALF_TRACK + i]
    fr, gr = wheel_forces(s, i, x + L * sn, y - L * c, v + om * L, c, sn, near)
    fl, gl = wheel_forces(s, i, x - L * sn, y + L * c, v - om * L, c, sn, near)
    fv = fr + fl
    fw = (fr - fl) * L
    gv = gr + gl
    gw = (gr - gl) * L
    return (v * c, v * sn, om, (s[FORCE + i] - fv - dv - gv) / s[MASS + i],
            (s[TORQUE + i] - fw - dw - gw) / s[INERTIA + i])  # fmt: skip


@inner(error_model="numpy")
def _rk4_step(s: np.ndarray, dt: float, near: bool) -> None:
    """One classical RK4 step of every world of the block (``docs/model.md`` §10.1).

    Two copies of the world loop, with and without the bump terms: the flag is a constant
    in each, so the loop that runs away from bumps has none of their arithmetic.
    """
    vecmath.wide_vectors()
    if near:
        _rk4_lanes(s, dt, near)
    else:
        _rk4_lanes(s, dt, near)


@inner(error_model="numpy", forceinline=True)
def _rk4_lanes(s: np.ndarray, dt: float, near: bool) -> None:
    """The world loop of :func:`_rk4_step`."""
    vecmath.wide_vectors()
    h = 0.5 * dt
    s6 = dt / 6.0
    for i in range(LANES):
        x, y, th, v, om = s[X + i], s[Y + i], s[THETA + i], s[V + i], s[OMEGA + i]
        a1, b1, c1, d1, e1 = derivative(s, i, x, y, th, v, om, s[DV1 + i], s[DW1 + i], near)
        a2, b2, c2, d2, e2 = derivative(s, i, x + h * a1, y + h * b1, th + h * c1, v + h * d1,
                                        om + h * e1, s[DVM + i], s[DWM + i], near)  # fmt: skip
        a3, b3, c3, d3, e3 = derivative(s, i, x + h * a2, y + h * b2, th + h * c2, v + h * d2,
                                        om + h * e2, s[DVM + i], s[DWM + i], near)  # fmt: skip
        a4, b4, c4, d4, e4 = derivative(s, i, x + dt * a3, y + dt * b3, th + dt * c3, v + dt * d3,
                                        om + dt * e3, s[DV4 + i], s[DW4 + i], near)  # fmt: skip
        s[X + i] = x + s6 * (a1 + 2 * a2 + 2 * a3 + a4)
        s[Y + i] = y + s6 * (b1 + 2 * b2 + 2 * b3 + b4)
        s[THETA + i] = th + s6 * (c1 + 2 * c2 + 2 * c3 + c4)
        s[V + i] = v + s6 * (d1 + 2 * d2 + 2 * d3 + d4)
        s[OMEGA + i] = om + s6 * (e1 + 2 * e2 + 2 * e3 + e4)


@inner(error_model="numpy")
def _euler_step(s: np.ndarray, dt: float, near: bool) -> None:
    """One semi-implicit Euler step: velocities first, then the pose with the new heading
    (``docs/model.md`` §10.2); the world loop twice, as in :func:`_rk4_step`."""
    vecmath.wide_vectors()
    if near:
        _euler_lanes(s, dt, near)
    else:
        _euler_lanes(s, dt, near)


@inner(error_model="numpy", forceinline=True)
def _euler_lanes(s: np.ndarray, dt: float, near: bool) -> None:
    """The world loop of :func:`_euler_step`."""
    vecmath.wide_vectors()
    for i in range(LANES):
        x, y, th, v, om = s[X + i], s[Y + i], s[THETA + i], s[V + i], s[OMEGA + i]
        _, _, _, dvdt, dwdt = derivative(s, i, x, y, th, v, om, s[DV1 + i], s[DW1 + i], near)
        v = v + dt * dvdt
        om = om + dt * dwdt
        th = th + dt * om
        s[V + i] = v
        s[OMEGA + i] = om
        s[THETA + i] = th
        s[X + i] = x + dt * v * COS(th)
        s[Y + i] = y + dt * v * SIN(th)


@inner(error_model="numpy")
def advance(s: np.ndarray, lo: int, near: bool, t: float, dt: float, n_sub: int, periodic: bool,
            r: int, dist: Disturbance) -> None:  # fmt: skip
    """``n_sub`` fixed steps of robot r's state rows in ``s``, by the variant's integrator.

    The integrator (RK4 or semi-implicit Euler) is part of the variant (:func:`variant`):
    only its step is compiled.

    The robot's constants, the worlds' surface and the period's disturbances are already in
    ``s`` (:func:`load_robot`, :func:`load_world`, :func:`disturbances`).

    Parameters
    ----------
    s : ndarray
        The block's scratch; its state rows are advanced in place.
    lo : int
        First world of the block.
    near : bool
        Whether any wheel of the block can reach a bump in the period.
    t : float
        Start of the period (s).
    dt : float
        Integration step (s).
    n_sub : int
        Steps per control period.
    periodic : bool
        Whether some world's disturbance has a sinusoid (then it is evaluated per step).
    r : int
        Robot index.
    dist : Disturbance
        Disturbance parameters per robot (R, Wp).
    """
    vecmath.wide_vectors()
    for j in range(n_sub):
        if periodic:
            periodic_disturbances(s, r, lo, t + j * dt, dt, dist)
        _STEP(s, dt, near)


#: The integrator step advance() takes; variant() binds the one of its integrator.
_STEP = _rk4_step


class PlantVariant(NamedTuple):
    """The plant compiled for one block width, zone and bump count and math path.

    Attributes
    ----------
    lanes : int
        Worlds per block.
    nscratch : int
        Length of a block's scratch vector.
    load_world, load_robot, store_robot, disturbances, advance : callable
        The compiled :func:`load_world`, :func:`load_robot`, :func:`store_robot`,
        :func:`disturbances` and :func:`advance` of this variant.
    """

    lanes: int
    nscratch: int
    load_world: Callable[..., None]
    load_robot: Callable[..., None]
    store_robot: Callable[..., None]
    disturbances: Callable[..., bool]
    advance: Callable[..., None]


_HELPERS = ("load_world", "load_robot", "store_robot", "disturbances", "periodic_disturbances",
            "wheel_forces", "derivative", "_rk4_lanes", "_rk4_step", "_euler_lanes", "_euler_step",
            "advance")  # fmt: skip
_INLINE = ("wheel_forces", "derivative", "_rk4_lanes", "_euler_lanes")
# Called once, by the plant period: inlined into it in numba's IR, advance is no compiled
# function of its own (each is optimised and code-generated for itself, then again inside
# every caller that links it in).
_IR_INLINE = ("advance",)


@functools.cache
def variant(lanes: int, scalar: bool, n_zones: int = 0, n_bumps: int = 0,
            integrator: int = RK4) -> PlantVariant:  # fmt: skip
    """The plant for blocks of ``lanes`` worlds with ``n_zones`` zones and ``n_bumps`` bumps.

    One source: every helper is re-created with the constants of :func:`layout` and the
    math functions of the path, under a distinct name (:func:`~platoonlab.engine.jit.rebind`)
    so that numba's disk cache keeps the variants apart and fresh.

    Parameters
    ----------
    lanes : int
        Worlds per block (a one-world batch runs blocks of one world instead of padding).
    scalar : bool
        Use libm (``math.sin`` …) instead of the vectorizable libmvec functions; forced
        when :data:`~platoonlab.engine.vecmath.SCALAR` is set or ``lanes`` is not a multiple
        of the vector width.
    n_zones, n_bumps : int
        Zones and bumps per world of the batch (:func:`platoonlab.engine.scratch.counts`).
    integrator : int
        :data:`~platoonlab.engine.batch.RK4` or :data:`~platoonlab.engine.batch.EULER`
        (the batch's ``timing.integrator``); only its step is compiled.
    """
    scalar = scalar or vecmath.SCALAR or lanes % max(vecmath.WIDTH, 1) != 0
    method = "rk4" if integrator == RK4 else "euler"
    tag = f"{lanes}_{n_zones}_{n_bumps}_{'scalar' if scalar else 'vector'}_{method}"
    g = {**vars(scratch), **globals()}
    g.update(layout(lanes, n_zones, n_bumps))
    vector = (vecmath.vsin, vecmath.vcos, vecmath.vtanh)
    g["SIN"], g["COS"], g["TANH"] = (vecmath.ssin, vecmath.scos, vecmath.stanh) if scalar else vector
    for name in _HELPERS:
        py = globals()[name].py_func
        # One shared namespace, so that the helpers call each other's variants.
        fn = rebind(py, f"{name}_{tag}", namespace=g)
        opts = {"inline": "always"} if name in _IR_INLINE else {"forceinline": name in _INLINE}
        g[name] = inner(error_model="numpy", **opts)(fn)
    g["_STEP"] = g["_rk4_step" if integrator == RK4 else "_euler_step"]
    return PlantVariant(lanes, g["NSCRATCH"], g["load_world"], g["load_robot"], g["store_robot"],
                        g["disturbances"], g["advance"])  # fmt: skip
