"""Runs of a plugin law across processes: a run folder read where the plugin cannot be
imported, the plugin's kernel loaded from the disk cache by a second process, and a sweep
of a plugin law on a real Dask cluster (a scheduler and two workers on loopback)."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "super_twisting.py"
MAIN = "import sys; from platoonlab.cli import main; main()"


def _env(*paths: Path) -> dict[str, str]:
    """The environment of a child process: the package's sources and ``paths`` importable."""
    src = Path(__import__("platoonlab").__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = os.pathsep.join(str(p) for p in (src, *paths))
    return env


def _cli(
    *args: str, cwd: Path, paths: tuple[Path, ...] = (), timeout: float = 600
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", MAIN, *args],
        cwd=cwd,
        env=_env(*paths),
        text=True,
        capture_output=True,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def plugin(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(folder of a copy of examples/super_twisting.py, a 1 s scenario naming it)."""
    base = tmp_path_factory.mktemp("sta")
    mod = base / "plugin"
    mod.mkdir()
    shutil.copy(EXAMPLE, mod / "super_twisting.py")
    text = (ROOT / "examples" / "super_twisting.toml").read_text()
    text = text.replace("duration = 10.0", "duration = 1.0")
    text = text.replace("steady_after = 5.0", "steady_after = 0.5")
    scen = base / "sta.toml"
    scen.write_text(text)
    return mod, scen


@pytest.fixture(scope="module")
def run_folder(plugin: tuple[Path, Path]) -> Path:
    """A plugin run made in a process where the plugin is importable."""
    mod, scen = plugin
    out = scen.parent / "run"
    p = _cli(
        "run",
        str(scen),
        "-c",
        "super_twisting",
        "--out",
        str(out),
        "--no-figures",
        cwd=scen.parent,
        paths=(mod,),
    )
    assert p.returncode == 0, p.stderr
    return out


def test_run_folder_records_its_law(run_folder: Path) -> None:
    rec = json.loads((run_folder / "laws.json").read_text())["super_twisting"]
    assert rec["type"] == "super_twisting:SuperTwisting"
    assert rec["law"] == "super_twisting:super_twisting_law"
    assert rec["source_sha256"] == hashlib.sha256(EXAMPLE.read_bytes()).hexdigest()
    assert rec["config"]["k1_v"] == 1.5 and rec["params"][4] == 1.5 and len(rec["state0"]) == 4
    assert rec["state_names"] == ["int_ev", "int_ew", "w_v", "w_w"]


def test_plugin_run_folder_travels(run_folder: Path, tmp_path: Path) -> None:
    """export, render, check-bounds and pl.load_run in a process that cannot import the plugin;
    running it there says in one line that it needs the law (exit 2)."""
    moved = tmp_path / "elsewhere"
    shutil.copytree(run_folder, moved)
    p = _cli("export", str(moved), "--mcap", str(tmp_path / "run.mcap"), cwd=tmp_path)
    assert p.returncode == 0 and (tmp_path / "run.mcap").stat().st_size > 0, p.stderr
    p = _cli(
        "render",
        str(moved),
        "--video",
        str(tmp_path / "run.gif"),
        "--duration",
        "0.3",
        "--fps",
        "5",
        cwd=tmp_path,
    )
    assert p.returncode == 0 and (tmp_path / "run.gif").is_file(), p.stderr
    p = _cli("check-bounds", str(moved), "--no-plots", cwd=tmp_path)
    assert p.returncode in (0, 4) and (moved / "bounds" / "bounds.json").is_file(), p.stderr
    code = (
        "import platoonlab as pl\n"
        f"r = pl.load_run({str(moved)!r})\n"
        "cfg = r.scenario.controllers['super_twisting']\n"
        "assert r.kind == 'run' and r.frame is not None and cfg.k1_v == 1.5, r\n"
        "try:\n    pl.run(r.scenario)\nexcept pl.ScenarioError as exc:\n    print(exc)\n"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=_env(), text=True, capture_output=True, timeout=300
    )
    assert p.returncode == 0, p.stderr
    assert "needs its law 'super_twisting:SuperTwisting'" in p.stdout and "sha256" in p.stdout, p.stdout
    p = _cli("run", str(moved / "scenario.toml"), "--out", str(tmp_path / "again"), cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "cannot import the module 'super_twisting'" in p.stderr


def test_second_process_compiles_nothing(plugin: tuple[Path, Path], run_folder: Path) -> None:
    """The plugin's kernels are cached on disk: a second process prints no compile note."""
    mod, scen = plugin
    t0 = time.perf_counter()
    p = _cli(
        "run",
        str(scen),
        "-c",
        "super_twisting",
        "--out",
        str(scen.parent / "second"),
        "--no-figures",
        cwd=scen.parent,
        paths=(mod,),
    )
    assert p.returncode == 0, p.stderr
    assert "compiling the engine" not in p.stderr, (p.stderr, time.perf_counter() - t0)


def _start(args: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        args, stdout=log.open("w"), stderr=subprocess.STDOUT, env=env, start_new_session=True
    )


def _stop(procs: list[subprocess.Popen]) -> None:
    for proc in reversed(procs):
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
    for proc in reversed(procs):
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def test_plugin_sweep_on_a_dask_cluster(plugin: tuple[Path, Path], run_folder: Path, tmp_path: Path) -> None:
    """``platoonlab sweep --scheduler`` of a plugin law on a scheduler and two worker processes
    on 127.0.0.1 (random ports); the workers load the plugin's kernel from the disk cache."""
    pytest.importorskip("dask.distributed")
    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("no dask command")
    mod, scen = plugin
    env = {**_env(mod), "NUMBA_DEBUG_CACHE": "1"}
    sched_file = tmp_path / "scheduler.json"
    procs: list[subprocess.Popen] = []
    try:
        sched = [
            dask,
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(sched_file),
        ]
        procs.append(_start(sched, tmp_path / "scheduler.log", env))
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert sched_file.is_file(), (tmp_path / "scheduler.log").read_text()
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            worker = [
                dask,
                "worker",
                "--scheduler-file",
                str(sched_file),
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--name",
                f"w{i}",
            ]
            procs.append(_start(worker, tmp_path / f"worker{i}.log", env))
        sweep = tmp_path / "sweep.toml"
        sweep.write_text(
            f'base = "{scen.as_posix()}"\nbatch_size = 1\ncontrollers = ["super_twisting"]\n'
            '[factors."controllers.super_twisting.k1_v"]\nvalues = [1.0, 2.0]\n'
        )
        p = _cli(
            "sweep",
            str(sweep),
            "--scheduler",
            address,
            "--out",
            str(tmp_path / "sw"),
            cwd=tmp_path,
            paths=(mod,),
            timeout=240,
        )
        logs = "".join((tmp_path / f"worker{i}.log").read_text() for i in range(2))
        assert p.returncode == 0, (p.stderr, logs[-3000:])
        import platoonlab as pl

        frame = pl.load_run(tmp_path / "sw").frame
        assert frame is not None and len(frame) == 2
        # The workers ran the plugin's kernel, loaded from the disk cache, never compiled.
        kernels = re.findall(r"\[cache\] data (loaded from|saved to) \S*run_law_\S*", logs)
        assert kernels and all(k == "loaded from" for k in kernels), logs[-3000:]
    finally:
        _stop(procs)
