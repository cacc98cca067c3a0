"""Output folders: file modes, the marker, --force, stale scratch, the lock, sweep parts, exit codes."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from hostile import invoke, tiny_scenario, tree, write_toml

from platoonlab.io import MARKER, _try_lock, _unlock, atomic_dir, atomic_write_bytes, claim_output
from platoonlab.sweep import load_results
from platoonlab.sweep.store import CORRUPT_DIR

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]


def mode(p: Path) -> int:
    return stat.S_IMODE(p.stat().st_mode)


@pytest.mark.parametrize(("umask", "expected"), [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_files_keep_the_umask(tmp_path: Path, umask: int, expected: int) -> None:
    old = os.umask(umask)
    try:
        atomic_write_bytes(tmp_path / "f.bin", b"x")
        with atomic_dir(tmp_path / "d") as tmp:
            (tmp / "plain.txt").write_text("y")
    finally:
        os.umask(old)
    assert mode(tmp_path / "f.bin") == expected
    assert mode(tmp_path / "d" / MARKER) == expected == mode(tmp_path / "d" / "plain.txt")
    assert mode(tmp_path / "d") == expected | ((expected & 0o444) >> 2)  # rwx where rw


def test_run_outputs_are_0644_and_marked(tmp_path: Path, capsys: Any) -> None:
    old = os.umask(0o022)
    try:
        f = write_toml(tmp_path / "s.toml", tiny_scenario())
        rc, _, err = invoke(["run", f, "--out", tmp_path / "o", "-c", "proposed"], capsys)
    finally:
        os.umask(old)
    assert rc == 0, err
    files = [p for p in (tmp_path / "o").rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {MARKER, "report.html", "metrics.json", "timeseries.parquet"}
    assert {oct(mode(p)) for p in files} == {oct(0o644)}
    assert tree(tmp_path) - {"s.toml"} == {"o"} | {f"o/{x}" for x in tree(tmp_path / "o")}


def test_a_folder_platoonlab_did_not_write_is_refused_unless_forced(tmp_path: Path, capsys: Any) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    f = write_toml(tmp_path / "s.toml", tiny_scenario())
    args = ["run", f, "--out", mine, "--no-figures", "-c", "proposed"]
    rc, _, err = invoke(args, capsys)
    assert rc == 2 and "was not written by platoonlab" in err and "--force" in err
    assert (mine / "thesis.tex").read_text() == "precious" and tree(mine) == {"thesis.tex"}
    assert tree(tmp_path) == {"s.toml", "mine", "mine/thesis.tex"}
    rc, _, err = invoke([*args, "--force"], capsys)
    assert rc == 0 and not (mine / "thesis.tex").exists() and (mine / MARKER).is_file()
    rc, _, err = invoke(args, capsys)  # ours now: replaced without --force
    assert rc == 0, err
    (tmp_path / "empty").mkdir()
    rc, _, err = invoke(["run", f, "--out", tmp_path / "empty", "--no-figures", "-c", "proposed"], capsys)
    assert rc == 0, err
    (tmp_path / "afile").write_text("")
    rc, _, err = invoke(["run", f, "--out", tmp_path / "afile", "--no-figures"], capsys)
    assert rc == 2 and "exists and is not a folder" in err


def test_scratch_of_killed_runs_is_cleaned_by_the_next_run(tmp_path: Path, capsys: Any) -> None:
    for name in (".o.tmp-abc123", ".o.old-4242", ".other.tmp-x", ".busy.tmp-y"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "big.parquet").write_bytes(b"0" * 1000)
    (tmp_path / ".unrelated").mkdir()
    fd = _try_lock(tmp_path / ".busy.lock")  # a live writer of ./busy (another fd: flock conflicts)
    assert fd is not None
    try:
        f = write_toml(tmp_path / "s.toml", tiny_scenario())
        rc, _, err = invoke(["run", f, "--out", tmp_path / "o", "--no-figures", "-c", "proposed"], capsys)
        assert rc == 0, err
    finally:
        _unlock(tmp_path / ".busy.lock", fd)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".busy.tmp-y", ".unrelated", "o", "s.toml"]


def test_a_second_concurrent_writer_fails_fast(tmp_path: Path, capsys: Any) -> None:
    data = tiny_scenario(duration=30.0, steady_after=1.0)
    f = write_toml(tmp_path / "s.toml", data)
    out = tmp_path / "o"
    first = subprocess.Popen(
        [*CLI, "run", str(f), "--out", str(out), "--no-figures", "-c", "proposed"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / ".o.lock").exists():
            assert first.poll() is None and time.monotonic() < deadline, first.communicate()
            time.sleep(0.05)
        t0 = time.perf_counter()
        rc, _, err = invoke(["run", f, "--out", out, "--no-figures", "-c", "proposed"], capsys)
        took = time.perf_counter() - t0
    finally:
        o, e = first.communicate(timeout=300)
    assert rc == 1 and "another platoonlab process is writing" in err and took < 5, (err, took)
    assert first.returncode == 0, e
    assert "wrote" in o and (out / MARKER).is_file() and (out / "timeseries.parquet").is_file()
    assert not (tmp_path / ".o.lock").exists()  # released and removed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o", "s.toml"]


def test_the_lock_is_reentrant_in_one_process(tmp_path: Path) -> None:
    with claim_output(tmp_path / "o"), atomic_dir(tmp_path / "o") as tmp:
        (tmp / "x").write_text("1")
    assert (tmp_path / "o" / "x").read_text() == "1" and not (tmp_path / ".o.lock").exists()


# ---------------------------------------------------------------- sweep store


def sweep_file(tmp_path: Path, extra: str = "", factors: str = "") -> Path:
    f = tmp_path / "sw.toml"
    f.write_text(
        'base = "paper-short"\ncontrollers = ["proposed"]\nbatch_size = 1\n'
        + extra
        + '[fixed]\n"timing.duration" = 0.05\n"timing.steady_after" = 0.02\n'
        + (factors or '[factors."platoon.gap"]\nvalues = [1.0, 1.1, 1.2]\n')
    )
    return f


@pytest.mark.parametrize("damage", ["truncate", "empty", "flip", "foreign"])
def test_a_bad_part_is_reported_set_aside_and_recomputed(tmp_path: Path, capsys: Any, damage: str) -> None:
    f = sweep_file(tmp_path)
    out = tmp_path / "o"
    rc, _, err = invoke(["sweep", f, "--serial", "--out", out], capsys)
    assert rc == 0, err
    good = load_results(out)
    parts = sorted((out / "runs").glob("part-*.parquet"))
    assert len(parts) == 3
    victim = parts[1]
    data = victim.read_bytes()
    if damage == "truncate":
        victim.write_bytes(data[: len(data) // 2])
    elif damage == "empty":
        victim.write_bytes(b"")
    elif damage == "flip":  # same length, one byte changed in the middle
        i = len(data) // 2
        victim.write_bytes(data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1 :])
    else:  # a readable Parquet file of the wrong shape, under a part's name
        pd.DataFrame({"a": [1]}).to_parquet(victim.with_name("part-0000.parquet"))
        victim = victim.with_name("part-0000.parquet")
    rc, out_text, err = invoke(["sweep-report", out], capsys)
    assert rc == 0, err
    assert f"sweep part {victim.name} is unreadable" in err and "Traceback" not in err
    assert (out / "runs" / CORRUPT_DIR / victim.name).is_file() and not victim.exists()
    rc, out_text, err = invoke(["sweep", f, "--serial", "--out", out], capsys)
    assert rc == 0, err
    expected = 0 if damage == "foreign" else 1
    assert f"{expected} runs in {expected} batches" in out_text
    cols = [c for c in good.columns if c not in ("elapsed",)]
    pd.testing.assert_frame_equal(load_results(out)[cols], good[cols])


# ---------------------------------------------------------------- exit codes of diverged runs


def test_a_sweep_with_diverged_runs_exits_3_unless_expected(tmp_path: Path, capsys: Any) -> None:
    factors = '[factors."limits.max_tracking_error"]\nvalues = [1e-9, 10.0]\n'
    f = sweep_file(tmp_path, factors=factors)
    rc, _, err = invoke(["sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 3 and "1 of 2 runs diverged" in err, err
    f = sweep_file(tmp_path, extra="expect_divergence = true\n", factors=factors)
    rc, out, err = invoke(["sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 0 and "1 of 2 runs diverged (expected" in out, err


def test_tune_with_diverged_trials_exits_3(tmp_path: Path, capsys: Any) -> None:
    pytest.importorskip("optuna")
    data = tiny_scenario()
    data["limits"]["max_tracking_error"] = 1e-9
    f = write_toml(tmp_path / "s.toml", data)
    rc, _, err = invoke(["tune", f, "--trials", "2", "--batch", "2", "--study", tmp_path / "study"], capsys)
    assert rc == 3 and "2 of 2 trials diverged" in err, err
    assert (tmp_path / "study" / MARKER).is_file() and (tmp_path / "study" / "best.toml").is_file()


def test_compare_engines_with_diverged_runs_exits_3(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("mujoco")
    from platoonlab.cli import engine_runs

    data = tiny_scenario()
    data["limits"]["max_tracking_error"] = 0.03  # the references start at speed: diverges at ~0.02 s
    f = write_toml(tmp_path / "s.toml", data)
    two = ["--engines", "embedded,mujoco"]  # the two-engine report; DART is compared in test_compare_engines
    rc, _, err = invoke(["compare-engines", f, "-c", "proposed", "--out", tmp_path / "o", *two], capsys)
    # Both runs diverge; their samples up to the divergence are kept and the folder is
    # written, and the exit code says so.
    assert rc == 3 and "2 of 2 runs diverged" in err, err
    assert (tmp_path / "o" / "compare.json").is_file()
    # A MuJoCo run that diverges keeps its samples and the report is written: still exit 3.
    real = engine_runs.run_engines

    def mujoco_diverges(*a: Any, **k: Any) -> Any:
        results, info = real(*a, **k)
        for (eng, _), row in info.items():
            if eng == "mujoco":
                row["diverged"] = "simulation diverged: robot2 at t = 0.030 s: test"
        return results, info

    monkeypatch.setattr(engine_runs, "run_engines", mujoco_diverges)
    f = write_toml(tmp_path / "s.toml", tiny_scenario())
    rc, _, err = invoke(["compare-engines", f, "-c", "proposed", "--out", tmp_path / "o", *two], capsys)
    assert rc == 3 and "1 of 2 runs diverged" in err, err
    assert (tmp_path / "o" / "compare.json").is_file()
