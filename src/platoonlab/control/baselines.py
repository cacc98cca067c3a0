"""Further baselines a user comparing controllers expects (docs/model.md §7.7)."""

from __future__ import annotations

import numpy as np

from platoonlab.engine.jit import njit

PID_PARAMS = ("kp_v", "ki_v", "kp_w", "ki_w")
PID_STATE = ("int_ev", "int_ew")


@njit(cache=True)
def pid_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """PI control of the velocity errors: ``F = −k_p e_v − k_i ∫e_v`` (same for τ).

    Not from the paper: a model-free reference point for the adaptive laws.

    Parameters
    ----------
    p : ndarray
        Packed parameters, in the order of :data:`PID_PARAMS`.
    z : ndarray
        Controller state ``(∫e_v, ∫e_ω)``, updated in place.
    inp : ndarray
        Inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)``.
    dt : float
        Control period T_c (s).
    out : ndarray, shape (6,)
        Written with ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)``; the diagnostics are (e_v, e_ω, 0, 0).
    """
    ev = inp[0]
    ew = inp[1]
    out[0] = -p[0] * ev - p[1] * z[0]
    out[1] = -p[2] * ew - p[3] * z[1]
    out[2] = ev
    out[3] = ew
    out[4] = 0.0
    out[5] = 0.0
    z[0] += ev * dt
    z[1] += ew * dt


CONSTANT_PARAMS = ("force", "torque")


@njit(cache=True)
def constant_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Open loop: a constant body force F and torque τ (for identification and tests).

    Parameters
    ----------
    p : ndarray
        Packed parameters, in the order of :data:`CONSTANT_PARAMS`.
    z : ndarray
        Controller state (empty, unused).
    inp : ndarray
        Inputs ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` (unused).
    dt : float
        Control period T_c (s) (unused).
    out : ndarray, shape (6,)
        Written with ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)``; the diagnostics are zero.
    """
    out[0] = p[0]
    out[1] = p[1]
    out[2] = 0.0
    out[3] = 0.0
    out[4] = 0.0
    out[5] = 0.0
