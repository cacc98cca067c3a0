"""The configuration tables of the built-in dynamic controllers (a scenario's ``[controllers.NAME]``).

Pydantic models, strict: :class:`ProposedASMCConfig` (the paper's ASMC with six adaptive gains,
initial values :class:`ProposedGains`), :class:`StandardASMCConfig` (one adaptive gain per
channel, :class:`StandardGains`), :class:`PIDConfig` and :class:`ConstantConfig`; the defaults
are the paper's (docs/model.md §7). :mod:`platoonlab.control.base` builds a controller from
each and re-exports them.
"""

from __future__ import annotations

import math
from typing import Literal

from platoonlab.validation import FiniteFloat, NonNegFloat, PosFloat, StrictModel


class ProposedGains(StrictModel):
    """Initial adaptive gains K̂(0) of the proposed ASMC (all > 0, paper: 0.01).

    Parameters
    ----------
    K_v0, K_v1, K_w2 : float
        Force-channel gains (docs/model.md §7.3).
    K_w0, K_w1, K_v2 : float
        Torque-channel gains.
    """

    K_v0: PosFloat = 0.01
    K_v1: PosFloat = 0.01
    K_w2: PosFloat = 0.01
    K_w0: PosFloat = 0.01
    K_w1: PosFloat = 0.01
    K_v2: PosFloat = 0.01


class _SlidingCommon(StrictModel):
    phi_v: PosFloat = 0.5
    phi_w: PosFloat = 0.1
    lambda_v: PosFloat = 3.0
    lambda_w: PosFloat = 2.0
    eps_v: PosFloat = 0.05
    eps_w: PosFloat = 0.05
    switching: Literal["sat", "sign"] = "sat"
    gain_floor: PosFloat = 1e-6
    gain_ceiling: PosFloat | None = None

    @property
    def ceiling(self) -> float:
        """``gain_ceiling`` as the law reads it: ``inf`` when there is none."""
        return math.inf if self.gain_ceiling is None else float(self.gain_ceiling)


class ProposedASMCConfig(_SlidingCommon):
    """Proposed ASMC (paper eqs. force_law, torque_law); defaults are the paper's gains.

    See docs/model.md §7.1–§7.5.

    Parameters
    ----------
    type : "proposed_asmc"
        The registered type.
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s; paper 0.5, 0.1).
    lambda_v, lambda_w : float
        Linear gains Λ_v, Λ_ω (paper 3, 2).
    eps_v, eps_w : float
        Boundary layers ε_v (m/s), ε_ω (rad/s) of ``sat`` (0.05).
    switching : {"sat", "sign"}
        Switching function (docs/model.md §7.4).
    gain_floor : float
        Smallest value an adaptive gain may take after an update (10⁻⁶).
    gain_ceiling : float or None
        Largest value an adaptive gain may take after an update, a projection of the
        adaptive laws (docs/model.md §7.5); None (the paper's law): no ceiling.
    alpha_v0, alpha_v1, alpha_w2 : float
        Leakage rates of the force-channel gains (1/s; paper 2.5, 2.5, 3).
    alpha_w0, alpha_w1, alpha_v2 : float
        Leakage rates of the torque-channel gains (1/s; paper 5, 5, 1.5).
    cross_adaptation : {"paper", "lyapunov"}
        What drives the cross gains K̂_ω2, K̂_v2 (docs/model.md §7.3).
    initial_gains : ProposedGains
        K̂(0) of the six gains.
    """

    type: Literal["proposed_asmc"] = "proposed_asmc"
    alpha_v0: PosFloat = 2.5
    alpha_v1: PosFloat = 2.5
    alpha_w2: PosFloat = 3.0
    alpha_w0: PosFloat = 5.0
    alpha_w1: PosFloat = 5.0
    alpha_v2: PosFloat = 1.5
    cross_adaptation: Literal["paper", "lyapunov"] = "paper"
    initial_gains: ProposedGains = ProposedGains()


class StandardGains(StrictModel):
    """Initial adaptive gains of the standard ASMC (paper: 0.01).

    Parameters
    ----------
    K_v, K_w : float
        Switching gains of the force and torque channels.
    """

    K_v: PosFloat = 0.01
    K_w: PosFloat = 0.01


class StandardASMCConfig(_SlidingCommon):
    """Standard ASMC baseline (docs/model.md §7.6); defaults are the paper's gains.

    Parameters
    ----------
    type : "standard_asmc"
        The registered type.
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s; paper 0.5, 0.1).
    lambda_v, lambda_w : float
        Linear gains Λ_v, Λ_ω (paper 3, 2).
    eps_v, eps_w : float
        Boundary layers ε_v (m/s), ε_ω (rad/s) of ``sat`` (0.05).
    switching : {"sat", "sign"}
        Switching function (docs/model.md §7.4).
    gain_floor : float
        Smallest value an adaptive gain may take after an update (10⁻⁶).
    gain_ceiling : float or None
        Largest value an adaptive gain may take after an update, a projection of the
        adaptive laws (docs/model.md §7.5); None (the paper's law): no ceiling.
    alpha_v, alpha_w : float
        Leakage rates of the two switching gains (1/s; paper 2.5, 5).
    initial_gains : StandardGains
        K̂(0) of the two gains.
    """

    type: Literal["standard_asmc"] = "standard_asmc"
    alpha_v: PosFloat = 2.5
    alpha_w: PosFloat = 5.0
    initial_gains: StandardGains = StandardGains()


class PIDConfig(StrictModel):
    """PI control of the velocity errors (a model-free baseline, not in the paper).

    See docs/model.md §7.7.

    Parameters
    ----------
    type : "pid"
        The registered type.
    kp_v, ki_v : float
        Proportional (N·s/m) and integral (N/m) gains of the force channel.
    kp_w, ki_w : float
        Proportional (N·m·s/rad) and integral (N·m/rad) gains of the torque channel.
    """

    type: Literal["pid"] = "pid"
    kp_v: NonNegFloat = 10.0
    ki_v: NonNegFloat = 5.0
    kp_w: NonNegFloat = 2.0
    ki_w: NonNegFloat = 1.0


class ConstantConfig(StrictModel):
    """Open-loop constant body force and torque (identification, tests).

    Parameters
    ----------
    type : "constant"
        The registered type.
    force : float
        Body force F (N).
    torque : float
        Yaw torque τ (N·m).
    """

    type: Literal["constant"] = "constant"
    force: FiniteFloat = 0.0
    torque: FiniteFloat = 0.0
