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

Every failure is a :class:`Finding` naming robot, channel, time and hypothesis. The
hypotheses themselves (the records, the scenario's class, the range checks) are in
:mod:`platoonlab.analysis.bounds_hypotheses`, the plant along the run in
:mod:`platoonlab.analysis.plant`; what ``check-bounds`` writes is
:mod:`platoonlab.analysis.bounds_report`'s; the records this module returns
(:class:`ChannelCheck`, :class:`RobotCheck`, :class:`ControllerCheck`) are defined in
:mod:`platoonlab.analysis.bounds_results` and re-exported here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from platoonlab.analysis import apriori, lyapunov, plant
from platoonlab.analysis.bounds_hypotheses import (
    BOTH,
    TOL,
    Finding,
    Hypothesis,
    check_hypotheses,
    class_findings,
    declared_set,
    posture_errors,
)
from platoonlab.analysis.bounds_results import ChannelCheck, ControllerCheck, RobotCheck
from platoonlab.analysis.plant import mass_timeline
from platoonlab.analysis.runs import load_run, series_from_frame, series_from_result
from platoonlab.control import recorded
from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario


def apriori_constants(world: CompiledScenario, controller: str) -> list[apriori.APriori]:
    """K* of every robot from the declared set, the path and the gains: no run data.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario: its path, platoon speed and ramp-up, kinematic gains,
        gravity, reference mode and declared uncertainty set.
    controller : str
        Name of a controller of the scenario; its φ_v, φ_w enter (0 for a law without
        them).

    Returns
    -------
    list of APriori
        One per robot, in the world's order: the leader's constants for every robot,
        except that followers in ``predecessor_position`` mode get those of a
        reference walked back from the predecessor (``follows_position``).
    """
    sc = world.scenario
    cfg = sc.controllers[controller]
    u = declared_set(world)
    ps = apriori.path_stats(
        world.path.curvature, world.path.ds, world.path.closed, sc.platoon.speed, sc.platoon.ramp_up
    )
    kin = sc.kinematic
    common = dict(
        k1=kin.k1,
        k2=kin.k2,
        k3=kin.k3,
        phi_v=float(getattr(cfg, "phi_v", 0.0)),
        phi_w=float(getattr(cfg, "phi_w", 0.0)),
        gravity=sc.arena.gravity,
    )
    position = sc.platoon.reference == "predecessor_position"
    roles = {False: apriori.constants(u, ps, follows_position=False, **common)}
    if position and world.n_robots > 1:
        roles[True] = apriori.constants(u, ps, follows_position=True, **common)
    return [roles[position and r > 0] for r in range(world.n_robots)]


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
        Control instants (s), spaced by the scenario's control period.
    series : dict
        Logged channels as (R, K) arrays (``x``, ``v_c``, ``s_v``, controller states …),
        as :func:`~platoonlab.analysis.runs.series_from_frame` or
        :func:`~platoonlab.analysis.runs.series_from_result` return them.

    Raises
    ------
    ScenarioError
        For a run of fewer than two samples (one that diverged at its second control
        instant, docs/model.md §9.10): v̇_c, ω̇_c and dV/dt need two.
    """
    if len(t) < 2:
        raise ScenarioError(
            f"controller: the {controller!r} run kept {len(t)} control sample(s) (it "
            "diverged at once); the bound check needs 2 or more (pick others with -c)"
        )
    sc = world.scenario
    cfg = sc.controllers[controller]
    # The law's state names and adaptive slots, from its record if it cannot be loaded here.
    law_states, adaptive = recorded.shape(world, controller)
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
            notes.append(
                "switching = 'sat': the proof is for the sign law (the paper says the "
                "saturation changes it only slightly)"
            )
        if cfg.cross_adaptation == "paper":
            notes.append(
                "cross_adaptation = 'paper': K_w2, K_v2 are driven as printed, which the "
                "proof's cancellation does not cover (use 'lyapunov')."
            )
    else:
        notes.append(
            f"controller type {kind!r}: eps is checked against the proposed bound "
            "structure; V and beta belong to the proposed law and are not checked."
        )
    state_names = list(law_states)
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
            mass=m,
            inertia=J,
            phi_v=phi_v,
            phi_w=phi_w,
            dvc=dvc,
            dwc=dwc,
            e_v=e_v,
            e_w=e_w,
            f_v=forces.f_v,
            f_w=forces.f_w,
            g_v=forces.g_v,
            g_w=forces.g_w,
            d_v=d_v,
            d_w=d_w,
        )
        e1, e2, e3 = posture_errors(series, r)
        mu = np.maximum(forces.mu_r, forces.mu_l), np.minimum(forces.mu_r, forces.mu_l)
        cc = np.maximum(forces.c_r, forces.c_l), np.minimum(forces.c_r, forces.c_l)
        slope = np.degrees(np.arctan(np.maximum(forces.grad_r, forces.grad_l)))
        torque = np.maximum(np.abs(series["tau_r"][r]), np.abs(series["tau_l"][r]))
        checks = [
            ("mu", BOTH, mu, *u.mu),
            ("c", BOTH, cc, *u.c),
            ("slope_deg", BOTH, slope, 0.0, u.slope_deg),
            ("payload", BOTH, payload, *u.payload),
            ("inertia", ("torque",), J, *u.inertia),
            ("e1", BOTH, np.abs(e1), 0.0, u.e1),
            ("e2", BOTH, np.abs(e2), 0.0, u.e2),
            ("e3", BOTH, np.abs(e3), 0.0, u.e3),
            ("e_v", BOTH, np.abs(e_v), 0.0, u.e_v),
            # Saturated torques: the applied F, τ are not the law's (strictly below the limit).
            ("torque_limit", BOTH, torque, 0.0, rp.torque_limit * (1 - 1e-9)),
        ]
        hyps, findings = check_hypotheses(name, t, checks)
        K = pre[r].K
        iv, iw = series[state_names[0]][r], series[state_names[1]][r]
        xi_v, xi_w = np.hypot(e_v, iv), np.hypot(e_w, iw)
        bv, bw = apriori.bound_structure(K, xi_v, xi_w)
        channels = {}
        for ch, eps, bnd, sym, unit in (
            ("force", eps_v, bv, "ε_v", "N"),
            ("torque", eps_w, bw, "ε_ω", "N·m"),
        ):
            ratio = np.abs(eps) / bnd
            k = int(np.argmax(ratio))
            channels[ch] = ChannelCheck(ch, eps, bnd, float(ratio[k]), float(t[k]))
            over = np.flatnonzero(ratio > 1 + TOL)
            if over.size:
                j = over[0]
                findings.append(
                    Finding(
                        name,
                        (ch,),
                        float(t[j]),
                        "bound (paper eq. varphi)",
                        f"|{sym}| = {abs(eps[j]):.4g} {unit} exceeds its a-priori bound {bnd[j]:.4g} {unit}",
                    )
                )
        gains = {nm: series[nm][r] for j, nm in enumerate(state_names) if j in adaptive}
        rc = RobotCheck(name, pre[r], hyps, channels, gains, findings=findings)
        if kind == "proposed_asmc":
            rc.V = lyapunov.lyapunov(series["s_v"][r], series["s_w"][r], gains, K, m, J)
            rc.beta, rc.rho, _ = lyapunov.ultimate_bound(K, cfg, u.mass[1] + u.payload[1], u.inertia[1])
            level = max(float(rc.V[0]), rc.beta)
            over = np.flatnonzero(rc.V > level * (1 + TOL))
            if over.size:
                j = over[0]
                findings.append(
                    Finding(
                        name,
                        ("Lyapunov function",),
                        float(t[j]),
                        "conclusion V ≤ max(V(0), β)",
                        f"V = {rc.V[j]:.4g} exceeds max(V(0), β) = {level:.4g}",
                    )
                )
            supply = 0.5 * sum(getattr(cfg, lyapunov.ALPHA_OF[k]) * K[k] ** 2 for k in apriori.K_NAMES)
            v_dot = np.gradient(rc.V, dt)
            slack = supply - rc.rho * rc.V - v_dot
            rc.dissipation_slack = float(slack.min())
            bad = np.flatnonzero(slack < -1e-6 * supply)
            if bad.size:
                j = bad[0]
                findings.append(
                    Finding(
                        name,
                        ("Lyapunov function",),
                        float(t[j]),
                        "dissipation dV/dt ≤ −ϱV + ½ΣαK*²",
                        f"dV/dt = {v_dot[j]:.4g} exceeds −ϱV + ½ΣαK*² = {supply - rc.rho * rc.V[j]:.4g}",
                    )
                )
            b_p, rho_p, _ = lyapunov.ultimate_bound(
                K, cfg, u.mass[1] + u.payload[1], u.inertia[1], as_printed=True
            )
            rc.printed = {
                "rho": rho_p,
                "beta": b_p,
                "dissipation_fails": float(np.mean(supply - rho_p * rc.V - v_dot < 0)),
            }
        robots.append(rc)
    return ControllerCheck(controller, kind, np.asarray(t, float), robots, class_findings(world), notes)


def check_run(
    run_dir: Path, controllers: list[str] | None = None
) -> tuple[CompiledScenario, list[ControllerCheck]]:
    """Check every (or the named) controller of a run folder.

    Parameters
    ----------
    run_dir : Path
        A run folder holding ``scenario.toml`` and ``timeseries.parquet``.
    controllers : list of str, optional
        Controllers to check; None (or empty) checks every controller in the run's
        time series.

    Returns
    -------
    world : CompiledScenario
        The run's scenario, recompiled.
    checks : list of ControllerCheck
        One per controller, in the order checked.

    Raises
    ------
    ScenarioError
        When ``run_dir`` is not a run folder, or a controller is not in the scenario or
        not in the run.
    """
    world, frame = load_run(run_dir)
    names = controllers or [str(c) for c in frame["controller"].unique()]
    out = []
    for c in names:
        if c not in world.scenario.controllers:
            raise ScenarioError(
                f"controller: {c!r} is not in the run's scenario; controllers: "
                f"{', '.join(world.scenario.controllers)}"
            )
        t, series = series_from_frame(frame, world, c)
        out.append(analyse(world, c, t, series))
    return world, out


__all__ = [
    "ChannelCheck",
    "ControllerCheck",
    "Finding",
    "Hypothesis",
    "RobotCheck",
    "analyse",
    "apriori_constants",
    "check_run",
    "class_findings",
    "declared_set",
    "load_run",
    "mass_timeline",
    "posture_errors",
    "series_from_frame",
    "series_from_result",
]
