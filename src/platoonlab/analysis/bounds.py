"""Check a logged run against the paper's theorem with a-priori constants (docs/bounds.md).

The constants K* and β come from the scenario's declared uncertainty set and its path
(:mod:`platoonlab.analysis.apriori`), never from the run. Along the run this module
then tests, per robot and channel:

1. the hypotheses: the plant the run met (μ, c and slope under each wheel, mass,
   payload, inertia, disturbance bounds) lies in the declared set, the posture and
   speed errors stay within their assumed bounds, the wheel torques never saturate,
   and the scenario uses no feature outside the theorem's class (docs/bounds.md §6);
2. the bound: |ε| ≤ K*_0 + K*_1|ξ| + K*_2|ξ'| at every sample, ε computed from the
   true plant (worst ratio |ε|/bound and where);
3. the conclusion (proposed ASMC): V(t) ≤ max(V(0), β).

Every failure is a :class:`Finding` naming robot, channel, time and hypothesis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.analysis import apriori, lyapunov, plant
from platoonlab.analysis.runs import load_run, series_from_frame, series_from_result
from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.uncertainty import UncertaintySet

BOTH = ("force", "torque")
_TOL = 1e-9


@dataclass(frozen=True)
class Finding:
    """One violated hypothesis or conclusion: robot, channel(s), time and what failed."""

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
    """One hypothesis along a run: the range it took, the allowed range, first time outside."""

    name: str
    channels: tuple[str, ...]
    observed: tuple[float, float]
    allowed: tuple[float, float]
    t_first: float | None

    @property
    def holds(self) -> bool:
        """True when the run never left the allowed range."""
        return self.t_first is None


@dataclass
class ChannelCheck:
    """|ε| against its a-priori bound in one channel of one robot."""

    name: str
    eps: np.ndarray
    bound: np.ndarray
    ratio: float
    t_worst: float


@dataclass
class RobotCheck:
    """The whole check of one robot under one controller."""

    name: str
    apriori: apriori.APriori
    hypotheses: list[Hypothesis]
    channels: dict[str, ChannelCheck]
    gains: dict[str, np.ndarray]
    V: np.ndarray | None = None
    beta: float | None = None
    rho: float | None = None
    #: min over samples of −ϱV + ½ΣαK*² − V̇ (the proof's dissipation step; ≥ 0 when it holds).
    dissipation_slack: float | None = None
    #: ϱ, β as the paper prints them, and the fraction of samples where the step fails with them.
    printed: dict[str, float] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)


@dataclass
class ControllerCheck:
    """The check of every robot of one controller's run."""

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


def declared_set(world: CompiledScenario) -> UncertaintySet:
    """The scenario's ``[uncertainty]`` table, or the paper's set when it has none."""
    return world.scenario.uncertainty or UncertaintySet()


def apriori_constants(world: CompiledScenario, controller: str) -> list[apriori.APriori]:
    """K* of every robot from the declared set, the path and the gains: no run data."""
    sc = world.scenario
    cfg = sc.controllers[controller]
    u = declared_set(world)
    ps = apriori.path_stats(world.path.curvature, world.path.ds, world.path.closed,
                            sc.platoon.speed, sc.platoon.ramp_up)  # fmt: skip
    kin = sc.kinematic
    common = dict(k1=kin.k1, k2=kin.k2, k3=kin.k3, phi_v=float(getattr(cfg, "phi_v", 0.0)),
                  phi_w=float(getattr(cfg, "phi_w", 0.0)), gravity=sc.arena.gravity)  # fmt: skip
    position = sc.platoon.reference == "predecessor_position"
    roles = {False: apriori.constants(u, ps, follows_position=False, **common)}
    if position and world.n_robots > 1:
        roles[True] = apriori.constants(u, ps, follows_position=True, **common)
    return [roles[position and r > 0] for r in range(world.n_robots)]


def class_findings(world: CompiledScenario) -> list[Finding]:
    """Scenario features outside the theorem's class or the declared set (t = 0)."""
    sc, u = world.scenario, declared_set(world)
    ar = sc.arena
    out = []

    def bad(field: str, text: str, robot: str = "all", ch: tuple[str, ...] = BOTH) -> None:
        out.append(Finding(robot, ch, 0.0, field, text))

    if ar.friction_model != "coulomb_viscous":
        bad("arena.friction_model", f"friction model {ar.friction_model!r} is not the declared "
            "Coulomb + viscous class")  # fmt: skip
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
        bad("platoon.algorithm", "index stepping makes the reference jump (Assumption 1: smooth "
            "reference)")  # fmt: skip
    for r, name in enumerate(world.names):
        rp = world.robots[r]
        body = rp.mass - _static_payload(sc, r)
        for fld, val, (lo, hi), ch in (("mass", body, u.mass, BOTH),
                                       ("half_track", rp.half_track, u.half_track, ("torque",))):  # fmt: skip
            if not lo - _TOL <= val <= hi + _TOL:
                bad(f"uncertainty.{fld}", f"{fld.replace('_', ' ')} {val:.4g} is outside the declared "
                    f"[{lo:g}, {hi:g}]", name, ch)  # fmt: skip
        dbv, dbw = plant.disturbance_bound(world, r)
        if dbv > u.force_disturbance + _TOL:
            bad("uncertainty.force_disturbance", f"force disturbance bound {dbv:.4g} N exceeds the "
                f"declared {u.force_disturbance:g} N", name, ("force",))  # fmt: skip
        if dbw > u.torque_disturbance + _TOL:
            bad("uncertainty.torque_disturbance", f"torque disturbance bound {dbw:.4g} N·m exceeds the "
                f"declared {u.torque_disturbance:g} N·m", name, ("torque",))  # fmt: skip
    return out


def _static_payload(scenario: Any, robot: int) -> float:
    """The payload robot ``robot`` starts with (the platoon's, or its override's)."""
    pl = scenario.platoon
    payload = pl.robot.payload
    for o in pl.overrides:
        if o.index == robot and "payload" in o.model_fields_set:
            payload = o.payload
    return float(payload)


def mass_timeline(
    world: CompiledScenario, robot: int, t: np.ndarray, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, inertia and payload of ``robot`` at each sample, with its payload events fired.

    An event fires at the first control instant t_k ≥ ``at``, or at the first one whose
    logged position is inside ``region``; the plant carries it from t_k on.
    """
    rp = world.robots[robot]
    m = np.full(t.size, rp.mass)
    J = np.full(t.size, rp.inertia)
    p = np.full(t.size, _static_payload(world.scenario, robot))
    for e in world.scenario.platoon.payload_events:
        if e.robot != "all" and e.robot != robot:
            continue
        if e.at is not None:
            due = t >= e.at - 1e-9
        else:
            (x0, x1), (y0, y1) = e.region.x, e.region.y  # type: ignore[union-attr]
            due = (x0 <= x) & (x < x1) & (y0 <= y) & (y < y1)
        hits = np.flatnonzero(due)
        if hits.size:
            k = hits[0]
            m[k:] += e.delta_mass
            J[k:] += e.delta_inertia
            p[k:] += e.delta_mass
    return m, J, p


def posture_errors(series: dict[str, np.ndarray], r: int) -> tuple[np.ndarray, ...]:
    """(e1, e2, e3) of paper eq. e from the logged pose and reference, e3 wrapped to (−π, π]."""
    th = series["theta"][r]
    dx, dy = series["x_ref"][r] - series["x"][r], series["y_ref"][r] - series["y"][r]
    c, s = np.cos(th), np.sin(th)
    e3 = np.angle(np.exp(1j * (series["theta_ref"][r] - th)))
    return c * dx + s * dy, -s * dx + c * dy, e3


def _hypothesis(
    name: str, ch: tuple[str, ...], t: np.ndarray, value: np.ndarray, lo: float, hi: float
) -> Hypothesis:
    value = np.asarray(value, dtype=float)
    out = (value < lo - _TOL) | (value > hi + _TOL)
    first = float(t[np.flatnonzero(out)[0]]) if out.any() else None
    return Hypothesis(name, ch, (float(value.min()), float(value.max())), (lo, hi), first)


_TEXT = {
    "mu": "μ under a wheel", "c": "c under a wheel (N·s/m)", "slope_deg": "slope under a wheel (°)",
    "payload": "payload (kg)", "inertia": "inertia (kg·m²)", "e1": "|e1| (m)", "e2": "|e2| (m)",
    "e3": "|e3| (rad)", "e_v": "|e_v| (m/s)", "torque_limit": "|wheel torque| (N·m)",
}  # fmt: skip


_UPPER_ONLY = {"slope_deg", "e1", "e2", "e3", "e_v", "torque_limit"}


def _finding(robot: str, t: np.ndarray, h: Hypothesis, value_at: np.ndarray) -> Finding:
    k = int(np.searchsorted(t, h.t_first))
    lo, hi = h.allowed
    rng = f"≤ {hi:g}" if h.name in _UPPER_ONLY else f"[{lo:g}, {hi:g}]"
    where = "limits: no wheel-torque saturation" if h.name == "torque_limit" else f"uncertainty.{h.name}"
    return Finding(robot, h.channels, float(t[k]), where,
                   f"{_TEXT[h.name]} = {float(value_at[k]):.4g} is outside the declared {rng}")


def analyse(
    world: CompiledScenario, controller: str, t: np.ndarray, series: dict[str, np.ndarray]
) -> ControllerCheck:
    """Check one controller's run: hypotheses, |ε| against the a-priori bounds, V against β.

    Parameters
    ----------
    world : CompiledScenario
        The run's scenario (its TRUE parameters and its declared uncertainty set).
    controller : str
        The scenario's controller name the run used.
    t : ndarray, shape (K,)
        Control instants.
    series : dict
        Logged channels as (R, K) arrays (``x``, ``v_c``, ``s_v``, controller states …).
    """
    sc = world.scenario
    cfg = sc.controllers[controller]
    ctrl = world.controller(controller)
    kind = cfg.type
    u = declared_set(world)
    phi_v, phi_w = float(getattr(cfg, "phi_v", 0.0)), float(getattr(cfg, "phi_w", 0.0))
    dt = float(sc.timing.control_period)
    notes = [
        "K* and beta come from the declared uncertainty set and the path only (docs/bounds.md); "
        "v_dot_c and omega_dot_c of the run are central differences of the logged commands.",
    ]
    if kind == "proposed_asmc":
        if getattr(cfg, "switching", None) == "sat":
            notes.append("switching = 'sat': the proof is for the sign law (the paper says the "
                         "saturation changes it only slightly)")  # fmt: skip
        if cfg.cross_adaptation == "paper":
            notes.append("cross_adaptation = 'paper': K_w2, K_v2 are driven as printed, which the "
                         "proof's cancellation does not cover (use 'lyapunov').")  # fmt: skip
    else:
        notes.append(f"controller type {kind!r}: eps is checked against the proposed bound "
                     "structure; V and beta belong to the proposed law and are not checked.")  # fmt: skip
    state_names = list(ctrl.state_names)
    pre = apriori_constants(world, controller)
    robots = []
    for r, name in enumerate(world.names):
        rp = world.robots[r]
        x, y, th = series["x"][r], series["y"][r], series["theta"][r]
        v, w = series["v"][r], series["omega"][r]
        e_v, e_w = series["e_v"][r], series["e_omega"][r]
        m, J, payload = mass_timeline(world, r, t, x, y)
        forces = plant.body_forces(x, y, th, v, w, m, rp.half_track, world)
        d_v, d_w = plant.disturbance(world, r, t)
        dvc, dwc = np.gradient(series["v_c"][r], dt), np.gradient(series["omega_c"][r], dt)
        eps_v, eps_w = apriori.uncertainty(
            mass=m, inertia=J, phi_v=phi_v, phi_w=phi_w, dvc=dvc, dwc=dwc, e_v=e_v, e_w=e_w,
            f_v=forces.f_v, f_w=forces.f_w, g_v=forces.g_v, g_w=forces.g_w, d_v=d_v, d_w=d_w)  # fmt: skip
        e1, e2, e3 = posture_errors(series, r)
        mu = np.maximum(forces.mu_r, forces.mu_l), np.minimum(forces.mu_r, forces.mu_l)
        cc = np.maximum(forces.c_r, forces.c_l), np.minimum(forces.c_r, forces.c_l)
        slope = np.degrees(np.arctan(np.maximum(forces.grad_r, forces.grad_l)))
        torque = np.maximum(np.abs(series["tau_r"][r]), np.abs(series["tau_l"][r]))
        checks = [
            ("mu", BOTH, mu, *u.mu), ("c", BOTH, cc, *u.c), ("slope_deg", BOTH, slope, 0.0, u.slope_deg),
            ("payload", BOTH, payload, *u.payload), ("inertia", ("torque",), J, *u.inertia),
            ("e1", BOTH, np.abs(e1), 0.0, u.e1), ("e2", BOTH, np.abs(e2), 0.0, u.e2),
            ("e3", BOTH, np.abs(e3), 0.0, u.e3), ("e_v", BOTH, np.abs(e_v), 0.0, u.e_v),
            # Saturated torques: the applied F, τ are not the law's (strictly below the limit).
            ("torque_limit", BOTH, torque, 0.0, rp.torque_limit * (1 - 1e-9)),
        ]  # fmt: skip
        hyps, findings = [], []
        for nm, ch, val, lo, hi in checks:
            pair = val if isinstance(val, tuple) else (val,)
            each = [_hypothesis(nm, ch, t, p, lo, hi) for p in pair]
            first = min(each, key=lambda q: math.inf if q.t_first is None else q.t_first)
            observed = (min(q.observed[0] for q in each), max(q.observed[1] for q in each))
            hyps.append(Hypothesis(nm, ch, observed, (lo, hi), first.t_first))
            if not first.holds:
                findings.append(_finding(name, t, first, pair[each.index(first)]))
        K = pre[r].K
        iv, iw = series[state_names[0]][r], series[state_names[1]][r]
        xi_v, xi_w = np.hypot(e_v, iv), np.hypot(e_w, iw)
        bv, bw = apriori.bound_structure(K, xi_v, xi_w)
        channels = {}
        for ch, eps, bnd, sym, unit in (("force", eps_v, bv, "ε_v", "N"),
                                        ("torque", eps_w, bw, "ε_ω", "N·m")):  # fmt: skip
            ratio = np.abs(eps) / bnd
            k = int(np.argmax(ratio))
            channels[ch] = ChannelCheck(ch, eps, bnd, float(ratio[k]), float(t[k]))
            over = np.flatnonzero(ratio > 1 + _TOL)
            if over.size:
                j = over[0]
                findings.append(Finding(name, (ch,), float(t[j]), "bound (paper eq. varphi)",
                                        f"|{sym}| = {abs(eps[j]):.4g} {unit} exceeds its a-priori "
                                        f"bound {bnd[j]:.4g} {unit}"))  # fmt: skip
        gains = {nm: series[nm][r] for j, nm in enumerate(state_names) if j in ctrl.adaptive}
        rc = RobotCheck(name, pre[r], hyps, channels, gains, findings=findings)
        if kind == "proposed_asmc":
            rc.V = lyapunov.lyapunov(series["s_v"][r], series["s_w"][r], gains, K, m, J)
            rc.beta, rc.rho, _ = lyapunov.ultimate_bound(K, cfg, u.mass[1] + u.payload[1], u.inertia[1])
            level = max(float(rc.V[0]), rc.beta)
            over = np.flatnonzero(rc.V > level * (1 + _TOL))
            if over.size:
                j = over[0]
                findings.append(Finding(name, ("Lyapunov function",), float(t[j]),
                                        "conclusion V ≤ max(V(0), β)",
                                        f"V = {rc.V[j]:.4g} exceeds max(V(0), β) = {level:.4g}"))  # fmt: skip
            supply = 0.5 * sum(getattr(cfg, lyapunov.ALPHA_OF[k]) * K[k] ** 2 for k in apriori.K_NAMES)
            v_dot = np.gradient(rc.V, dt)
            slack = supply - rc.rho * rc.V - v_dot
            rc.dissipation_slack = float(slack.min())
            bad = np.flatnonzero(slack < -1e-6 * supply)
            if bad.size:
                j = bad[0]
                findings.append(Finding(name, ("Lyapunov function",), float(t[j]),
                                        "dissipation dV/dt ≤ −ϱV + ½ΣαK*²",
                                        f"dV/dt = {v_dot[j]:.4g} exceeds −ϱV + ½ΣαK*² = "
                                        f"{supply - rc.rho * rc.V[j]:.4g}"))  # fmt: skip
            b_p, rho_p, _ = lyapunov.ultimate_bound(K, cfg, u.mass[1] + u.payload[1], u.inertia[1],
                                                   as_printed=True)  # fmt: skip
            rc.printed = {"rho": rho_p, "beta": b_p,
                          "dissipation_fails": float(np.mean(supply - rho_p * rc.V - v_dot < 0))}  # fmt: skip
        robots.append(rc)
    return ControllerCheck(controller, kind, np.asarray(t, float), robots, class_findings(world), notes)


def check_run(
    run_dir: Path, controllers: list[str] | None = None
) -> tuple[CompiledScenario, list[ControllerCheck]]:
    """Check every (or the named) controller of a run folder."""
    world, frame = load_run(run_dir)
    names = controllers or [str(c) for c in frame["controller"].unique()]
    out = []
    for c in names:
        if c not in world.scenario.controllers:
            raise ScenarioError(f"controller: {c!r} is not in the run's scenario; controllers: "
                                f"{', '.join(world.scenario.controllers)}")  # fmt: skip
        t, series = series_from_frame(frame, world, c)
        out.append(analyse(world, c, t, series))
    return world, out


__all__ = [
    "ChannelCheck", "ControllerCheck", "Finding", "Hypothesis", "RobotCheck", "analyse",
    "apriori_constants", "check_run", "class_findings", "declared_set", "load_run", "mass_timeline",
    "posture_errors", "series_from_frame", "series_from_result",
]  # fmt: skip
