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
    """What tuning needs from an executor.

    A structural type: any class with these members is an executor, with no need to
    subclass it (:class:`SerialExecutor`, :class:`DaskExecutor`).

    Parameters
    ----------
    *args, **kwargs
        None: a protocol is not instantiated.

    Attributes
    ----------
    n_workers : int
        How many tasks run at once (≥ 1); tuning splits its work into that many chunks.
    """

    n_workers: int

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item; return the results in item order.

        Parameters
        ----------
        fn : callable
            A function of one item; module-level (picklable) for a distributed executor.
        items : iterable
            The tasks' inputs, plain data.
        """
        ...

    def close(self) -> None:
        """Release workers (no-op for the serial executor)."""
        ...


class SerialExecutor:
    """Run tasks one after the other in this process.

    Attributes
    ----------
    n_workers : int
        Always 1.
    """

    n_workers = 1

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item in order.

        Parameters
        ----------
        fn : callable
            A function of one item.
        items : iterable
            The inputs, consumed in order.
        """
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
        With a scheduler address it only stands in for the worker count when the
        scheduler reports no workers.

    Attributes
    ----------
    client : distributed.Client
        The open client.
    n_workers : int
        Workers the scheduler reports at start (``workers`` when it reports none).

    Raises
    ------
    MissingExtra
        When ``dask.distributed`` is not installed.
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
        """Submit one task per item and gather the results in order.

        Parameters
        ----------
        fn : callable
            A module-level (picklable) function of one item.
        items : iterable
            The inputs, picklable plain data; each is one task (``pure=False``: equal
            items are still run each).
        """
        futures = self.client.map(fn, list(items), pure=False)
        return self.client.gather(futures)

    def close(self) -> None:
        """Close the client (and the local cluster if this executor started it)."""
        self._stack.close()


def make_executor(scheduler: str | None = None, workers: int | None = None) -> Executor:
    """Serial by default; Dask when a scheduler address or a worker count > 1 is given.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``, ``--scheduler``).
    workers : int, optional
        Worker processes (``--workers``, ≥ 1). Without a scheduler, more than 1 starts a
        local Dask cluster of that many; None or 1 gives the serial executor.

    Returns
    -------
    Executor
        A :class:`SerialExecutor` or a :class:`DaskExecutor` (close it when done).

    Raises
    ------
    ScenarioError
        When ``workers`` < 1.
    """
    if workers is not None and workers < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {workers}")
    if scheduler or (workers or 1) > 1:
        return DaskExecutor(scheduler, workers or 2)
    return SerialExecutor()
