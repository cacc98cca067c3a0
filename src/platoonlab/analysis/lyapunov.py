"""The paper's Lyapunov function and its ultimate bound β, with a-priori constants.

Pure functions over numbers and arrays (docs/bounds.md §5): V = V_v + V_ω of paper
eq. lyp, evaluated along a run with the a-priori K* of :mod:`platoonlab.analysis.apriori`,
and the ultimate bound β and decay rate ϱ the paper's stability analysis concludes
with, valid and as printed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.analysis.apriori import K_NAMES

#: Constant -> its α in the proposed ASMC config.
ALPHA_OF = {
    "K_v0": "alpha_v0",
    "K_v1": "alpha_v1",
    "K_w2": "alpha_w2",
    "K_w0": "alpha_w0",
    "K_w1": "alpha_w1",
    "K_v2": "alpha_v2",
}


def lyapunov(
    s_v: np.ndarray,
    s_w: np.ndarray,
    gains: dict[str, np.ndarray],
    K: dict[str, float],
    mass: np.ndarray | float,
    inertia: np.ndarray | float,
) -> np.ndarray:
    """Lyapunov function of paper eq. lyp, V = V_v + V_ω.

    ``V_v = ½[m s_v² + (K̂_v0 − K*_v0)² + (K̂_v1 − K*_v1)² + (K̂_ω2 − K*_ω2)²]`` and
    ``V_ω = ½[J s_ω² + (K̂_ω0 − K*_ω0)² + (K̂_ω1 − K*_ω1)² + (K̂_v2 − K*_v2)²]``
    (docs/bounds.md §5). Arrays are broadcast against each other (shape (K,) along a run).

    Parameters
    ----------
    s_v, s_w : ndarray
        Sliding variables s_v (m/s) and s_ω (rad/s) (docs/model.md §7.1).
    gains : dict of str to ndarray
        Adaptive gains K̂ keyed by :data:`K_NAMES` (other keys are ignored).
    K : dict of str to float
        The a-priori constants K*, keyed by :data:`K_NAMES`.
    mass : float or ndarray
        True mass m (kg), payload included.
    inertia : float or ndarray
        True yaw inertia J (kg·m²).

    Returns
    -------
    ndarray
        V at each sample.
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
    when an α is the minimum (it divides α by 1/2).

    Parameters
    ----------
    K : dict of str to float
        The a-priori constants K*, keyed by :data:`K_NAMES`.
    cfg : ProposedASMCConfig
        The proposed law's configuration (anything with ``lambda_v``, ``lambda_w``
        and ``alpha_v0`` … ``alpha_v2``): Λ_v (N·s/m), Λ_ω (N·m·s/rad), α (1/s).
    mass : float
        m̄ (kg): the set's largest mass with payload, which gives the smallest ϱ.
    inertia : float
        J̄ (kg·m²): the set's largest yaw inertia.
    as_printed : bool, optional
        False (default): the valid ϱ; True: the paper's printed ϱ, for comparison.

    Returns
    -------
    beta, rho, kappa : float
        β (the unit of V), ϱ and κ = ϱ/2 (1/s).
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


__all__ = ["ALPHA_OF", "lyapunov", "ultimate_bound"]
