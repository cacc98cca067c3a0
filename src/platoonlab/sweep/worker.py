"""What a worker runs: one batch of scenario mappings -> one row of metrics per run.

:func:`execute_batch` is a pure function of its payload (plain data in, plain data
out), so it runs the same in-process, in a process pool or on a Dask worker.
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.engine import embedded
from platoonlab.engine.layout import STATUS_SAMPLE
from platoonlab.engine.outcome import run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.metrics.string_stability import string_stability
from platoonlab.metrics.tracking import summarize
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.load import validate

STATUS_OK, STATUS_DIVERGED, STATUS_ERROR = "ok", "diverged", "error"


def _compile(run: dict[str, Any], base_dir: Path | None) -> Any:
    try:
        return compile_scenario(validate(run["scenario"]), base_dir)
    except Exception as exc:  # noqa: BLE001 - becomes a failed row
        return exc


def flatten_metrics(summary: dict[str, Any]) -> dict[str, float]:
    """One column per metric of :func:`platoonlab.metrics.summarize`.

    Robots as ``robot1.rms_x``, pairs as ``robot1-robot2.rms_gap``, regions as
    ``zone.Q3.robot1.rms_x`` and ``bump.bump1.robot1-robot2.rms_gap`` (with their sample
    counts ``….n``), and the aggregates ``mean_rms_x``, ``mean_rms_y``, ``mean_rms_pos``
    (mean over robots of the RMS position error), ``mean_rms_gap``, ``max_max_pos`` and
    ``max_max_gap``.

    Parameters
    ----------
    summary : dict
        The output of :func:`platoonlab.metrics.summarize` for one run (errors in m).

    Returns
    -------
    dict of str to float
        Column -> value, with NaN for the pair aggregates of a lone robot.
    """
    row: dict[str, float] = {}
    for block in ("robots", "pairs"):
        for item in summary[block]:
            for k, v in item.items():
                if k != "name":
                    row[f"{item['name']}.{k}"] = float(v)
    for region, prefix in (("zones", "zone"), ("bumps", "bump")):
        for label, sub in summary[region].items():
            for item in sub["robots"] + sub["pairs"]:
                for k, v in item.items():
                    if k != "name":
                        row[f"{prefix}.{label}.{item['name']}.{k}"] = float(v)
    robots, pairs = summary["robots"], summary["pairs"]
    row["mean_rms_x"] = float(np.mean([r["rms_x"] for r in robots]))
    row["mean_rms_y"] = float(np.mean([r["rms_y"] for r in robots]))
    row["mean_rms_pos"] = float(np.mean([np.hypot(r["rms_x"], r["rms_y"]) for r in robots]))
    row["max_max_pos"] = float(np.max([r["max_pos"] for r in robots]))
    row["mean_rms_gap"] = float(np.mean([p["rms_gap"] for p in pairs])) if pairs else float("nan")
    row["max_max_gap"] = float(np.max([p["max_gap"] for p in pairs])) if pairs else float("nan")
    return row


def string_stability_columns(summary: dict[str, Any]) -> dict[str, Any]:
    """String-stability columns of a sweep row (docs/model.md §9.9).

    ``worst_l2_gain``, ``worst_linf_gain``, ``gap_growth`` (last pair's RMS gap error
    over the first's), ``rms_gap_first`` / ``rms_gap_last`` and ``string_verdict``; NaN
    and empty with fewer than 3 robots.

    Parameters
    ----------
    summary : dict
        The output of :func:`platoonlab.metrics.summarize`.
    """
    nan = float("nan")
    pairs = summary["pairs"]
    out: dict[str, Any] = {
        "worst_l2_gain": nan,
        "worst_linf_gain": nan,
        "gap_growth": nan,
        "rms_gap_first": float(pairs[0]["rms_gap"]) if pairs else nan,
        "rms_gap_last": float(pairs[-1]["rms_gap"]) if pairs else nan,
        "string_verdict": "",
    }
    if len(pairs) >= 2:
        ss = string_stability(summary)
        for key, src in (
            ("worst_l2_gain", "worst_l2_gain"),
            ("worst_linf_gain", "worst_linf_gain"),
            ("gap_growth", "growth"),
        ):
            out[key] = nan if ss[src] is None else float(ss[src])
        out["string_verdict"] = ss["verdict"] or ""
    return out


def _row(run: dict[str, Any], engine: str, status: str, message: str) -> dict[str, Any]:
    row = {"run_hash": run["run_hash"], "variant": run["variant"]}
    row.update(run["factors"])
    row.update(controller=run["controller"], engine=engine, status=status, message=message)
    return row


def _set_threads(threads: int | None) -> None:
    if threads is None:
        return
    import numba

    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


Outcome = tuple[RunResult | None, str, str]


def _run_embedded(worlds: list[Any], ctrls: list[Any], keep: bool) -> list[Outcome]:
    """All worlds in one kernel call: (result or None, status, message) per world."""
    if not worlds:
        return []
    try:
        results = embedded.run_batch(worlds, ctrls, log=keep, raise_on_divergence=False)
    except Exception as exc:  # noqa: BLE001 - recorded as failed runs
        return [(None, STATUS_ERROR, f"{type(exc).__name__}: {exc}")] * len(worlds)
    out: list[Outcome] = []
    for world, res in zip(worlds, results, strict=True):
        div = res.extra.pop("diverged", None)
        if div is None:
            out.append((res, STATUS_OK, ""))
            continue
        # The row keeps the metrics and the series the samples before the divergence.
        period = world.scenario.timing.control_period
        message = str(embedded.diverged_error(world, np.asarray(div), period))
        out.append((res.head(int(div[STATUS_SAMPLE])), STATUS_DIVERGED, message))
    return out


def _run_contact(world: Any, ctrl: Any, engine: str) -> Outcome:
    """One world on a contact engine (docs/model.md §10.5, §10.6), kept up to a divergence."""
    try:
        res, err = run_keeping_divergence(world, ctrl, engine)
    except Exception as exc:  # noqa: BLE001 - recorded as a failed run
        return None, STATUS_ERROR, f"{type(exc).__name__}: {exc}"
    if err is None:
        return res, STATUS_OK, ""
    return res, STATUS_DIVERGED, str(err)


def execute_batch(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one batch (see :meth:`platoonlab.sweep.batches.Batch.payload`).

    On the embedded engine the batch's worlds run as one kernel call; on a contact
    engine (``mujoco``, ``dart``: docs/model.md §10.5, §10.6) they run one at a time,
    giving rows of the same columns. Runs that fail to compile or to run and worlds that
    diverge become rows with status ``error`` / ``diverged`` and a message (for a
    divergence: the robot, the time and the cause, docs/model.md §9.10); they never fail
    the batch.

    Parameters
    ----------
    payload : dict
        :meth:`~platoonlab.sweep.batches.Batch.payload`: ``id``, ``engine``,
        ``base_dir``, ``threads`` (numba threads, ``None``: unchanged), ``timeseries``
        and ``runs``, whose scenarios are validated and compiled here.

    Returns
    -------
    dict
        ``id``, ``rows`` (one dict per run, in payload order), ``elapsed`` (s), ``pid``, and
        with ``timeseries`` in the payload, ``timeseries``: run hash -> Parquet bytes.
    """
    t0 = time.perf_counter()
    _set_threads(payload.get("threads"))
    engine = payload["engine"]
    base_dir = Path(payload["base_dir"]) if payload.get("base_dir") else None
    rows: list[dict[str, Any] | None] = [None] * len(payload["runs"])
    keep = bool(payload.get("timeseries", False))
    series: dict[str, bytes] = {}
    worlds, ctrls, slots = [], [], []
    compiled = [_compile(run, base_dir) for run in payload["runs"]]
    for i, (run, world) in enumerate(zip(payload["runs"], compiled, strict=True)):
        try:
            if isinstance(world, Exception):
                raise world
            ctrls.append(world.controller(run["controller"]))
            worlds.append(world)
            slots.append(i)
        except Exception as exc:  # noqa: BLE001 - recorded as a failed run
            rows[i] = _row(run, engine, STATUS_ERROR, f"{type(exc).__name__}: {exc}")
    if engine == "embedded":
        outcomes = _run_embedded(worlds, ctrls, keep)
    else:
        outcomes = [_run_contact(world, ctrl, engine) for world, ctrl in zip(worlds, ctrls, strict=True)]
    for i, (res, status, message) in zip(slots, outcomes, strict=True):
        row = _row(payload["runs"][i], engine, status, message)
        if res is not None:
            summary = summarize(res)
            row.update(flatten_metrics(summary))
            row.update(string_stability_columns(summary))
            if keep:
                buf = io.BytesIO()
                res.to_frame().to_parquet(buf, index=False)
                series[payload["runs"][i]["run_hash"]] = buf.getvalue()
        rows[i] = row
    out = {"id": payload["id"], "rows": rows, "elapsed": time.perf_counter() - t0, "pid": os.getpid()}
    if keep:
        out["timeseries"] = series
    return out
