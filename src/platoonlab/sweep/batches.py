"""Pack runs into batches: compatible runs (one kernel call) of at most ``batch_size``."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

from platoonlab.sweep.expand import Run, canonical_json


def compat_key(run: Run) -> str:
    """What runs of one kernel call must share: path, robot count, timing, modes, law."""
    s = run.scenario
    pl = s["platoon"]
    law = s["controllers"][run.controller]["type"]
    return canonical_json([s["path"], pl["n_robots"], s["timing"], pl["reference"], pl["algorithm"], law])


@dataclass(frozen=True)
class Batch:
    """A unit of work: runs that the engine runs as one (worlds, robots) array call."""

    id: str
    runs: tuple[Run, ...]

    def payload(self, engine: str, base_dir: str | None, threads: int | None,
                timeseries: bool = False) -> dict[str, Any]:  # fmt: skip
        """What a worker needs: plain scenario mappings (workers validate and compile)."""
        return {
            "id": self.id,
            "engine": engine,
            "base_dir": base_dir,
            "threads": threads,
            "timeseries": timeseries,
            "runs": [
                {"run_hash": r.run_hash, "variant": r.variant, "controller": r.controller,
                 "factors": r.factors, "scenario": r.scenario}
                for r in self.runs
            ],
        }  # fmt: skip


def batch_id(runs: tuple[Run, ...]) -> str:
    """Content hash of a batch (its runs' hashes)."""
    return hashlib.sha256(",".join(r.run_hash for r in runs).encode()).hexdigest()[:16]


def make_batches(runs: list[Run], batch_size: int) -> list[Batch]:
    """Group ``runs`` by :func:`compat_key` (first-seen order) and chunk each group."""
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
