"""Bounds on the reference and on the kinematic commands, the inputs of the a-priori constants.

:func:`path_stats` reads v_d, sup κ, sup |dκ/ds| and sup |v̇_d| off the path and reference;
:func:`command_bounds` bounds the kinematic law's commands and their derivatives over the
declared uncertainty set (docs/bounds.md). :mod:`platoonlab.analysis.apriori` builds the
constants K* on them and re-exports both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platoonlab.errors import ScenarioError
from platoonlab.scenario.uncertainty import UncertaintySet


@dataclass(frozen=True)
class PathStats:
    """What the bounds need of the path and the reference's motion (docs/bounds.md §3).

    Attributes
    ----------
    speed : float
        Reference speed v_d (m/s).
    kappa_max : float
        sup |κ| over the path (1/m).
    dkappa_max : float
        sup |dκ/ds| over the path (1/m²).
    accel_max : float
        sup |v̇_d| (m/s²): v_d / ramp_up with a soft start, 0 for the paper's step start.
    """

    speed: float
    kappa_max: float
    dkappa_max: float
    accel_max: float


def path_stats(
    curvature: np.ndarray, ds: float, closed: bool, speed: float, ramp_up: float = 0.0
) -> PathStats:
    """sup |κ| and sup |dκ/ds| of a sampled path (central differences, wrapped if closed).

    Parameters
    ----------
    curvature : ndarray, shape (N,)
        Signed curvature κ (1/m) at the path's points, uniformly spaced in arc length
        (``Path.curvature``, docs/model.md §8.1).
    ds : float
        Arc-length spacing of the points (m).
    closed : bool
        True for a closed path: dκ/ds wraps round its end. An open path takes one-sided
        differences at its ends (``numpy.gradient``); under 3 points dκ/ds is taken as 0.
    speed : float
        Reference speed v_d (m/s, ``platoon.speed``).
    ramp_up : float, optional
        Time T_r (s) over which the reference speed rises linearly from 0 to v_d
        (docs/model.md §8.2), giving sup |v̇_d| = v_d / T_r; 0 (the default, the paper's
        step start) gives 0.

    Returns
    -------
    PathStats
    """
    k = np.asarray(curvature, dtype=float)
    if k.size < 3:
        dk = np.zeros_like(k)
    elif closed:
        dk = (np.roll(k, -1) - np.roll(k, 1)) / (2.0 * ds)
    else:
        dk = np.gradient(k, ds)
    accel = speed / ramp_up if ramp_up > 0 else 0.0
    return PathStats(float(speed), float(np.max(np.abs(k))), float(np.max(np.abs(dk))), accel)


@dataclass(frozen=True)
class CommandBounds:
    """Bounds of the kinematic commands and of their derivatives (docs/bounds.md §3).

    ``|v_c| ≤ vc``, ``|ω_c| ≤ wc``; the reference point moves along the path at a speed
    σ with ``|σ| ≤ sigma`` and ``|σ − v_d| ≤ dsigma``; ``|σκ − ω_c| ≤ e3dot``; and

        |v̇_c| ≤ a_v + c_vv |e_v| + c_vw |e_ω|,   |ω̇_c| ≤ a_w + b_w |e_ω|.

    Attributes
    ----------
    vc : float
        V̄c = v_d + k1 ē1, bound of |v_c| (m/s).
    wc : float
        W̄c = v_d κ̄ + k2 v_d ē2 + k3 v_d sin ē3, bound of |ω_c| (rad/s).
    sigma : float
        σ̄, bound of the speed of the reference point along the path (m/s): v_d when the
        reference moves at the law's speed, (V̄c + ē_v)/(1 − κ̄ d̄) when it is walked back
        from the predecessor's projection (d̄ = √(ē1² + ē2²)).
    dsigma : float
        Δσ̄, bound of |σ − v_d| (m/s): 0, or σ̄ + v_d when following the projection.
    e3dot : float
        Ė3 = Δσ̄ κ̄ + k2 v_d ē2 + k3 v_d sin ē3, bound of |σκ − ω_c| (rad/s).
    a_v : float
        A_v, the state-independent part of the |v̇_c| bound (m/s²).
    c_vv : float
        Coefficient of |e_v| in the |v̇_c| bound, k1 (1/s).
    c_vw : float
        Coefficient of |e_ω| in the |v̇_c| bound, v_d sin ē3 + k1 ē2 (m/s).
    a_w : float
        A_ω, the state-independent part of the |ω̇_c| bound (rad/s²).
    b_w : float
        Coefficient of |e_ω| in the |ω̇_c| bound, k2 v_d ē1 + k3 v_d (1/s).
    """

    vc: float
    wc: float
    sigma: float
    dsigma: float
    e3dot: float
    a_v: float
    c_vv: float
    c_vw: float
    a_w: float
    b_w: float


def command_bounds(
    u: UncertaintySet, ps: PathStats, k1: float, k2: float, k3: float, *, follows_position: bool
) -> CommandBounds:
    """Bounds of v_c, ω_c, v̇_c and ω̇_c under the posture-error hypotheses (docs/bounds.md §3).

    For the kinematic law v_c = v_d cos e3 + k1 e1, ω_c = v_d κ + k2 v_d e2 + k3 v_d sin e3
    (docs/model.md §6.2) with |e_i| ≤ ē_i, and with ē3 taken no larger than π/2:

        A_v = a_d + v_d sin ē3 Ė3 + k1 (k1 ē1 + Δσ̄ + W̄c ē2),
        A_ω = v_d κ̄' σ̄ + a_d (κ̄ + k2 ē2 + k3 sin ē3) + k2 v_d (W̄c ē1 + σ̄ sin ē3) + k3 v_d Ė3,

    with a_d = sup |v̇_d|, κ̄ = sup |κ|, κ̄' = sup |dκ/ds| (see :class:`CommandBounds` for
    the other symbols).

    Parameters
    ----------
    u : UncertaintySet
        The declared set; its error hypotheses ``e1``, ``e2`` (m), ``e3`` (rad) and
        ``e_v`` (m/s) enter.
    ps : PathStats
        v_d, κ̄, κ̄' and a_d of the path and reference (:func:`path_stats`).
    k1, k2, k3 : float
        Gains of the kinematic law (1/s, rad/m², rad/m; docs/model.md §6.2).
    follows_position : bool
        True when the reference is walked back from the predecessor's projected
        position (a follower in ``predecessor_position`` mode), so it moves at the speed
        of that projection, bounded through the predecessor's own error hypotheses;
        False when it moves at v_d (the leader, or ``predecessor_target`` mode).

    Returns
    -------
    CommandBounds

    Raises
    ------
    ScenarioError
        With ``follows_position``, when κ̄ d̄ ≥ 1: a predecessor that far off the path
        may be past its centre of curvature, and its projection is not smooth.
    """
    vd, kap, s3 = ps.speed, ps.kappa_max, math.sin(min(u.e3, math.pi / 2))
    vc = vd + k1 * u.e1
    wc = vd * kap + k2 * vd * u.e2 + k3 * vd * s3
    if follows_position:
        offset = math.hypot(u.e1, u.e2)  # the predecessor's distance from the path
        if kap * offset >= 1.0:
            raise ScenarioError(
                f"uncertainty.e1, uncertainty.e2: a predecessor {offset:.3g} m off the path is past"
                f" its centre of curvature (sup κ = {kap:.3g} 1/m); the projection is not smooth"
            )
        sigma = (vc + u.e_v) / (1.0 - kap * offset)
        dsigma = sigma + vd
    else:
        sigma, dsigma = vd, 0.0
    e3dot = dsigma * kap + k2 * vd * u.e2 + k3 * vd * s3
    a_v = ps.accel_max + vd * s3 * e3dot + k1 * (k1 * u.e1 + dsigma + wc * u.e2)
    c_vw = vd * s3 + k1 * u.e2
    a_w = (
        vd * ps.dkappa_max * sigma
        + ps.accel_max * (kap + k2 * u.e2 + k3 * s3)
        + k2 * vd * (wc * u.e1 + sigma * s3)
        + k3 * vd * e3dot
    )
    b_w = k2 * vd * u.e1 + k3 * vd
    return CommandBounds(vc, wc, sigma, dsigma, e3dot, a_v, k1, c_vw, a_w, b_w)
