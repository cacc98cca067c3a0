"""Measurements that need a fresh process: compile time, cached start, memory, the CLI.

Each runs a small script in a subprocess (the same interpreter) and reads one JSON
line back, so the parent's imports and numba caches do not affect the numbers.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

_FIRST_STEP = """
import json, time, warnings
warnings.filterwarnings("ignore")
from platoonlab.engine import embedded
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario
sc = builtin("paper")
sc = sc.model_copy(update={"timing": sc.timing.model_copy(update={"duration": sc.timing.control_period})})
embedded.run(compile_scenario(sc), "proposed", log=False)
print(json.dumps({"done": time.time()}))
"""

_MEMORY = """
import json, sys, warnings
warnings.filterwarnings("ignore")
from bench.workloads import batch_worlds, status_kib
from platoonlab.engine import embedded
n, duration = int(sys.argv[1]), float(sys.argv[2])
worlds, ctrls = batch_worlds(n, duration)
embedded.run_batch(worlds[:2], ctrls[:2], log=False)  # load the kernel
before = status_kib()["VmRSS"]
embedded.run_batch(worlds, ctrls, log=False)
after = status_kib()
print(json.dumps({"rss_before_mib": before / 1024, "peak_rss_mib": after["VmHWM"] / 1024,
                  "delta_mib": (after["VmHWM"] - before) / 1024}))
"""


def _last_json(out: str) -> dict[str, Any]:
    for line in reversed(out.strip().splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"no result from the subprocess:\n{out}")


def _first_step(env: dict[str, str]) -> float:
    t0 = time.time()
    proc = subprocess.run(
        [sys.executable, "-c", _FIRST_STEP], env=env, capture_output=True, text=True, check=True
    )
    return _last_json(proc.stdout)["done"] - t0


def compile_times() -> dict[str, float]:
    """Seconds from process start to the first simulated step: cold and cached.

    Cold uses an empty ``NUMBA_CACHE_DIR`` (everything compiles); cached is a second
    process on that cache. Neither touches the repository's ``__pycache__``.
    """
    cache = tempfile.mkdtemp(prefix="platoonlab-bench-numba-")
    try:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = _first_step(env)
        cached = min(_first_step(env) for _ in range(2))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return {"cold_s": cold, "cached_s": cached}


def batch_memory(worlds: int, duration: float) -> dict[str, float]:
    """Peak memory of one ``run_batch(..., log=False)`` of ``worlds`` worlds.

    Reported as the process's high-water mark (VmHWM) and its rise over the resident
    set just before the call (inputs already built, kernel loaded). Without time
    series the memory does not depend on the duration.
    """
    root = str(Path(__file__).resolve().parent.parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run(
        [sys.executable, "-c", _MEMORY, str(worlds), str(duration)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=root,
    )
    out = _last_json(proc.stdout)
    out["worlds"] = worlds
    return out


def cli_paper(figures: bool) -> dict[str, Any]:
    """Wall time of ``platoonlab paper --out TMP`` (best of two; the first warms caches)."""
    exe = shutil.which("platoonlab") or str(Path(sys.executable).with_name("platoonlab"))
    args = [exe, "paper", "--out"]
    walls = []
    for _ in range(2):
        out = tempfile.mkdtemp(prefix="platoonlab-bench-cli-")
        try:
            cmd = [*args, str(Path(out) / "paper")] + ([] if figures else ["--no-figures"])
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                return {
                    "wall_s": None,
                    "error": (proc.stderr or proc.stdout).strip()[-300:],
                    "figures": figures,
                }
        finally:
            shutil.rmtree(out, ignore_errors=True)
    return {"wall_s": min(walls), "first_wall_s": walls[0], "figures": figures}


def cli_help(rounds: int = 5) -> dict[str, Any]:
    """Wall time of ``platoonlab --help`` in a fresh process: median and best of ``rounds``.

    What a user waits for before any command answers (help, a bad option, a missing file).

    Parameters
    ----------
    rounds : int
        Fresh processes timed.
    """
    exe = shutil.which("platoonlab") or str(Path(sys.executable).with_name("platoonlab"))
    walls = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        subprocess.run([exe, "--help"], capture_output=True, text=True)
        walls.append(time.perf_counter() - t0)
    walls.sort()
    return {"median_s": walls[len(walls) // 2], "best_s": walls[0], "rounds": rounds}
