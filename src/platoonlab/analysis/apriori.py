"""A-priori constants of the paper's uncertainty bounds, and the lumped uncertainty.

Pure functions over numbers and arrays: no run data enters the constants, no files,
no figures. docs/bounds.md derives every formula; the section numbers below are its.
The Lyapunov function and the ultimate bound built on these constants are in
:mod:`platoonlab.analysis.lyapunov`; the path's statistics and the bounds on the kinematic
commands they start from are in :mod:`platoonlab.analysis.reference_bounds` (re-exported here).

The paper (§Force Control, §Torque Control) bounds the lumped uncertainties

    |ε_v| ≤ K*_v0 + K*_v1 |ξ_v| + K*_ω2 |ξ_ω|,   |ε_ω| ≤ K*_ω0 + K*_ω1 |ξ_ω| + K*_v2 |ξ_v|

with constants it calls "unknown scalars". Here they are computed from a declared
uncertainty set (:class:`~platoonlab.scenario.uncertainty.UncertaintySet`), the
kinematic gains and the path (v_d, sup κ, sup |dκ/ds|), before any run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from platoonlab.analysis.reference_bounds import CommandBounds, PathStats, command_bounds, path_stats
from platoonlab.scenario.uncertainty import UncertaintySet

#: The six constants, in the order of the proposed law's adaptive gains.
K_NAMES = ("K_v0", "K_v1", "K_w2", "K_w0", "K_w1", "K_v2")
#: The constants of each channel's bound.
CHANNEL_K = {"force": ("K_v0", "K_v1", "K_w2"), "torque": ("K_w0", "K_w1", "K_v2")}


@dataclass(frozen=True)
class APriori:
    """The a-priori constants of one robot role and the terms they are made of.

    ``terms[K]`` maps each named contribution (docs/bounds.md §4) to its value, so
    ``K[name] == sum(terms[name].values())``.

    Attributes
    ----------
    K : dict of str to float
        The six constants K*, keyed by :data:`K_NAMES`: ``K_v0`` (N), ``K_v1`` and
        ``K_w2`` (N per unit of |ξ_v|, |ξ_ω|), ``K_w0`` (N·m), ``K_w1`` and ``K_v2``
        (N·m per unit of |ξ_ω|, |ξ_v|).
    terms : dict of str to dict of str to float
        For each constant, its contributions by label (``"coulomb mu*m*g"``, …), in the
        constant's unit.
    commands : CommandBounds
        The command bounds the constants were built from.
    path : PathStats
        The path quantities the constants were built from.
    """

    K: dict[str, float]
    terms: dict[str, dict[str, float]]
    commands: CommandBounds
    path: PathStats

    def summary(self) -> dict[str, Any]:
        """JSON-ready constants, terms and intermediate bounds."""
        return {
            "K_star": self.K,
            "terms": self.terms,
            "commands": vars(self.commands),
            "path": vars(self.path),
        }


def constants(
    u: UncertaintySet,
    ps: PathStats,
    *,
    k1: float,
    k2: float,
    k3: float,
    phi_v: float,
    phi_w: float,
    gravity: float,
    follows_position: bool,
) -> APriori:
    """K*_v0 … K*_v2 of paper eqs. varphiv and varphiw from the declared set (docs/bounds.md §4).

    Every factor is the set's worst case: m̄ = mass_max + payload_max, J̄, L̄, μ̄, c̄,
    Δc = c_max − c_min, s_θ the sine of the steepest slope, d̄_v, d̄_ω; V̄c, W̄c, A_v,
    A_ω and the coefficients come from :func:`command_bounds` (s3 = sin ē3):

        K*_v0 = d̄_v + m̄ A_v + μ̄ m̄ g + m̄ g s_θ + 2c̄ V̄c + L̄ Δc W̄c
        K*_v1 = m̄ (φ_v + k1) + 2c̄
        K*_ω2 = m̄ (v_d s3 + k1 ē2) + L̄ Δc
        K*_ω0 = d̄_ω + J̄ A_ω + L̄ m̄ g (μ̄ + s_θ) + L̄ Δc V̄c + 2 L̄² c̄ W̄c
        K*_ω1 = J̄ (φ_ω + k2 v_d ē1 + k3 v_d) + 2 L̄² c̄
        K*_v2 = L̄ Δc

    so that |ε_v| and |ε_ω| of docs/model.md §7.8 stay under :func:`bound_structure`
    for every state of the set.

    Parameters
    ----------
    u : UncertaintySet
        The declared set (plant ranges and error hypotheses).
    ps : PathStats
        The path and reference quantities (:func:`path_stats`).
    k1, k2, k3 : float
        Gains of the kinematic law (1/s, rad/m², rad/m; docs/model.md §6.2).
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s; docs/model.md §7.1);
        0 for a law without them.
    gravity : float
        Gravitational acceleration g (m/s², ``arena.gravity``).
    follows_position : bool
        True for a follower whose reference is walked back from its predecessor's
        projection (``predecessor_position`` mode); see :func:`command_bounds`.

    Returns
    -------
    APriori
    """
    cb = command_bounds(u, ps, k1, k2, k3, follows_position=follows_position)
    m = u.mass[1] + u.payload[1]
    J, L = u.inertia[1], u.half_track[1]
    mu, c_hi, dc = u.mu[1], u.c[1], u.c[1] - u.c[0]
    sin_slope = math.sin(math.radians(u.slope_deg))
    terms = {
        "K_v0": {
            "disturbance": u.force_disturbance,
            "m*|dv_c| (offset)": m * cb.a_v,
            "coulomb mu*m*g": mu * m * gravity,
            "terrain m*g*sin(slope)": m * gravity * sin_slope,
            "viscous 2c*|v_c|": 2 * c_hi * cb.vc,
            "viscous L*dc*|w_c|": L * dc * cb.wc,
        },
        "K_v1": {"m*phi_v": m * phi_v, "m*k1 (dv_c)": m * cb.c_vv, "viscous 2c": 2 * c_hi},
        "K_w2": {"m*(v_d sin e3 + k1 e2) (dv_c)": m * cb.c_vw, "viscous L*dc": L * dc},
        "K_w0": {
            "disturbance": u.torque_disturbance,
            "J*|dw_c| (offset)": J * cb.a_w,
            "coulomb L*mu*m*g": L * mu * m * gravity,
            "terrain L*m*g*sin(slope)": L * m * gravity * sin_slope,
            "viscous L*dc*|v_c|": L * dc * cb.vc,
            "viscous 2L^2*c*|w_c|": 2 * L * L * c_hi * cb.wc,
        },
        "K_w1": {
            "J*phi_w": J * phi_w,
            "J*(k2 v_d e1 + k3 v_d) (dw_c)": J * cb.b_w,
            "viscous 2L^2*c": 2 * L * L * c_hi,
        },
        "K_v2": {"viscous L*dc": L * dc},
    }
    K = {name: float(sum(parts.values())) for name, parts in terms.items()}
    return APriori(K, {n: {k: float(v) for k, v in p.items()} for n, p in terms.items()}, cb, ps)


def bound_structure(K: dict[str, float], xi_v: np.ndarray, xi_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand sides of paper eqs. varphiv and varphiw for given constants.

        b_v = K*_v0 + K*_v1 |ξ_v| + K*_ω2 |ξ_ω|,   b_ω = K*_ω0 + K*_ω1 |ξ_ω| + K*_v2 |ξ_v|

    (docs/model.md §7.8), the bounds of |ε_v| (N) and |ε_ω| (N·m).

    Parameters
    ----------
    K : dict of str to float
        The constants K*, keyed by :data:`K_NAMES` (e.g. :attr:`APriori.K`).
    xi_v, xi_w : ndarray
        Norms |ξ_v| = |[e_v, ∫e_v]| and |ξ_ω| = |[e_ω, ∫e_ω]| (mixed units, as in the
        paper; docs/model.md §7.1), broadcast against each other.

    Returns
    -------
    b_v, b_w : ndarray
    """
    bv = K["K_v0"] + K["K_v1"] * np.asarray(xi_v) + K["K_w2"] * np.asarray(xi_w)
    bw = K["K_w0"] + K["K_w1"] * np.asarray(xi_w) + K["K_v2"] * np.asarray(xi_v)
    return bv, bw


def uncertainty(
    *,
    mass: np.ndarray | float,
    inertia: np.ndarray | float,
    phi_v: float,
    phi_w: float,
    dvc: np.ndarray,
    dwc: np.ndarray,
    e_v: np.ndarray,
    e_w: np.ndarray,
    f_v: np.ndarray,
    f_w: np.ndarray,
    g_v: np.ndarray,
    g_w: np.ndarray,
    d_v: np.ndarray,
    d_w: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Lumped uncertainties of paper eqs. msvdot and mswdot, with the terrain terms.

        ε_v = −(d_v + m v̇_c + f_v + g_v − m φ_v e_v),
        ε_ω = −(d_ω + J ω̇_c + f_ω + g_ω − J φ_ω e_ω),

    so that ``m ṡ_v = F + ε_v`` and ``J ṡ_ω = τ + ε_ω`` for the plant of docs/model.md
    §2.3 (docs/model.md §7.8). All arrays are broadcast against each other (typically
    shape (K,), one value per control sample).

    Parameters
    ----------
    mass : float or ndarray
        True mass m (kg), payload included; an array when payload events change it.
    inertia : float or ndarray
        True yaw inertia J (kg·m²).
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s).
    dvc, dwc : ndarray
        Command derivatives v̇_c (m/s²) and ω̇_c (rad/s²).
    e_v, e_w : ndarray
        Velocity errors e_v = v − v_c (m/s) and e_ω = ω − ω_c (rad/s).
    f_v, f_w : ndarray
        Friction force (N) and torque (N·m) on the body (docs/model.md §3.2).
    g_v, g_w : ndarray
        Terrain force (N) and torque (N·m) along the heading (docs/model.md §4.1).
    d_v, d_w : ndarray
        External disturbance force (N) and torque (N·m) (docs/model.md §5.1).

    Returns
    -------
    eps_v, eps_w : ndarray
        ε_v (N) and ε_ω (N·m).
    """
    eps_v = -(d_v + mass * dvc + f_v + g_v - mass * phi_v * e_v)
    eps_w = -(d_w + inertia * dwc + f_w + g_w - inertia * phi_w * e_w)
    return eps_v, eps_w


__all__ = [
    "APriori",
    "CHANNEL_K",
    "CommandBounds",
    "K_NAMES",
    "PathStats",
    "bound_structure",
    "command_bounds",
    "constants",
    "path_stats",
    "uncertainty",
]
