"""Pack runs into batches: compatible runs (one kernel call) of at most ``batch_size``."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

from platoonlab.control.base import BUILTIN_TYPES
from platoonlab.sweep.expand import Run, canonical_json


def compat_key(run: Run) -> str:
    """What runs of one kernel call must share: path, robot count, timing, modes, law.

    Parameters
    ----------
    run : Run
        One run of the sweep.

    Returns
    -------
    str
        Canonical JSON of the run's engine, path, ``n_robots``, ``timing``, reference
        mode, Algorithm 1 variant and the controller's law type: equal keys, one batch.
        Every built-in type is one law type here: the embedded engine runs built-in laws
        of any mix in one batch (:mod:`platoonlab.engine.builtin_laws`); a user's type
        (a plugin's, a registered one) is a batch of its own.
    """
    s = run.scenario
    pl = s["platoon"]
    law = s["controllers"][run.controller]["type"]
    law = "built-in" if law in BUILTIN_TYPES else law
    return canonical_json(
        [run.engine, s["path"], pl["n_robots"], s["timing"], pl["reference"], pl["algorithm"], law]
    )


@dataclass(frozen=True)
class Batch:
    """A unit of work: runs that the engine runs as one (worlds, robots) array call.

    Attributes
    ----------
    id : str
        :func:`batch_id` of the runs (names its part file).
    runs : tuple of Run
        The runs, all with one :func:`compat_key`.
    """

    id: str
    runs: tuple[Run, ...]

    @property
    def engine(self) -> str:
        """The engine of the batch's runs (one batch, one engine: :func:`compat_key`)."""
        return self.runs[0].engine

    def payload(
        self, engine: str, base_dir: str | None, threads: int | None, timeseries: bool = False
    ) -> dict[str, Any]:
        """What a worker needs: plain scenario mappings (workers validate and compile).

        Parameters
        ----------
        engine : str
            Engine name recorded in each row and run by the worker (``"embedded"``,
            ``"mujoco"``, ``"dart"``).
        base_dir : str or None
            Folder of the base scenario file, for its relative paths; ``None`` for a
            built-in.
        threads : int or None
            Numba threads the worker may use for the batch; ``None`` leaves its setting.
        timeseries : bool
            Whether the worker returns each run's full time series as Parquet bytes.

        Returns
        -------
        dict
            The input of :func:`platoonlab.sweep.worker.execute_batch`: ``id``,
            ``engine``, ``base_dir``, ``threads``, ``timeseries`` and ``runs`` (each with
            ``run_hash``, ``variant``, ``controller``, ``factors``, ``scenario``).
        """
        return {
            "id": self.id,
            "engine": engine,
            "base_dir": base_dir,
            "threads": threads,
            "timeseries": timeseries,
            "runs": [
                {
                    "run_hash": r.run_hash,
                    "variant": r.variant,
                    "controller": r.controller,
                    "factors": r.factors,
                    "scenario": r.scenario,
                }
                for r in self.runs
            ],
        }


def batch_id(runs: tuple[Run, ...]) -> str:
    """Content hash of a batch (its runs' hashes).

    Parameters
    ----------
    runs : tuple of Run
        The batch's runs, in order (the order changes the id).

    Returns
    -------
    str
        The first 16 hex digits of the SHA-256 of the comma-joined run hashes.
    """
    return hashlib.sha256(",".join(r.run_hash for r in runs).encode()).hexdigest()[:16]


def make_batches(runs: list[Run], batch_size: int) -> list[Batch]:
    """Group ``runs`` by :func:`compat_key` (first-seen order) and chunk each group.

    Parameters
    ----------
    runs : list of Run
        The runs to pack (e.g. those of a plan not yet stored).
    batch_size : int
        Most runs per batch (≥ 1); a group's last chunk may be smaller.
    """
    if batch_size < 1:
        raise ValueError("batch_size must be ≥ 1")
    groups: dict[str, list[Run]] = {}
    for r in runs:
        groups.setdefault(compat_key(r), []).append(r)
    out = []
    for members in groups.values():
        for i in range(0, len(members), batch_size):
            chunk = tuple(members[i : i + batch_size])
            out.append(Batch(batch_id(chunk), chunk))
    return out
