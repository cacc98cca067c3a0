"""The theorem's hypotheses, tested on a scenario and along a run (docs/bounds.md §6).

What :mod:`platoonlab.analysis.bounds` needs to say whether a run stayed inside the
declared class: the declared set itself, the scenario features outside the class
(checked once, at t = 0), the posture errors of the logged states, and the range check
of a quantity along the run. Every failure is a :class:`Finding` naming robot,
channel, time and hypothesis; every range tested is kept as a :class:`Hypothesis`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platoonlab.analysis import plant
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.uncertainty import UncertaintySet

#: The two channels of the bound: ε_v (force) and ε_ω (torque).
BOTH = ("force", "torque")
#: Slack of every comparison with a declared limit or bound (absolute for a range,
#: relative for a ratio): round-off does not count as a violation.
TOL = 1e-9


@dataclass(frozen=True)
class Finding:
    """One violated hypothesis or conclusion: robot, channel(s), time and what failed.

    Attributes
    ----------
    robot : str
        The robot's name (``CompiledScenario.names``), or ``"all"`` for a feature of the
        scenario that concerns every robot.
    channels : tuple of str
        What is affected: ``("force",)``, ``("torque",)``, :data:`BOTH`, or
        ``("Lyapunov function",)`` for the conclusion of the theorem.
    t : float
        Time of the first violation (s); 0 for a scenario feature.
    hypothesis : str
        What was violated: the scenario key that declares it (``"uncertainty.mu"``,
        ``"arena.friction_model"``, ``"limits: no wheel-torque saturation"``) or the
        inequality (``"bound (paper eq. varphi)"``, ``"conclusion V ≤ max(V(0), β)"``).
    text : str
        The violation in words, with the offending value and the declared limit.
    """

    robot: str
    channels: tuple[str, ...]
    t: float
    hypothesis: str
    text: str

    def line(self) -> str:
        """The one line a user reads: robot, channel, time, what failed and the hypothesis."""
        if self.channels == BOTH:
            where = "force and torque channels"
        elif len(self.channels) == 1 and self.channels[0] in BOTH:
            where = f"{self.channels[0]} channel"
        else:
            where = " and ".join(self.channels)
        return f"{self.robot}, {where}, t = {self.t:.2f} s: {self.text} [{self.hypothesis}]"


@dataclass
class Hypothesis:
    """One hypothesis along a run: the range it took, the allowed range, first time outside.

    Attributes
    ----------
    name : str
        The quantity checked: a field of the declared set (``"mu"``, ``"c"``,
        ``"slope_deg"``, ``"payload"``, ``"inertia"``, ``"e1"``, ``"e2"``, ``"e3"``,
        ``"e_v"``) or ``"torque_limit"`` (the largest |wheel torque|, N·m).
    channels : tuple of str
        The channels whose bound relies on it (``("torque",)`` or :data:`BOTH`).
    observed : (float, float)
        Smallest and largest value the quantity took along the run, in its unit.
    allowed : (float, float)
        The declared range [lo, hi] (lo = 0 for a bound on an absolute value).
    t_first : float or None
        First sample time (s) at which the quantity was outside ``allowed`` by more
        than :data:`TOL`; None when it never was.
    """

    name: str
    channels: tuple[str, ...]
    observed: tuple[float, float]
    allowed: tuple[float, float]
    t_first: float | None

    @property
    def holds(self) -> bool:
        """True when the run never left the allowed range."""
        return self.t_first is None


def declared_set(world: CompiledScenario) -> UncertaintySet:
    """The scenario's ``[uncertainty]`` table, or the paper's set when it has none.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario whose declared set is wanted.
    """
    return world.scenario.uncertainty or UncertaintySet()


def class_findings(world: CompiledScenario) -> list[Finding]:
    """Scenario features outside the theorem's class or the declared set (t = 0).

    Outside the class: a friction model other than Coulomb + viscous, slopes, ramps,
    wet patches, a rough road or tyre wear (the bound check does not model them),
    sensing noise, a delayed, held or lossy predecessor channel, and ``index`` stepping
    of Algorithm 1 in a platoon (the reference jumps). Outside the set: a robot's body
    mass (payload excluded) or half track, or its disturbances' a-priori bound
    (:func:`platoonlab.analysis.plant.disturbance_bound`).

    Parameters
    ----------
    world : CompiledScenario
        The run's compiled scenario: its features, robots and declared set.

    Returns
    -------
    list of Finding
        Empty when the scenario is inside the class and the set.
    """
    sc, u = world.scenario, declared_set(world)
    ar = sc.arena
    out = []

    def bad(field: str, text: str, robot: str = "all", ch: tuple[str, ...] = BOTH) -> None:
        out.append(Finding(robot, ch, 0.0, field, text))

    if ar.friction_model != "coulomb_viscous":
        bad(
            "arena.friction_model",
            f"friction model {ar.friction_model!r} is not the declared Coulomb + viscous class",
        )
    for name in ("slopes", "ramps", "wet_patches"):
        if getattr(ar, name):
            bad(f"arena.{name}", f"{name.replace('_', ' ')}: terrain the bound check does not model")
    for name in ("rough", "wear"):
        if getattr(ar, name) is not None:
            bad(f"arena.{name}", f"{name}: a plant change the bound check does not model")
    sn = sc.sensing
    if sn is not None and (sn.position or sn.heading or sn.speed or sn.yaw_rate):
        bad("sensing", "measurement noise: the theorem assumes exact measurements")
    cm = sc.communication
    if cm is not None and (cm.delay or cm.period > 1 or cm.loss > 0):
        bad("communication", "a delayed / held predecessor channel makes the reference jump")
    if sc.platoon.algorithm == "index" and world.n_robots > 1:
        bad("platoon.algorithm", "index stepping makes the reference jump (Assumption 1: smooth reference)")
    for r, name in enumerate(world.names):
        rp = world.robots[r]
        body = rp.mass - plant.static_payload(sc, r)
        for fld, val, (lo, hi), ch in (
            ("mass", body, u.mass, BOTH),
            ("half_track", rp.half_track, u.half_track, ("torque",)),
        ):
            if not lo - TOL <= val <= hi + TOL:
                bad(
                    f"uncertainty.{fld}",
                    f"{fld.replace('_', ' ')} {val:.4g} is outside the declared [{lo:g}, {hi:g}]",
                    name,
                    ch,
                )
        dbv, dbw = plant.disturbance_bound(world, r)
        if dbv > u.force_disturbance + TOL:
            bad(
                "uncertainty.force_disturbance",
                f"force disturbance bound {dbv:.4g} N exceeds the declared {u.force_disturbance:g} N",
                name,
                ("force",),
            )
        if dbw > u.torque_disturbance + TOL:
            bad(
                "uncertainty.torque_disturbance",
                f"torque disturbance bound {dbw:.4g} N·m exceeds the declared {u.torque_disturbance:g} N·m",
                name,
                ("torque",),
            )
    return out


def posture_errors(series: dict[str, np.ndarray], r: int) -> tuple[np.ndarray, ...]:
    """(e1, e2, e3) of paper eq. e from the logged pose and reference, e3 wrapped to (−π, π].

        e1 =  cos θ (x_r − x) + sin θ (y_r − y),
        e2 = −sin θ (x_r − x) + cos θ (y_r − y),
        e3 = wrap(θ_r − θ)

    (docs/model.md §6.1), from the true (logged) pose.

    Parameters
    ----------
    series : dict of str to ndarray
        Logged channels as (R, K) arrays; ``x``, ``y`` (m), ``theta`` (rad) and the
        reference ``x_ref``, ``y_ref``, ``theta_ref`` are used.
    r : int
        Index of the robot (0 is the leader).

    Returns
    -------
    e1, e2, e3 : ndarray, shape (K,)
        Errors along the heading (m), to the left (m) and of heading (rad).
    """
    th = series["theta"][r]
    dx, dy = series["x_ref"][r] - series["x"][r], series["y_ref"][r] - series["y"][r]
    c, s = np.cos(th), np.sin(th)
    e3 = np.angle(np.exp(1j * (series["theta_ref"][r] - th)))
    return c * dx + s * dy, -s * dx + c * dy, e3


_TEXT = {
    "mu": "μ under a wheel",
    "c": "c under a wheel (N·s/m)",
    "slope_deg": "slope under a wheel (°)",
    "payload": "payload (kg)",
    "inertia": "inertia (kg·m²)",
    "e1": "|e1| (m)",
    "e2": "|e2| (m)",
    "e3": "|e3| (rad)",
    "e_v": "|e_v| (m/s)",
    "torque_limit": "|wheel torque| (N·m)",
}


_UPPER_ONLY = {"slope_deg", "e1", "e2", "e3", "e_v", "torque_limit"}


def _hypothesis(
    name: str, ch: tuple[str, ...], t: np.ndarray, value: np.ndarray, lo: float, hi: float
) -> Hypothesis:
    value = np.asarray(value, dtype=float)
    out = (value < lo - TOL) | (value > hi + TOL)
    first = float(t[np.flatnonzero(out)[0]]) if out.any() else None
    return Hypothesis(name, ch, (float(value.min()), float(value.max())), (lo, hi), first)


def _finding(robot: str, t: np.ndarray, h: Hypothesis, value_at: np.ndarray) -> Finding:
    k = int(np.searchsorted(t, h.t_first))
    lo, hi = h.allowed
    rng = f"≤ {hi:g}" if h.name in _UPPER_ONLY else f"[{lo:g}, {hi:g}]"
    where = "limits: no wheel-torque saturation" if h.name == "torque_limit" else f"uncertainty.{h.name}"
    return Finding(
        robot,
        h.channels,
        float(t[k]),
        where,
        f"{_TEXT[h.name]} = {float(value_at[k]):.4g} is outside the declared {rng}",
    )


#: One range check of :func:`check_hypotheses`: (name, channels, values, lo, hi).
Check = tuple[str, tuple[str, ...], np.ndarray | tuple[np.ndarray, ...], float, float]


def check_hypotheses(
    robot: str, t: np.ndarray, checks: list[Check]
) -> tuple[list[Hypothesis], list[Finding]]:
    """Test quantities of one robot along its run against their declared ranges.

    Parameters
    ----------
    robot : str
        The robot's name, for the findings.
    t : ndarray, shape (K,)
        Sample times (s), increasing.
    checks : list of (name, channels, value, lo, hi)
        One entry per hypothesis: its :attr:`Hypothesis.name` and channels, the values
        along the run (an array of shape (K,), or a tuple of such arrays all held to the
        same range, e.g. the larger and the smaller of the two wheels' μ) and the
        declared range [lo, hi] in the quantity's unit.

    Returns
    -------
    hypotheses : list of Hypothesis
        One per check, the observed range over all its arrays and its earliest exit.
    findings : list of Finding
        One per check that fails, at its earliest exit, with the value found there.
    """
    hyps, findings = [], []
    for nm, ch, val, lo, hi in checks:
        pair = val if isinstance(val, tuple) else (val,)
        each = [_hypothesis(nm, ch, t, p, lo, hi) for p in pair]
        first = min(each, key=lambda q: math.inf if q.t_first is None else q.t_first)
        observed = (min(q.observed[0] for q in each), max(q.observed[1] for q in each))
        hyps.append(Hypothesis(nm, ch, observed, (lo, hi), first.t_first))
        if not first.holds:
            findings.append(_finding(robot, t, first, pair[each.index(first)]))
    return hyps, findings


__all__ = [
    "BOTH",
    "TOL",
    "Check",
    "Finding",
    "Hypothesis",
    "check_hypotheses",
    "class_findings",
    "declared_set",
    "posture_errors",
]
