"""The results folder: ``sweep.json`` and one Parquet part file per finished batch.

``DIR/runs/part-<batch>.parquet`` is written atomically (temporary file + rename), so
a part either holds its whole batch or does not exist; together the parts are one
Parquet dataset with one row per run.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow.parquet as pq

from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_write_bytes

RUNS_DIR = "runs"
SPEC_FILE = "sweep.json"


def part_path(out: Path, batch: str) -> Path:
    """Where the part file of batch ``batch`` goes."""
    return Path(out) / RUNS_DIR / f"part-{batch}.parquet"


def write_part(out: Path, batch: str, rows: list[dict[str, Any]]) -> Path:
    """Write one batch's rows as a Parquet part, atomically."""
    buf = io.BytesIO()
    pd.DataFrame(rows).to_parquet(buf, index=False)
    path = part_path(out, batch)
    atomic_write_bytes(path, buf.getvalue())
    return path


def write_spec(out: Path, plan_json: dict[str, Any]) -> None:
    """Write the expanded sweep (``sweep.json``)."""
    atomic_write_bytes(Path(out) / SPEC_FILE, json.dumps(plan_json, indent=1).encode())


def read_spec(out: Path) -> dict[str, Any] | None:
    """The expanded sweep of a results folder, if any."""
    p = Path(out) / SPEC_FILE
    return json.loads(p.read_text()) if p.is_file() else None


def _parts(out: Path) -> list[Path]:
    return sorted((Path(out) / RUNS_DIR).glob("part-*.parquet"))


def stored_hashes(out: Path) -> set[str]:
    """Run hashes already stored in ``out`` (reads only that column)."""
    done: set[str] = set()
    for p in _parts(out):
        done.update(pq.read_table(p, columns=["run_hash"]).column("run_hash").to_pylist())
    return done


def load_results(out: str | Path, *, spec_only: bool = True) -> pd.DataFrame:
    """All stored runs of a sweep folder as one DataFrame, ordered by variant.

    Parameters
    ----------
    out : path
        The sweep's output folder.
    spec_only : bool
        Keep only the runs of the folder's current ``sweep.json`` (a folder reused by an
        edited sweep may hold runs of the earlier one), with their current variant index.
    """
    out = Path(out)
    parts = _parts(out)
    if not parts:
        raise ScenarioError(f"{out}: no sweep results (no {RUNS_DIR}/part-*.parquet)")
    df = pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)
    df = df.drop_duplicates("run_hash", keep="last")
    spec = read_spec(out) if spec_only else None
    if spec is not None:
        order = {r["run_hash"]: r["variant"] for r in spec["runs"]}
        df = df[df["run_hash"].isin(order)].copy()
        df["variant"] = df["run_hash"].map(order).astype("int64")
    return df.sort_values("variant", kind="stable").reset_index(drop=True)
