"""What an ensemble costs: ``platoonlab paper`` against ``platoonlab paper --ensemble 32``.

Run: ``.venv/bin/python -m bench.ensemble_cost [--rounds 3] [--size 32]``. Each round runs
the two commands one after the other in fresh processes, on a warm numba cache (a first
untimed round of each compiles what it needs), so a shared machine's drift hits both
alike; the medians and the median of the per-round ratios are reported. A benchmark, not
a test.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def _wall(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - t0


def measure(rounds: int = 3, size: int = 32) -> dict[str, Any]:
    """Medians of the two commands' wall times (s) and of their per-round ratio."""
    exe = shutil.which("platoonlab") or str(Path(sys.executable).with_name("platoonlab"))
    with tempfile.TemporaryDirectory(prefix="platoonlab-bench-ens-") as tmp:
        single = [exe, "paper", "--force", "--out", str(Path(tmp) / "single")]
        ensemble = [exe, "paper", "--force", "--ensemble", str(size), "--out", str(Path(tmp) / "ens")]
        _wall(single), _wall(ensemble)  # warm the caches
        a, b = [], []
        for _ in range(rounds):
            a.append(_wall(single))
            b.append(_wall(ensemble))
    ratio = statistics.median(y / x for x, y in zip(a, b, strict=True))
    return {
        "size": size,
        "rounds": rounds,
        "single_s": statistics.median(a),
        "ensemble_s": statistics.median(b),
        "ratio": ratio,
        "single_all_s": a,
        "ensemble_all_s": b,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--size", type=int, default=32)
    opts = ap.parse_args()
    res = measure(opts.rounds, opts.size)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
