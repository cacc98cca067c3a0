"""A-priori constants of the paper's uncertainty bounds and the Lyapunov analysis.

Pure functions over numbers and arrays: no run data enters the constants, no files,
no figures. docs/bounds.md derives every formula; the section numbers below are its.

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

from platoonlab.errors import ScenarioError
from platoonlab.scenario.uncertainty import UncertaintySet

#: The six constants, in the order of the proposed law's adaptive gains.
K_NAMES = ("K_v0", "K_v1", "K_w2", "K_w0", "K_w1", "K_v2")
#: The constants of each channel's bound.
CHANNEL_K = {"force": ("K_v0", "K_v1", "K_w2"), "torque": ("K_w0", "K_w1", "K_v2")}
#: Constant -> its α in the proposed ASMC config.
ALPHA_OF = {"K_v0": "alpha_v0", "K_v1": "alpha_v1", "K_w2": "alpha_w2",
            "K_w0": "alpha_w0", "K_w1": "alpha_w1", "K_v2": "alpha_v2"}  # fmt: skip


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
    """sup |κ| and sup |dκ/ds| of a sampled path (central differences, wrapped if closed)."""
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

        |v̇_c| ≤ a_v + k1 |e_v| + c_vw |e_ω|,   |ω̇_c| ≤ a_w + b_w |e_ω|.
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

    ``follows_position``: the reference is walked back from the predecessor's projected
    position (a follower in ``predecessor_position`` mode), so it moves at the speed of
    that projection, bounded through the predecessor's own error hypotheses.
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
    a_w = (vd * ps.dkappa_max * sigma + ps.accel_max * (kap + k2 * u.e2 + k3 * s3)
           + k2 * vd * (wc * u.e1 + sigma * s3) + k3 * vd * e3dot)  # fmt: skip
    b_w = k2 * vd * u.e1 + k3 * vd
    return CommandBounds(vc, wc, sigma, dsigma, e3dot, a_v, k1, c_vw, a_w, b_w)


@dataclass(frozen=True)
class APriori:
    """The a-priori constants of one robot role and the terms they are made of.

    ``terms[K]`` maps each named contribution (docs/bounds.md §4) to its value, so
    ``K[name] == sum(terms[name].values())``.
    """

    K: dict[str, float]
    terms: dict[str, dict[str, float]]
    commands: CommandBounds
    path: PathStats

    def summary(self) -> dict[str, Any]:
        """JSON-ready constants, terms and intermediate bounds."""
        return {"K_star": self.K, "terms": self.terms, "commands": vars(self.commands),
                "path": vars(self.path)}  # fmt: skip


def constants(
    u: UncertaintySet, ps: PathStats, *, k1: float, k2: float, k3: float, phi_v: float,
    phi_w: float, gravity: float, follows_position: bool,
) -> APriori:  # fmt: skip
    """K*_v0 … K*_v2 of paper eqs. varphiv and varphiw from the declared set (docs/bounds.md §4).

    Every factor is the set's worst case: m̄ = mass_max + payload_max, J̄, L̄, μ̄, c̄,
    Δc = c_max − c_min, sin of the steepest slope, d̄_v, d̄_ω; the command terms come
    from :func:`command_bounds`.
    """
    cb = command_bounds(u, ps, k1, k2, k3, follows_position=follows_position)
    m = u.mass[1] + u.payload[1]
    J, L = u.inertia[1], u.half_track[1]
    mu, c_hi, dc = u.mu[1], u.c[1], u.c[1] - u.c[0]
    sin_slope = math.sin(math.radians(u.slope_deg))
    terms = {
        "K_v0": {"disturbance": u.force_disturbance, "m*|dv_c| (offset)": m * cb.a_v,
                 "coulomb mu*m*g": mu * m * gravity, "terrain m*g*sin(slope)": m * gravity * sin_slope,
                 "viscous 2c*|v_c|": 2 * c_hi * cb.vc, "viscous L*dc*|w_c|": L * dc * cb.wc},
        "K_v1": {"m*phi_v": m * phi_v, "m*k1 (dv_c)": m * cb.c_vv, "viscous 2c": 2 * c_hi},
        "K_w2": {"m*(v_d sin e3 + k1 e2) (dv_c)": m * cb.c_vw, "viscous L*dc": L * dc},
        "K_w0": {"disturbance": u.torque_disturbance, "J*|dw_c| (offset)": J * cb.a_w,
                 "coulomb L*mu*m*g": L * mu * m * gravity,
                 "terrain L*m*g*sin(slope)": L * m * gravity * sin_slope,
                 "viscous L*dc*|v_c|": L * dc * cb.vc, "viscous 2L^2*c*|w_c|": 2 * L * L * c_hi * cb.wc},
        "K_w1": {"J*phi_w": J * phi_w, "J*(k2 v_d e1 + k3 v_d) (dw_c)": J * cb.b_w,
                 "viscous 2L^2*c": 2 * L * L * c_hi},
        "K_v2": {"viscous L*dc": L * dc},
    }  # fmt: skip
    K = {name: float(sum(parts.values())) for name, parts in terms.items()}
    return APriori(K, {n: {k: float(v) for k, v in p.items()} for n, p in terms.items()}, cb, ps)


def bound_structure(
    K: dict[str, float], xi_v: np.ndarray, xi_w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand sides of paper eqs. varphiv and varphiw for given constants."""
    bv = K["K_v0"] + K["K_v1"] * np.asarray(xi_v) + K["K_w2"] * np.asarray(xi_w)
    bw = K["K_w0"] + K["K_w1"] * np.asarray(xi_w) + K["K_v2"] * np.asarray(xi_v)
    return bv, bw


def uncertainty(
    *, mass: np.ndarray | float, inertia: np.ndarray | float, phi_v: float, phi_w: float,
    dvc: np.ndarray, dwc: np.ndarray, e_v: np.ndarray, e_w: np.ndarray, f_v: np.ndarray,
    f_w: np.ndarray, g_v: np.ndarray, g_w: np.ndarray, d_v: np.ndarray, d_w: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Lumped uncertainties of paper eqs. msvdot and mswdot, with the terrain terms.

    ``ε_v = −(d_v + m v̇_c + f_v + g_v − m φ_v e_v)`` and
    ``ε_ω = −(d_ω + J ω̇_c + f_ω + g_ω − J φ_ω e_ω)``, so that ``m ṡ_v = F + ε_v`` and
    ``J ṡ_ω = τ + ε_ω`` for the plant of docs/bounds.md §2.
    """
    eps_v = -(d_v + mass * dvc + f_v + g_v - mass * phi_v * e_v)
    eps_w = -(d_w + inertia * dwc + f_w + g_w - inertia * phi_w * e_w)
    return eps_v, eps_w


def lyapunov(
    s_v: np.ndarray, s_w: np.ndarray, gains: dict[str, np.ndarray], K: dict[str, float],
    mass: np.ndarray | float, inertia: np.ndarray | float,
) -> np.ndarray:  # fmt: skip
    """Lyapunov function of paper eq. lyp, V = V_v + V_ω.

    ``V_v = ½[m s_v² + (K̂_v0 − K*_v0)² + (K̂_v1 − K*_v1)² + (K̂_ω2 − K*_ω2)²]`` and
    ``V_ω = ½[J s_ω² + (K̂_ω0 − K*_ω0)² + (K̂_ω1 − K*_ω1)² + (K̂_v2 − K*_v2)²]``.
    """
    V = 0.5 * (mass * np.asarray(s_v) ** 2 + inertia * np.asarray(s_w) ** 2)
    for k in K_NAMES:
        V = V + 0.5 * (gains[k] - K[k]) ** 2
    return V


def ultimate_bound(
    K: dict[str, float], cfg: Any, mass: float, inertia: float, *, as_printed: bool = False
) -> tuple[float, float, float]:
    """Ultimate bound β of the paper's stability analysis, with κ = ϱ/2 (docs/bounds.md §5).

    ``β = Σ α K*² / (2(ϱ − κ))`` with ϱ = min(ϱ_v, ϱ_ω). The dissipation step
    ``Λ s² + ½ Σ α K̃² ≥ ϱ V`` holds for ``ϱ_v = min(2Λ_v/m, α_v0, α_v1, α_ω2)`` (and
    the mirror with J); ``as_printed`` gives the paper's
    ``ϱ_v = min(Λ_v, α_v0, α_v1, α_ω2)/max(m/2, 1/2)``, which exceeds the valid value
    when an α is the minimum (it divides α by 1/2). ``mass`` and ``inertia`` are the
    set's largest, which give the smallest ϱ.

    Returns
    -------
    beta, rho, kappa : float
    """
    a_v = min(cfg.alpha_v0, cfg.alpha_v1, cfg.alpha_w2)
    a_w = min(cfg.alpha_w0, cfg.alpha_w1, cfg.alpha_v2)
    if as_printed:
        rho_v = min(cfg.lambda_v, a_v) / max(mass / 2, 0.5)
        rho_w = min(cfg.lambda_w, a_w) / max(inertia / 2, 0.5)
    else:
        rho_v = min(2 * cfg.lambda_v / mass, a_v)
        rho_w = min(2 * cfg.lambda_w / inertia, a_w)
    rho = min(rho_v, rho_w)
    kappa = rho / 2
    total = sum(getattr(cfg, ALPHA_OF[k]) * K[k] ** 2 for k in K_NAMES)
    return total / (2 * (rho - kappa)), rho, kappa


__all__ = [
    "ALPHA_OF", "APriori", "CHANNEL_K", "CommandBounds", "K_NAMES", "PathStats", "bound_structure",
    "command_bounds", "constants", "lyapunov", "path_stats", "ultimate_bound", "uncertainty",
]  # fmt: skip
