"""The task executor of tuning: serial, or the sweeps' Dask cluster (``sweep.cluster``).

Anything with ``map(fn, items) -> list`` (results in item order), ``n_workers`` and
``close()`` works. ``fn`` and the items must be picklable for Dask
(module-level functions, plain data).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from platoonlab.errors import MissingExtra, ScenarioError


class Executor(Protocol):
    """What tuning needs from an executor."""

    n_workers: int

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item; return the results in item order."""
        ...

    def close(self) -> None:
        """Release workers (no-op for the serial executor)."""
        ...


class SerialExecutor:
    """Run tasks one after the other in this process."""

    n_workers = 1

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item in order."""
        return [fn(x) for x in items]

    def close(self) -> None:
        """Nothing to release."""


class DaskExecutor:
    """Run tasks on a ``dask.distributed`` cluster (a scheduler address or a local cluster).

    Parameters
    ----------
    scheduler : str or None
        Address of a running scheduler (``tcp://host:8786``); None starts a local cluster.
    workers : int
        Worker processes of the local cluster (one thread each; the kernel is numba-parallel).
    """

    def __init__(self, scheduler: str | None = None, workers: int = 2) -> None:
        try:
            from platoonlab.sweep.cluster import dask_client
        except ModuleNotFoundError as exc:
            raise MissingExtra((exc.name or "distributed").split(".")[0]) from None
        # The sweep's cluster context, held open until close().
        self._stack = contextlib.ExitStack()
        self.client, _ = self._stack.enter_context(dask_client(scheduler, workers))
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})) or workers)

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Submit one task per item and gather the results in order."""
        futures = self.client.map(fn, list(items), pure=False)
        return self.client.gather(futures)

    def close(self) -> None:
        """Close the client (and the local cluster if this executor started it)."""
        self._stack.close()


def make_executor(scheduler: str | None = None, workers: int | None = None) -> Executor:
    """Serial by default; Dask when a scheduler address or a worker count > 1 is given."""
    if workers is not None and workers < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {workers}")
    if scheduler or (workers or 1) > 1:
        return DaskExecutor(scheduler, workers or 2)
    return SerialExecutor()
