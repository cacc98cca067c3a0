"""The step API and the vectorised Gymnasium env, timed (``python -m bench --only step``).

1. :func:`step_api_single`: one paper world advanced period by period through
   :class:`platoonlab.engine.stepping.StepBatch` with fixed actuation (the API's own
   cost: one compiled call per period) and with the standard ASMC re-implemented in
   numpy (a realistic Python controller): control periods per second.
2. :func:`vec_env`: :class:`platoonlab.gym.PlatoonVecEnv` over ``n`` worlds, all robots
   driven by the baseline ASMC policy, against the batch kernel (``run_batch``) on the
   same worlds, both on one thread: robot-steps per second.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bench.workloads import _best, _row, _set_threads, paper_world


def step_api_single(duration: float, repeats: int) -> dict[str, Any]:
    """Control periods per second of the step API on one paper world."""
    from platoonlab.engine.stepping import StepBatch

    _set_threads(1)
    w = paper_world(duration)
    sb = StepBatch([w])
    zero = np.zeros((1, w.n_robots))

    def fixed() -> int:
        sb.reset()
        while not sb.done:
            sb.step(zero, zero)
        return sb.k

    c = w.controller("standard")
    p, dt = c.params, sb.period

    def asmc() -> int:
        sb.reset()
        z = np.tile(c.state0, (1, w.n_robots, 1))
        while not sb.done:
            inp = sb.inp
            ev, ew = inp[..., 0], inp[..., 1]
            sv, sw = ev + p[0] * z[..., 0], ew + p[1] * z[..., 1]
            f = -p[2] * sv - z[..., 2] * np.clip(sv / p[4], -1, 1)
            tau = -p[3] * sw - z[..., 3] * np.clip(sw / p[5], -1, 1)
            for i, (s, a) in enumerate(((sv, p[6]), (sw, p[7]))):
                d = math.exp(-a * dt)
                z[..., 2 + i] = np.maximum(p[9], z[..., 2 + i] * d + np.abs(s) / a * (1 - d))
            z[..., 0] += ev * dt
            z[..., 1] += ew * dt
            sb.step(f, tau)
        return sb.k

    wall, periods = _best(fixed, repeats)
    wall_py, _ = _best(asmc, repeats)
    tm = w.scenario.timing
    return _row(
        "step API, 1 world (fixed actuation)",
        wall,
        w.n_robots,
        tm.duration,
        tm.dt,
        periods=periods,
        periods_per_s=periods / wall,
        threads=1,
        periods_per_s_python_asmc=periods / wall_py,
    )


def vec_env(n: int, duration: float, repeats: int) -> dict[str, Any]:
    """Robot-steps/s of the vectorised env (baseline policy) and of the batch kernel."""
    from platoonlab.engine import embedded
    from platoonlab.gym import BaselinePolicy, PlatoonVecEnv

    _set_threads(1)
    w = paper_world(duration)
    env = PlatoonVecEnv(n, scenario=w, robot=None, baseline="standard")
    pol = BaselinePolicy(env, "standard")

    def episode() -> int:
        obs, _ = env.reset(seed=0)
        steps = 0
        while not env.core.ended.all():
            obs, *_ = env.step(pol(obs))
            steps += 1
        return steps

    wall, steps = _best(episode, repeats)
    tm = w.scenario.timing
    row = _row(
        f"vectorised env, {n:,} worlds", wall, w.n_robots, tm.duration, tm.dt, n, threads=1, env_steps=steps
    )
    c = w.controller("standard")
    kwall, _ = _best(lambda: embedded.run_batch([w] * n, [c] * n, log=False, threads=1), repeats)
    kernel = _row(f"batch kernel, {n:,} worlds", kwall, w.n_robots, tm.duration, tm.dt, n, threads=1)
    row["kernel"] = kernel
    row["fraction_of_kernel"] = row["robot_steps_per_s"] / kernel["robot_steps_per_s"]
    return row
