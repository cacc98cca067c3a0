"""The embedded plant over a block of worlds: the model's right-hand side and RK4, once.

For one robot and a block of ``nb`` consecutive worlds ``lo … lo+nb−1`` of a
:class:`~platoonlab.engine.batch.Batch`, :func:`advance` integrates the model of
``docs/model.md`` §1–§3 over one control period with the wheel torques held:

    ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω,
    m v̇ = F − f_v − d_v − g_v,  J ω̇ = τ − f_ω − d_ω − g_ω,

with per-wheel Coulomb + viscous friction ``f_j = μ_j N_j tanh(v_j/ε) + c_j v_j`` from the
zone under each wheel and the bumps' slope along the heading. Every step is a loop over
the block's worlds (innermost, unit stride) that the compiler vectorizes; sin, cos and
tanh go through :mod:`platoonlab.engine.vecmath`. The arithmetic is, operation for
operation, that of the point-wise plant (:func:`platoonlab.engine.plant_point.deriv`), so
with scalar math both give the same bits.

Blocks are :data:`~platoonlab.engine.vecmath.LANES` worlds wide. Working rows live in one
scratch vector ``scr``, row after row of LANES values at the offsets :data:`ROW` names:
constant offsets and trip counts are what lets the compiler vectorize every loop without
run-time alias checks.
"""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit

from platoonlab.engine import vecmath
from platoonlab.engine.batch import RK4, Arena, Disturbance, PlantState, Robots
from platoonlab.engine.features import hash_uniform
from platoonlab.engine.plant_point import rebind
from platoonlab.engine.vecmath import LANES, scos, ssin, stanh, vcos, vsin, vtanh

# --- scratch rows: the state at the start of the step, a stage's input, the four stage
# derivatives, then the wheel quantities of one derivative evaluation and the robot's
# per-world constants over the period.
_ROWS = (
    "x0", "y0", "th0", "v0", "w0",  # the state at the start of the step
    "xs", "ys", "ths", "vs", "ws",  # a stage's input
    *(f"k{s}_{q}" for s in range(1, 5) for q in ("x", "y", "th", "v", "w")),  # stage derivatives
    "cos", "sin", "xr", "yr", "xl", "yl",  # heading; wheel contact points (right at −L)
    "vr", "vl", "ur", "ul", "tr", "tl",  # rim speeds v ± ωL, v_j/ε, tanh(v_j/ε)
    "mur", "cr", "mul", "cl", "gxr", "gyr", "gxl", "gyl",  # surface and slope under each wheel
    "force", "torque", "mass", "inertia", "half", "half_mg", "eps",  # the robot over the period
    "dv1", "dw1", "dvm", "dwm", "dv4", "dw4",  # d_v, d_ω at t, t + h/2, t + h
    "noise_v", "noise_w",  # the period's held noise of d_v, d_ω
)  # fmt: skip
#: Offset constant -> scratch row it names (the constants are ``row index × LANES``).
_CONSTANTS = {
    "X0": "x0", "Y0": "y0", "TH0": "th0", "V0": "v0", "W0": "w0", "XS": "xs",
    "K1": "k1_x", "K2": "k2_x", "K3": "k3_x", "K4": "k4_x",  # each 5 rows: ẋ, ẏ, θ̇, v̇, ω̇
    "COS": "cos", "SIN": "sin", "XR": "xr", "YR": "yr", "XL": "xl", "YL": "yl",
    "VR": "vr", "VL": "vl", "UR": "ur", "UL": "ul", "TR": "tr", "TL": "tl",
    "MUR": "mur", "CR": "cr", "MUL": "mul", "CL": "cl",
    "GXR": "gxr", "GYR": "gyr", "GXL": "gxl", "GYL": "gyl",
    "FORCE": "force", "TORQUE": "torque", "MASS": "mass", "INERTIA": "inertia",
    "HALF": "half", "HALF_MG": "half_mg", "EPS": "eps",
    "DV1": "dv1", "DW1": "dw1", "DVM": "dvm", "DWM": "dwm", "DV4": "dv4", "DW4": "dw4",
    "NOISE_V": "noise_v", "NOISE_W": "noise_w",
}  # fmt: skip


def layout(lanes: int) -> dict[str, int]:
    """The scratch layout for blocks of ``lanes`` worlds: every offset constant, ``Q`` (the
    stride between rows), ``LANES`` and ``NSCRATCH``."""
    out = {c: _ROWS.index(row) * lanes for c, row in _CONSTANTS.items()}
    out.update(Q=lanes, LANES=lanes, NSCRATCH=len(_ROWS) * lanes)
    return out


# The default layout (blocks of LANES worlds); variant() re-creates the helpers for others.
_DEFAULT = layout(LANES)
X0 = _DEFAULT["X0"]
Y0 = _DEFAULT["Y0"]
TH0 = _DEFAULT["TH0"]
V0 = _DEFAULT["V0"]
W0 = _DEFAULT["W0"]
XS = _DEFAULT["XS"]
K1 = _DEFAULT["K1"]
K2 = _DEFAULT["K2"]
K3 = _DEFAULT["K3"]
K4 = _DEFAULT["K4"]
COS = _DEFAULT["COS"]
SIN = _DEFAULT["SIN"]
XR = _DEFAULT["XR"]
YR = _DEFAULT["YR"]
XL = _DEFAULT["XL"]
YL = _DEFAULT["YL"]
VR = _DEFAULT["VR"]
VL = _DEFAULT["VL"]
UR = _DEFAULT["UR"]
UL = _DEFAULT["UL"]
TR = _DEFAULT["TR"]
TL = _DEFAULT["TL"]
MUR = _DEFAULT["MUR"]
CR = _DEFAULT["CR"]
MUL = _DEFAULT["MUL"]
CL = _DEFAULT["CL"]
GXR = _DEFAULT["GXR"]
GYR = _DEFAULT["GYR"]
GXL = _DEFAULT["GXL"]
GYL = _DEFAULT["GYL"]
FORCE = _DEFAULT["FORCE"]
TORQUE = _DEFAULT["TORQUE"]
MASS = _DEFAULT["MASS"]
INERTIA = _DEFAULT["INERTIA"]
HALF = _DEFAULT["HALF"]
HALF_MG = _DEFAULT["HALF_MG"]
EPS = _DEFAULT["EPS"]
DV1 = _DEFAULT["DV1"]
DW1 = _DEFAULT["DW1"]
DVM = _DEFAULT["DVM"]
DWM = _DEFAULT["DWM"]
DV4 = _DEFAULT["DV4"]
DW4 = _DEFAULT["DW4"]
NOISE_V = _DEFAULT["NOISE_V"]
NOISE_W = _DEFAULT["NOISE_W"]
Q = _DEFAULT["Q"]
NSCRATCH = _DEFAULT["NSCRATCH"]
ROW = {name: i * LANES for i, name in enumerate(_ROWS)}


@njit(cache=True, error_model="numpy", _nrt=False)
def load_robot(scr: np.ndarray, r: int, lo: int, st: PlantState, rob: Robots,
               tq_r: np.ndarray, tq_l: np.ndarray, arena: Arena) -> None:  # fmt: skip
    """Copy robot r's state, held actuation and constants of worlds lo… into ``scr``."""
    for i in range(LANES):
        w = lo + i
        scr[X0 + i] = st.x[r, w]
        scr[Y0 + i] = st.y[r, w]
        scr[TH0 + i] = st.theta[r, w]
        scr[V0 + i] = st.v[r, w]
        scr[W0 + i] = st.omega[r, w]
        rw = rob.wheel_radius[r, w]
        L = rob.half_track[r, w]
        scr[FORCE + i] = (tq_r[r, w] + tq_l[r, w]) / rw
        scr[TORQUE + i] = (tq_r[r, w] - tq_l[r, w]) * L / rw
        scr[MASS + i] = rob.mass[r, w]
        scr[INERTIA + i] = rob.inertia[r, w]
        scr[HALF + i] = L
        scr[HALF_MG + i] = 0.5 * rob.mass[r, w] * arena.gravity[w]
        scr[EPS + i] = arena.friction_eps[w]


@njit(cache=True, error_model="numpy", _nrt=False)
def store_robot(scr: np.ndarray, r: int, lo: int, st: PlantState) -> None:
    """Write the advanced state of robot r back into the batch."""
    for i in range(LANES):
        w = lo + i
        st.x[r, w] = scr[X0 + i]
        st.y[r, w] = scr[Y0 + i]
        st.theta[r, w] = scr[TH0 + i]
        st.v[r, w] = scr[V0 + i]
        st.omega[r, w] = scr[W0 + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def disturbances(scr: np.ndarray, r: int, lo: int, k: int, dist: Disturbance,
                 seed: np.ndarray) -> bool:  # fmt: skip
    """Constant part and held noise of d_v, d_ω of period k; whether any is periodic.

    The noise of robot r in period k is a counter-based draw (same in any batch); the
    sinusoids are added per stage by :func:`periodic_disturbances`.
    """
    periodic = False
    for i in range(LANES):
        w = lo + i
        nv = 0.0
        nw = 0.0
        if dist.force_noise[r, w] > 0.0 or dist.torque_noise[r, w] > 0.0:
            nv = dist.force_noise[r, w] * hash_uniform(seed[w], np.uint64(2 * r + 1), np.uint64(k))
            nw = dist.torque_noise[r, w] * hash_uniform(seed[w], np.uint64(2 * r + 2), np.uint64(k))
        # The same expression as a zero-amplitude sinusoid: d + A·0 + n.
        scr[DV1 + i] = dist.force[r, w] + dist.force_amplitude[r, w] * 0.0 + nv
        scr[DW1 + i] = dist.torque[r, w] + dist.torque_amplitude[r, w] * 0.0 + nw
        scr[NOISE_V + i] = nv
        scr[NOISE_W + i] = nw
        if dist.force_amplitude[r, w] != 0.0 or dist.torque_amplitude[r, w] != 0.0:
            periodic = True
    if not periodic:
        for i in range(LANES):
            scr[DVM + i] = scr[DV1 + i]
            scr[DWM + i] = scr[DW1 + i]
            scr[DV4 + i] = scr[DV1 + i]
            scr[DW4 + i] = scr[DW1 + i]
    return periodic


@njit(cache=True, error_model="numpy", _nrt=False)
def periodic_disturbances(scr: np.ndarray, r: int, lo: int, tj: float, h: float,
                          dist: Disturbance) -> None:  # fmt: skip
    """d_v, d_ω at t_j, t_j + h/2 and t_j + h for a step of length h (sinusoid + noise)."""
    for i in range(LANES):
        w = lo + i
        periodic = dist.force_amplitude[r, w] != 0.0 or dist.torque_amplitude[r, w] != 0.0
        f = dist.frequency[r, w]
        sa = math.sin(2.0 * math.pi * f * tj) if periodic else 0.0
        sm = math.sin(2.0 * math.pi * f * (tj + 0.5 * h)) if periodic else 0.0
        se = math.sin(2.0 * math.pi * f * (tj + h)) if periodic else 0.0
        fa = dist.force_amplitude[r, w]
        ta = dist.torque_amplitude[r, w]
        scr[DV1 + i] = dist.force[r, w] + fa * sa + scr[NOISE_V + i]
        scr[DW1 + i] = dist.torque[r, w] + ta * sa + scr[NOISE_W + i]
        scr[DVM + i] = dist.force[r, w] + fa * sm + scr[NOISE_V + i]
        scr[DWM + i] = dist.torque[r, w] + ta * sm + scr[NOISE_W + i]
        scr[DV4 + i] = dist.force[r, w] + fa * se + scr[NOISE_V + i]
        scr[DW4 + i] = dist.torque[r, w] + ta * se + scr[NOISE_W + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _wheels(scr: np.ndarray, src: int, lo: int, arena: Arena) -> None:
    """Wheel contact points, rim speeds and v_j/ε; the default surface, flat ground."""
    for i in range(LANES):
        x = scr[src + i]
        y = scr[src + 1 * Q + i]
        v = scr[src + 3 * Q + i]
        w = scr[src + 4 * Q + i]
        L = scr[HALF + i]
        c = scr[COS + i]
        s = scr[SIN + i]
        scr[XR + i] = x + L * s
        scr[YR + i] = y - L * c
        scr[XL + i] = x - L * s
        scr[YL + i] = y + L * c
        vr = v + w * L
        vl = v - w * L
        scr[VR + i] = vr
        scr[VL + i] = vl
        scr[UR + i] = vr / scr[EPS + i]
        scr[UL + i] = vl / scr[EPS + i]
        mu0 = arena.default_mu[lo + i]
        c0 = arena.default_c[lo + i]
        scr[MUR + i] = mu0
        scr[CR + i] = c0
        scr[MUL + i] = mu0
        scr[CL + i] = c0
        scr[GXR + i] = 0.0
        scr[GYR + i] = 0.0
        scr[GXL + i] = 0.0
        scr[GYL + i] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _zones(scr: np.ndarray, lo: int, arena: Arena) -> None:
    """μ, c under each wheel: the first zone that contains it (scanned last to first)."""
    for z in range(arena.zone_mu.shape[0] - 1, -1, -1):
        for i in range(LANES):
            w = lo + i
            x0 = arena.zone_x0[z, w]
            x1 = arena.zone_x1[z, w]
            y0 = arena.zone_y0[z, w]
            y1 = arena.zone_y1[z, w]
            mu = arena.zone_mu[z, w]
            c = arena.zone_c[z, w]
            xr = scr[XR + i]
            yr = scr[YR + i]
            in_r = (x0 <= xr) & (xr < x1) & (y0 <= yr) & (yr < y1)
            scr[MUR + i] = mu if in_r else scr[MUR + i]
            scr[CR + i] = c if in_r else scr[CR + i]
            xl = scr[XL + i]
            yl = scr[YL + i]
            in_l = (x0 <= xl) & (xl < x1) & (y0 <= yl) & (yl < y1)
            scr[MUL + i] = mu if in_l else scr[MUL + i]
            scr[CL + i] = c if in_l else scr[CL + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _bumps(scr: np.ndarray, lo: int, arena: Arena) -> None:
    """Terrain gradient of the bumps under each wheel (cylinders across the road)."""
    for b in range(arena.bump_cx.shape[0]):
        for side in range(2):
            xq = XR if side == 0 else XL
            gq = GXR if side == 0 else GXL
            for i in range(LANES):
                w = lo + i
                ax = arena.bump_ax[b, w]
                ay = arena.bump_ay[b, w]
                dx = scr[xq + i] - arena.bump_cx[b, w]
                dy = scr[xq + Q + i] - arena.bump_cy[b, w]
                along = dx * ax + dy * ay
                perp = -dx * ay + dy * ax
                r = arena.bump_radius[b, w]
                sink = r - arena.bump_height[b, w]
                root2 = r * r - perp * perp
                on = (abs(along) <= arena.bump_half_length[b, w]) & (root2 > sink * sink)
                slope = -perp / math.sqrt(root2 if on else 1.0)
                scr[gq + i] = scr[gq + i] + slope * -ay if on else scr[gq + i]
                scr[gq + Q + i] = scr[gq + Q + i] + slope * ax if on else scr[gq + Q + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _accelerations(scr: np.ndarray, src: int, dst: int, dv: int, dw: int) -> None:
    """Friction, gravity along the heading and the right-hand side into rows dst…dst+4."""
    for i in range(LANES):
        c = scr[COS + i]
        s = scr[SIN + i]
        hmg = scr[HALF_MG + i]
        gxr = scr[GXR + i]
        gyr = scr[GYR + i]
        gxl = scr[GXL + i]
        gyl = scr[GYL + i]
        inv_r = 1.0 if (gxr == 0.0) & (gyr == 0.0) else 1.0 / math.sqrt(1.0 + gxr * gxr + gyr * gyr)
        inv_l = 1.0 if (gxl == 0.0) & (gyl == 0.0) else 1.0 / math.sqrt(1.0 + gxl * gxl + gyl * gyl)
        fr = scr[MUR + i] * (hmg * inv_r) * scr[TR + i] + scr[CR + i] * scr[VR + i]
        fl = scr[MUL + i] * (hmg * inv_l) * scr[TL + i] + scr[CL + i] * scr[VL + i]
        gr = hmg * (gxr * c + gyr * s) * inv_r
        gl = hmg * (gxl * c + gyl * s) * inv_l
        L = scr[HALF + i]
        fv = fr + fl
        fw = (fr - fl) * L
        gv = gr + gl
        gw = (gr - gl) * L
        v = scr[src + 3 * Q + i]
        scr[dst + i] = v * c
        scr[dst + 1 * Q + i] = v * s
        scr[dst + 2 * Q + i] = scr[src + 4 * Q + i]
        scr[dst + 3 * Q + i] = (scr[FORCE + i] - fv - scr[dv + i] - gv) / scr[MASS + i]
        scr[dst + 4 * Q + i] = (scr[TORQUE + i] - fw - scr[dw + i] - gw) / scr[INERTIA + i]


def _derivative_py(scr: np.ndarray, src: int, dst: int, dv: int, dw: int, lo: int,
                   arena: Arena, near_bumps: bool) -> None:  # fmt: skip
    """The model's right-hand side at the states in rows src…src+4 into rows dst…dst+4.

    ``near_bumps`` false skips the bump terms: exact when no wheel of the block can reach
    a bump within the period (see :func:`platoonlab.engine.kernel.near_bumps`).
    """
    _COS(scr, src + 2 * Q, COS)
    _SIN(scr, src + 2 * Q, SIN)
    _wheels(scr, src, lo, arena)
    _zones(scr, lo, arena)
    if near_bumps:
        _bumps(scr, lo, arena)
    _TANH(scr, UR, TR)
    _TANH(scr, UL, TL)
    _accelerations(scr, src, dst, dv, dw)


@njit(cache=True, error_model="numpy", _nrt=False)
def _stage(scr: np.ndarray, dst: int, k: int, h: float) -> None:
    """Stage input rows XS… = state + h · (derivative rows k…)."""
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
    for i in range(LANES):
        scr[X0 + i] += dt * scr[V0 + i] * scr[COS + i]
        scr[Y0 + i] += dt * scr[V0 + i] * scr[SIN + i]


def _advance_py(scr: np.ndarray, lo: int, arena: Arena, near_bumps: bool, t: float,
                dt: float, n_sub: int, integrator: int, periodic: bool, r: int,
                dist: Disturbance) -> None:  # fmt: skip
    """``n_sub`` fixed steps (RK4 or semi-implicit Euler) of the rows X0… of ``scr``.

    The robot's constants and the period's disturbances are already in ``scr``
    (:func:`load_robot`, :func:`disturbances`).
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
    """The plant compiled for one block width and math path (see :func:`variant`)."""

    lanes: int
    nscratch: int
    load_robot: Callable[..., None]
    store_robot: Callable[..., None]
    disturbances: Callable[..., bool]
    advance: Callable[..., None]


_HELPERS = ("load_robot", "store_robot", "disturbances", "periodic_disturbances", "_wheels",
            "_zones", "_bumps", "_accelerations", "_stage", "_rk4_update", "_euler_update",
            "_euler_pose", "_derivative_py", "_advance_py")  # fmt: skip


@functools.cache
def variant(lanes: int, scalar: bool) -> PlantVariant:
    """The plant for blocks of ``lanes`` worlds, with libm (``scalar``) or libmvec math.

    One source: every helper is re-created with the layout of :func:`layout` and the math
    functions of the path, so a one-world batch runs blocks of one world instead of
    padding to :data:`LANES`. Vector math needs ``lanes`` to be a multiple of the vector
    width; narrower blocks use the scalar path.
    """
    scalar = scalar or vecmath.SCALAR or lanes % max(vecmath.WIDTH, 1) != 0
    tag = f"{lanes}_{'scalar' if scalar else 'vector'}"
    g = dict(globals())
    g.update(layout(lanes))
    for name in ("ssin", "scos", "stanh", "vsin", "vcos", "vtanh"):
        f = getattr(vecmath, name)
        g[name] = njit(cache=True, error_model="numpy", _nrt=False)(
            rebind(f.py_func, f"{name}_{lanes}", LANES=lanes))
    g["_COS"], g["_SIN"], g["_TANH"] = (
        (g["scos"], g["ssin"], g["stanh"]) if scalar else (g["vcos"], g["vsin"], g["vtanh"]))
    for name in _HELPERS:
        f = globals()[name]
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
