"""Adaptive sliding mode controllers: the paper's proposed ASMC and the standard ASMC.

See docs/model.md §7. Both are compiled *laws* with one signature, ``law(p, z, inp, dt, out)``:

- ``p``   float64 parameter vector (layout: the ``*_PARAMS`` tuples below);
- ``z``   float64 controller state, updated in place (integrals, adaptive gains);
- ``inp`` float64 inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` (paper eq. err);
- ``dt``  control period (s): the law is sampled and held;
- ``out`` float64[6] written with ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)``.

The adaptive laws are linear in K̂ with an input held over the period, so they are
discretised exactly (zero-order hold): ``K⁺ = K e^{−αT} + (u/α)(1 − e^{−αT})``.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.jit import njit

PROPOSED_PARAMS = (
    "phi_v",
    "phi_w",
    "lambda_v",
    "lambda_w",
    "eps_v",
    "eps_w",
    "alpha_v0",
    "alpha_v1",
    "alpha_w2",
    "alpha_w0",
    "alpha_w1",
    "alpha_v2",
    "switching",
    "cross_adaptation",
    "gain_floor",
    "gain_ceiling",
)
PROPOSED_STATE = ("int_ev", "int_ew", "K_v0", "K_v1", "K_w2", "K_w0", "K_w1", "K_v2")

STANDARD_PARAMS = (
    "phi_v",
    "phi_w",
    "lambda_v",
    "lambda_w",
    "eps_v",
    "eps_w",
    "alpha_v",
    "alpha_w",
    "switching",
    "gain_floor",
    "gain_ceiling",
)
STANDARD_STATE = ("int_ev", "int_ew", "K_v", "K_w")

SWITCH_SAT, SWITCH_SIGN = 0, 1
CROSS_PAPER, CROSS_LYAPUNOV = 0, 1


@njit(cache=True)
def switch(s: float, eps: float, mode: float) -> float:
    """``sat(s/ε)`` (mode 0) or ``sgn(s)`` (mode 1), the switching term of eq. force_law.

    See docs/model.md §7.4.

    Parameters
    ----------
    s : float
        Sliding variable.
    eps : float
        Boundary layer ε (same unit as ``s``), used by ``sat``.
    mode : float
        :data:`SWITCH_SAT` or :data:`SWITCH_SIGN`.
    """
    if mode == SWITCH_SIGN:
        if s > 0.0:
            return 1.0
        if s < 0.0:
            return -1.0
        return 0.0
    u = s / eps
    return min(1.0, max(-1.0, u))


@njit(cache=True)
def adapt(k: float, drive: float, alpha: float, dt: float, floor: float, ceiling: float) -> float:
    """Exact ZOH step of ``K̇ = drive − α K`` (paper eqs. adaptivelaw_force/torque).

    Solution over one period with ``drive`` held: ``K e^{−αT} + (drive/α)(1 − e^{−αT})``;
    clamped at ``floor`` to keep the gain positive and projected onto ``ceiling``
    (docs/model.md §7.5; an infinite ceiling leaves the paper's law unchanged).

    Parameters
    ----------
    k : float
        Gain at the start of the period.
    drive : float
        Adaptation input, held over the period.
    alpha : float
        Leakage rate α (1/s), > 0.
    dt : float
        Control period T_c (s).
    floor : float
        Smallest value the gain may take.
    ceiling : float
        Largest value the gain may take (``inf``: no projection).
    """
    decay = math.exp(-alpha * dt)
    k = max(floor, k * decay + drive / alpha * (1.0 - decay))
    if k > ceiling:
        return ceiling
    return k


@njit(cache=True)
def proposed_asmc_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """The proposed ASMC, paper eqs. sliding_funv, sliding_funw, force_law, torque_law,
    adaptivelaw_force and adaptivelaw_torque.

    ``s_v = e_v + φ_v ∫e_v``, ``F = −Λ_v s_v − ρ_v sat(s_v/ε_v)``,
    ``ρ_v = K̂_v0 + K̂_v1 |ξ_v| + K̂_ω2 |ξ_ω|`` and the mirrored torque law; ``ξ_v = [e_v, ∫e_v]``.
    With ``cross_adaptation = lyapunov`` the cross gains K̂_ω2, K̂_v2 are driven by
    ``|s_v||ξ_ω|`` and ``|s_ω||ξ_v|`` (what the proof's cancellation needs,
    docs/model.md §7.3). Discretised as in docs/model.md §7.5.

    Parameters
    ----------
    p : ndarray
        Packed parameters, in the order of :data:`PROPOSED_PARAMS`.
    z : ndarray
        Controller state, in the order of :data:`PROPOSED_STATE`; updated in place to the next
        control instant.
    inp : ndarray
        Inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` (m/s, rad/s, m/s², rad/s²).
    dt : float
        Control period T_c (s).
    out : ndarray, shape (6,)
        Written with ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)`` (N, N·m, m/s, rad/s, N, N·m).
    """
    ev = inp[0]
    ew = inp[1]
    iv = z[0]
    iw = z[1]
    sv = ev + p[0] * iv
    sw = ew + p[1] * iw
    xi_v = math.sqrt(ev * ev + iv * iv)
    xi_w = math.sqrt(ew * ew + iw * iw)
    rho_v = z[2] + z[3] * xi_v + z[4] * xi_w
    rho_w = z[5] + z[6] * xi_w + z[7] * xi_v
    out[0] = -p[2] * sv - rho_v * switch(sv, p[4], p[12])
    out[1] = -p[3] * sw - rho_w * switch(sw, p[5], p[12])
    out[2] = sv
    out[3] = sw
    out[4] = rho_v
    out[5] = rho_w
    asv = abs(sv)
    asw = abs(sw)
    if p[13] == CROSS_LYAPUNOV:
        drive_w2 = asv * xi_w
        drive_v2 = asw * xi_v
    else:
        drive_w2 = asw * xi_w
        drive_v2 = asv * xi_v
    floor = p[14]
    top = p[15]
    z[2] = adapt(z[2], asv, p[6], dt, floor, top)
    z[3] = adapt(z[3], asv * xi_v, p[7], dt, floor, top)
    z[4] = adapt(z[4], drive_w2, p[8], dt, floor, top)
    z[5] = adapt(z[5], asw, p[9], dt, floor, top)
    z[6] = adapt(z[6], asw * xi_w, p[10], dt, floor, top)
    z[7] = adapt(z[7], drive_v2, p[11], dt, floor, top)
    # Left Riemann sum: s at t_k uses ∫ over [0, t_k).
    z[0] = iv + ev * dt
    z[1] = iw + ew * dt


@njit(cache=True)
def standard_asmc_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """The standard ASMC baseline (docs/model.md §7.6, after Asif et al. 2014).

    Same sliding variables and Λ as the proposed law, one adaptive switching gain per
    channel and no state-dependent terms: ``F = −Λ_v s_v − K̂_v sat(s_v/ε_v)``,
    ``K̂̇_v = |s_v| − α_v K̂_v`` (and the same for τ).

    Parameters
    ----------
    p : ndarray
        Packed parameters, in the order of :data:`STANDARD_PARAMS`.
    z : ndarray
        Controller state, in the order of :data:`STANDARD_STATE`; updated in place to the next
        control instant.
    inp : ndarray
        Inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` (m/s, rad/s, m/s², rad/s²).
    dt : float
        Control period T_c (s).
    out : ndarray, shape (6,)
        Written with ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)`` (N, N·m, m/s, rad/s, N, N·m).
    """
    ev = inp[0]
    ew = inp[1]
    sv = ev + p[0] * z[0]
    sw = ew + p[1] * z[1]
    out[0] = -p[2] * sv - z[2] * switch(sv, p[4], p[8])
    out[1] = -p[3] * sw - z[3] * switch(sw, p[5], p[8])
    out[2] = sv
    out[3] = sw
    out[4] = z[2]
    out[5] = z[3]
    z[2] = adapt(z[2], abs(sv), p[6], dt, p[9], p[10])
    z[3] = adapt(z[3], abs(sw), p[7], dt, p[9], p[10])
    z[0] += ev * dt
    z[1] += ew * dt
