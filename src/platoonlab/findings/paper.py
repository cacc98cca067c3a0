"""The paper's experiment: its claims over an ensemble, Tables I and II, and the bound check.

- :func:`paper` runs ``platoonlab paper --ensemble 32`` through
  :func:`platoonlab.pipeline.run_experiment`: the claims as paired verdicts with
  confidence intervals (docs/model.md §12.4), the nominal run's Tables I and II whole and
  steady beside the paper's columns (§9.2, §11), per zone and bump (§9.5), sliding-mode
  fractions and chattering (§9.7, §9.8), and where in time the errors fall;
- :func:`paper_target` the same scenario in ``predecessor_target`` mode (§8.4);
- :func:`bounds` ``check-bounds`` on the paper's runs and on two runs outside the
  declared set (docs/bounds.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.analysis.bounds import analyse, series_from_result
from platoonlab.analysis.bounds_results import ControllerCheck
from platoonlab.engine.outcome import run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.findings.context import Context, clean, divergence, source
from platoonlab.metrics import summarize
from platoonlab.pipeline import run_experiment
from platoonlab.report.tables import PAPER_TABLE1, PAPER_TABLE2


def _records(df: Any) -> list[dict[str, Any]]:
    return clean(df.to_dict(orient="records"))


def _claim(c: dict[str, Any]) -> dict[str, Any]:
    keep = ("mean", "low", "high", "half_width")
    return {
        "claim": c["claim"],
        "text": c["text"],
        "window": c["window"],
        "unit": c["unit"],
        "n": c["n"],
        "verdict": c["verdict"],
        "note": c["note"],
        "ratio": c["ratio"],
        **{w: {k: c[w][k] for k in keep} for w in ("standard", "proposed", "difference")},
    }


def _timing(res: RunResult) -> list[dict[str, Any]]:
    """Per robot: the largest position error and its time, and how early the leader's e_y² falls.

    ``share_ey2_first_1s`` and ``share_ey2_first_5s``: the fraction of the run's
    Σ e_y² (docs/model.md §9.3) from the samples t < 1 s and t < 5 s.
    """
    t = np.asarray(res.t)
    ex = res.channel("x_ref") - res.channel("x")
    ey = res.channel("y_ref") - res.channel("y")
    pos = np.hypot(ex, ey)
    out = []
    for i, name in enumerate(res.robots):
        k = int(np.argmax(pos[i]))
        total = float(np.sum(ey[i] ** 2))
        out.append(
            {
                "name": name,
                "max_pos": float(pos[i, k]),
                "t_max_pos": float(t[k]),
                "share_ey2_first_1s": float(np.sum(ey[i, t < 1.0] ** 2) / total),
                "share_ey2_first_5s": float(np.sum(ey[i, t < 5.0] ** 2) / total),
            }
        )
    return out


def _regions(df: Any) -> dict[str, dict[str, dict[str, float]]]:
    """``zones_summary`` / ``bumps_summary`` as controller -> region -> rms_x, rms_y, rms_gap."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for _, row in df.iterrows():
        for col in df.columns:
            if " " in col and col.split(" ")[0].startswith("rms"):
                metric, ctrl = col.split(" ", 1)
                out.setdefault(ctrl, {}).setdefault(row["region"], {})[metric] = float(row[col])
    return clean(out)


def _facts(world: Any) -> dict[str, Any]:
    """The scenario's inputs the findings' sentences name (docs/model.md §11)."""
    sc = world.scenario
    return {
        "speed_mps": sc.platoon.speed,
        "control_period_s": sc.timing.control_period,
        "zones_mu": {z.name: z.mu for z in sc.arena.zones},
        "default_mu": sc.arena.default.mu,
        "bump_height_m": max((b.height for b in sc.arena.bumps), default=None),
        "bump_window_m": sc.arena.bump_window,
    }


def paper(ctx: Context) -> dict[str, Any]:
    """``platoonlab paper --ensemble N``: claims, Tables I and II, regions, sliding, chattering.

    The nominal runs (replica 0, the scenario itself) stay in ``ctx.shared["paper"]`` for
    :func:`bounds` and the engine comparison.

    Parameters
    ----------
    ctx : Context
        The findings run (quick mode: 6 s, 4 replicas).
    """
    world = ctx.world("paper")
    n = ctx.ensemble
    ctx.say(f"paper: both controllers and an ensemble of {n} replicas (embedded)")
    exp = run_experiment(world, ensemble=n, progress=lambda c: ctx.say(f"paper: running {c}"), detail=ctx.say)
    ctx.shared["paper"] = exp
    m = exp.metrics
    ens = m["ensemble"]
    sec = source(
        f"platoonlab paper --ensemble {n}",
        "paper",
        duration_s=world.scenario.timing.duration,
        steady_after_s=world.scenario.timing.steady_after,
    )
    sec.update(
        {
            "runs": m["runs"],
            "ensemble": {
                "size": ens["size"],
                "start_offset_m": ens["start_offset"],
                "confidence": ens["confidence"],
                "diverged": {c: r["diverged"] for c, r in ens["runs"].items()},
            },
            "claims": [_claim(c) for c in m["claims"]],
            "sensitivity": {
                c: {"max_relative_change": s["max_relative_change"], "sensitive": s["sensitive"]}
                for c, s in m["sensitivity"].items()
            },
            "table1": _records(exp.tables["table1_tracking"]),
            "table2": _records(exp.tables["table2_gap"]),
            "zones": _regions(exp.tables["zones_summary"]),
            "bumps": _regions(exp.tables["bumps_summary"]),
            "robots": {c: s["robots"] for c, s in m["controllers"].items()},
            "sliding": {c: s["sliding"]["robots"] for c, s in m["controllers"].items()},
            "timing": {c: _timing(r) for c, r in exp.results.items()},
            "eps": {
                c: {"eps_v": getattr(cfg, "eps_v", None), "eps_w": getattr(cfg, "eps_w", None)}
                for c, cfg in world.scenario.controllers.items()
            },
            "facts": _facts(world),
            # The paper's own numbers (Gazebo), also when the tables leave them out (a cut run).
            "paper_ref": {
                "table1": {f"{r}.{a}": list(v) for (r, a), v in PAPER_TABLE1.items()},
                "table2": {k: list(v) for k, v in PAPER_TABLE2.items()},
            },
        }
    )
    return clean(sec)


def paper_target(ctx: Context) -> dict[str, Any]:
    """``platoonlab run paper-target``: the RMS gap error of each pair (docs/model.md §8.4).

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    world = ctx.world("paper-target")
    sec = source("platoonlab run paper-target", "paper-target", duration_s=world.scenario.timing.duration)
    sec["controllers"] = {}
    for c in world.scenario.controllers:
        ctx.say(f"paper-target: running {c}")
        res, err = run_keeping_divergence(world, world.controller(c))
        s = summarize(res)
        sec["controllers"][c] = {
            **divergence(err),
            "pairs": [{"name": p["name"], "rms_gap": p["rms_gap"]} for p in s["pairs"]],
        }
    return clean(sec)


def _check(cc: ControllerCheck) -> dict[str, Any]:
    """The figures of one controller's bound check that the findings quote."""
    first = cc.first_violation()
    worst = {}
    for ch in ("force", "torque"):
        rc = max(cc.robots, key=lambda r: r.channels[ch].ratio)
        worst[ch] = {"ratio": rc.channels[ch].ratio, "robot": rc.name, "t_s": rc.channels[ch].t_worst}
    out: dict[str, Any] = {
        "type": cc.kind,
        "holds": cc.holds,
        "worst": worst,
        "first_violation": None
        if first is None
        else {"robot": first.robot, "t_s": first.t, "hypothesis": first.hypothesis, "line": first.line()},
    }
    lead = cc.robots[0]
    out["leader"] = {
        "K_star": lead.apriori.K,
        "K_v0_terms": lead.apriori.terms["K_v0"],
        "K_hat_max": {k: float(np.max(v)) for k, v in lead.gains.items()},
    }
    # The largest adaptive gain any robot reached, against its K*.
    out["K_hat_max"] = {k: max(float(np.max(r.gains[k])) for r in cc.robots) for k in lead.gains}
    if lead.V is not None:
        out["lyapunov"] = [
            {
                "robot": r.name,
                "V0": float(r.V[0]),
                "V_final": float(r.V[-1]),
                "V_max": float(np.max(r.V)),
                "beta": r.beta,
                "rho": r.rho,
                "rho_printed": r.printed.get("rho"),
                "dissipation_fails_printed": r.printed.get("dissipation_fails"),
            }
            for r in cc.robots
            if r.V is not None
        ]
    return out


def _checks(
    world: Any, results: dict[str, RunResult], errors: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The bound check of each controller's run, with how the run ended."""
    errors = errors or {}
    return {
        c: {**divergence(errors.get(c)), **_check(analyse(world, c, *series_from_result(r)))}
        for c, r in results.items()
    }


#: Runs outside the paper's declared set: (key, built-in, overrides, what changes).
OUTSIDE = (
    ("q3_mu", "paper", {"arena.zones.Q3.mu": 0.3}, "μ = 0.3 in Q3"),
    ("payload", "payload-start", {}, "+0.5 kg on every robot from t = 0"),
)


def bounds(ctx: Context) -> dict[str, Any]:
    """``check-bounds`` on the paper's runs and on runs outside its declared set (docs/bounds.md).

    Parameters
    ----------
    ctx : Context
        The findings run; uses the paper's nominal runs of :func:`paper` when it ran.
    """
    exp = ctx.shared.get("paper")
    world = exp.world if exp is not None else ctx.world("paper")
    if exp is not None:
        results = exp.results
    else:
        results = {
            c: run_keeping_divergence(world, world.controller(c))[0] for c in world.scenario.controllers
        }
    ctx.say("check-bounds: paper")
    sec = source(
        "platoonlab paper --out results/paper && platoonlab check-bounds results/paper",
        "paper",
        duration_s=world.scenario.timing.duration,
    )
    sec["paper"] = _checks(world, results)
    for key, name, ov, what in OUTSIDE:
        ctx.say(f"check-bounds: {name} with {what}")
        w = ctx.world(name, ov)
        runs = {c: run_keeping_divergence(w, w.controller(c)) for c in w.scenario.controllers}
        sec[key] = {
            **source(f"platoonlab run {name} --out R && platoonlab check-bounds R", name, ov),
            "what": what,
            "checks": _checks(w, {c: r for c, (r, _) in runs.items()}, {c: e for c, (_, e) in runs.items()}),
        }
    return clean(sec)
