"""Backstepping kinematic controller (paper §Kinematic Control Design; docs/model.md §6)."""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.jit import njit


@njit(cache=True)
def wrap_angle(a: float) -> float:
    """Wrap an angle to (-π, π].

    Parameters
    ----------
    a : float
        Angle (rad).
    """
    # Python's % takes the sign of the divisor: the result is in [0, 2π).
    a = (a + math.pi) % (2.0 * math.pi)
    if a == 0.0:
        a = 2.0 * math.pi
    return a - math.pi


@njit(cache=True)
def posture_error(
    x: float, y: float, th: float, xr: float, yr: float, thr: float
) -> tuple[float, float, float]:
    """Posture error in the robot frame, paper eq. e: q_e = Rot(θ)ᵀ (q_r − q).

    Returns (e1, e2, e3) with e3 wrapped to (−π, π] (docs/model.md §6.1).

    Parameters
    ----------
    x, y, th : float
        Pose of the robot (m, m, rad).
    xr, yr, thr : float
        Reference pose (m, m, rad).
    """
    c = math.cos(th)
    s = math.sin(th)
    dx = xr - x
    dy = yr - y
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(thr - th)


@njit(cache=True)
def kinematic_control(
    e1: float, e2: float, e3: float, vd: float, wd: float, k1: float, k2: float, k3: float
) -> tuple[float, float]:
    """Velocity commands of the backstepping law (paper §Kinematic Control Design).

    ``v_c = v_d cos e3 + k1 e1``, ``ω_c = ω_d + k2 v_d e2 + k3 v_d sin e3``
    (docs/model.md §6.2).

    Parameters
    ----------
    e1, e2, e3 : float
        Posture error in the robot frame (m, m, rad), from :func:`posture_error`.
    vd, wd : float
        Reference speed v_d (m/s) and yaw rate ω_d (rad/s).
    k1, k2, k3 : float
        Gains (1/s, rad/m², rad/m).

    Returns
    -------
    v_c, w_c : float
        Commanded speed (m/s) and yaw rate (rad/s).
    """
    return vd * math.cos(e3) + k1 * e1, wd + k2 * vd * e2 + k3 * vd * math.sin(e3)


@njit(cache=True)
def velocity_inputs(
    inp: np.ndarray,
    v: float,
    w: float,
    vc: float,
    wc: float,
    vc_prev: float,
    wc_prev: float,
    dt: float,
    first: bool,
) -> None:
    """The dynamic law's inputs (paper eq. err): ``e_v = v − v_c``, ``e_ω = ω − ω_c``.

    Writes ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` into ``inp``; the command
    derivatives are backward differences over the control period (0 at the first sample);
    docs/model.md §6.3.

    Parameters
    ----------
    inp : ndarray, shape (8,)
        Written in place.
    v, w : float
        Measured speed (m/s) and yaw rate (rad/s).
    vc, wc : float
        Commands of the kinematic law at this sample.
    vc_prev, wc_prev : float
        Commands at the previous sample.
    dt : float
        Control period T_c (s).
    first : bool
        Whether this is the first sample (the derivatives are then 0).
    """
    inp[0] = v - vc
    inp[1] = w - wc
    inp[2] = v
    inp[3] = w
    inp[4] = vc
    inp[5] = wc
    inp[6] = 0.0 if first else (vc - vc_prev) / dt
    inp[7] = 0.0 if first else (wc - wc_prev) / dt
