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
from platoonlab.analysis.bounds_hypotheses import Finding, declared_set
from platoonlab.analysis.bounds_plots import write_bounds_figures
from platoonlab.analysis.bounds_results import ControllerCheck, RobotCheck
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_dir, is_platoonlab_output
from platoonlab.scenario.compile import CompiledScenario


def _finding(f: Finding) -> dict[str, Any]:
    return {
        "robot": f.robot,
        "channels": list(f.channels),
        "t": f.t,
        "hypothesis": f.hypothesis,
        "text": f.text,
        "line": f.line(),
    }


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
        "hypotheses": {
            h.name: {
                "channels": list(h.channels),
                "observed": list(h.observed),
                "allowed": list(h.allowed),
                "holds": h.holds,
                "t_first": h.t_first,
            }
            for h in rc.hypotheses
        },
        "channels": {
            ch: {
                "worst_ratio": c.ratio,
                "t_worst": c.t_worst,
                "max_abs_eps": float(np.max(np.abs(c.eps))),
                "K_star": {k: rc.apriori.K[k] for k in CHANNEL_K[ch]},
            }
            for ch, c in rc.channels.items()
        },
        "K_hat_final": {k: float(v[-1]) for k, v in rc.gains.items()},
        "K_hat_max": {k: float(np.max(v)) for k, v in rc.gains.items()},
        "findings": [_finding(f) for f in rc.findings],
    }
    if rc.V is not None:
        level = max(float(rc.V[0]), float(rc.beta or 0.0))
        out["lyapunov"] = {
            "V0": float(rc.V[0]),
            "V_max": float(np.max(rc.V)),
            "V_final": float(rc.V[-1]),
            "beta": rc.beta,
            "rho": rc.rho,
            "kappa": None if rc.rho is None else rc.rho / 2,
            "worst_ratio_V_over_max_V0_beta": float(np.max(rc.V) / level),
            "dissipation_slack_min": rc.dissipation_slack,
            "as_printed_in_paper": rc.printed,
        }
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
        "controller": cc.controller,
        "type": cc.kind,
        "verdict": "hold" if cc.holds else "violated",
        "first_violation": None if first is None else _finding(first),
        "scenario_findings": [_finding(f) for f in cc.findings],
        "notes": cc.notes,
        "robots": [robot_summary(r) for r in cc.robots],
    }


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
                lyap = (
                    float(np.max(rc.V)) / max(float(rc.V[0]), rc.beta or 0.0)
                    if rc.V is not None
                    else float("nan")
                )
                mine = [f for f in rc.findings if ch in f.channels or "Lyapunov function" in f.channels]
                rows.append(
                    {
                        "ctrl": cc.controller,
                        "robot": rc.name,
                        "channel": ch,
                        "in set": "yes" if all(h.holds for h in hyp) else "NO",
                        "|ε|/bound": c.ratio,
                        "t (s)": c.t_worst,
                        "V/max(V0,β)": lyap,
                        "verdict": "hold" if not (mine or cc.findings) else "violated",
                    }
                )
    return pd.DataFrame(rows)


def bounds_target(run_dir: Path, out: Path | None = None) -> Path:
    """The folder ``check-bounds`` writes: ``out``, or RUN_DIR/bounds when None.

    Parameters
    ----------
    run_dir : Path
        The run folder checked.
    out : Path, optional
        The ``--out`` folder. ScenarioError (one line) when it is the run folder or
        holds it (replacing it would delete the run), when it or a parent is a file, or
        when it is a non-empty folder platoonlab did not write (never replaced).

    Returns
    -------
    Path
        The absolute target folder.
    """
    run = Path(run_dir).resolve()
    if out is None:
        return run / "bounds"
    target = Path(out).resolve()
    if target == run or target in run.parents:
        raise ScenarioError(
            f"--out: {str(out)!r} is or holds the run folder being checked; choose another folder"
        )
    found = next(p for p in [target, *target.parents] if p.exists())
    if Path(out).is_symlink() or not found.is_dir():
        raise ScenarioError(f"--out: {str(found)!r} exists and is not a folder; choose another path")
    if target.is_dir() and not is_platoonlab_output(target) and any(target.iterdir()):
        raise ScenarioError(
            f"--out: {str(out)!r} exists and was not written by platoonlab; choose another folder"
        )
    return target


def write_bounds(
    run_dir: Path,
    world: CompiledScenario,
    results: list[ControllerCheck],
    *,
    plots: bool = True,
    out: Path | None = None,
) -> Path:
    """Write bounds.json, the PNG figures and report.html into one folder, atomically.

    The folder (:func:`bounds_target`) is RUN_DIR/bounds/ or ``out``; it is complete or
    absent, replaced only when platoonlab wrote it (:func:`platoonlab.io.atomic_dir`).
    The figures, per controller: ``*_uncertainty.png`` (|ε| and its a-priori bound),
    ``*_gains.png`` (K̂(t) against K*, for a law with adaptive gains) and
    ``*_lyapunov.png`` (V(t) against β, proposed ASMC only).

    Parameters
    ----------
    run_dir : Path
        The run folder checked.
    world : CompiledScenario
        The run's scenario (its declared uncertainty set goes into ``bounds.json``).
    results : list of ControllerCheck
        The checks to write, from :func:`platoonlab.analysis.bounds.check_run`.
    plots : bool, optional
        Draw the PNG figures (default True); False writes only ``bounds.json`` and
        the page.
    out : Path, optional
        Write there instead of RUN_DIR/bounds/ (``check-bounds --out``).

    Returns
    -------
    Path
        The folder written.
    """
    target = bounds_target(run_dir, out)
    with atomic_dir(target, kind="bounds") as tmp:
        figures: list[str] = []
        if plots:
            for cc in results:
                figures += write_bounds_figures(cc, tmp)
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


__all__ = ["bounds_frame", "bounds_target", "controller_summary", "robot_summary", "write_bounds"]
