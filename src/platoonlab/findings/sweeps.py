"""The README's sweeps, run in this process (docs/architecture.md: sweeps).

- :func:`q3_payload`: ``examples/sweep_q3_payload.toml``, μ of Q3 × payload × controller:
  how many runs of each law diverged and where, and the proposed/standard ratios of the
  RMS tracking and gap errors where both laws complete;
- :func:`magnitude`: ``examples/sweep_magnitude.toml``, control period × odometry noise ×
  payload: does any of them bring the leader near the paper's errors?
- the same question on three engines: :mod:`platoonlab.findings.magnitude_engines`.

The runs go through :func:`platoonlab.sweep.expand` and
:func:`platoonlab.sweep.execute_batch`, the functions ``platoonlab sweep`` calls, without
a results folder. Metrics are those of the sweep rows (docs/model.md §9.1):
``mean_rms_pos`` is the mean over robots of √(rms_x² + rms_y²).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pandas as pd

from platoonlab.errors import ScenarioError
from platoonlab.findings.context import QUICK_DURATION, Context, clean, source
from platoonlab.report.tables import PAPER_TABLE1
from platoonlab.sweep import execute_batch, expand, make_batches, read_sweep

#: The example sweeps, relative to the repository root.
EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
#: Columns of a sweep row the findings keep.
KEEP = ("mean_rms_pos", "mean_rms_gap", "robot1.rms_x", "robot1.rms_y", "robot3.rms_x")


def run_rows(
    path: Path, ctx: Context, engine: str | list[str] | None = None
) -> tuple[pd.DataFrame, list[str], dict[str, Any]]:
    """Every run of a sweep file, one row each, and the factor columns; quick: 6 s runs.

    Parameters
    ----------
    path : pathlib.Path
        The sweep TOML.
    ctx : Context
        The findings run.
    engine : str or list of str, optional
        Run on this engine instead of the file's (``platoonlab sweep FILE --engine E``), or
        on these of the file's engines (those whose extras are installed).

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
        spec = spec.model_copy(update={"engine": engine})
        flag = f" --engine {engine}" if isinstance(engine, str) else ""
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
