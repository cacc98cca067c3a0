"""SIGKILL at random moments: no output folder or a complete one; the next run cleans up."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from hostile import tiny_scenario, write_toml

import platoonlab
from platoonlab.io import MARKER
from platoonlab.sweep import load_results

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]
#: The subprocesses import this checkout's package whatever their working folder.
ENV = {**os.environ, "PYTHONPATH": str(Path(platoonlab.__file__).resolve().parents[1])}
#: Seeded kill moments (s after start); printed on failure through the test id.
SEED = 12
KILLS = 2


def _kill_after(args: list[str], delay: float, cwd: Path) -> int | None:
    proc = subprocess.Popen(
        [*CLI, *args], cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV
    )
    try:
        proc.wait(timeout=delay)
        return proc.returncode  # finished before the kill
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        return None


def _commands(root: Path) -> dict[str, list[str]]:
    f = write_toml(root / "s.toml", tiny_scenario(duration=2.0, steady_after=1.0))
    sw = root / "sw.toml"
    sw.write_text(
        'base = "paper-short"\ncontrollers = ["proposed"]\nbatch_size = 1\n'
        '[fixed]\n"timing.duration" = 0.5\n"timing.steady_after" = 0.1\n'
        '[factors."platoon.gap"]\nvalues = [1.0, 1.1, 1.2, 1.3]\n'
    )
    return {
        "run": ["run", str(f), "--out", "OUT"],
        "paper": ["paper", "--out", "OUT", "--no-figures"],
        "sweep": ["sweep", str(sw), "--serial", "--out", "OUT"],
        "tune": ["tune", str(f), "--trials", "2", "--batch", "1", "--study", "OUT"],
    }


def _complete(kind: str, out: Path) -> bool:
    if kind in ("run", "paper"):
        names = (MARKER, "metrics.json", "timeseries.parquet", "scenario.toml")
        return all((out / n).is_file() for n in names)
    return (out / MARKER).is_file()


@pytest.mark.parametrize("kind", ["run", "paper", "sweep", "tune"])
def test_sigkill_leaves_nothing_or_a_complete_folder(tmp_path: Path, kind: str) -> None:
    if kind == "tune":
        pytest.importorskip("optuna")
    rng = random.Random(f"{SEED}-{kind}")
    args = _commands(tmp_path)[kind]
    outs = []
    for i in range(KILLS):
        out = tmp_path / f"{kind}{i}"
        delay = rng.uniform(1.0, 8.0)
        rc = _kill_after([a.replace("OUT", str(out)) for a in args], delay, tmp_path)
        assert rc in (None, 0, 3), (kind, delay, rc)
        outs.append((out, delay))
        if out.exists():
            assert _complete(kind, out), f"{kind} killed after {delay:.2f} s left a partial {out}"
    if kind == "sweep":  # a killed sweep resumes to the full result
        for out, _ in outs:
            done = subprocess.run(
                [*CLI, *[a.replace("OUT", str(out)) for a in args]],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=300,
                env=ENV,
            )
            assert done.returncode == 0, done.stderr
            assert len(load_results(out)) == 4
    # The next run into the same parent removes every scratch folder the kills left.
    nxt = subprocess.run(
        [
            *CLI,
            "run",
            str(tmp_path / "s.toml"),
            "--out",
            str(tmp_path / "next"),
            "--no-figures",
            "-c",
            "proposed",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=ENV,
    )
    assert nxt.returncode == 0, nxt.stderr
    stray = [
        p.name for p in tmp_path.iterdir() if ".tmp-" in p.name or ".old-" in p.name or p.suffix == ".lock"
    ]
    assert not stray, stray
