"""Wall time of ``platoonlab paper`` end to end: cold compile and cached.

Run: ``.venv/bin/python bench/paper_walltime.py [--repeat 3]``. Each measurement is a
fresh process (``platoonlab paper --out TMP``): "cold" with an empty numba cache
directory (the kernel compiles), "cached" with a warm one. Also times the same command
with ``--no-figures`` to separate simulation from plotting. A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _time(args: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path)
    opts = ap.parse_args()
    exe = [sys.executable, "-c", "from platoonlab.cli import main; main()"]
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba"))
        out = str(Path(tmp) / "out")
        cold = _time([*exe, "paper", "--out", out], env)
        cached = min(_time([*exe, "paper", "--out", out], env) for _ in range(opts.repeat))
        no_fig = min(_time([*exe, "paper", "--no-figures", "--out", out], env) for _ in range(opts.repeat))
        startup = min(_time([*exe, "--help"], env) for _ in range(opts.repeat))
    res = {
        "cold_s": cold,
        "cached_s": cached,
        "cached_no_figures_s": no_fig,
        "cli_startup_s": startup,
        "compile_s_estimate": cold - cached,
    }
    for k, v in res.items():
        print(f"{k:>22}: {v:6.2f} s")
    if opts.json:
        opts.json.write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
