"""``timeseries.parquet``: every logged channel with its unit and description.

The Parquet schema carries, per column, ``unit`` and ``description`` field metadata
(and ``formula`` for a column computed from others), and the file carries
``platoonlab.columns`` (the same as JSON) so a reader without platoonlab can tell what
each number is; all of it comes from :mod:`platoonlab.columns`. Besides the engine's
channels the file holds the zone name of each sample and the pair's gap errors
(docs/model.md §9.4).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from platoonlab import __version__
from platoonlab.columns import metadata
from platoonlab.engine.result import RunResult
from platoonlab.report.series import gap_error_series, straight_gap_error_series
from platoonlab.scenario.compile import CompiledScenario


def gap_error_columns(result: RunResult, world: CompiledScenario) -> tuple[np.ndarray, np.ndarray]:
    """Per-robot gap errors, shape (R, K) each: along the path and straight-line.

    Row k is the gap error of pair (k−1, k), desired minus actual gap (docs/model.md
    §9.4, :func:`~platoonlab.report.series.gap_error_series`); row 0 (the leader) is NaN.

    Parameters
    ----------
    result : RunResult
        A run with its time series.
    world : CompiledScenario
        The compiled scenario of the run (path length for the arc-length wrap).

    Returns
    -------
    along, line : numpy.ndarray, shape (R, K)
        Gap error (m) along the path and in a straight line.
    """
    s = result.channel("s_path")
    along = np.full(s.shape, np.nan)
    line = np.full(s.shape, np.nan)
    if s.shape[0] > 1:
        along[1:] = gap_error_series(result, world)
        line[1:] = straight_gap_error_series(result, world)
    return along, line


def run_frame(result: RunResult, world: CompiledScenario) -> pd.DataFrame:
    """The run's long table with the zone names and gap errors added.

    :meth:`RunResult.to_frame <platoonlab.engine.result.RunResult.to_frame>` (one row
    per robot and control sample), with ``zone_name`` after ``zone`` and the
    ``gap_error`` and ``gap_error_line`` columns of :func:`gap_error_columns`; units and
    meanings in :data:`platoonlab.columns.COLUMNS`.

    Parameters
    ----------
    result : RunResult
        A run with its time series.
    world : CompiledScenario
        The compiled scenario of the run.
    """
    df = result.to_frame()
    names = [*result.zone_names, "default"]
    zone = np.clip(df["zone"].to_numpy().astype(int), 0, len(names) - 1)
    df.insert(df.columns.get_loc("zone") + 1, "zone_name", pd.Categorical.from_codes(zone, categories=names))
    along, line = gap_error_columns(result, world)
    df["gap_error"] = along.reshape(-1)
    df["gap_error_line"] = line.reshape(-1)
    return df


def schema_metadata(df: pd.DataFrame) -> dict[str, dict[str, str]]:
    """Column -> ``{"unit", "description"[, "formula"]}`` for the columns of ``df``.

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`run_frame`; the entries are :mod:`platoonlab.columns`'s, and a
        column the registry lacks gets unit and description ``"?"``.
    """
    return metadata([str(c) for c in df.columns])


def write_timeseries(results: dict[str, RunResult], world: CompiledScenario, path: Path) -> Path:
    """Write all runs' samples to one Parquet file with units and descriptions.

    Parameters
    ----------
    results : dict of str to RunResult
        Runs with logs, by controller label.
    world : CompiledScenario
        The compiled scenario of the runs (path length for the gap wrap).
    path : Path
        Target file.

    Returns
    -------
    Path
        The written file.
    """
    df = pd.concat([run_frame(r, world) for r in results.values()], ignore_index=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = schema_metadata(df)
    fields = [f.with_metadata(meta[f.name]) for f in table.schema]
    file_meta = dict(table.schema.metadata or {})
    file_meta[b"platoonlab.columns"] = json.dumps(meta, ensure_ascii=False).encode()
    file_meta[b"platoonlab.version"] = __version__.encode()
    table = table.cast(pa.schema(fields, metadata=file_meta))
    pq.write_table(table, path)
    return Path(path)
