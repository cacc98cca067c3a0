"""Throughput of a 1,000-variant sweep of the paper scenario (a script, not a test).

Runs the same sweep (μ of Q3 × payload × both controllers = 1,000 runs) serially and
on a local Dask cluster for several batch sizes and worker counts, and prints runs/s
and robot-steps/s (runs × robots × duration / dt, independent of the duration).
Workers are started and warmed (numba kernels loaded) before timing, so the numbers
are steady-state throughput; cluster start-up is reported separately.

    python bench/sweep_throughput.py [--duration 10] [--batch-sizes 1 16 64 250]
                                     [--workers 1 2] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from typing import Any

from platoonlab.sweep import expand, parse_sweep, run_sweep


def make_plan(duration: float, n_mu: int, n_payload: int) -> Any:
    """The benchmark sweep: n_mu × n_payload × 2 controllers over the paper scenario."""
    return expand(
        parse_sweep(
            {
                "name": "bench",
                "base": "paper",
                "fixed": {"timing.duration": duration, "timing.steady_after": min(5.0, duration / 2)},
                "factors": {
                    "arena.zones.Q3.mu": {"linspace": [0.05, 0.30, n_mu]},
                    "platoon.robot.payload": {"linspace": [0.0, 0.3, n_payload]},
                },
            }
        )
    )


def timed(plan: Any, batch: int, **kw: Any) -> dict[str, Any]:
    """Run the plan into a fresh folder; return the timing row."""
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        res = run_sweep(plan, out, batch_size=batch, **kw)
        wall = time.perf_counter() - t0
    tm = plan.runs[0].scenario["timing"]
    robots = plan.runs[0].scenario["platoon"]["n_robots"]
    steps = res.executed_runs * robots * round(tm["duration"] / tm["dt"])
    return {
        "batch_size": batch,
        "runs": res.executed_runs,
        "batches": res.executed_batches,
        "wall_s": wall,
        "runs_per_s": res.executed_runs / wall,
        "robot_steps_per_s": steps / wall,
    }


def main() -> None:
    """Parse arguments, run the grid of configurations, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run (paper: 75)")
    ap.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 16, 64, 250])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument(
        "--serial",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also time the in-process (no Dask) runner",
    )
    ap.add_argument("--json", help="write the rows as JSON here")
    args = ap.parse_args()

    from dask.distributed import Client, LocalCluster

    plan = make_plan(args.duration, 25, 20)
    cores = os.cpu_count() or 1
    print(f"{len(plan.runs)} runs of the paper scenario, {args.duration:g} s each, {cores} cores")
    run_sweep(make_plan(min(args.duration, 2.0), 1, 1), tempfile.mkdtemp(), serial=True)  # compile/load
    rows = []
    if args.serial:
        for b in args.batch_sizes:
            rows.append({"mode": "serial", "workers": 0} | timed(plan, b, serial=True))
            print(rows[-1])
    for n in args.workers:
        t0 = time.perf_counter()
        with (
            LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as client,
        ):
            threads = max(1, cores // n)
            run_sweep(
                make_plan(2.0, 1, 2), tempfile.mkdtemp(), client=client, threads=threads, batch_size=1
            )  # warm every worker
            startup = time.perf_counter() - t0
            for b in args.batch_sizes:
                row = {"mode": "dask", "workers": n} | timed(plan, b, client=client, threads=threads)
                rows.append(row | {"cluster_start_s": startup})
                print(rows[-1])
    print(
        f"\n{'mode':7} {'workers':>7} {'batch':>6} {'batches':>8} {'wall s':>8} {'runs/s':>8} "
        f"{'robot-steps/s':>14}"
    )
    for r in rows:
        print(
            f"{r['mode']:7} {r['workers']:>7} {r['batch_size']:>6} {r['batches']:>8} {r['wall_s']:>8.2f}"
            f" {r['runs_per_s']:>8.2f} {r['robot_steps_per_s']:>14.3e}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"duration_s": args.duration, "cores": cores, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
