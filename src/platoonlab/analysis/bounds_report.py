"""What ``check-bounds`` writes: bounds.json, the verdict table and the figures.

Reads the results of :mod:`platoonlab.analysis.bounds`; docs/bounds.md explains them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.analysis.apriori import CHANNEL_K
from platoonlab.analysis.bounds import ControllerCheck, RobotCheck
from platoonlab.analysis.bounds_hypotheses import Finding, declared_set
from platoonlab.io import atomic_dir
from platoonlab.scenario.compile import CompiledScenario


def _finding(f: Finding) -> dict[str, Any]:
    return {"robot": f.robot, "channels": list(f.channels), "t": f.t, "hypothesis": f.hypothesis,
            "text": f.text, "line": f.line()}  # fmt: skip


def robot_summary(rc: RobotCheck) -> dict[str, Any]:
    """JSON-ready check of one robot: hypotheses, per-channel ratios, V against β.

    Parameters
    ----------
    rc : RobotCheck
        The robot's check, from :func:`platoonlab.analysis.bounds.analyse`.

    Returns
    -------
    dict
        ``name``, ``holds``, ``a_priori`` (K*, terms, command and path bounds),
        ``hypotheses``, ``channels`` (worst ratio, its time, max |ε|, the channel's K*),
        the final and largest K̂, ``findings`` and, for the proposed ASMC, ``lyapunov``
        (V(0), max V, β, ϱ, κ, the dissipation slack and the paper's printed ϱ and β).
    """
    out: dict[str, Any] = {
        "name": rc.name,
        "holds": not rc.findings,
        "a_priori": rc.apriori.summary(),
        "hypotheses": {h.name: {"channels": list(h.channels), "observed": list(h.observed),
                                "allowed": list(h.allowed), "holds": h.holds, "t_first": h.t_first}
                       for h in rc.hypotheses},
        "channels": {ch: {"worst_ratio": c.ratio, "t_worst": c.t_worst,
                          "max_abs_eps": float(np.max(np.abs(c.eps))),
                          "K_star": {k: rc.apriori.K[k] for k in CHANNEL_K[ch]}}
                     for ch, c in rc.channels.items()},
        "K_hat_final": {k: float(v[-1]) for k, v in rc.gains.items()},
        "K_hat_max": {k: float(np.max(v)) for k, v in rc.gains.items()},
        "findings": [_finding(f) for f in rc.findings],
    }  # fmt: skip
    if rc.V is not None:
        level = max(float(rc.V[0]), float(rc.beta or 0.0))
        out["lyapunov"] = {
            "V0": float(rc.V[0]), "V_max": float(np.max(rc.V)), "V_final": float(rc.V[-1]),
            "beta": rc.beta, "rho": rc.rho, "kappa": None if rc.rho is None else rc.rho / 2,
            "worst_ratio_V_over_max_V0_beta": float(np.max(rc.V) / level),
            "dissipation_slack_min": rc.dissipation_slack, "as_printed_in_paper": rc.printed,
        }  # fmt: skip
    return out


def controller_summary(cc: ControllerCheck) -> dict[str, Any]:
    """JSON-ready verdict of one controller.

    Parameters
    ----------
    cc : ControllerCheck
        The controller's check, from :func:`platoonlab.analysis.bounds.analyse`.

    Returns
    -------
    dict
        ``controller``, ``type``, ``verdict`` (``"hold"`` or ``"violated"``), the
        ``first_violation``, the ``scenario_findings``, the ``notes`` and one
        :func:`robot_summary` per robot.
    """
    first = cc.first_violation()
    return {
        "controller": cc.controller, "type": cc.kind, "verdict": "hold" if cc.holds else "violated",
        "first_violation": None if first is None else _finding(first),
        "scenario_findings": [_finding(f) for f in cc.findings], "notes": cc.notes,
        "robots": [robot_summary(r) for r in cc.robots],
    }  # fmt: skip


def bounds_frame(results: list[ControllerCheck]) -> pd.DataFrame:
    """One row per controller, robot and channel: the verdict table the command prints.

    Parameters
    ----------
    results : list of ControllerCheck
        The checks of a run's controllers.

    Returns
    -------
    pandas.DataFrame
        Columns ``ctrl``, ``robot``, ``channel``, ``in set`` (``"yes"`` when every
        hypothesis of the channel held), ``|ε|/bound`` (worst ratio), ``t (s)`` (its
        time), ``V/max(V0,β)`` (NaN for a law other than the proposed ASMC) and
        ``verdict`` (``"hold"`` or ``"violated"``).
    """
    rows = []
    for cc in results:
        for rc in cc.robots:
            for ch, c in rc.channels.items():
                hyp = [h for h in rc.hypotheses if ch in h.channels]
                lyap = (float(np.max(rc.V)) / max(float(rc.V[0]), rc.beta or 0.0)
                        if rc.V is not None else float("nan"))  # fmt: skip
                mine = [f for f in rc.findings if ch in f.channels or "Lyapunov function" in f.channels]
                rows.append({
                    "ctrl": cc.controller, "robot": rc.name, "channel": ch,
                    "in set": "yes" if all(h.holds for h in hyp) else "NO",
                    "|ε|/bound": c.ratio, "t (s)": c.t_worst, "V/max(V0,β)": lyap,
                    "verdict": "hold" if not (mine or cc.findings) else "violated",
                })  # fmt: skip
    return pd.DataFrame(rows)


def _plots(cc: ControllerCheck, folder: Path) -> list[str]:
    from matplotlib.figure import Figure

    files = []
    R = len(cc.robots)
    fig = Figure(figsize=(4.2 * R, 5.5), layout="constrained")
    axes = fig.subplots(2, R, squeeze=False)
    for j, rc in enumerate(cc.robots):
        for i, (ch, lab) in enumerate((("force", "ε_v (N)"), ("torque", "ε_ω (N·m)"))):
            c = rc.channels[ch]
            ax = axes[i, j]
            ax.plot(cc.t, np.abs(c.eps), lw=0.7, label="|ε| (true plant)")
            ax.plot(cc.t, c.bound, lw=0.9, color="C3", label="a-priori bound")
            ax.set_yscale("log")
            ax.set_title(f"{rc.name}: {lab}, worst ratio {c.ratio:.3g}", fontsize=9)
            ax.set_xlabel("t (s)")
            ax.legend(fontsize=7)
    fig.suptitle(f"{cc.controller}: uncertainty vs its a-priori bound", fontsize=10)
    files.append(f"{cc.controller}_uncertainty.png")
    fig.savefig(folder / files[-1], dpi=110)

    names = list(cc.robots[0].gains)
    if names:
        cols = min(3, len(names))
        rows = int(np.ceil(len(names) / cols))
        fig = Figure(figsize=(4.2 * cols, 3.0 * rows), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        for a, nm in zip(axes, names, strict=False):
            for j, rc in enumerate(cc.robots):
                a.plot(cc.t, rc.gains[nm], lw=0.8, color=f"C{j}", label=f"K̂ {rc.name}")
                if nm in rc.apriori.K:
                    a.axhline(rc.apriori.K[nm], color=f"C{j}", ls="--", lw=0.8)
            a.set_title(f"{nm} (dashed: a-priori K*)" if nm in cc.robots[0].apriori.K else nm, fontsize=9)
            a.set_xlabel("t (s)")
            a.set_yscale("symlog", linthresh=1e-3)
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{cc.controller}: adaptive gains K̂(t) vs the a-priori K*", fontsize=10)
        files.append(f"{cc.controller}_gains.png")
        fig.savefig(folder / files[-1], dpi=110)

    if cc.robots[0].V is not None:
        fig = Figure(figsize=(7, 4), layout="constrained")
        ax = fig.subplots()
        for j, rc in enumerate(cc.robots):
            ax.plot(cc.t, rc.V, lw=0.8, color=f"C{j}", label=f"V {rc.name}")
            ax.axhline(rc.beta or 0.0, color=f"C{j}", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_title(f"{cc.controller}: Lyapunov function V(t) (dashed: a-priori β, κ = ϱ/2)", fontsize=9)
        ax.legend(fontsize=7)
        files.append(f"{cc.controller}_lyapunov.png")
        fig.savefig(folder / files[-1], dpi=110)
    return files


def write_bounds(
    run_dir: Path, world: CompiledScenario, results: list[ControllerCheck], *, plots: bool = True
) -> Path:
    """Write RUN_DIR/bounds/ (bounds.json, PNG figures and report.html) atomically.

    The figures, per controller: ``*_uncertainty.png`` (|ε| and its a-priori bound),
    ``*_gains.png`` (K̂(t) against K*, for a law with adaptive gains) and
    ``*_lyapunov.png`` (V(t) against β, proposed ASMC only).

    Parameters
    ----------
    run_dir : Path
        The run folder; ``bounds/`` in it is replaced as a whole once all is written.
    world : CompiledScenario
        The run's scenario (its declared uncertainty set goes into ``bounds.json``).
    results : list of ControllerCheck
        The checks to write, from :func:`platoonlab.analysis.bounds.check_run`.
    plots : bool, optional
        Draw the PNG figures (default True); False writes only ``bounds.json`` and
        the page.

    Returns
    -------
    Path
        ``run_dir / "bounds"``.
    """
    target = Path(run_dir) / "bounds"
    with atomic_dir(target) as tmp:
        figures: list[str] = []
        if plots:
            for cc in results:
                figures += _plots(cc, tmp)
        u = declared_set(world)
        doc = {
            "run_dir": str(run_dir),
            "holds": all(cc.holds for cc in results),
            "uncertainty_set": u.model_dump(mode="json"),
            "uncertainty_declared": world.scenario.uncertainty is not None,
            "derivation": "docs/bounds.md",
            "controllers": {cc.controller: controller_summary(cc) for cc in results},
            "figures": figures,
        }
        (tmp / "bounds.json").write_text(json.dumps(doc, indent=2, allow_nan=True))
        from platoonlab.report.analysis_pages import write_bounds_page

        write_bounds_page(tmp, bounds_frame(results), doc, figures)
    return target


__all__ = ["bounds_frame", "controller_summary", "robot_summary", "write_bounds"]
