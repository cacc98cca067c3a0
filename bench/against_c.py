"""The embedded engine against the C loops, one core, alternated in one window.

``python -m bench.against_c [--rounds 3] [--quick]``

Three comparisons, each per robot-step (one robot advanced by one 1 ms RK4 step):

- one world (the paper platoon, 3 robots, proposed ASMC, time series off) against the
  scalar C loop ``shared/limit/kernel.c`` with one world;
- a 1,000-world batch (a μ sweep of Q3, as :func:`bench.workloads.batch_worlds`) against
  the vectorised C loop ``shared/limit/kernel_simd.c`` (worlds innermost, ``sweep`` mode)
  with 1,000 worlds;
- a 50-robot world (built-in ``long-platoon``, proposed ASMC) against the same
  vectorised C loop, per robot-step.

Each round runs all five once, in that order, on one thread, so that the shared
machine's load falls on all alike; the table gives medians over the rounds and the
ratios with their targets (0.8, 0.7 and 0.5). The C files are measuring sticks built
here with gcc (``-O3 -march=native -ffast-math``; the vectorised one also with
``-mprefer-vector-width=512 -fopenmp-simd``); without gcc or the files the C rows are
left out and the ratios are not given.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from bench import workloads
from platoonlab.engine import embedded
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario

#: The C loops (the repository's sibling ``shared/limit``).
LIMIT = Path(__file__).resolve().parents[2] / "shared" / "limit"
FLAGS = ["-O3", "-march=native", "-ffast-math"]
SIMD_FLAGS = [*FLAGS, "-mprefer-vector-width=512", "-fopenmp-simd"]
#: comparison -> (embedded row, C row, target ratio)
COMPARISONS = {
    "one_world_vs_scalar_c": ("embedded_1_world", "c_scalar_1_world", 0.8),
    "batch_1000_vs_vector_c": ("embedded_1000_worlds", "c_vector_1000_worlds", 0.7),
    "robots_50_vs_vector_c": ("embedded_50_robots", "c_vector_1000_worlds", 0.5),
}


def build_c(folder: Path) -> dict[str, Path]:
    """The two C loops compiled into ``folder``; empty when gcc or the sources are missing.

    Parameters
    ----------
    folder : pathlib.Path
        Where the executables go.
    """
    scalar, simd = LIMIT / "kernel.c", LIMIT / "kernel_simd.c"
    if shutil.which("gcc") is None or not scalar.is_file() or not simd.is_file():
        return {}
    out = {"scalar": folder / "kernel", "vector": folder / "kernel_simd"}
    subprocess.run(
        ["gcc", *FLAGS, "-o", str(out["scalar"]), str(scalar), "-lm"], check=True, capture_output=True
    )
    subprocess.run(
        ["gcc", *SIMD_FLAGS, "-o", str(out["vector"]), str(simd), "-lm"], check=True, capture_output=True
    )
    return out


def run_c(exe: Path, worlds: int, seconds: float, *extra: str) -> float:
    """Robot-steps per second of one C loop run.

    Parameters
    ----------
    exe : pathlib.Path
        The executable (:func:`build_c`).
    worlds : int
        Worlds of the batch.
    seconds : float
        Simulated seconds.
    *extra : str
        More arguments (``"sweep"`` for the vectorised loop's μ sweep).
    """
    env = {"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    out = subprocess.run(
        [str(exe), str(worlds), str(seconds), *extra], check=True, capture_output=True, text=True, env=env
    ).stdout
    return float(re.search(r"robot-steps/s=([0-9.e+]+)", out).group(1))


def _timed(fn: Any) -> float:
    import time

    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def measure(rounds: int = 3, quick: bool = False, log: Any = print) -> dict[str, Any]:
    """Medians over ``rounds`` alternated rounds and the three ratios.

    Parameters
    ----------
    rounds : int
        Rounds; each runs the five workloads once.
    quick : bool
        Shorter horizons (10 s one world, 2 s batch and long platoon) instead of 30 / 10 / 10 s.
    log : callable
        Progress printer.
    """
    workloads._set_threads(1)
    single_s, batch_s, long_s = (10.0, 2.0, 2.0) if quick else (30.0, 10.0, 10.0)
    one = workloads.paper_world(single_s)
    one_ctrl = one.controller("proposed")
    batch, batch_ctrls = workloads.batch_worlds(1_000, batch_s)
    sc = builtin("long-platoon")
    long_world = compile_scenario(
        sc.model_copy(update={"timing": sc.timing.model_copy(update={"duration": long_s})})
    )
    long_ctrl = long_world.controller("proposed")
    dt = one.scenario.timing.dt
    jobs = {
        "embedded_1_world": (lambda: embedded.run(one, one_ctrl, log=False), 3 * single_s / dt),
        "embedded_1000_worlds": (
            lambda: embedded.run_batch(batch, batch_ctrls, log=False),
            3_000 * batch_s / dt,
        ),
        "embedded_50_robots": (lambda: embedded.run(long_world, long_ctrl, log=False), 50 * long_s / dt),
    }
    samples: dict[str, list[float]] = {
        name: [] for name in (*jobs, "c_scalar_1_world", "c_vector_1000_worlds")
    }
    for fn, _ in jobs.values():
        fn()  # compile / warm up, untimed
    with tempfile.TemporaryDirectory() as tmp:
        exes = build_c(Path(tmp))
        for i in range(rounds):
            log(f"round {i + 1}/{rounds} …")
            if exes:
                samples["c_scalar_1_world"].append(run_c(exes["scalar"], 1, single_s))
            samples["embedded_1_world"].append(
                jobs["embedded_1_world"][1] / _timed(jobs["embedded_1_world"][0])
            )
            if exes:
                samples["c_vector_1000_worlds"].append(run_c(exes["vector"], 1_000, batch_s, "sweep"))
            for name in ("embedded_1000_worlds", "embedded_50_robots"):
                fn, steps = jobs[name]
                samples[name].append(steps / _timed(fn))
    workloads._set_threads(None)
    rates = {
        name: {"robot_steps_per_s": statistics.median(v), "rounds": v} for name, v in samples.items() if v
    }
    ratios = {}
    for key, (ours, theirs, target) in COMPARISONS.items():
        if ours in rates and theirs in rates:
            value = rates[ours]["robot_steps_per_s"] / rates[theirs]["robot_steps_per_s"]
            ratios[key] = {"value": value, "target": f">= {target}", "met": value >= target}
    return {
        "rounds": rounds,
        "quick": quick,
        "seconds": {"one_world": single_s, "batch": batch_s, "long": long_s},
        "rates": rates,
        "ratios": ratios,
        "c_built": bool(samples["c_scalar_1_world"]),
    }


def lines(res: dict[str, Any]) -> list[str]:
    """The rates and ratios of :func:`measure` as text lines.

    Parameters
    ----------
    res : dict
        What :func:`measure` returned.
    """
    out = [f"one core, medians of {res['rounds']} alternated rounds (robot-steps/s):"]
    for name, row in res["rates"].items():
        out.append(f"  {name:22s} {row['robot_steps_per_s'] / 1e6:8.2f} M")
    if not res["c_built"]:
        out.append("  (no gcc or no shared/limit: the C loops are not measured)")
    for key, r in res["ratios"].items():
        out.append(
            f"  {'met    ' if r['met'] else 'NOT met'}  {key}: {r['value']:.2f} (target {r['target']})"
        )
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: print the rates and ratios.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the process's).
    """
    ap = argparse.ArgumentParser(prog="python -m bench.against_c", description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    print("\n".join(lines(measure(args.rounds, args.quick))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
