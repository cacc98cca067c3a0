"""Sweeps on the contact engines: MuJoCo and DART rows are the embedded engine's rows.

A 2-run sweep of 1 s (one run that completes, one that exceeds a tight tracking-error
limit at once) on each engine, serial: the same columns in the same order, the engine
in every row, the diverged run recorded with its robot, time and cause; a sweep asking
for an engine whose extra is missing is refused in one line before any run.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from conftest import cli_exit

from platoonlab.sweep import expand, load_results, parse_sweep, run_sweep

#: One variant that completes, one that diverges at its first control instants.
LIMITS = {"limits.max_tracking_error": {"values": [10.0, 0.02]}}


def sweep_data(engine: str) -> dict[str, Any]:
    """paper-short cut to 1 s, the proposed ASMC, the two tracking-error limits."""
    return {"name": "engines", "base": "paper-short", "engine": engine, "controllers": ["proposed"],
            "fixed": {"timing.duration": 1.0, "timing.steady_after": 0.5}, "factors": LIMITS}  # fmt: skip


def rows_of(engine: str, out: Path) -> pd.DataFrame:
    run_sweep(expand(parse_sweep(sweep_data(engine))), out, serial=True)
    return load_results(out).sort_values("limits.max_tracking_error", ascending=False).reset_index(drop=True)


@pytest.fixture(scope="module")
def embedded_rows(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    return rows_of("embedded", tmp_path_factory.mktemp("embedded"))


@pytest.mark.parametrize("engine, package", [("mujoco", "mujoco"), ("dart", "dartpy")])
def test_a_contact_sweep_has_the_embedded_columns_and_keeps_its_divergence(
    engine: str, package: str, embedded_rows: pd.DataFrame, tmp_path: Path
) -> None:
    pytest.importorskip(package)
    df = rows_of(engine, tmp_path)
    assert list(df.columns) == list(embedded_rows.columns)
    assert len(df) == 2 and (df["engine"] == engine).all()
    # the engine is part of the run hash: one folder keeps each engine's runs apart
    assert not set(df["run_hash"]) & set(embedded_rows["run_hash"])
    ok, div = df.iloc[0], df.iloc[1]
    assert ok["status"] == "ok" and ok["message"] == ""
    assert 0 < ok["robot1.rms_x"] < 1 and ok["string_verdict"] != ""
    assert div["status"] == "diverged", div["message"]
    assert div["message"].startswith("simulation diverged: robot1 at t = 0.0")
    assert "limits.max_tracking_error = 0.02 m" in div["message"]
    # a diverged row keeps the metrics of its samples before the divergence
    assert div["robot1.rms_x"] == div["robot1.rms_x"]  # not NaN


def test_a_sweep_on_an_engine_without_its_extra_is_one_line(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "dartpy", None)
    for mod in ("platoonlab.engine.dart_engine", "platoonlab.engine.dart_model"):
        monkeypatch.delitem(sys.modules, mod, raising=False)
    toml = tmp_path / "s.toml"
    toml.write_text('base = "paper-short"\nengine = "dart"\n[fixed]\n"timing.duration" = 1.0\n'
                    '"timing.steady_after" = 0.5\n[factors."platoon.gap"]\nvalues = [1.0, 1.2]\n')
    out = tmp_path / "out"
    assert cli_exit("sweep", str(toml), "--serial", "--out", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'dartpy'" in err[0] and "platoonlab[dart]" in err[0], err
    assert not out.exists()


def test_engine_option_overrides_the_file(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    toml = tmp_path / "s.toml"
    toml.write_text('base = "paper-short"\ncontrollers = ["standard"]\n[fixed]\n"timing.duration" = 0.5\n'
                    '"timing.steady_after" = 0.25\n[factors."platoon.gap"]\nvalues = [1.0, 1.2]\n')
    out = tmp_path / "out"
    assert cli_exit("sweep", str(toml), "--serial", "--engine", "mujoco", "--out", str(out)) == 0
    df = load_results(out)
    assert len(df) == 2 and (df["engine"] == "mujoco").all() and (df["status"] == "ok").all()
