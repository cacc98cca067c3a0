"""What a bound check returns: one record per channel, robot and controller (docs/bounds.md).

:class:`ChannelCheck` is |ε| against its a-priori bound in one channel, :class:`RobotCheck`
the whole check of one robot (hypotheses, channels, adaptive gains, the Lyapunov function)
and :class:`ControllerCheck` every robot of one controller's run with its verdict.
:func:`platoonlab.analysis.bounds.analyse` fills them; :mod:`platoonlab.analysis.bounds`
re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from platoonlab.analysis import apriori
from platoonlab.analysis.bounds_hypotheses import (
    Finding,
    Hypothesis,
)


@dataclass
class ChannelCheck:
    """|ε| against its a-priori bound in one channel of one robot.

    Attributes
    ----------
    name : str
        ``"force"`` (ε_v) or ``"torque"`` (ε_ω).
    eps : ndarray, shape (K,)
        The lumped uncertainty at each sample, from the true plant (N or N·m;
        docs/model.md §7.8).
    bound : ndarray, shape (K,)
        Its a-priori bound K*_0 + K*_1|ξ| + K*_2|ξ'| at each sample, same unit.
    ratio : float
        The worst |ε|/bound over the run (> 1: the bound was exceeded).
    t_worst : float
        Time of the worst ratio (s).
    """

    name: str
    eps: np.ndarray
    bound: np.ndarray
    ratio: float
    t_worst: float


@dataclass
class RobotCheck:
    """The whole check of one robot under one controller.

    Attributes
    ----------
    name : str
        The robot's name.
    apriori : APriori
        The a-priori constants of its role (leader or follower).
    hypotheses : list of Hypothesis
        Every hypothesis tested along its run, held or not.
    channels : dict of str to ChannelCheck
        ``"force"`` and ``"torque"``: |ε| against its bound.
    gains : dict of str to ndarray
        The controller's adaptive gains K̂ along the run, by state name (``K_v0`` …
        ``K_v2`` for the proposed ASMC, ``K_v``, ``K_w`` for the standard one; none for
        a law without adaptive gains), each of shape (K,).
    V : ndarray or None
        Lyapunov function V(t) with the a-priori K* (proposed ASMC only).
    beta : float or None
        Ultimate bound β with the valid ϱ (proposed ASMC only).
    rho : float or None
        The valid decay rate ϱ (1/s; proposed ASMC only).
    dissipation_slack : float or None
        min over the samples of −ϱV + ½ΣαK*² − V̇, the slack of the proof's
        dissipation step (≥ 0 when it holds; proposed ASMC only).
    printed : dict of str to float
        ``rho`` and ``beta`` as the paper prints them and ``dissipation_fails``, the
        fraction of samples at which the dissipation step fails with that ϱ (empty
        unless proposed ASMC).
    findings : list of Finding
        This robot's violations, hypotheses first, then bounds, then the conclusion.
    """

    name: str
    apriori: apriori.APriori
    hypotheses: list[Hypothesis]
    channels: dict[str, ChannelCheck]
    gains: dict[str, np.ndarray]
    V: np.ndarray | None = None
    beta: float | None = None
    rho: float | None = None
    dissipation_slack: float | None = None
    printed: dict[str, float] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)


@dataclass
class ControllerCheck:
    """The check of every robot of one controller's run.

    Attributes
    ----------
    controller : str
        The controller's name in the scenario.
    kind : str
        Its registered type (``"proposed_asmc"``, ``"standard_asmc"``, ``"pid"``, …).
    t : ndarray, shape (K,)
        The control instants checked (s).
    robots : list of RobotCheck
        One per robot, leader first.
    findings : list of Finding
        Scenario features outside the class or the declared set (t = 0), from
        :func:`~platoonlab.analysis.bounds_hypotheses.class_findings`.
    notes : list of str
        What the check does not cover for this controller (e.g. a ``sat`` switching
        function where the proof is for ``sign``).
    """

    controller: str
    kind: str
    t: np.ndarray
    robots: list[RobotCheck]
    findings: list[Finding]
    notes: list[str]

    @property
    def holds(self) -> bool:
        """True when the hypotheses, the bounds and the conclusion hold for every robot."""
        return not self.findings and all(not r.findings for r in self.robots)

    def first_violation(self) -> Finding | None:
        """The earliest finding of this controller (scenario-level ones first)."""
        every = self.findings + [f for r in self.robots for f in r.findings]
        return min(every, key=lambda f: f.t) if every else None
