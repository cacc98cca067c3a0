"""The magnitude gap on three engines: which factor moves the leader toward the paper?

``examples/sweep_magnitude_engines.toml`` runs the soft start on the embedded engine,
MuJoCo and DART (``engine = [...]``) across the ROS/Gazebo loop's timing (actuator
delay, sensing rate, control-loop jitter: docs/model.md §5.5–§5.6) and the TurtleBot3
Gazebo wheel contact (``contact.profile``, docs/model.md §10.7). For each factor, every
level other than the file's first is compared with the first (the embedded engine for
``engine``) in pairs of runs that differ only in it (:func:`effect`); a ``contact.*``
factor only on the contact engines, which are the ones that read it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.engine import get_engine
from platoonlab.errors import MissingExtra
from platoonlab.findings.context import Context, clean
from platoonlab.findings.sweeps import EXAMPLES, run_rows
from platoonlab.report.tables import PAPER_COLUMNS, PAPER_TABLE1
from platoonlab.sweep import read_sweep

#: The sweep file.
PATH = EXAMPLES / "sweep_magnitude_engines.toml"
#: Display names of the engines.
NAMES = {"embedded": "the embedded engine", "mujoco": "MuJoCo", "dart": "DART"}
#: A pair's x or y value moves toward (away from) the paper when it closes (opens) the
#: log-distance to the paper's value by more than ln 1.1; a cell is near the paper within
#: a factor 1.25 of its x and y values, past it above twice either of them.
MOVE, NEAR, PAST = math.log(1.1), 1.25, 2.0


def _paper(ctrl: str, ax: str) -> float:
    return PAPER_TABLE1[("robot1", ax)][PAPER_COLUMNS[ctrl]]


def label(factor: str, level: Any, reference: Any) -> str:
    """What changing ``factor`` from ``reference`` to ``level`` is, in words.

    Parameters
    ----------
    factor : str
        ``"engine"`` or a dotted scenario path.
    level : object
        The compared level.
    reference : object
        The reference level.
    """
    if factor == "engine":
        return f"{NAMES[level]} instead of {NAMES[reference]}"
    if factor == "actuation.delay":
        return f"a delay of {level:g} control period{'s' if level != 1 else ''}"
    if factor == "sensing.rate":
        return f"sensing at {level:g} Hz instead of {reference:g} Hz"
    if factor == "actuation.jitter":
        return f"a control-loop jitter of up to {1000 * level:g} ms"
    if factor == "contact.profile":
        return f"the {level} contact profile instead of the {reference} one (MuJoCo and DART)"
    return f"{factor} = {level} instead of {reference}"


def crossing(factor: str, values: list[Any]) -> str:
    """The levels a factor takes, in words (for the sentence that says what the sweep crosses).

    Parameters
    ----------
    factor : str
        A dotted scenario path.
    values : list
        Its levels, in the file's order.
    """
    levels = " / ".join(f"{v:g}" if isinstance(v, float | int) else str(v) for v in values)
    if factor == "actuation.delay":
        return f"an actuator delay of {levels} control period"
    if factor == "sensing.rate":
        return f"a sensing rate of {levels} Hz (the TurtleBot3 odometry's 30 Hz)"
    if factor == "actuation.jitter":
        ms = " / ".join(f"{1000 * v:g}" for v in values)
        return f"a control-loop jitter of up to {ms} ms"
    if factor == "contact.profile":
        return (
            f"the {levels} contact profile (TurtleBot3: Gazebo's wheel μ 0.1; its kp, kd not honoured,"
            " docs/model.md §10.7)"
        )
    return f"{factor} = {levels}"


def effect(df: pd.DataFrame, factor: str, level: Any, reference: Any, factors: list[str]) -> dict[str, Any]:
    """Pairs of runs differing only in ``factor`` (``reference`` vs ``level``), both completed.

    For each pair and axis (the leader's RMS x and y): the ratio new / reference and
    whether |ln(RMS / paper)| shrinks (``toward``) or grows (``away``) by more than
    :data:`MOVE`, the paper's value being Table I's for the leader, that axis and that
    controller. ``verdict``: ``toward`` (half the values or more toward, under a quarter
    away), ``away`` (the converse), ``both ways`` (a quarter or more each), ``no change``,
    or ``none`` without a pair of completed runs. A ``contact.*`` factor is compared on
    the contact engines only.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's rows, with the factor columns, ``controller``, ``status``, ``rms_x``
        and ``rms_y`` (m).
    factor : str
        The factor compared (a column of ``df``).
    level : object
        The level compared with ``reference``.
    reference : object
        The reference level.
    factors : list of str
        Every factor column; the pairs agree on all but ``factor``.
    """
    if factor.startswith("contact.") and "engine" in df:
        df = df[df["engine"] != "embedded"]
    others = [k for k in [*factors, "controller"] if k != factor]
    a = df[df[factor] == reference].set_index(others)
    b = df[df[factor] == level].set_index(others)
    both = a.merge(b, left_index=True, right_index=True, suffixes=("_ref", "_new"))
    ratios, moves = [], []
    for key, r in both.iterrows():
        if r["status_ref"] != "ok" or r["status_new"] != "ok":
            continue
        ctrl = key[others.index("controller")] if len(others) > 1 else key
        for ax in ("x", "y"):
            paper = _paper(ctrl, ax)
            old, new = r[f"rms_{ax}_ref"], r[f"rms_{ax}_new"]
            ratios.append(new / old)
            moves.append(abs(math.log(new / paper)) - abs(math.log(old / paper)))
    n = len(moves)
    toward, away = sum(m < -MOVE for m in moves), sum(m > MOVE for m in moves)
    t, w = toward / max(n, 1), away / max(n, 1)
    if not n:
        verdict = "none"
    elif t >= 0.5 and w < 0.25:
        verdict = "toward"
    elif w >= 0.5 and t < 0.25:
        verdict = "away"
    elif t >= 0.25 and w >= 0.25:
        verdict = "both ways"
    else:
        verdict = "no change"
    lost = both[(both["status_ref"] == "ok") & (both["status_new"] != "ok")]
    return {
        "factor": factor,
        "level": level,
        "reference": reference,
        "label": label(factor, level, reference),
        "compared": n,
        "toward": toward,
        "away": away,
        "ratio": [min(ratios, default=None), max(ratios, default=None)],
        "median_ratio": float(np.median(ratios)) if ratios else None,
        "verdict": verdict,
        "diverged_only_here": len(lost),
    }


def magnitude_engines(ctx: Context) -> dict[str, Any]:
    """The sweep on every installed engine: the leader's RMS per run and each factor's effect.

    Keeps per run the engine, the controller, every factor's value, the status and the
    leader's RMS x and y errors (docs/model.md §9.1), and each factor level's
    :func:`effect`. An engine whose extra is not installed is left out of the file's
    list and named in ``missing``.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    spec, _ = read_sweep(PATH)
    missing: dict[str, str] = {}
    engines = []
    for eng in spec.engines:
        try:
            get_engine(eng)
            engines.append(eng)
        except MissingExtra as exc:
            missing[eng] = str(exc)
    df, factors, sec = run_rows(PATH, ctx, engines if engines != spec.engines else None)
    if "engine" not in factors:
        factors = ["engine", *factors]
    df = df.rename(columns={"robot1.rms_x": "rms_x", "robot1.rms_y": "rms_y"})
    sec.update(runs=len(df), engines=engines, missing=missing)
    values = {f: list(dict.fromkeys(df[f].tolist())) for f in factors}
    sec["factors"] = values
    sec["crosses"] = [crossing(f, v) for f, v in values.items() if f != "engine"]
    sec["rows"] = [
        {
            **{f: r[f] for f in factors},
            "controller": r["controller"],
            "status": r["status"],
            "message": r["message"],
            "rms_x": r["rms_x"],
            "rms_y": r["rms_y"],
        }
        for _, r in df.iterrows()
    ]
    sec["effects"] = [effect(df, f, lv, vals[0], factors) for f, vals in values.items() for lv in vals[1:]]
    sec["paper_leader"] = sorted(v for k, vals in PAPER_TABLE1.items() if k[0] == "robot1" for v in vals)
    ok = df[df["status"] == "ok"]
    ratio = [ok[f"rms_{ax}"] / ok["controller"].map(lambda c, ax=ax: _paper(c, ax)) for ax in ("x", "y")]
    sec["completed"] = len(ok)
    sec["near_paper"] = int(((ratio[0].between(1 / NEAR, NEAR)) & (ratio[1].between(1 / NEAR, NEAR))).sum())
    sec["past_paper"] = int(((ratio[0] > PAST) | (ratio[1] > PAST)).sum())
    sec["leader_max"] = {"rms_x": float(ok["rms_x"].max()), "rms_y": float(ok["rms_y"].max())}
    return clean(sec)
