"""``python -m bench``: the embedded engine against the alternatives, in one run.

Same closed loop everywhere: the paper scenario with the proposed ASMC. Measured:

1. the embedded engine, one world (the paper platoon, 75 s), 1 thread and all threads;
2. the embedded engine, batches of 100, 1,000 and 10,000 worlds (10 s each, no time
   series), 1 thread and all threads;
3. python-control (``nlsys`` + ``input_output_response``) and ``scipy`` ``solve_ivp``
   on the leader's closed loop (:mod:`bench.closed_loop`), 10 ms output grid;
4. the MuJoCo engine on the paper scenario, and a minimal MuJoCo loop (:mod:`bench.mujoco_loop`,
   labelled as such; it stands in for the engine when that module is absent);
5. control periods per second of the embedded, MuJoCo and DART engines on ``paper``,
   alternated in one window (:mod:`bench.engines`);
6. one world, a 1,000-world batch and a 50-robot world on one core against the scalar and
   the vectorised C loops of ``shared/limit``, alternated in one window (:mod:`bench.against_c`);

plus compile time (cold and cached, from process start to the first step), the peak
memory of a 10,000-world batch, the wall time of ``platoonlab paper`` and what
``--ensemble 32`` adds to it (:mod:`bench.ensemble_cost`).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from bench import against_c, engines, ensemble_cost, startup, workloads
from bench import stepping as step_bench


def _machine() -> dict[str, Any]:
    import numba
    import numpy as np

    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
    }


def _guard(fn: Any, *args: Any) -> dict[str, Any] | None:
    """Run one alternative; a failure becomes None (with a warning), not a lost run."""
    try:
        return fn(*args)
    except Exception as exc:  # noqa: BLE001 - report and carry on with the others
        print(f"warning: {fn.__name__} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return None


def measure_step(quick: bool, log: Any = print) -> dict[str, Any]:
    """The step API (one world) and the vectorised env (1,024 worlds) only."""
    log("step API, one world …")
    res: dict[str, Any] = {"step_api": step_bench.step_api_single(2.0 if quick else 10.0, 2 if quick else 3)}
    log("vectorised env, 1,024 worlds …")
    res["vec_env"] = step_bench.vec_env(1024, 0.2 if quick else 1.0, 1 if quick else 2)
    workloads._set_threads(None)
    return res


def step_targets(res: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The step API's targets: ≥ 20,000 periods/s; the vec env ≥ half the batch kernel."""
    rate = res["step_api"]["periods_per_s"]
    frac = res["vec_env"]["fraction_of_kernel"]
    return {
        "step_api_periods_per_s": {"value": rate, "target": ">= 20,000", "met": rate >= 20_000},
        "vec_env_fraction_of_kernel": {"value": frac, "target": ">= 0.5", "met": frac >= 0.5},
    }


def measure(quick: bool, log: Any = print) -> dict[str, Any]:
    """Run every measurement; return the JSON object (see the module docstring)."""
    single_s = 10.0 if quick else 75.0
    batch_s = 1.0 if quick else 10.0
    sizes = (100, 1_000, 10_000)
    ode_s = 2.0 if quick else 5.0
    reps = 2 if quick else 5
    res: dict[str, Any] = {"quick": quick, "machine": _machine()}

    log("embedded engine, one world …")
    one = workloads.embedded_single(single_s, reps + 2, 1)
    res["embedded_single"] = workloads.embedded_single(single_s, reps + 2, None)
    res["embedded_single"]["one_thread"] = one
    res["embedded_batch"] = []
    for n in sizes:
        log(f"embedded engine, batch of {n:,} …")
        r = 1 if n >= 10_000 else (2 if n >= 1_000 else reps)
        row = workloads.embedded_batch(n, batch_s, r, None)
        row["one_thread"] = workloads.embedded_batch(n, batch_s, r, 1)
        res["embedded_batch"].append(row)
    log("embedded engine, per core: vector and scalar math, and the C limit probe …")
    res["per_core"] = []
    for n in (1_000, 10_000):
        secs = batch_s if n == 1_000 else batch_s / 10
        for scalar in (False, True, False, True):  # alternated: the machine is shared
            res["per_core"].append(workloads.embedded_batch(n, secs, 1, 1, scalar_math=scalar))
        res["per_core"].append(_guard(workloads.c_limit, n, secs))
    workloads._set_threads(None)
    log("python-control …")
    res["python_control"] = _guard(workloads.python_control_leader, ode_s, max(reps - 2, 1))
    log("scipy solve_ivp …")
    res["solve_ivp"] = _guard(workloads.solve_ivp_leader, ode_s, max(reps - 2, 1))
    log("mujoco …")
    mj_s = 10.0 if quick else single_s
    res["mujoco_minimal"] = _guard(workloads.mujoco_minimal_paper, mj_s, max(reps - 2, 1))
    res["mujoco"] = _guard(workloads.mujoco_engine_paper, mj_s, max(reps - 3, 1)) or res["mujoco_minimal"]
    log("embedded, MuJoCo and DART engines, alternated …")
    res["engines"] = _guard(engines.measure, "paper", 5.0 if quick else 10.0, 2 if quick else 3)
    log("one core against the C loops, alternated …")
    res["against_c"] = _guard(against_c.measure, 2 if quick else 3, quick)
    log("compile time (cold, cached) …")
    res["compile"] = startup.compile_times()
    log("memory of a 10,000-world batch …")
    res["memory_10k"] = startup.batch_memory(10_000, 0.1)
    log("platoonlab paper …")
    figures = importlib.util.find_spec("platoonlab.report.plots") is not None
    res["cli_paper"] = startup.cli_paper(figures)
    res["cli_help"] = startup.cli_help()
    log("platoonlab paper --ensemble 32 against platoonlab paper …")
    res["ensemble_cost"] = _guard(ensemble_cost.measure, 1 if quick else 3, 32)
    res.update(measure_step(quick, log))
    _ratios(res)
    res["targets"] = targets(res)
    return res


def _reference(res: dict[str, Any]) -> float:
    """The embedded rate the others are compared with: one world on one thread.

    One thread because every alternative runs on one core; a single world gains nothing
    from more threads (one world is one prange iteration).
    """
    return res["embedded_single"]["one_thread"]["robot_steps_per_s"]


def _ratios(res: dict[str, Any]) -> None:
    ref = _reference(res)
    for key in ("python_control", "solve_ivp", "mujoco", "mujoco_minimal"):
        if res.get(key):
            res[key]["embedded_speedup"] = ref / res[key]["robot_steps_per_s"]


def targets(res: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The issue's targets, each with the measured value and whether it is met."""
    one = res["embedded_single"]["one_thread"]["robot_steps_per_s"]
    batch_one = min(b["one_thread"]["robot_steps_per_s"] for b in res["embedded_batch"])
    out = {
        "single_one_core_msteps": {"value": one / 1e6, "target": ">= 3.5", "met": one >= 3.5e6},
        "batch_one_core_msteps": {"value": batch_one / 1e6, "target": ">= 3.5", "met": batch_one >= 3.5e6},
        "cached_start_s": {
            "value": res["compile"]["cached_s"],
            "target": "< 1",
            "met": res["compile"]["cached_s"] < 1.0,
        },
        "cold_compile_s": {
            "value": res["compile"]["cold_s"],
            "target": "< 10",
            "met": res["compile"]["cold_s"] < 10.0,
        },
        "batch_10k_memory_mib": {
            "value": res["memory_10k"]["peak_rss_mib"],
            "target": "< 1024",
            "met": res["memory_10k"]["peak_rss_mib"] < 1024,
        },
    }
    for key, goal in (("python_control", 50.0), ("solve_ivp", None), ("mujoco", 20.0)):
        if res.get(key) and goal:
            v = res[key]["embedded_speedup"]
            out[f"vs_{key}"] = {"value": v, "target": f">= {goal:g}x", "met": v >= goal}
    med = per_core_medians(res, 1_000)
    if med:
        # The engine's targets, for 1,000 worlds × 10 s (the full run; --quick runs 1 s, in
        # which the robots still accelerate from rest).
        out["per_core_vector_1k_msteps"] = {"value": med[0] / 1e6, "target": ">= 15", "met": med[0] >= 15e6}
        out["per_core_scalar_1k_msteps"] = {"value": med[1] / 1e6, "target": ">= 8", "met": med[1] >= 8e6}
    cold = res["compile"]["cold_s"]
    out["cold_start_engine_s"] = {"value": cold, "target": "<= 5", "met": cold <= 5.0}
    wall = res["cli_paper"].get("wall_s")
    out["cli_paper_s"] = {"value": wall, "target": "< 5", "met": wall is not None and wall < 5.0}
    if res.get("ensemble_cost"):
        ratio = res["ensemble_cost"]["ratio"]
        out["paper_ensemble32_over_single"] = {"value": ratio, "target": "<= 3", "met": ratio <= 3.0}
    out.update(step_targets(res))
    return out


def _fmt_rate(x: float) -> str:
    return f"{x / 1e6:,.2f} M" if x >= 1e5 else f"{x / 1e3:,.1f} k"


def table(res: dict[str, Any]) -> Table:
    """The results as a rich table."""
    ref = _reference(res)
    t = Table(title="platoonlab benchmark — paper closed loop, proposed ASMC", title_justify="left")
    for col in (
        "workload",
        "threads",
        "simulated",
        "wall (s)",
        "robot-steps/s",
        "ns/robot-step",
        "real-time ×",
        "vs embedded 1 world 1 thread",
        "robot-steps/CPU-s",
    ):
        t.add_column(col, justify="left" if col == "workload" else "right")

    def add(row: dict[str, Any], threads: str | None = None) -> None:
        sim = f"{row['worlds']:,} × {row['robots']} robots × {row['sim_s']:g} s"
        rate = row["robot_steps_per_s"]
        per_cpu = row.get("robot_steps_per_cpu_s")
        t.add_row(
            row["label"],
            threads or str(row.get("threads", 1)),
            sim,
            f"{row['wall_s']:.3f}",
            _fmt_rate(rate),
            f"{row['ns_per_robot_step']:.0f}",
            f"{row['real_time_factor']:,.0f}",
            f"{rate / ref:.2f}" if rate >= ref else f"1/{ref / rate:,.0f}",
            _fmt_rate(per_cpu) if per_cpu else "",
        )

    s = res["embedded_single"]
    add(s["one_thread"])
    add(s)
    for b in res["embedded_batch"]:
        add(b)
        add(b["one_thread"])
    rows = ["python_control", "solve_ivp", "mujoco"]
    if res.get("mujoco_minimal") is not res.get("mujoco"):
        rows.append("mujoco_minimal")
    for key in rows:
        if res.get(key):
            add(res[key], "1")
    for row in res.get("per_core", []):
        if row and "real_time_factor" in row:
            add(row)
    return t


def per_core_medians(res: dict[str, Any], worlds: int) -> tuple[float, float, float | None] | None:
    """(vector, scalar, C probe) robot-steps/s of the per-core rows for ``worlds`` worlds.

    Medians of the alternated runs; None when the rows are missing, the C probe None when
    gcc was not found.
    """
    import statistics

    rows = [r for r in res.get("per_core", []) if r and r.get("worlds") == worlds]
    vec = [r["robot_steps_per_s"] for r in rows if r["label"].endswith("vector math")]
    sca = [r["robot_steps_per_s"] for r in rows if r["label"].endswith("scalar math")]
    c = [r["robot_steps_per_s"] for r in rows if r["label"].startswith("C limit")]
    if not (vec and sca):
        return None
    return statistics.median(vec), statistics.median(sca), (c[0] if c else None)


def per_core_lines(res: dict[str, Any]) -> list[str]:
    """Median per-core rates of the vector and scalar paths and the C probe, and ratios."""
    out = []
    for n in (1_000, 10_000):
        med = per_core_medians(res, n)
        if med:
            v, s, c = med
            line = f"{n:,} worlds, one core: vector {v / 1e6:.2f} M, scalar {s / 1e6:.2f} M robot-steps/s"
            if c:
                line += f", C probe {c / 1e6:.2f} M (vector/C {v / c:.2f}, scalar/C {s / c:.2f})"
            out.append(line)
    return out


def summary_lines(res: dict[str, Any]) -> list[str]:
    """Compile, memory, CLI and target lines printed under the table."""
    c, m, cli = res["compile"], res["memory_10k"], res["cli_paper"]
    lines = [
        f"compile: cold {c['cold_s']:.2f} s, cached {c['cached_s']:.2f} s (process start to first step)",
        f"10,000-world batch, no time series: peak RSS {m['peak_rss_mib']:.0f} MiB "
        f"(+{m['delta_mib']:.0f} MiB over the {m['rss_before_mib']:.0f} MiB before the call)",
        "platoonlab paper: "
        + (
            f"{cli['wall_s']:.2f} s wall (cached, figures {'on' if cli['figures'] else 'off'})"
            if cli.get("wall_s") is not None
            else f"failed: {cli.get('error')}"
        ),
    ]
    if res.get("cli_help"):
        h = res["cli_help"]
        lines.append(f"platoonlab --help: {h['median_s']:.2f} s wall (median of {h['rounds']} processes)")
    if res.get("mujoco"):
        lines.append(f"'mujoco' in the JSON and the ≥ 20× target: {res['mujoco']['kind']}")
    lines.append("targets:")
    for k, v in res["targets"].items():
        val = v["value"]
        shown = "n/a" if val is None else f"{val:,.2f}"
        lines.append(f"  {'met    ' if v['met'] else 'NOT met'}  {k}: {shown} (target {v['target']})")
    return lines


def step_lines(res: dict[str, Any]) -> list[str]:
    """The step API and vectorised env lines."""
    s, v = res["step_api"], res["vec_env"]
    return [
        f"step API, 1 world, 1 thread: {s['periods_per_s']:,.0f} control periods/s with fixed actuation, "
        f"{s['periods_per_s_python_asmc']:,.0f} with the standard ASMC in numpy",
        f"vectorised env, {v['worlds']:,} worlds, 1 thread: "
        f"{v['robot_steps_per_s'] / 1e6:,.2f} M robot-steps/s = {v['fraction_of_kernel']:.2f} × "
        f"the batch kernel's {v['kernel']['robot_steps_per_s'] / 1e6:,.2f} M",
        *(
            f"  {'met    ' if t['met'] else 'NOT met'}  {k}: {t['value']:,.2f} (target {t['target']})"
            for k, t in res["targets"].items()
        ),
    ]


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m bench``."""
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the results as one JSON object to this file")
    ap.add_argument("--quick", action="store_true", help="shorter horizons and fewer repeats (~2 min)")
    ap.add_argument(
        "--only",
        choices=("all", "step", "engines", "against-c"),
        default="all",
        help="'step': only the step API and the vectorised env; 'engines': only the"
        " three engines' periods per second; 'against-c': only one core against the"
        " C loops",
    )
    args = ap.parse_args(argv)
    import warnings

    warnings.filterwarnings("ignore", module="numba")
    console = Console(highlight=False, width=max(Console().width, 150))
    if args.only == "step":
        res = measure_step(args.quick, log=lambda s: console.print(f"[dim]{s}[/]"))
        res["targets"] = step_targets(res)
        for line in step_lines(res):
            console.print(line, markup=False)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(res, indent=2))
        return 0
    if args.only == "engines":
        res = engines.measure(
            "paper",
            5.0 if args.quick else 10.0,
            2 if args.quick else 3,
            log=lambda s: console.print(f"[dim]{s}[/]"),
        )
        for line in engines.lines(res):
            console.print(line, markup=False)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(res, indent=2))
        return 0
    if args.only == "against-c":
        say = lambda s: console.print(f"[dim]{s}[/]")  # noqa: E731
        res = against_c.measure(2 if args.quick else 3, args.quick, log=say)
        for line in against_c.lines(res):
            console.print(line, markup=False)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(res, indent=2))
        return 0
    res = measure(args.quick, log=lambda s: console.print(f"[dim]{s}[/]"))
    console.print(table(res))
    engine_lines = engines.lines(res["engines"]) if res.get("engines") else []
    engine_lines += against_c.lines(res["against_c"]) if res.get("against_c") else []
    for line in per_core_lines(res) + summary_lines(res) + engine_lines + step_lines(res)[:2]:
        console.print(line, markup=False)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=2))
        console.print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
