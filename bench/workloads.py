"""The timed workloads: one closed loop (paper scenario, proposed ASMC) on each tool.

Every timing is the best of ``repeats`` runs after one untimed warm-up run, so compile
and cache loading are excluded (they are reported separately, see
:mod:`bench.startup`). A *robot-step* is one robot advanced by one 1 ms step of the
plant, whatever the tool does internally: ``robots × simulated time / dt``.
"""

from __future__ import annotations

import dataclasses
import importlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine import embedded
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import CompiledScenario, compile_scenario


def status_kib() -> dict[str, int]:
    """The ``Vm*`` lines of /proc/self/status in KiB (VmRSS, VmHWM, …)."""
    out: dict[str, int] = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("Vm"):
            key, val = line.split(":", 1)
            out[key] = int(val.split()[0])
    return out


def paper_world(duration: float | None = None) -> CompiledScenario:
    """The paper scenario, optionally cut to ``duration`` seconds."""
    sc = builtin("paper")
    if duration is not None:
        sc = sc.model_copy(update={"timing": sc.timing.model_copy(update={"duration": duration})})
    return compile_scenario(sc)


def batch_worlds(n: int, duration: float) -> tuple[list[CompiledScenario], list[DynamicController]]:
    """``n`` variants of the paper world: Q3's friction μ swept over [0.10, 0.16].

    A sweep, not ``n`` copies of one world, so the batch does real, distinct work.
    """
    base = paper_world(duration)
    q3 = base.zone_names.index("Q3")
    worlds = []
    for mu in np.linspace(0.10, 0.16, n):
        zones = base.zones.copy()
        zones[q3, 4] = mu
        worlds.append(dataclasses.replace(base, zones=zones))
    ctrl = base.controller("proposed")
    return worlds, [ctrl] * n


_LAST_CPU: list[float] = [float("nan")]


def _best(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Best wall time of ``repeats`` calls after a warm-up; the best CPU time goes to _LAST_CPU.

    CPU time (all threads of the process) is kept because this machine is shared: when
    other processes compete for the cores, wall time grows but CPU time barely moves.
    """
    fn()  # warm-up, excluded
    best, best_cpu, out = float("inf"), float("inf"), None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    _LAST_CPU[0] = best_cpu
    return best, out


def _row(
    label: str, wall: float, robots: int, sim_s: float, dt: float, worlds: int = 1, **extra: Any
) -> dict[str, Any]:
    steps = worlds * robots * sim_s / dt
    cpu = _LAST_CPU[0]
    return {
        "label": label,
        "wall_s": wall,
        "robot_steps": steps,
        "robot_steps_per_s": steps / wall,
        "cpu_s": cpu,
        "robot_steps_per_cpu_s": steps / cpu if cpu > 0 else None,
        "ns_per_robot_step": 1e9 * wall / steps,
        "real_time_factor": worlds * sim_s / wall,
        "robots": robots,
        "sim_s": sim_s,
        "worlds": worlds,
        **extra,
    }


def _set_threads(n: int | None) -> int:
    import numba

    numba.set_num_threads(n or numba.config.NUMBA_NUM_THREADS)
    return numba.get_num_threads()


def embedded_single(duration: float, repeats: int, threads: int | None) -> dict[str, Any]:
    """The paper platoon, one world, ``run(..., log=False)``; also timed with ``log=True``."""
    n = _set_threads(threads)
    w = paper_world(duration)
    c = w.controller("proposed")
    tm = w.scenario.timing
    wall, _ = _best(lambda: embedded.run(w, c, log=False), repeats)
    wall_log, _ = _best(lambda: embedded.run(w, c, log=True), repeats)
    return _row("embedded, 1 world", wall, w.n_robots, tm.duration, tm.dt, threads=n, wall_s_log=wall_log)


def embedded_batch(
    worlds: int, duration: float, repeats: int, threads: int | None, scalar_math: bool | None = None
) -> dict[str, Any]:
    """``worlds`` paper worlds (a μ sweep) in one ``run_batch(..., log=False)`` call.

    ``scalar_math`` forces libm (True) or the vector library (False); None: the default.
    """
    n = _set_threads(threads)
    ws, cs = batch_worlds(worlds, duration)
    tm = ws[0].scenario.timing
    wall, _ = _best(lambda: embedded.run_batch(ws, cs, log=False, scalar_math=scalar_math), repeats)
    math = {None: "", True: ", scalar math", False: ", vector math"}[scalar_math]
    return _row(
        f"embedded, {worlds:,} worlds{math}", wall, ws[0].n_robots, tm.duration, tm.dt, worlds, threads=n
    )


def c_limit(worlds: int, duration: float) -> dict[str, Any] | None:
    """The scalar C loop of the shared limit probe (``shared/limit/kernel.c``), if gcc is here.

    A measuring stick (same model, RK4 1 ms, control 10 ms, proposed ASMC, three robots),
    built with ``gcc -O3 -march=native -ffast-math``; None when the file or gcc is missing.
    """
    import re
    import shutil
    import subprocess
    import tempfile
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "shared" / "limit" / "kernel.c"
    if not src.is_file() or shutil.which("gcc") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "kernel"
        subprocess.run(
            ["gcc", "-O3", "-march=native", "-ffast-math", "-o", str(exe), str(src), "-lm"],
            check=True,
            capture_output=True,
        )
        out = subprocess.run(
            [str(exe), str(worlds), str(duration)], check=True, capture_output=True, text=True
        ).stdout
    rate = float(re.search(r"robot-steps/s=([0-9.e+]+)", out).group(1))
    wall = float(re.search(r"wall=([0-9.]+)s", out).group(1))
    return {
        "label": f"C limit probe, {worlds:,} worlds",
        "wall_s": wall,
        "robot_steps_per_s": rate,
        "ns_per_robot_step": 1e9 / rate,
        "threads": 1,
        "worlds": worlds,
    }


def _ivp_kwargs() -> dict[str, float]:
    # Tolerances for an accuracy comparable with RK4 at 1 ms on this loop.
    return {"rtol": 1e-6, "atol": 1e-8}


def solve_ivp_leader(duration: float, repeats: int) -> dict[str, Any]:
    """``scipy.integrate.solve_ivp`` (RK45) on the leader's continuous closed loop."""
    from scipy.integrate import solve_ivp

    from bench.closed_loop import LeaderLoop

    w = paper_world()
    loop = LeaderLoop(w)
    grid = np.arange(0.0, duration + 1e-9, w.scenario.timing.control_period)
    wall, sol = _best(
        lambda: solve_ivp(loop.rhs, (0.0, duration), loop.x0, t_eval=grid, **_ivp_kwargs()), repeats
    )
    return _row(
        "scipy solve_ivp (RK45), leader",
        wall,
        1,
        duration,
        w.scenario.timing.dt,
        nfev=int(sol.nfev),
        method="RK45",
        **_ivp_kwargs(),
    )


def python_control_leader(duration: float, repeats: int) -> dict[str, Any]:
    """python-control ``nlsys`` + ``input_output_response`` on the same loop and grid."""
    import control as ct

    from bench.closed_loop import N_STATES, LeaderLoop

    w = paper_world()
    loop = LeaderLoop(w)
    calls = [0]

    def upd(t: float, x: np.ndarray, u: np.ndarray, params: dict) -> np.ndarray:
        calls[0] += 1
        return loop.rhs(t, x)

    sys_ = ct.nlsys(upd, None, inputs=0, outputs=N_STATES, states=N_STATES, dt=0, name="leader")
    grid = np.arange(0.0, duration + 1e-9, w.scenario.timing.control_period)

    def once() -> Any:
        calls[0] = 0
        return ct.input_output_response(sys_, grid, 0.0, loop.x0, solve_ivp_kwargs=_ivp_kwargs())

    wall, _ = _best(once, repeats)
    return _row(
        "python-control input_output_response, leader",
        wall,
        1,
        duration,
        w.scenario.timing.dt,
        nfev=calls[0],
        method="RK45",
        version=ct.__version__,
        **_ivp_kwargs(),
    )


def mujoco_engine_paper(duration: float, repeats: int) -> dict[str, Any] | None:
    """The MuJoCo engine (``platoonlab.engine.mujoco_engine``) on the paper platoon.

    None when MuJoCo or the engine module is unavailable. If the run diverges, the
    timing is taken over the horizon before the divergence (rounded down to whole
    seconds, 1 s margin) and ``diverged_at_s`` says where the full run stopped.
    """
    try:
        import mujoco

        eng = importlib.import_module("platoonlab.engine.mujoco_engine")
    except ImportError:
        return None
    from platoonlab.errors import SimulationDiverged

    diverged_at = None
    try:
        eng.run(paper_world(duration), "proposed", log=False)
    except SimulationDiverged as exc:
        diverged_at = float(exc.time)
        duration = float(max(1.0, np.floor(diverged_at) - 1.0))
    w = paper_world(duration)
    tm = w.scenario.timing
    wall, _ = _best(lambda: eng.run(w, "proposed", log=False), repeats)
    label = "mujoco engine" + (f" ({duration:g} s; diverges at {diverged_at:.2f} s)" if diverged_at else "")
    return _row(
        label,
        wall,
        w.n_robots,
        tm.duration,
        tm.dt,
        kind="mujoco engine",
        version=mujoco.__version__,
        diverged_at_s=diverged_at,
    )


def mujoco_minimal_paper(duration: float, repeats: int) -> dict[str, Any] | None:
    """The minimal MuJoCo loop of :mod:`bench.mujoco_loop` (flat ground, no zones or bumps)."""
    try:
        import mujoco
    except ImportError:
        return None
    from bench.mujoco_loop import MinimalMujocoPlatoon

    w = paper_world(duration)
    tm = w.scenario.timing

    def once() -> float:
        return MinimalMujocoPlatoon(w).run(tm.duration)

    wall, rms = _best(once, repeats)
    return _row(
        "mujoco (minimal loop)",
        wall,
        w.n_robots,
        tm.duration,
        tm.dt,
        kind="mujoco (minimal loop)",
        version=mujoco.__version__,
        leader_rms_error_m=rms,
    )
