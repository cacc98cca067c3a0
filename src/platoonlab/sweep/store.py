"""The results folder: ``sweep.json`` and one Parquet part file per finished batch.

``DIR/runs/part-<batch>.<sha>.parquet`` is written atomically (temporary file +
rename), so a part either holds its whole batch or does not exist; ``<sha>`` is the
start of the SHA-256 of the file's bytes. Every read checks it, the Parquet schema and
the row count: a part that fails (truncated, corrupted, edited) is moved to
``DIR/runs/corrupt/``, reported by name and never read as data; its runs count as not
stored, so the next ``sweep`` recomputes them. Together the good parts are one Parquet
dataset with one row per run.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import warnings
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from platoonlab.errors import PlatoonlabNote, ScenarioError
from platoonlab.io import atomic_write_bytes

RUNS_DIR = "runs"
SPEC_FILE = "sweep.json"
#: Where unreadable parts are moved (inside ``DIR/runs``).
CORRUPT_DIR = "corrupt"
#: Columns every part has.
REQUIRED = ("run_hash", "variant", "controller", "status")
_DIGEST = 16


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:_DIGEST]


def part_path(out: Path, batch: str, digest: str) -> Path:
    """Where the part file of batch ``batch`` with content digest ``digest`` goes.

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    batch : str
        The batch id (:func:`platoonlab.sweep.batches.batch_id`).
    digest : str
        Start (16 hex digits) of the SHA-256 of the part file's bytes.

    Returns
    -------
    Path
        ``out/runs/part-<batch>.<digest>.parquet``.
    """
    return Path(out) / RUNS_DIR / f"part-{batch}.{digest}.parquet"


def write_part(out: Path, batch: str, rows: list[dict[str, Any]]) -> Path:
    """Write one batch's rows as a Parquet part named by its checksum, atomically.

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    batch : str
        The batch id.
    rows : list of dict
        One row per run (column -> value), as :func:`platoonlab.sweep.worker.execute_batch`
        returns them; must include the :data:`REQUIRED` columns.

    Returns
    -------
    Path
        The part file written (see :func:`part_path`).
    """
    buf = io.BytesIO()
    pd.DataFrame(rows).to_parquet(buf, index=False)
    data = buf.getvalue()
    path = part_path(out, batch, _digest(data))
    atomic_write_bytes(path, data)
    return path


def read_part(path: Path) -> pa.Table:
    """A verified part: checksum, Parquet schema and row count.

    Parameters
    ----------
    path : Path
        A part file ``part-<batch>.<digest>.parquet`` (a name without ``.<digest>`` is
        read without the checksum test).

    Returns
    -------
    pyarrow.Table
        The part's rows (at least one, with the :data:`REQUIRED` columns).

    Raises
    ------
    ValueError
        Saying what is wrong with the part.
    """
    data = Path(path).read_bytes()
    stem = Path(path).name[: -len(".parquet")]
    _, dot, digest = stem.partition(".")
    if dot and digest != _digest(data):
        raise ValueError("checksum mismatch (the file was truncated or changed)")
    try:
        pf = pq.ParquetFile(io.BytesIO(data))
        table = pf.read()
    except Exception as exc:  # noqa: BLE001 - any parse failure makes the part unreadable
        raise ValueError(f"not a readable Parquet file ({type(exc).__name__})") from None
    missing = [c for c in REQUIRED if c not in table.column_names]
    if missing:
        raise ValueError(f"missing columns {', '.join(missing)}")
    if table.num_rows != pf.metadata.num_rows or table.num_rows == 0:
        raise ValueError(f"{table.num_rows} rows where the file says {pf.metadata.num_rows}")
    return table


def verified_parts(out: Path) -> tuple[list[tuple[Path, pa.Table]], list[str]]:
    """The good parts of ``out`` with their tables, and the names of the parts set aside.

    A bad part is moved to ``runs/corrupt/`` and reported with a :class:`PlatoonlabNote`.

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    """
    good: list[tuple[Path, pa.Table]] = []
    bad: list[str] = []
    for p in _parts(out):
        try:
            good.append((p, read_part(p)))
        except (ValueError, OSError) as exc:
            corrupt = p.parent / CORRUPT_DIR
            corrupt.mkdir(exist_ok=True)
            os.replace(p, corrupt / p.name)
            bad.append(p.name)
            warnings.warn(
                PlatoonlabNote(
                    f"{out}: sweep part {p.name} is unreadable ({exc}); moved to"
                    f" {RUNS_DIR}/{CORRUPT_DIR}/, its runs count as not stored"
                ),
                stacklevel=2,
            )
    return good, bad


def write_spec(out: Path, plan_json: dict[str, Any]) -> None:
    """Write the expanded sweep (``sweep.json``), atomically.

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    plan_json : dict
        The expanded sweep (:meth:`platoonlab.sweep.expand.SweepPlan.to_json`).
    """
    atomic_write_bytes(Path(out) / SPEC_FILE, json.dumps(plan_json, indent=1).encode())


def read_spec(out: Path) -> dict[str, Any] | None:
    """The expanded sweep of a results folder, if any.

    Parameters
    ----------
    out : Path
        The sweep's results folder.

    Returns
    -------
    dict or None
        The content of ``out/sweep.json``; ``None`` when the folder has none.

    Raises
    ------
    ScenarioError
        When ``sweep.json`` is unreadable or has no ``runs`` list.
    """
    p = Path(out) / SPEC_FILE
    if not p.is_file():
        return None
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (ValueError, OSError):
        raise ScenarioError(f"{p}: not a readable sweep.json; rerun the sweep to rewrite it") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("runs"), list):
        raise ScenarioError(f"{p}: not a sweep.json of platoonlab; rerun the sweep to rewrite it")
    return doc


def _parts(out: Path) -> list[Path]:
    return sorted((Path(out) / RUNS_DIR).glob("part-*.parquet"))


def stored_hashes(out: Path) -> set[str]:
    """Run hashes stored in the verified parts of ``out`` (bad parts are set aside).

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    """
    return check_store(out)[0]


def check_store(out: Path) -> tuple[set[str], list[str]]:
    """Run hashes of the verified parts of ``out``, and the names of the parts set aside.

    Parameters
    ----------
    out : Path
        The sweep's results folder.
    """
    good, bad = verified_parts(out)
    done: set[str] = set()
    for _, table in good:
        done.update(table.column("run_hash").to_pylist())
    return done, bad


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
    good, _ = verified_parts(out)
    if not good:
        raise ScenarioError(f"{out}: no sweep results (no readable {RUNS_DIR}/part-*.parquet)")
    df = pd.concat([t.to_pandas() for _, t in good], ignore_index=True)
    df = df.drop_duplicates("run_hash", keep="last")
    spec = read_spec(out) if spec_only else None
    if spec is not None:
        order = {r["run_hash"]: r["variant"] for r in spec["runs"]}
        df = df[df["run_hash"].isin(order)].copy()
        df["variant"] = df["run_hash"].map(order).astype("int64")
    return df.sort_values("variant", kind="stable").reset_index(drop=True)
