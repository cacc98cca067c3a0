"""The embedded plant over a block of worlds: RK4 (or Euler) over a period, and its variants.

For one robot and a block of ``nb`` consecutive worlds ``lo … lo+nb−1`` of a
:class:`~platoonlab.engine.batch.Batch`, the plant integrates the model of
``docs/model.md`` §2–§4 over one control period with the wheel torques held (§10.1):

    ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω,
    m v̇ = F − f_v − d_v − g_v,  J ω̇ = τ − f_ω − d_ω − g_ω,

with per-wheel Coulomb + viscous friction ``f_j = μ_j N_j tanh(v_j/ε) + c_j v_j`` from the
zone under each wheel and the bumps' slope along the heading. A period is
:func:`~platoonlab.engine.plant_load.load_robot` and
:func:`~platoonlab.engine.plant_load.disturbances` (the period's inputs into the scratch),
:func:`_advance_py` (``n_sub`` fixed steps, this module) and
:func:`~platoonlab.engine.plant_load.store_robot`; the right-hand side's terms are
:mod:`platoonlab.engine.plant_rhs`, composed here by :func:`_derivative_py`.
:func:`variant` compiles all of them for one block width and math path.

Every step is a loop over the block's worlds (innermost, unit stride) that the compiler
vectorizes; sin, cos and tanh go through :mod:`platoonlab.engine.vecmath`. The
arithmetic is, operation for operation, that of the point-wise plant
(:func:`platoonlab.engine.plant_point.deriv`), so with scalar math both give the same
bits. Working rows live in one scratch vector ``scr`` at the offsets of
:mod:`platoonlab.engine.scratch`.
"""

from __future__ import annotations

import functools
import types
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit

from platoonlab.engine import plant_load, plant_rhs, vecmath
from platoonlab.engine.batch import RK4, Arena, Disturbance
from platoonlab.engine.plant_load import periodic_disturbances
from platoonlab.engine.plant_point import rebind
from platoonlab.engine.plant_rhs import accelerations, bump_slopes, wheels, zone_surface
from platoonlab.engine.scratch import layout
from platoonlab.engine.vecmath import LANES, scos, ssin, stanh, vcos, vsin, vtanh

# The scratch offsets the helpers read as globals; variant() rebinds them per block width.
from platoonlab.engine.scratch import (  # isort: skip
    COS, DV1, DV4, DVM, DW1, DW4, DWM, K1, K2, K3, K4, SIN, TH0, TL, TR, UL, UR, V0, W0, X0, XS, Y0, Q,
)  # fmt: skip


def _derivative_py(scr: np.ndarray, src: int, dst: int, dv: int, dw: int, lo: int,
                   arena: Arena, near_bumps: bool) -> None:  # fmt: skip
    """The model's right-hand side at the states in rows src… into rows dst….

    cos θ and sin θ, the wheels (:func:`~platoonlab.engine.plant_rhs.wheels`), the zone
    under each (:func:`~platoonlab.engine.plant_rhs.zone_surface`), the bumps' slope
    (:func:`~platoonlab.engine.plant_rhs.bump_slopes`), tanh(v_j/ε) and then
    (ẋ, ẏ, θ̇, v̇, ω̇) (:func:`~platoonlab.engine.plant_rhs.accelerations`, which writes the
    equations of ``docs/model.md`` §2.1, §2.3, §3.1 and §4.1).

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector, ``(NSCRATCH,)`` floats (:mod:`platoonlab.engine.scratch`).
    src : int
        First of the five rows of the state evaluated: ``X0`` or ``XS``.
    dst : int
        First of the five rows that receive the derivative: one of ``K1`` … ``K4``.
    dv, dw : int
        Rows of d_v and d_ω at the stage's time (``DV1``/``DW1``, ``DVM``/``DWM`` or
        ``DV4``/``DW4``).
    lo : int
        The block's first world.
    arena : Arena
        The batch's arena (default surface, zones, bumps).
    near_bumps : bool
        False skips the bump terms: exact when no wheel of the block can reach a bump
        within the period (see :func:`platoonlab.engine.kernel.near_bumps`).
    """
    _COS(scr, src + 2 * Q, COS)
    _SIN(scr, src + 2 * Q, SIN)
    wheels(scr, src, lo, arena)
    zone_surface(scr, lo, arena)
    if near_bumps:
        bump_slopes(scr, lo, arena)
    _TANH(scr, UR, TR)
    _TANH(scr, UL, TL)
    accelerations(scr, src, dst, dv, dw)


@njit(cache=True, error_model="numpy", _nrt=False)
def _stage(scr: np.ndarray, dst: int, k: int, h: float) -> None:
    """A stage's input: rows dst… = state rows X0… + h · derivative rows k… (five rows)."""
    for q in range(5):
        for i in range(LANES):
            scr[dst + q * Q + i] = scr[q * Q + i] + h * scr[k + q * Q + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_update(scr: np.ndarray, dt: float) -> None:
    """x ← x + dt/6 (k1 + 2 k2 + 2 k3 + k4), for the five state rows."""
    s6 = dt / 6.0
    for q in range(5):
        for i in range(LANES):
            scr[q * Q + i] += s6 * (scr[K1 + q * Q + i] + 2 * scr[K2 + q * Q + i] + 2 * scr[K3 + q * Q + i]
                               + scr[K4 + q * Q + i])  # fmt: skip


@njit(cache=True, error_model="numpy", _nrt=False)
def _euler_update(scr: np.ndarray, dt: float) -> None:
    """Semi-implicit Euler: velocities first, then the pose with the new heading."""
    for i in range(LANES):
        scr[V0 + i] += dt * scr[K1 + 3 * Q + i]
        scr[W0 + i] += dt * scr[K1 + 4 * Q + i]
        scr[TH0 + i] += dt * scr[W0 + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _euler_pose(scr: np.ndarray, dt: float) -> None:
    """Semi-implicit Euler, the pose: x, y advanced with the new v and cos θ, sin θ."""
    for i in range(LANES):
        scr[X0 + i] += dt * scr[V0 + i] * scr[COS + i]
        scr[Y0 + i] += dt * scr[V0 + i] * scr[SIN + i]


def _advance_py(scr: np.ndarray, lo: int, arena: Arena, near_bumps: bool, t: float,
                dt: float, n_sub: int, integrator: int, periodic: bool, r: int,
                dist: Disturbance) -> None:  # fmt: skip
    """``n_sub`` fixed steps (RK4 or semi-implicit Euler) of the state rows X0… of ``scr``.

    With f the right-hand side (:func:`_derivative_py`) and the step h = dt, each step
    from t_j = t + j·dt is the classical RK4 (``docs/model.md`` §10.1),

        k1 = f(t_j, q),  k2 = f(t_j + h/2, q + (h/2) k1),  k3 = f(t_j + h/2, q + (h/2) k2),
        k4 = f(t_j + h, q + h k3),   q ← q + (h/6)(k1 + 2 k2 + 2 k3 + k4),

    where the time enters only through the disturbance, or semi-implicit Euler (§10.2):
    v ← v + h v̇, ω ← ω + h ω̇, then θ ← θ + h ω, x ← x + h v cos θ, y ← y + h v sin θ with
    the new values. The robot's constants and the period's disturbances are already in
    ``scr`` (:mod:`platoonlab.engine.plant_load`). Compiled per block width and math
    path by :func:`variant`.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector; rows ``X0`` … ``W0`` hold the advanced state on return.
    lo : int
        The block's first world.
    arena : Arena
        The batch's arena, read by the right-hand side.
    near_bumps : bool
        Whether to evaluate the bump terms (see :func:`_derivative_py`).
    t : float
        Time at the start of the period, s (k·T_c).
    dt : float
        The physics step, s.
    n_sub : int
        Physics steps per control period (T_c/dt).
    integrator : int
        :data:`~platoonlab.engine.batch.RK4` or :data:`~platoonlab.engine.batch.EULER`.
    periodic : bool
        Whether a disturbance sinusoid is on in the block (what
        :func:`~platoonlab.engine.plant_load.disturbances` returned); then d_v, d_ω are
        re-evaluated at each step's stage times.
    r : int
        The robot (for its disturbance parameters).
    dist : Disturbance
        The disturbance parameters, read when ``periodic``.
    """
    h = 0.5 * dt
    for j in range(n_sub):
        tj = t + j * dt
        if periodic:
            periodic_disturbances(scr, r, lo, tj, dt, dist)
        _DERIVATIVE(scr, X0, K1, DV1, DW1, lo, arena, near_bumps)
        if integrator == RK4:
            _stage(scr, XS, K1, h)
            _DERIVATIVE(scr, XS, K2, DVM, DWM, lo, arena, near_bumps)
            _stage(scr, XS, K2, h)
            _DERIVATIVE(scr, XS, K3, DVM, DWM, lo, arena, near_bumps)
            _stage(scr, XS, K3, dt)
            _DERIVATIVE(scr, XS, K4, DV4, DW4, lo, arena, near_bumps)
            _rk4_update(scr, dt)
        else:
            _euler_update(scr, dt)
            _COS(scr, TH0, COS)
            _SIN(scr, TH0, SIN)
            _euler_pose(scr, dt)


class PlantVariant(NamedTuple):
    """The plant compiled for one block width and math path (see :func:`variant`).

    Attributes
    ----------
    lanes : int
        Worlds per block.
    nscratch : int
        Length of each block's scratch vector (``NSCRATCH`` of the layout).
    load_robot, store_robot, disturbances : callable
        :func:`~platoonlab.engine.plant_load.load_robot`,
        :func:`~platoonlab.engine.plant_load.store_robot` and
        :func:`~platoonlab.engine.plant_load.disturbances` for this width.
    advance : callable
        :func:`_advance_py` for this width and math path.
    """

    lanes: int
    nscratch: int
    load_robot: Callable[..., None]
    store_robot: Callable[..., None]
    disturbances: Callable[..., bool]
    advance: Callable[..., None]


#: The helpers variant() re-creates: plant_load's, plant_rhs's and this module's.
_HELPERS = ("load_robot", "store_robot", "disturbances", "periodic_disturbances", "wheels",
            "zone_surface", "bump_slopes", "accelerations", "_stage", "_rk4_update", "_euler_update",
            "_euler_pose", "_derivative_py", "_advance_py")  # fmt: skip


@functools.cache
def variant(lanes: int, scalar: bool) -> PlantVariant:
    """The plant for blocks of ``lanes`` worlds, with libm (``scalar``) or libmvec math.

    One source: every helper (:data:`_HELPERS`) is re-created with the offsets of
    :func:`~platoonlab.engine.scratch.layout` and the math functions of the path, so a
    one-world batch runs blocks of one world instead of padding to :data:`LANES`. Vector
    math needs ``lanes`` to be a multiple of the vector width; narrower blocks use the
    scalar path. Cached: each variant is built once per process.

    Parameters
    ----------
    lanes : int
        Worlds per block (:data:`LANES`, or 1 for batches that do not fill a block).
    scalar : bool
        Use libm's scalar sin, cos and tanh; forced when the platform has no vector math
        (:data:`~platoonlab.engine.vecmath.SCALAR`) or ``lanes`` is not a multiple of its
        width.

    Returns
    -------
    PlantVariant
        The compiled helpers and the scratch length for this width.
    """
    scalar = scalar or vecmath.SCALAR or lanes % max(vecmath.WIDTH, 1) != 0
    tag = f"{lanes}_{'scalar' if scalar else 'vector'}"
    # The three modules' globals (this one's win), so that every helper finds the others
    # and the names its code reads; then the offsets of this width.
    base = {**vars(plant_load), **vars(plant_rhs), **globals()}
    g = dict(base)
    g.update(layout(lanes))
    for name in ("ssin", "scos", "stanh", "vsin", "vcos", "vtanh"):
        f = getattr(vecmath, name)
        g[name] = njit(cache=True, error_model="numpy", _nrt=False)(
            rebind(f.py_func, f"{name}_{lanes}", LANES=lanes)
        )
    g["_COS"], g["_SIN"], g["_TANH"] = (
        (g["scos"], g["ssin"], g["stanh"]) if scalar else (g["vcos"], g["vsin"], g["vtanh"])
    )
    for name in _HELPERS:
        f = base[name]
        py = getattr(f, "py_func", f)
        # One shared globals dict, so that the helpers call each other's variants; a
        # distinct qualified name, so that numba's disk cache keeps the variants apart.
        fn = types.FunctionType(py.__code__, g, f"{name}_{tag}")
        fn.__qualname__ = f"{name}_{tag}"
        g[name] = njit(cache=True, error_model="numpy", _nrt=False)(fn)
    g["_DERIVATIVE"] = g["_derivative_py"]
    return PlantVariant(lanes, g["NSCRATCH"], g["load_robot"], g["store_robot"], g["disturbances"],
                        g["_advance_py"])  # fmt: skip


# One source, two compiled math paths: libmvec vector calls or libm scalar calls.
_COS, _SIN, _TANH = vcos, vsin, vtanh
_derivative_vector = njit(cache=True, error_model="numpy", _nrt=False)(
    rebind(_derivative_py, "_derivative_vector")
)
_derivative_scalar = njit(cache=True, error_model="numpy", _nrt=False)(
    rebind(_derivative_py, "_derivative_scalar", _COS=scos, _SIN=ssin, _TANH=stanh)
)
_DERIVATIVE = _derivative_vector
#: :func:`_advance_py` compiled with vector math and with scalar math.
advance_vector = njit(cache=True, error_model="numpy", _nrt=False)(rebind(_advance_py, "advance_vector"))
advance_scalar = njit(cache=True, error_model="numpy", _nrt=False)(
    rebind(_advance_py, "advance_scalar", _DERIVATIVE=_derivative_scalar, _COS=scos, _SIN=ssin)
)
