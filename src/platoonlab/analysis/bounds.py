"""Check the paper's uncertainty bounds and Lyapunov function along a logged run.

The simulator knows the true plant, so along a run it can compute the lumped
uncertainty the proposed ASMC is designed against (paper eqs. msvdot, mswdot)

    ε_v = −(d_v + m v̇_c + f_v + g_v − m φ_v e_v),
    ε_ω = −(d_ω + J ω̇_c + f_ω + g_ω − J φ_ω e_ω)

(g_v, g_ω the terrain terms the paper lacks), and compare it with the bound
structure of paper eqs. varphiv, varphiw,

    |ε_v| ≤ K*_v0 + K*_v1 |ξ_v| + K*_ω2 |ξ_ω|,   |ε_ω| ≤ K*_ω0 + K*_ω1 |ξ_ω| + K*_v2 |ξ_v|,

with TRUE constants derived for the simulated plant (see :func:`true_constants`).

Coefficients that differ from the paper, and why
------------------------------------------------
The simulated wheels run at v_r = v + ωL, v_l = v − ωL (L the half track; DESIGN.md §1),
not the paper's (2v ± ωL)/2. With f_j = μ_j N_j tanh(v_j/ε) + c_j v_j:

    f_v = Σ μ_j N_j tanh(·) + (c_r + c_l) v + (c_r − c_l) L ω
    f_ω = L [μ_r N_r tanh(·) − μ_l N_l tanh(·)] + (c_r − c_l) L v + (c_r + c_l) L² ω

hence |f_v| ≤ Σμ_jN_j + |v| Σc_j + L|ω||c_r − c_l| and
|f_ω| ≤ L Σμ_jN_j + L|v||c_r − c_l| + L²|ω| Σc_j. Therefore, versus the paper:

- K*_ω2 and the |ω_c| term of K*_v0: ``L·Δc`` instead of ``(L/2)(|c_r| + |c_l|)``
  (factor L, not L/2, and only the viscous *difference* acts: zero on uniform ground);
- K*_ω1 and the |ω_c| term of K*_ω0: ``L²·Σc`` instead of ``(L²/2)·Σc``;
- K*_v2 and the |v_c| term of K*_ω0: ``L·Δc`` instead of ``L·Σc``;
- K*_v0 and K*_ω0 gain the terrain terms ḡ_v and ḡ_ω (the paper has no terrain term).

Constants are constants of the run: Σc ≤ 2 c_max, Δc = c_max − c_min and
Σμ_jN_j ≤ μ_max m g over every surface of the arena (a robot may straddle any zone
boundary), and the signals enter through the run's own sup of |v_c|, |ω_c|, |v̇_c|,
|ω̇_c| (finite differences of the logged commands), |g_v|, |g_ω|, and the a priori
disturbance bounds d̄ = |constant| + amplitude + noise.

Lyapunov function and ultimate bound
------------------------------------
V = V_v + V_ω (paper eq. lyp) from the logged s_v, s_ω and adaptive gains with these
K*; the ultimate bound ``β = Σ α K*² / (2(ϱ − κ))``, ϱ = min(ϱ_v, ϱ_ω),
ϱ_v = min(Λ_v, α_v0, α_v1, α_ω2)/max(m/2, 1/2), ϱ_ω = min(Λ_ω, α_ω0, α_ω1, α_v2)/max(J/2, 1/2),
with the choice **κ = ϱ/2** (so β = Σ α K*² / ϱ). The paper's proof assumes the pure
sign law, continuous time and Lyapunov-consistent cross-adaptation; with
``switching = "sat"``, sample-and-hold and ``cross_adaptation = "paper"`` the
inequality V(t) ≤ max(V(0), β) is reported as an observation, not a guarantee.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.analysis import plant
from platoonlab.engine import kernel
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_dir
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import load_scenario

#: The six true constants, in the order of the proposed law's adaptive gains.
K_NAMES = ("K_v0", "K_v1", "K_w2", "K_w0", "K_w1", "K_v2")
#: Gain -> its α in the proposed ASMC config.
ALPHA_OF = {"K_v0": "alpha_v0", "K_v1": "alpha_v1", "K_w2": "alpha_w2",
            "K_w0": "alpha_w0", "K_w1": "alpha_w1", "K_v2": "alpha_v2"}  # fmt: skip

COEFFICIENT_NOTES = (
    "K*_w2 and the |omega_c| term of K*_v0: L*dc instead of the paper's (L/2)(c_r+c_l) "
    "(rim speeds are v +/- omega*L, viscous terms give (c_r-c_l)*L*omega)",
    "K*_w1 and the |omega_c| term of K*_w0: L^2*sum(c) instead of (L^2/2)*sum(c) "
    "(f_w = (f_r-f_l)L contains (c_r+c_l)*L^2*omega)",
    "K*_v2 and the |v_c| term of K*_w0: L*dc instead of L*sum(c) (f_w contains (c_r-c_l)*L*v)",
    "K*_v0 and K*_w0 add the terrain terms sup|g_v|, sup|g_w| (absent from the paper)",
)

#: Number of violating samples named per robot.
N_FIRST = 5


@dataclass
class RobotBounds:
    """The bound check of one robot under one controller.

    Time series (``eps_v`` …) are (K,) arrays over the control samples ``t``.
    """

    name: str
    holds: bool
    K_star: dict[str, float]
    sups: dict[str, float]
    eps_v: np.ndarray
    eps_w: np.ndarray
    bound_v: np.ndarray
    bound_w: np.ndarray
    gains: dict[str, np.ndarray]
    V: np.ndarray | None
    beta: float | None
    rho: float | None
    first_violations: list[dict[str, Any]] = field(default_factory=list)
    n_violations: dict[str, int] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready verdict of this robot."""
        out: dict[str, Any] = {
            "name": self.name,
            "holds": self.holds,
            "n_samples": int(self.eps_v.size),
            "n_violations": self.n_violations,
            "first_violations": self.first_violations,
            "max_ratio_v": float(np.max(np.abs(self.eps_v) / self.bound_v)),
            "max_ratio_w": float(np.max(np.abs(self.eps_w) / self.bound_w)),
            "max_abs_eps_v": float(np.max(np.abs(self.eps_v))),
            "max_abs_eps_w": float(np.max(np.abs(self.eps_w))),
            "K_star": self.K_star,
            "sups": self.sups,
            "K_hat_final": {k: float(v[-1]) for k, v in self.gains.items()},
            "K_hat_max": {k: float(np.max(v)) for k, v in self.gains.items()},
        }
        if self.V is not None:
            v0 = float(self.V[0])
            out.update(
                V0=v0, V_max=float(np.max(self.V)), V_final=float(self.V[-1]), beta=self.beta,
                rho=self.rho, kappa=None if self.rho is None else self.rho / 2,
                V_within_max_V0_beta=bool(np.all(self.V <= max(v0, self.beta) * (1 + 1e-9))),
            )  # fmt: skip
        return out


@dataclass
class ControllerBounds:
    """The bound check of every robot of one controller's run."""

    controller: str
    kind: str
    scale: float
    t: np.ndarray
    robots: list[RobotBounds]
    notes: list[str]

    @property
    def holds(self) -> bool:
        """True when |ε| ≤ bound at every sample for every robot."""
        return all(r.holds for r in self.robots)

    def summary(self) -> dict[str, Any]:
        """JSON-ready verdict of this controller."""
        return {
            "controller": self.controller, "type": self.kind, "scale": self.scale,
            "verdict": "hold" if self.holds else "violated", "notes": self.notes,
            "robots": [r.summary() for r in self.robots],
        }  # fmt: skip


# ---------------------------------------------------------------- the equations


def derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """Finite-difference time derivative along the last axis (central inside, one-sided ends)."""
    return np.gradient(np.asarray(x, dtype=float), dt, axis=-1)


def uncertainty(
    *, mass: float, inertia: float, phi_v: float, phi_w: float, dvc: np.ndarray, dwc: np.ndarray,
    e_v: np.ndarray, e_w: np.ndarray, forces: plant.BodyForces, d_v: np.ndarray, d_w: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Lumped uncertainties ε_v, ε_ω of paper eqs. msvdot and mswdot, with terrain terms.

    ``ε_v = −(d_v + m v̇_c + f_v + g_v − m φ_v e_v)``,
    ``ε_ω = −(d_ω + J ω̇_c + f_ω + g_ω − J φ_ω e_ω)``, so that ``m ṡ_v = F + ε_v`` and
    ``J ṡ_ω = τ + ε_ω`` for the plant of DESIGN.md §1.
    """
    eps_v = -(d_v + mass * dvc + forces.f_v + forces.g_v - mass * phi_v * e_v)
    eps_w = -(d_w + inertia * dwc + forces.f_w + forces.g_w - inertia * phi_w * e_w)
    return eps_v, eps_w


def true_constants(
    *, mass: float, inertia: float, half_track: float, gravity: float, phi_v: float, phi_w: float,
    mu_max: float, c_max: float, dc: float, d_bar_v: float, d_bar_w: float, sup_vc: float,
    sup_wc: float, sup_dvc: float, sup_dwc: float, sup_gv: float, sup_gw: float,
) -> dict[str, float]:  # fmt: skip
    """True constants K* of paper eqs. varphiv and varphiw, derived for this plant.

    ``K*_v0 = d̄_v + m sup|v̇_c| + μ_max m g + ḡ_v + 2c_max sup|v_c| + L Δc sup|ω_c|``,
    ``K*_v1 = m φ_v + 2 c_max``, ``K*_ω2 = L Δc``,
    ``K*_ω0 = d̄_ω + J sup|ω̇_c| + L μ_max m g + ḡ_ω + L Δc sup|v_c| + 2 L² c_max sup|ω_c|``,
    ``K*_ω1 = J φ_ω + 2 L² c_max``, ``K*_v2 = L Δc``. See the module docstring for the
    coefficients that differ from the paper's printed ones.
    """
    L = half_track
    coulomb = mu_max * mass * gravity  # Σ μ_j N_j ≤ 2 μ_max (m g / 2)
    sum_c = 2.0 * c_max
    K = {
        "K_v0": d_bar_v + mass * sup_dvc + coulomb + sup_gv + sum_c * sup_vc + L * dc * sup_wc,
        "K_v1": mass * phi_v + sum_c,
        "K_w2": L * dc,
        "K_w0": d_bar_w + inertia * sup_dwc + L * coulomb + sup_gw + L * dc * sup_vc
        + L * L * sum_c * sup_wc,
        "K_w1": inertia * phi_w + L * L * sum_c,
        "K_v2": L * dc,
    }
    return {k: float(v) for k, v in K.items()}


def bound_structure(
    K: dict[str, float], xi_v: np.ndarray, xi_w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand sides of paper eqs. varphiv and varphiw for given constants."""
    bv = K["K_v0"] + K["K_v1"] * xi_v + K["K_w2"] * xi_w
    bw = K["K_w0"] + K["K_w1"] * xi_w + K["K_v2"] * xi_v
    return bv, bw


def lyapunov(
    s_v: np.ndarray, s_w: np.ndarray, gains: dict[str, np.ndarray], K: dict[str, float],
    mass: float, inertia: float,
) -> np.ndarray:  # fmt: skip
    """Lyapunov function of paper eq. lyp, V = V_v + V_ω.

    ``V_v = ½[m s_v² + (K̂_v0 − K*_v0)² + (K̂_v1 − K*_v1)² + (K̂_ω2 − K*_ω2)²]`` and
    ``V_ω = ½[J s_ω² + (K̂_ω0 − K*_ω0)² + (K̂_ω1 − K*_ω1)² + (K̂_v2 − K*_v2)²]``.
    """
    V = 0.5 * (mass * s_v**2 + inertia * s_w**2)
    for k in K_NAMES:
        V = V + 0.5 * (gains[k] - K[k]) ** 2
    return V


def ultimate_bound(
    K: dict[str, float], cfg: Any, mass: float, inertia: float
) -> tuple[float, float, float]:
    """Ultimate bound β of the paper's stability analysis, with κ = ϱ/2.

    ``ϱ_v = min(Λ_v, α_v0, α_v1, α_ω2)/max(m/2, 1/2)``,
    ``ϱ_ω = min(Λ_ω, α_ω0, α_ω1, α_v2)/max(J/2, 1/2)``, ϱ = min(ϱ_v, ϱ_ω) and
    ``β = Σ α K*² / (2(ϱ − κ))``.

    Returns
    -------
    beta, rho, kappa : float
    """
    rho_v = min(cfg.lambda_v, cfg.alpha_v0, cfg.alpha_v1, cfg.alpha_w2) / max(mass / 2, 0.5)
    rho_w = min(cfg.lambda_w, cfg.alpha_w0, cfg.alpha_w1, cfg.alpha_v2) / max(inertia / 2, 0.5)
    rho = min(rho_v, rho_w)
    kappa = rho / 2
    total = sum(getattr(cfg, ALPHA_OF[k]) * K[k] ** 2 for k in K_NAMES)
    return total / (2 * (rho - kappa)), rho, kappa


# ---------------------------------------------------------------- along a run


def analyse(
    world: CompiledScenario, controller: str, t: np.ndarray, series: dict[str, np.ndarray],
    *, scale: float = 1.0,
) -> ControllerBounds:  # fmt: skip
    """Check the bound structure and compute V(t) for one controller's run.

    Parameters
    ----------
    world : CompiledScenario
        The run's scenario (its TRUE parameters).
    controller : str
        The scenario's controller name the run used.
    t : ndarray, shape (K,)
        Control instants.
    series : dict
        Logged channels as (R, K) arrays (``x``, ``v_c``, ``s_v``, controller states …).
    scale : float
        Multiplies every K* (``scale < 1`` makes the constants too small).
    """
    if not scale > 0:
        raise ScenarioError(f"--scale: must be > 0, got {scale:g}")
    cfg = world.scenario.controllers[controller]
    ctrl = world.controller(controller)
    kind = cfg.type
    phi_v = float(getattr(cfg, "phi_v", 0.0))
    phi_w = float(getattr(cfg, "phi_w", 0.0))
    dt = float(world.scenario.timing.control_period)
    gravity = float(world.env_p[kernel.G])
    mus, cs = plant.arena_surfaces(world)
    notes = [
        "K* are the true constants of this plant (see coefficients_vs_paper); v_dot_c and "
        "omega_dot_c are central finite differences of the logged commands.",
    ]
    sw = getattr(cfg, "switching", None)
    if kind == "proposed_asmc":
        notes.append("beta uses kappa = rho/2.")
        if sw == "sat":
            notes.append("switching = 'sat': the law is not the pure sign law the proof assumes; "
                         "V(t) <= max(V(0), beta) is an observation, not a guarantee.")  # fmt: skip
        if cfg.cross_adaptation == "paper":
            notes.append("cross_adaptation = 'paper': K_w2, K_v2 are driven as printed, which the "
                         "proof's cancellation does not cover (use 'lyapunov').")  # fmt: skip
    else:
        notes.append(f"controller type {kind!r} has no K* structure of its own: eps is checked "
                     "against the proposed structure; V and beta are not defined.")  # fmt: skip
    state_names = list(ctrl.state_names)
    robots = []
    for r, name in enumerate(world.names):
        rp = world.robots[r]
        m, J, L = rp.mass, rp.inertia, rp.half_track
        x, y, th = series["x"][r], series["y"][r], series["theta"][r]
        v, w = series["v"][r], series["omega"][r]
        vc, wc = series["v_c"][r], series["omega_c"][r]
        e_v, e_w = series["e_v"][r], series["e_omega"][r]
        dvc, dwc = derivative(vc, dt), derivative(wc, dt)
        forces = plant.body_forces(x, y, th, v, w, m, L, world)
        d_v, d_w = plant.disturbance(world, r, t)
        eps_v, eps_w = uncertainty(mass=m, inertia=J, phi_v=phi_v, phi_w=phi_w, dvc=dvc, dwc=dwc,
                                   e_v=e_v, e_w=e_w, forces=forces, d_v=d_v, d_w=d_w)  # fmt: skip
        dbv, dbw = plant.disturbance_bound(world, r)
        sups = {
            "v_c": float(np.max(np.abs(vc))), "omega_c": float(np.max(np.abs(wc))),
            "v_dot_c": float(np.max(np.abs(dvc))), "omega_dot_c": float(np.max(np.abs(dwc))),
            "g_v": float(np.max(np.abs(forces.g_v))), "g_w": float(np.max(np.abs(forces.g_w))),
            "d_v": float(dbv), "d_w": float(dbw), "mu_max": float(mus.max()), "c_max": float(cs.max()),
            "dc": float(cs.max() - cs.min()),
        }  # fmt: skip
        K = true_constants(
            mass=m, inertia=J, half_track=L, gravity=gravity, phi_v=phi_v, phi_w=phi_w,
            mu_max=sups["mu_max"], c_max=sups["c_max"], dc=sups["dc"], d_bar_v=dbv, d_bar_w=dbw,
            sup_vc=sups["v_c"], sup_wc=sups["omega_c"], sup_dvc=sups["v_dot_c"],
            sup_dwc=sups["omega_dot_c"], sup_gv=sups["g_v"], sup_gw=sups["g_w"],
        )  # fmt: skip
        K = {k: scale * val for k, val in K.items()}
        # ξ at the sample: e and the integral the law used at t_k (the kernel logs the
        # controller state before the law updates it).
        iv, iw = series[state_names[0]][r], series[state_names[1]][r]
        xi_v, xi_w = np.hypot(e_v, iv), np.hypot(e_w, iw)
        bv, bw = bound_structure(K, xi_v, xi_w)
        gains = {nm: series[nm][r] for j, nm in enumerate(state_names) if j in ctrl.adaptive}
        V = beta = rho = None
        if kind == "proposed_asmc":
            V = lyapunov(series["s_v"][r], series["s_w"][r], gains, K, m, J)
            beta, rho, _ = ultimate_bound(K, cfg, m, J)
        tol = 1e-9
        bad_v = np.abs(eps_v) > bv * (1 + tol) + tol
        bad_w = np.abs(eps_w) > bw * (1 + tol) + tol
        first: list[dict[str, Any]] = []
        for k in np.flatnonzero(bad_v | bad_w)[:N_FIRST]:
            for ch, bad, e, b in (("v", bad_v, eps_v, bv), ("omega", bad_w, eps_w, bw)):
                if bad[k]:
                    first.append({"robot": name, "channel": ch, "sample": int(k), "t": float(t[k]),
                                  "eps": float(e[k]), "bound": float(b[k])})  # fmt: skip
        robots.append(RobotBounds(
            name=name, holds=not (bad_v.any() or bad_w.any()), K_star=K, sups=sups,
            eps_v=eps_v, eps_w=eps_w, bound_v=bv, bound_w=bw, gains=gains, V=V, beta=beta, rho=rho,
            first_violations=first, n_violations={"v": int(bad_v.sum()), "omega": int(bad_w.sum())},
        ))  # fmt: skip
    return ControllerBounds(controller, kind, scale, np.asarray(t, float), robots, notes)


def series_from_result(result: Any) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t, channels as (R, K) arrays) of an in-memory :class:`RunResult`."""
    names = list(kernel.CHANNELS[: kernel.CH["z0"]]) + list(result.state_names)
    return np.asarray(result.t), {n: result.channel(n) for n in names}


def load_run(run_dir: Path) -> tuple[CompiledScenario, pd.DataFrame]:
    """The scenario (recompiled from RUN_DIR/scenario.toml) and the time series of a run folder."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} is not a folder")
    for f in ("scenario.toml", "timeseries.parquet"):
        if not (run_dir / f).is_file():
            raise ScenarioError(f"RUN_DIR: {str(run_dir / f)!r} is missing (not a run folder?)")
    scenario, base = load_scenario(run_dir / "scenario.toml")
    world = compile_scenario(scenario, base)
    return world, pd.read_parquet(run_dir / "timeseries.parquet")


def series_from_frame(
    frame: pd.DataFrame, world: CompiledScenario, controller: str
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t, channels as (R, K) arrays in the world's robot order) of one controller's rows."""
    sub = frame[frame["controller"] == controller]
    if sub.empty:
        have = ", ".join(map(str, frame["controller"].unique()))
        raise ScenarioError(f"--controller: {controller!r} is not in this run; run controllers: {have}")
    order = {n: i for i, n in enumerate(world.names)}
    sub = sub.assign(_r=sub["robot"].map(order)).sort_values(["_r", "t"], kind="stable")
    R = len(world.names)
    K = len(sub) // R
    t = sub["t"].to_numpy()[:K]
    skip = {"controller", "robot", "t", "_r"}
    series = {c: sub[c].to_numpy(dtype=float).reshape(R, K) for c in sub.columns
              if c not in skip and pd.api.types.is_numeric_dtype(sub[c])}  # fmt: skip
    return t, series


def check_run(
    run_dir: Path, controllers: list[str] | None = None, *, scale: float = 1.0
) -> tuple[CompiledScenario, list[ControllerBounds]]:
    """Check the bounds of every (or the named) controller of a run folder."""
    world, frame = load_run(run_dir)
    names = controllers or [str(c) for c in frame["controller"].unique()]
    out = []
    for c in names:
        if c not in world.scenario.controllers:
            raise ScenarioError(
                f"--controller: {c!r} is not in the run's scenario; controllers: "
                f"{', '.join(world.scenario.controllers)}"
            )
        t, series = series_from_frame(frame, world, c)
        out.append(analyse(world, c, t, series, scale=scale))
    return world, out


# ---------------------------------------------------------------- outputs


def _plots(cb: ControllerBounds, folder: Path) -> list[str]:
    from matplotlib.figure import Figure

    files = []
    R = len(cb.robots)
    fig = Figure(figsize=(4.2 * R, 5.5), layout="constrained")
    axes = fig.subplots(2, R, squeeze=False)
    for j, rb in enumerate(cb.robots):
        for i, (e, b, lab) in enumerate(((rb.eps_v, rb.bound_v, "ε_v (N)"),
                                         (rb.eps_w, rb.bound_w, "ε_ω (N·m)"))):  # fmt: skip
            ax = axes[i, j]
            ax.plot(cb.t, np.abs(e), lw=0.7, label="|ε|")
            ax.plot(cb.t, b, lw=0.9, color="C3", label="bound (varphi)")
            ax.set_title(f"{rb.name}: {lab}", fontsize=9)
            ax.set_xlabel("t (s)")
            ax.legend(fontsize=7)
    fig.suptitle(f"{cb.controller}: uncertainty vs bound structure (K* × {cb.scale:g})", fontsize=10)
    files.append(f"{cb.controller}_uncertainty.png")
    fig.savefig(folder / files[-1], dpi=110)

    names = list(cb.robots[0].gains)
    if names:
        cols = min(3, len(names))
        rows = int(np.ceil(len(names) / cols))
        fig = Figure(figsize=(4.2 * cols, 3.0 * rows), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        for a, nm in zip(axes, names, strict=False):
            for j, rb in enumerate(cb.robots):
                a.plot(cb.t, rb.gains[nm], lw=0.8, color=f"C{j}", label=f"K̂ {rb.name}")
                if nm in rb.K_star:
                    a.axhline(rb.K_star[nm], color=f"C{j}", ls="--", lw=0.8)
            a.set_title(f"{nm} (dashed: K*)" if nm in cb.robots[0].K_star else nm, fontsize=9)
            a.set_xlabel("t (s)")
            a.set_yscale("symlog", linthresh=1e-3)
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{cb.controller}: adaptive estimates vs true constants", fontsize=10)
        files.append(f"{cb.controller}_gains.png")
        fig.savefig(folder / files[-1], dpi=110)

    if cb.robots[0].V is not None:
        fig = Figure(figsize=(7, 4), layout="constrained")
        ax = fig.subplots()
        for j, rb in enumerate(cb.robots):
            ax.plot(cb.t, rb.V, lw=0.8, color=f"C{j}", label=f"V {rb.name}")
            ax.axhline(max(float(rb.V[0]), rb.beta or 0.0), color=f"C{j}", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_title(f"{cb.controller}: Lyapunov function V(t) (dashed: max(V(0), β), κ = ϱ/2)",
                     fontsize=9)  # fmt: skip
        ax.legend(fontsize=7)
        files.append(f"{cb.controller}_lyapunov.png")
        fig.savefig(folder / files[-1], dpi=110)
    return files


def write_bounds(
    run_dir: Path, results: list[ControllerBounds], *, plots: bool = True
) -> Path:
    """Write RUN_DIR/bounds/ (bounds.json, PNG plots and report.html) atomically."""
    target = Path(run_dir) / "bounds"
    with atomic_dir(target) as tmp:
        figures: list[str] = []
        if plots:
            for cb in results:
                figures += _plots(cb, tmp)
        doc = {
            "run_dir": str(run_dir),
            "holds": all(cb.holds for cb in results),
            "scale": results[0].scale if results else 1.0,
            "kappa": "kappa = rho/2",
            "coefficients_vs_paper": list(COEFFICIENT_NOTES),
            "controllers": {cb.controller: cb.summary() for cb in results},
            "figures": figures,
        }
        (tmp / "bounds.json").write_text(json.dumps(doc, indent=2, allow_nan=True))
        from platoonlab.report.analysis_pages import write_bounds_page

        write_bounds_page(tmp, bounds_frame(results), doc, figures)
    return target


def bounds_frame(results: list[ControllerBounds]) -> pd.DataFrame:
    """One row per controller and robot: the verdict table the CLI prints (max ratios)."""
    rows = []
    for cb in results:
        for rb in cb.robots:
            s = rb.summary()
            rows.append({
                "controller": cb.controller, "robot": rb.name,
                "|ε_v|/bound": s["max_ratio_v"], "|ε_ω|/bound": s["max_ratio_w"],
                "violations": s["n_violations"]["v"] + s["n_violations"]["omega"],
                "V(0)": s.get("V0", float("nan")), "max V": s.get("V_max", float("nan")),
                "β": float("nan") if s.get("beta") is None else s["beta"],
                "verdict": "hold" if rb.holds else "violated",
            })  # fmt: skip
    return pd.DataFrame(rows)


__all__ = [
    "COEFFICIENT_NOTES", "ControllerBounds", "K_NAMES", "RobotBounds", "analyse", "bound_structure",
    "bounds_frame", "check_run", "derivative", "load_run", "lyapunov", "series_from_frame",
    "series_from_result", "true_constants", "ultimate_bound", "uncertainty", "write_bounds",
]
