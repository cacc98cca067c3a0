"""What the sliding mode controllers actually do along a run: sliding and chattering.

Computed from a run's time series (control instants), never from the engine's sums:

- **boundary layer**: per robot and channel (v, ω), the fraction of samples with
  ``|s| ≤ ε`` (ε the controller's ``eps_v`` / ``eps_w``), where the ``sat`` law acts as
  a high-gain linear law instead of switching (docs/model.md §7.4, §9.8);
- **reaching condition**: the fraction with ``ρ ≥ |ε_true|``, ε_true the TRUE lumped
  uncertainty of the channel (paper eqs. msvdot, mswdot: ``m ṡ_v = F + ε_v``,
  ``J ṡ_ω = τ + ε_ω``) evaluated from the run's states with the model plant
  (docs/model.md §7.8); only where it holds does the switching gain dominate the
  uncertainty, as the paper's sliding-mode argument needs;
- **chattering**: total variation per second of the applied body force F (N/s), the
  applied yaw torque τ (N·m/s) and of each wheel torque τ_r, τ_l (N·m/s)
  (docs/model.md §9.7).

Both fractions are given over the whole run and from ``timing.steady_after`` on.

It sits in ``analysis/``, not ``metrics/``, because ε_true needs the model plant evaluated
along the run (:mod:`platoonlab.analysis.plant`) and the lumped uncertainty of
:mod:`platoonlab.analysis.apriori`: metrics stay below the analyses that read them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.analysis import apriori, plant
from platoonlab.analysis.bounds import mass_timeline
from platoonlab.engine.result import RunResult
from platoonlab.scenario.compile import CompiledScenario

#: Chattering figures: key -> (logged channel, what it measures, unit).
TV_CHANNELS = {
    "tv_F": ("F", "applied body force F = (tau_r + tau_l)/R", "N/s"),
    "tv_tau": ("tau", "applied yaw torque tau = (tau_r - tau_l) L/R", "N*m/s"),
    "tv_tau_r": ("tau_r", "right wheel torque", "N*m/s"),
    "tv_tau_l": ("tau_l", "left wheel torque", "N*m/s"),
}


def total_variation_rate(series: np.ndarray, duration: float) -> np.ndarray:
    """Total variation per second along the last axis (docs/model.md §9.7).

    Parameters
    ----------
    series : ndarray
        Samples, time along the last axis.
    duration : float
        The run's duration T (s): the result is ``Σ |x_{k+1} − x_k| / T``.
    """
    return np.abs(np.diff(np.asarray(series, dtype=float), axis=-1)).sum(-1) / max(duration, 1e-12)


def _rate(series: np.ndarray, dt: float) -> np.ndarray:
    """Central differences of a logged command (1/s); NaN for a run of fewer than 2 samples.

    A run that diverged at its second sample keeps one (docs/model.md §9.10): it has no
    derivative, so neither ε_true nor the reaching condition is defined on it.
    """
    series = np.asarray(series, dtype=float)
    return np.gradient(series, dt) if series.size >= 2 else np.full_like(series, np.nan)


def lumped_uncertainty(
    result: RunResult, world: CompiledScenario, controller: str
) -> tuple[np.ndarray, np.ndarray]:
    """True ε_v, ε_ω of every robot, (R, K) each, from the run's series and the model plant.

    ``ε_v = −(d_v + m v̇_c + f_v + g_v − m φ_v e_v)`` (and the ω mirror), with
    v̇_c, ω̇_c central differences of the logged commands and f, g the model's friction
    and terrain forces at the logged states (docs/model.md §2.3, §7.8), with the mass
    and inertia the plant carried at each sample (payload events fired). NaN where it is
    not defined: a run of fewer than two samples has no v̇_c.

    Parameters
    ----------
    result : RunResult
        A run with its time series (``log=True``).
    world : CompiledScenario
        The scenario the run used (its true plant parameters).
    controller : str
        The scenario's controller name (its φ_v, φ_ω enter ε).
    """
    cfg = world.scenario.controllers[controller]
    phi_v, phi_w = float(getattr(cfg, "phi_v", 0.0)), float(getattr(cfg, "phi_w", 0.0))
    dt = float(world.scenario.timing.control_period)
    t = np.asarray(result.t)
    ev, ew = [], []
    for r in range(len(result.robots)):
        ch = {
            n: result.channel(n)[r]
            for n in ("x", "y", "theta", "v", "omega", "v_c", "omega_c", "e_v", "e_omega")
        }
        m, J, _ = mass_timeline(world, r, t, ch["x"], ch["y"])
        forces = plant.body_forces(
            ch["x"], ch["y"], ch["theta"], ch["v"], ch["omega"], m, world.robots[r].half_track, world
        )
        d_v, d_w = plant.disturbance(world, r, t)
        e_v, e_w = apriori.uncertainty(
            mass=m,
            inertia=J,
            phi_v=phi_v,
            phi_w=phi_w,
            dvc=_rate(ch["v_c"], dt),
            dwc=_rate(ch["omega_c"], dt),
            e_v=ch["e_v"],
            e_w=ch["e_omega"],
            f_v=forces.f_v,
            f_w=forces.f_w,
            g_v=forces.g_v,
            g_w=forces.g_w,
            d_v=d_v,
            d_w=d_w,
        )
        ev.append(e_v)
        ew.append(e_w)
    return np.array(ev), np.array(ew)


def _fraction(mask: np.ndarray) -> float:
    return float(mask.mean()) if mask.size else float("nan")


def sliding_metrics(result: RunResult, world: CompiledScenario) -> dict[str, Any]:
    """Sliding-mode fractions and chattering figures of one run, per robot (docs/model.md §9.8).

    Parameters
    ----------
    result : RunResult
        A run with its time series (``log=True``).
    world : CompiledScenario
        The scenario the run used.

    Returns
    -------
    dict
        ``robots``: one dict per robot with ``in_layer_v``, ``in_layer_w`` (fraction of
        samples with |s| ≤ ε), ``reaching_v``, ``reaching_w`` (fraction with
        ρ ≥ |ε_true|, over the samples where ε_true is defined; NaN where it is nowhere,
        as in a run of one sample), the same with ``_steady`` (t ≥ steady_after), ``tv_F``,
        ``tv_tau``, ``tv_tau_r``, ``tv_tau_l`` (total variation per second); the
        fractions are None for a law without a sliding variable (not an ASMC).
        ``labels``: key -> what it measures, with its unit.
    """
    cfg = world.scenario.controllers[result.controller]
    has_s = hasattr(cfg, "eps_v") and cfg.type in ("proposed_asmc", "standard_asmc")
    t = np.asarray(result.t)
    steady = t >= world.scenario.timing.steady_after - 1e-9
    tv = {
        k: total_variation_rate(result.channel(ch), result.duration) for k, (ch, _, _) in TV_CHANNELS.items()
    }
    if has_s:
        eps_true = dict(zip(("v", "w"), lumped_uncertainty(result, world, result.controller), strict=True))
        layer = {"v": float(cfg.eps_v), "w": float(cfg.eps_w)}
    robots = []
    for r, name in enumerate(result.robots):
        row: dict[str, Any] = {"name": name}
        for chn in ("v", "w"):
            for suffix, sel in (("", slice(None)), ("_steady", steady)):
                if not has_s:
                    row[f"in_layer_{chn}{suffix}"] = row[f"reaching_{chn}{suffix}"] = None
                    continue
                s = result.channel(f"s_{chn}")[r][sel]
                rho = result.channel(f"rho_{chn}")[r][sel]
                row[f"in_layer_{chn}{suffix}"] = _fraction(np.abs(s) <= layer[chn])
                eps = np.abs(eps_true[chn][r][sel])
                known = ~np.isnan(eps)
                row[f"reaching_{chn}{suffix}"] = _fraction(rho[known] >= eps[known])
        row |= {k: float(v[r]) for k, v in tv.items()}
        robots.append(row)
    labels = {
        "in_layer_v": "fraction of control samples with |s_v| <= eps_v (inside the boundary layer)",
        "in_layer_w": "fraction of control samples with |s_w| <= eps_w",
        "reaching_v": "fraction with rho_v >= |eps_v true| (reaching condition, model plant)",
        "reaching_w": "fraction with rho_w >= |eps_w true|",
    } | {
        k: f"total variation per second of the {what} ({unit})" for k, (_, what, unit) in TV_CHANNELS.items()
    }
    return {"robots": robots, "labels": labels}
