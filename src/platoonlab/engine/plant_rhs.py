"""The block plant's right-hand side, term by term, over the rows of the scratch vector.

For one robot and a block of consecutive worlds, these helpers evaluate the model of
``docs/model.md`` §2–§4 at the states in five rows of the scratch vector
(:mod:`platoonlab.engine.scratch`): the wheels' contact points and rim speeds
(:func:`wheels`), the surface under each wheel (:func:`zone_surface`), the bumps' slope
there (:func:`bump_slopes`) and then friction, gravity along the heading and the
accelerations (:func:`accelerations`). :func:`platoonlab.engine.plant._derivative_py`
chains them (with the block's sin, cos and tanh between) and the integrator of
:mod:`platoonlab.engine.plant` calls that at each Runge–Kutta stage.

Every loop runs over the block's worlds, innermost and at unit stride, so that the
compiler vectorizes it; :func:`platoonlab.engine.plant.variant` re-creates these helpers
for each block width, with the offsets of :func:`platoonlab.engine.scratch.layout`. The
arithmetic is, operation for operation, that of the point-wise plant
(:func:`platoonlab.engine.plant_point.deriv`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from platoonlab.engine.batch import Arena
from platoonlab.engine.vecmath import LANES

# The scratch offsets these helpers read as globals; plant.variant() rebinds them per width.
from platoonlab.engine.scratch import (  # isort: skip
    CL, COS, CR, EPS, FORCE, GXL, GXR, GYL, GYR, HALF, HALF_MG, INERTIA, MASS, MUL, MUR, SIN,
    TL, TORQUE, TR, UL, UR, VL, VR, XL, XR, YL, YR, Q,
)  # fmt: skip


@njit(cache=True, error_model="numpy", _nrt=False)
def wheels(scr: np.ndarray, src: int, lo: int, arena: Arena) -> None:
    """Wheel contact points, rim speeds and v_j/ε; the default surface on flat ground.

    With the half track L, at the state (x, y, θ, v, ω) of rows ``src`` … (``docs/model.md``
    §2.2):

        right wheel at (x + L sin θ, y − L cos θ),   left at (x − L sin θ, y + L cos θ),
        v_r = v + ω L,   v_l = v − ω L,   u_j = v_j / ε.

    Reads the state rows, ``COS``, ``SIN`` (already set for this state), ``HALF`` and
    ``EPS``; writes ``XR`` … ``YL``, ``VR``, ``VL``, ``UR``, ``UL``, sets μ and c of both
    wheels (``MUR`` … ``CL``) to the default surface and the gradients ``GXR`` … ``GYL``
    to 0, for :func:`zone_surface` and :func:`bump_slopes` to overwrite.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector, ``(NSCRATCH,)`` floats (rows of
        :mod:`platoonlab.engine.scratch`).
    src : int
        Offset of the first of the five rows (x, y, θ, v, ω) of the state evaluated:
        ``X0`` (the step's start) or ``XS`` (a stage's input).
    lo : int
        The block's first world (the block is worlds ``lo`` … ``lo + LANES − 1``).
    arena : Arena
        The batch's arena; reads ``default_mu`` and ``default_c`` (N·s/m), each ``(Wp,)``.
    """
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
def zone_surface(scr: np.ndarray, lo: int, arena: Arena) -> None:
    """μ, c under each wheel: the first friction zone that contains its contact point.

    Zones are half-open rectangles [x0, x1) × [y0, y1); the first in the list that
    contains a point wins, outside every zone the default surface set by :func:`wheels`
    stays (``docs/model.md`` §3.3). The zones are scanned last to first, so that the
    first containing zone is the last one written. Reads ``XR`` … ``YL``; writes ``MUR``,
    ``CR``, ``MUL``, ``CL``.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`wheels`).
    lo : int
        The block's first world.
    arena : Arena
        The batch's arena; reads the zones' ``zone_x0``, ``zone_x1``, ``zone_y0``,
        ``zone_y1`` (m), ``zone_mu`` and ``zone_c`` (N·s/m), each ``(Z, Wp)``.
    """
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
def bump_slopes(scr: np.ndarray, lo: int, arena: Arena) -> None:
    """Terrain gradient of the speed bumps under each wheel, added to ``GXR`` … ``GYL``.

    A bump is a cylinder of radius r across the road, axis a = (a_x, a_y) through the
    centre c, height h_b and half length ℓ (``docs/model.md`` §4.2). For a contact point
    p, with along = (p − c)·a, d = (p − c)·n and n = (−a_y, a_x):

        on the bump where |along| ≤ ℓ and r² − d² > (r − h_b)²  (there h > 0),
        ∂h/∂d = −d / √(r² − d²),   ∇h += (∂h/∂d) n;

    overlapping bumps add their gradients, and a padding bump (ℓ < 0) is never on.
    Reads ``XR`` … ``YL``.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`wheels`).
    lo : int
        The block's first world.
    arena : Arena
        The batch's arena; reads the bumps' ``bump_cx``, ``bump_cy`` (m), ``bump_ax``,
        ``bump_ay`` (unit axis), ``bump_radius``, ``bump_height`` and
        ``bump_half_length`` (m), each ``(B, Wp)``.
    """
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
def accelerations(scr: np.ndarray, src: int, dst: int, dv: int, dw: int) -> None:
    """Friction, gravity along the heading and the right-hand side into rows ``dst`` ….

    Per wheel j ∈ {r, l}, with ∇h_j its terrain gradient and t̂ = (cos θ, sin θ)
    (``docs/model.md`` §3.1, §3.2, §4.1):

        cos β_j = 1/√(1 + |∇h_j|²)  (exactly 1 on flat ground),   N_j = (m g/2) cos β_j,
        f_j = μ_j N_j tanh(v_j/ε) + c_j v_j,   g_j = (m g/2) (∇h_j · t̂) cos β_j,
        f_v = f_r + f_l,  f_ω = (f_r − f_l) L,  g_v = g_r + g_l,  g_ω = (g_r − g_l) L;

    then the right-hand side of §2.1 and §2.3:

        ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω,
        v̇ = (F − f_v − d_v − g_v)/m,  ω̇ = (τ − f_ω − d_ω − g_ω)/J.

    Reads every wheel row set by :func:`wheels`, :func:`zone_surface` and
    :func:`bump_slopes`, ``TR`` and ``TL`` (tanh(v_j/ε), set by the caller), ``COS``,
    ``SIN`` and the robot's rows ``FORCE`` … ``HALF_MG``.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`wheels`).
    src : int
        First of the five rows of the state evaluated (``X0`` or ``XS``); v and ω are read.
    dst : int
        First of the five rows that receive (ẋ, ẏ, θ̇, v̇, ω̇): one of ``K1`` … ``K4``.
    dv, dw : int
        Offsets of the rows of d_v (N) and d_ω (N·m) at the stage's time: ``DV1``/``DW1``
        (the step's start), ``DVM``/``DWM`` (its middle) or ``DV4``/``DW4`` (its end).
    """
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
