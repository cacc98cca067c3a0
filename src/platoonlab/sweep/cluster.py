"""The Dask cluster every parallel command uses: a scheduler address or a local cluster.

``platoonlab sweep`` and ``platoonlab tune`` both run their work through
:func:`dask_client`, so moving from a laptop to a cluster is one ``--scheduler``.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import Any

from platoonlab.errors import ScenarioError


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[tuple[Any, int | None]]:
    """A Dask client and the numba threads per task, for an address or a local cluster.

    A local cluster has ``workers`` single-threaded worker processes (default: one per
    core); each task then may use ``cores // workers`` numba threads.

    Parameters
    ----------
    scheduler : str or None
        Address of a running Dask scheduler (e.g. ``tcp://host:8786``), reached within
        10 s; ``None`` or empty: start a local cluster for the duration of the ``with``.
    workers : int or None
        Worker processes of the local cluster; ``None`` (or 0): one per core. Ignored
        with a ``scheduler``.

    Yields
    ------
    (dask.distributed.Client, int or None)
        The client, and the numba threads per task (``None`` with a ``scheduler``:
        the workers' own setting).

    Raises
    ------
    ScenarioError
        When the scheduler cannot be reached.
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise ScenarioError(f"--scheduler: cannot reach {scheduler!r}: {exc}") from None
        with client:
            yield client, None
        return
    cores = os.cpu_count() or 1
    n = workers or cores
    with (
        LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster,
        Client(cluster) as client,
    ):
        yield client, max(1, cores // n)
