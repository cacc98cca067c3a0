"""The README's sweeps, run in this process (docs/architecture.md: sweeps).

- :func:`q3_payload`: ``examples/sweep_q3_payload.toml``, μ of Q3 × payload × controller:
  how many runs of each law diverged and where, and the proposed/standard ratios of the
  RMS tracking and gap errors where both laws complete;
- :func:`magnitude`: ``examples/sweep_magnitude.toml``, control period × odometry noise ×
  payload: does any of them bring the leader near the paper's errors?
- :func:`magnitude_engines`: ``examples/sweep_magnitude_engines.toml`` on the embedded,
  MuJoCo and DART engines, actuator delay × sensing rate (docs/model.md §5.5–§5.6,
  §10.5–§10.6): which of engine, delay and rate move the leader toward those errors?

The runs go through :func:`platoonlab.sweep.expand` and
:func:`platoonlab.sweep.execute_batch`, the functions ``platoonlab sweep`` calls, without
a results folder. Metrics are those of the sweep rows (docs/model.md §9.1):
``mean_rms_pos`` is the mean over robots of √(rms_x² + rms_y²).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.engine import get_engine
from platoonlab.errors import MissingExtra, ScenarioError
from platoonlab.findings.context import QUICK_DURATION, Context, clean, source
from platoonlab.report.tables import PAPER_COLUMNS, PAPER_TABLE1
from platoonlab.sweep import execute_batch, expand, make_batches, read_sweep

#: The example sweeps, relative to the repository root.
EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
#: Columns of a sweep row the findings keep.
KEEP = ("mean_rms_pos", "mean_rms_gap", "robot1.rms_x", "robot1.rms_y", "robot3.rms_x")


def run_rows(
    path: Path, ctx: Context, engine: str | None = None
) -> tuple[pd.DataFrame, list[str], dict[str, Any]]:
    """Every run of a sweep file, one row each, and the factor columns; quick: 6 s runs.

    Parameters
    ----------
    path : pathlib.Path
        The sweep TOML.
    ctx : Context
        The findings run.
    engine : str, optional
        Run on this engine instead of the file's (``platoonlab sweep FILE --engine E``).

    Returns
    -------
    rows : pandas.DataFrame
        One row per run (:func:`platoonlab.sweep.execute_batch`'s columns).
    factors : list of str
        The factor columns (dotted paths), in the file's order.
    head : dict
        The section's head (:func:`~platoonlab.findings.context.source`): the command,
        the file, ``runs``, ``duration_s`` (each run's, s) and ``wall_s`` (wall time of
        the runs on this machine, s).
    """
    if not path.is_file():
        raise ScenarioError(
            f"findings: {path} is missing; platoonlab findings runs from a checkout of the "
            "repository (its examples/ folder)"
        )
    spec, folder = read_sweep(path)
    if ctx.quick:
        spec = spec.model_copy(update={"fixed": {**spec.fixed, "timing.duration": QUICK_DURATION}})
    flag = ""
    if engine is not None and engine != spec.engine:
        spec, flag = spec.model_copy(update={"engine": engine}), f" --engine {engine}"
    plan = expand(spec, folder)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    batches = make_batches(plan.runs, spec.batch_size)
    for i, b in enumerate(batches):
        ctx.say(f"sweep {spec.name} on {b.engine}: batch {i + 1} of {len(batches)} ({len(plan.runs)} runs)")
        rows += execute_batch(b.payload(b.engine, plan.base_dir, None, False))["rows"]
    rel = f"examples/{path.name}"
    head = source(
        f"platoonlab sweep {rel}{flag}",
        rel,
        runs=len(rows),
        factors=plan.factor_names,
        duration_s=float(plan.runs[0].scenario["timing"]["duration"]),
        wall_s=time.perf_counter() - t0,
    )
    return pd.DataFrame(rows), plan.factor_names, head


def _counts(df: pd.DataFrame) -> dict[str, dict[str, int]]:
    return {
        c: {
            "runs": int(len(g)),
            "diverged": int((g["status"] == "diverged").sum()),
            "error": int((g["status"] == "error").sum()),
        }
        for c, g in df.groupby("controller", sort=False)
    }


def _pairs(df: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    """One row per variant with both laws' columns side by side (suffixes _p, _s)."""
    p = df[df["controller"] == "proposed"].set_index(factors)
    s = df[df["controller"] == "standard"].set_index(factors)
    return p.join(s, lsuffix="_p", rsuffix="_s").reset_index()


def q3_payload(ctx: Context) -> dict[str, Any]:
    """``platoonlab sweep examples/sweep_q3_payload.toml``: divergences and ratios.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    path = EXAMPLES / "sweep_q3_payload.toml"
    df, factors, sec = run_rows(path, ctx)
    mu, pay = factors
    sec["mu"] = sorted(df[mu].unique().tolist())
    sec["payload"] = sorted(df[pay].unique().tolist())
    sec["counts"] = _counts(df)
    sec["diverged"] = {
        c: g.loc[g["status"] == "diverged", [mu, pay]].values.tolist()
        for c, g in df.groupby("controller", sort=False)
    }
    both = _pairs(df, factors)
    ok = both[(both["status_p"] == "ok") & (both["status_s"] == "ok")]
    sec["both_complete"] = [
        {
            "mu": r[mu],
            "payload": r[pay],
            "tracking_ratio": r["mean_rms_pos_p"] / r["mean_rms_pos_s"],
            "gap_ratio": r["mean_rms_gap_p"] / r["mean_rms_gap_s"],
        }
        for _, r in ok.iterrows()
    ]
    return clean(sec)


def magnitude(ctx: Context) -> dict[str, Any]:
    """``platoonlab sweep examples/sweep_magnitude.toml``: the leader's errors and divergences.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    path = EXAMPLES / "sweep_magnitude.toml"
    df, _, sec = run_rows(path, ctx)
    period, noise, pay = "timing.control_period", "sensing.position", "platoon.robot.payload"
    sec["counts"] = _counts(df)
    sec["rows"] = [
        {
            "control_period": r[period],
            "noise_position": r[noise],
            "payload": r[pay],
            "controller": r["controller"],
            "status": r["status"],
            **{k: r[k] for k in KEEP},
        }
        for _, r in df.iterrows()
    ]
    std = df[df["controller"] == "standard"]
    sec["standard"] = {k: [float(std[k].min()), float(std[k].max())] for k in KEEP}
    sec["standard_completed"] = int((std["status"] == "ok").sum())
    both = _pairs(df, [period, noise, pay])
    base = both[(both[period] == both[period].min()) & (both[pay] == 0.0)]
    sec["ratio_fastest_no_payload"] = [
        {
            "noise_position": r[noise],
            "ratio": r["mean_rms_pos_p"] / r["mean_rms_pos_s"],
            "completed": bool(r["status_p"] == "ok" and r["status_s"] == "ok"),
        }
        for _, r in base.iterrows()
    ]
    sec["diverged"] = [
        {
            "control_period": r[period],
            "noise_position": r[noise],
            "payload": r[pay],
            "controller": r["controller"],
        }
        for _, r in df[df["status"] == "diverged"].iterrows()
    ]
    sec["paper_leader"] = sorted(v for k, vals in PAPER_TABLE1.items() if k[0] == "robot1" for v in vals)
    return clean(sec)


#: Engines of :func:`magnitude_engines`, in column order, and the factor levels it
#: compares with the reference cell (embedded engine, no delay, sensing at 100 Hz).
ENGINES = ("embedded", "mujoco", "dart")
DELAY, RATE = "actuation.delay", "sensing.rate"
LEVELS = (("engine", "mujoco"), ("engine", "dart"), (DELAY, 1), (RATE, 30.0))
#: A pair's x or y value moves toward (away from) the paper when it closes (opens) the
#: log-distance to the paper's value by more than ln 1.1; a cell is near the paper within
#: a factor 1.25 of its x and y values, past it above twice either of them.
MOVE, NEAR, PAST = math.log(1.1), 1.25, 2.0


def _paper(ctrl: str, ax: str) -> float:
    return PAPER_TABLE1[("robot1", ax)][PAPER_COLUMNS[ctrl]]


def _effect(df: pd.DataFrame, factor: str, level: Any) -> dict[str, Any]:
    """Pairs of cells differing only in ``factor`` (reference vs ``level``), both completed.

    For each pair and axis (the leader's RMS x and y): the ratio new / reference and
    whether |ln(RMS / paper)| shrinks (``toward``) or grows (``away``) by more than
    :data:`MOVE`, the paper's value being Table I's for the leader, that axis and that
    controller. ``verdict``: ``toward`` (half the values or more toward, under a quarter
    away), ``away`` (the converse), ``both ways`` (a quarter or more each), ``no change``,
    or ``none`` without a pair of completed runs.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's rows on every engine, with ``engine``, ``actuation.delay``,
        ``sensing.rate``, ``controller``, ``status``, ``rms_x`` and ``rms_y`` (m).
    factor : str
        ``"engine"``, ``"actuation.delay"`` or ``"sensing.rate"``.
    level : object
        The level compared with the reference (embedded, no delay, 100 Hz).
    """
    ref = {"engine": "embedded", DELAY: 0, RATE: 100.0}
    others = [k for k in ("engine", DELAY, RATE, "controller") if k != factor]
    a = df[df[factor] == ref[factor]].set_index(others)
    b = df[df[factor] == level].set_index(others)
    both = a.merge(b, left_index=True, right_index=True, suffixes=("_ref", "_new"))
    ratios, moves = [], []
    for key, r in both.iterrows():
        if r["status_ref"] != "ok" or r["status_new"] != "ok":
            continue
        for ax in ("x", "y"):
            paper = _paper(key[others.index("controller")], ax)
            old, new = r[f"rms_{ax}_ref"], r[f"rms_{ax}_new"]
            ratios.append(new / old)
            moves.append(abs(math.log(new / paper)) - abs(math.log(old / paper)))
    n = len(moves)
    toward, away = sum(m < -MOVE for m in moves), sum(m > MOVE for m in moves)
    t, w = toward / max(n, 1), away / max(n, 1)
    verdict = (
        "none"
        if not n
        else "toward"
        if t >= 0.5 and w < 0.25
        else "away"
        if w >= 0.5 and t < 0.25
        else "both ways"
        if t >= 0.25 and w >= 0.25
        else "no change"
    )
    lost = both[(both["status_ref"] == "ok") & (both["status_new"] != "ok")]
    return {
        "factor": factor,
        "level": level,
        "compared": n,
        "toward": toward,
        "away": away,
        "ratio": [min(ratios, default=None), max(ratios, default=None)],
        "median_ratio": float(np.median(ratios)) if ratios else None,
        "verdict": verdict,
        "diverged_only_here": len(lost),
    }


def magnitude_engines(ctx: Context) -> dict[str, Any]:
    """``examples/sweep_magnitude_engines.toml`` on each engine: the leader's RMS per cell.

    Keeps per engine × controller × actuator delay × sensing rate the leader's RMS x
    and y errors (docs/model.md §9.1) and the run's status, and for each of a contact
    engine, a delay of one control period and a 30 Hz sensing rate whether it moves the
    leader toward the paper's Table I (:func:`_effect`). An engine whose extra is not
    installed is left out and named in ``missing``.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    path = EXAMPLES / "sweep_magnitude_engines.toml"
    frames, sec, walls, missing = [], {}, {}, {}
    for eng in ENGINES:
        try:
            get_engine(eng)
        except MissingExtra as exc:
            missing[eng] = str(exc)
            continue
        df, _, head = run_rows(path, ctx, eng)
        walls[eng] = head["wall_s"]
        sec = {**head, "command": head["command"].split(" --engine")[0] + " --engine E"}
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    df = df.rename(columns={"robot1.rms_x": "rms_x", "robot1.rms_y": "rms_y"})
    sec.update(runs=len(df), engines=[e for e in ENGINES if e in walls], missing=missing, engine_wall_s=walls)
    sec["rows"] = [
        {
            "engine": r["engine"],
            "controller": r["controller"],
            "delay": r[DELAY],
            "rate": r[RATE],
            "status": r["status"],
            "message": r["message"],
            "rms_x": r["rms_x"],
            "rms_y": r["rms_y"],
        }
        for _, r in df.iterrows()
    ]
    sec["effects"] = [_effect(df, f, lv) for f, lv in LEVELS if f != "engine" or lv in walls]
    sec["paper_leader"] = sorted(v for k, vals in PAPER_TABLE1.items() if k[0] == "robot1" for v in vals)
    ok = df[df["status"] == "ok"]
    ratio = [ok[f"rms_{ax}"] / ok["controller"].map(lambda c, ax=ax: _paper(c, ax)) for ax in ("x", "y")]
    sec["completed"] = len(ok)
    sec["near_paper"] = int(((ratio[0].between(1 / NEAR, NEAR)) & (ratio[1].between(1 / NEAR, NEAR))).sum())
    sec["past_paper"] = int(((ratio[0] > PAST) | (ratio[1] > PAST)).sum())
    sec["leader_max"] = {"rms_x": float(ok["rms_x"].max()), "rms_y": float(ok["rms_y"].max())}
    return clean(sec)
