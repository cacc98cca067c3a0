"""Per-wheel Coulomb + viscous friction (paper eq. friction_eq)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def wheel_friction(v_wheel: float, mu: float, c: float, normal: float, eps: float) -> float:
    """Friction force of one wheel, paper eq. friction_eq (DESIGN.md §1).

    ``f = mu * N * sgn_eps(v) + c * v`` with the smooth sign ``tanh(v / eps)`` so the
    plant stays integrable at a 1 ms step.

    Parameters
    ----------
    v_wheel : float
        Rim speed of the wheel, v ± ωL (m/s).
    mu, c : float
        Coulomb coefficient (-) and viscous coefficient (N·s/m) of the surface under it.
    normal : float
        Normal force on the wheel (N).
    eps : float
        Smoothing speed of the sign function (m/s).
    """
    return mu * normal * math.tanh(v_wheel / eps) + c * v_wheel


@njit(cache=True)
def body_friction(f_right: float, f_left: float, half_track: float) -> tuple[float, float]:
    """Friction force and torque on the body, paper eq. friction_eq (a) and (b).

    ``f_v = f_r + f_l`` and ``f_w = (f_r - f_l) L`` (DESIGN.md: the paper's
    ``f_w = f_r + f_l`` under eq. dyn is a typo).
    """
    return f_right + f_left, (f_right - f_left) * half_track
