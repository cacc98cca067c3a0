"""Run a sweep's batches in-process or on Dask, storing each batch as it finishes."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from platoonlab.errors import PlatoonlabError
from platoonlab.io import atomic_write_bytes, output_folder
from platoonlab.sweep.batches import Batch, make_batches
from platoonlab.sweep.cluster import dask_client
from platoonlab.sweep.expand import SweepPlan
from platoonlab.sweep.store import check_store, load_results, write_part, write_spec
from platoonlab.sweep.worker import execute_batch


@dataclass(frozen=True)
class BatchDone:
    """Progress report after a batch is stored.

    Attributes
    ----------
    id : str
        The batch id.
    n_runs : int
        Runs in the batch.
    elapsed : float
        Wall time the worker spent on the batch (s).
    pid : int
        Process id of the worker that ran it.
    done_runs : int
        Runs computed so far in this call of :func:`run_sweep`, this batch included.
    total_runs : int
        Runs to compute in this call (those not already stored).
    """

    id: str
    n_runs: int
    elapsed: float
    pid: int
    done_runs: int
    total_runs: int


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    total : int
        Runs in the sweep.
    skipped : int
        Runs found already stored (not recomputed).
    executed_runs, executed_batches : int
        Runs and batches computed now.
    failed_batches : dict
        Batch id -> error, for batches that failed even after retries (their runs are
        not stored; rerunning the sweep tries them again).
    elapsed : float
        Wall time (s).
    diverged : int
        Stored runs of the sweep whose status is ``diverged``.
    set_aside : list of str
        Unreadable part files moved to ``runs/corrupt/`` (their runs were recomputed).
    """

    total: int
    skipped: int
    executed_runs: int = 0
    executed_batches: int = 0
    failed_batches: dict[str, str] = field(default_factory=dict)
    elapsed: float = 0.0
    diverged: int = 0
    set_aside: list[str] = field(default_factory=list)

    @property
    def runs_per_s(self) -> float:
        """Computed runs per second of wall time."""
        return self.executed_runs / self.elapsed if self.elapsed > 0 else float("nan")


class SweepBatchesFailed(PlatoonlabError):
    """Some batches failed after their retries; finished ones are stored."""


def _serial(batches: list[Batch], plan: SweepPlan) -> Iterator[dict[str, Any]]:
    for b in batches:
        yield execute_batch(b.payload(b.engine, plan.base_dir, None, plan.spec.timeseries))


def _dask(
    batches: list[Batch], plan: SweepPlan, client: Any, threads: int | None, failed: dict[str, str]
) -> Iterator[dict[str, Any]]:
    from dask.distributed import as_completed

    futures = [
        client.submit(
            execute_batch,
            b.payload(b.engine, plan.base_dir, threads, plan.spec.timeseries),
            key=f"platoonlab-batch-{b.id}",
            retries=2,
            pure=False,
        )
        for b in batches
    ]
    ids = {f.key: b.id for f, b in zip(futures, batches, strict=True)}
    try:
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - reported, the sweep goes on
                failed[ids[fut.key]] = f"{type(exc).__name__}: {exc}"
    finally:
        client.cancel([f for f in futures if not f.done()])


def run_sweep(
    plan: SweepPlan,
    out: str | Path,
    *,
    scheduler: str | None = None,
    client: Any = None,
    workers: int | None = None,
    serial: bool = False,
    batch_size: int | None = None,
    threads: int | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_batch: Callable[[BatchDone], None] | None = None,
) -> SweepOutcome:
    """Run the runs of ``plan`` not yet stored in ``out``; store each batch as it ends.

    Parameters
    ----------
    plan : SweepPlan
        The expanded sweep (:func:`platoonlab.sweep.expand`).
    out : path
        Results folder (``sweep.json`` and ``runs/part-*.parquet``).
    scheduler : str, optional
        Address of a Dask scheduler to connect to.
    client : dask.distributed.Client, optional
        An existing client (used as is, not closed).
    workers : int, optional
        Worker processes of the local cluster (default: one per core); 0 means serial.
    serial : bool
        Run in this process without Dask (the reference for the distributed runs).
    batch_size : int, optional
        Runs per batch (default: the sweep file's ``batch_size``).
    threads : int, optional
        Numba threads per batch on workers (default: cores / workers locally).
    on_start : callable, optional
        ``on_start(pending_runs, skipped_runs)`` before the first batch.
    on_batch : callable, optional
        Called with a :class:`BatchDone` after each batch is stored; an exception it
        raises stops the sweep (batches in flight are cancelled, stored ones stay).
    """
    with output_folder(Path(out), kind="sweep") as folder:
        return _run_sweep(
            plan, folder, scheduler, client, workers, serial, batch_size, threads, on_start, on_batch
        )


def _run_sweep(
    plan: SweepPlan,
    out: Path,
    scheduler: str | None,
    client: Any,
    workers: int | None,
    serial: bool,
    batch_size: int | None,
    threads: int | None,
    on_start: Callable[[int, int], None] | None,
    on_batch: Callable[[BatchDone], None] | None,
) -> SweepOutcome:
    t0 = time.perf_counter()
    write_spec(out, plan.to_json())
    done, bad = check_store(out)
    pending = [r for r in plan.runs if r.run_hash not in done]
    outcome = SweepOutcome(total=len(plan.runs), skipped=len(plan.runs) - len(pending), set_aside=bad)
    batches = make_batches(pending, batch_size or plan.spec.batch_size)
    if on_start:
        on_start(len(pending), outcome.skipped)
    size = {b.id: len(b.runs) for b in batches}
    if serial or workers == 0:
        stream_ctx: Any = contextlib.nullcontext((None, None))
    elif client is not None:
        stream_ctx = contextlib.nullcontext((client, threads))
    else:
        stream_ctx = dask_client(scheduler, workers)
    with stream_ctx as (cl, thr):
        if cl is None:
            stream = _serial(batches, plan)
        else:
            stream = _dask(batches, plan, cl, threads if threads is not None else thr, outcome.failed_batches)
        try:
            for res in stream:
                # Time series first: a stored run always has its series when asked for.
                for run_hash, data in res.get("timeseries", {}).items():
                    atomic_write_bytes(out / "timeseries" / f"{run_hash}.parquet", data)
                write_part(out, res["id"], res["rows"])
                outcome.executed_batches += 1
                outcome.executed_runs += size[res["id"]]
                if on_batch:
                    on_batch(
                        BatchDone(
                            res["id"],
                            size[res["id"]],
                            res["elapsed"],
                            res["pid"],
                            outcome.executed_runs,
                            len(pending),
                        )
                    )
        finally:
            close = getattr(stream, "close", None)
            if close:
                close()
    outcome.elapsed = time.perf_counter() - t0
    if outcome.executed_batches or outcome.skipped:
        status = load_results(out)["status"]
        outcome.diverged = int((status == "diverged").sum())
    return outcome
