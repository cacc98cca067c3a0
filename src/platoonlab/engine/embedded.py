"""The embedded engine: DESIGN.md §1 integrated by the compiled kernel.

:func:`run` runs one scenario with one controller; :func:`run_batch` runs many
compatible worlds (same path, robot count and timing) in one kernel call.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from platoonlab.control.base import MAX_STATE, DynamicController
from platoonlab.engine import extensions as xt
from platoonlab.engine import kernel
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.model.terrain import ROUGH_NP, SLOPE_NP
from platoonlab.scenario.compile import CompiledScenario

_CAUSES = {
    kernel.NONFINITE: "state became non-finite (NaN or infinity)",
    kernel.SPEED: "speed exceeds the runaway limit limits.max_speed = {maxv:g} m/s",
    kernel.YAW_RATE: "yaw rate exceeds the runaway limit limits.max_yaw_rate = {maxw:g} rad/s",
    kernel.TRACKING: "distance to its reference exceeds limits.max_tracking_error = {maxe:g} m",
}


def _pad(rows: list[np.ndarray], width: int, fill: np.ndarray) -> np.ndarray:
    n = max([r.shape[0] for r in rows] + [0])
    out = np.tile(fill, (len(rows), max(n, 0), 1)).reshape(len(rows), n, width)
    for i, r in enumerate(rows):
        out[i, : r.shape[0]] = r
    return out


def run_batch(
    worlds: Sequence[CompiledScenario],
    controllers: Sequence[DynamicController],
    *,
    log: bool = False,
    raise_on_divergence: bool = True,
) -> list[RunResult]:
    """Run compatible worlds, world i with ``controllers[i]``, in one kernel call.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        Worlds sharing path, robot count, timing, reference modes and integrator.
    controllers : sequence of DynamicController
        One per world, all with the same law (the kernel is compiled per law).
    log : bool
        Keep full time series (memory ∝ worlds × robots × samples × 31 floats).
    raise_on_divergence : bool
        Raise :class:`SimulationDiverged` for the first diverged world; otherwise the
        results of diverged worlds carry ``extra["diverged"]`` and their metrics cover
        the samples before the divergence.
    """
    if not worlds:
        return []
    if len(controllers) != len(worlds):
        raise ValueError("one controller per world is required")
    w0, c0 = worlds[0], controllers[0]
    tm = w0.scenario.timing
    for w, c in zip(worlds, controllers, strict=True):
        if c.law is not c0.law:
            raise ValueError("a batch runs one controller law; split the batch by law")
        if (w.path is not w0.path and not np.array_equal(w.path.x, w0.path.x)) or (
            w.n_robots != w0.n_robots
            or w.scenario.timing != tm
            or (w.ref_mode, w.alg_mode) != (w0.ref_mode, w0.alg_mode)
        ):
            raise ValueError("batched worlds must share path, robot count, timing and modes")
    W, R = len(worlds), w0.n_robots
    n_ctrl = tm.n_control
    k_steady = int(np.ceil(tm.steady_after / tm.control_period - 1e-9))
    n_par = max(c.params.size for c in controllers)
    ctrl_p = np.zeros((W, R, n_par))
    z0 = np.zeros((W, R, MAX_STATE))
    for i, c in enumerate(controllers):
        ctrl_p[i, :, : c.params.size] = c.params
        z0[i, :, : c.state0.size] = c.state0
    zones = _pad([w.zones for w in worlds], 6, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    bumps = _pad([w.bumps for w in worlds], 7, np.array([0, 0, 1, 0, 1, 0, -1.0]))
    Z, B = zones.shape[1], bumps.shape[1]
    # Issue 6 extensions; padding rows are inert (empty rectangles, zero amplitude).
    slopes = _pad([w.slopes for w in worlds], SLOPE_NP, np.array([0, 0, 1, 0, -1, -1, 0, 0.0]))
    rough = _pad([w.rough for w in worlds], ROUGH_NP, np.zeros(ROUGH_NP))
    wet = _pad([w.wet for w in worlds], xt.WET_NP, xt.WET_PAD)
    payload = _pad([w.payload for w in worlds], xt.PAYLOAD_NP, xt.PAYLOAD_PAD)
    path = w0.path
    turn = float(2 * np.pi * np.round((path.heading[-1] - path.heading[0]) / (2 * np.pi)))
    logs = np.zeros((W, R, n_ctrl + 1 if log else 0, kernel.NCH))
    acc = np.zeros((W, R, kernel.n_acc(Z, B)))
    status = np.zeros((W, 3), dtype=np.int64)
    zr = [c.state0.size for c in controllers]
    kind = kernel.BUILTIN_LAWS.get(c0.law)
    xi = np.stack([w.xi for w in worlds])
    if kind is None:
        simulate = kernel.custom_kernel(c0.law)
    else:
        simulate = kernel.kernel_for(kernel.plant_extended(xi, slopes, rough, wet))
    simulate(
        kind if kind is not None else -1,
        np.stack([w.state0 for w in worlds]),
        np.stack([w.robot_p for w in worlds]),
        ctrl_p,
        z0,
        np.stack([w.kin_p for w in worlds]),
        np.stack([w.plat_p for w in worlds]),
        np.stack([w.env_p for w in worlds]),
        zones,
        np.stack([w.surface0 for w in worlds]),
        bumps,
        np.stack([w.dist_p for w in worlds]),
        np.array([w.scenario.seed for w in worlds], dtype=np.int64),
        path.x, path.y, path.heading, path.curvature, path.ds, path.length, path.closed,
        turn,
        np.stack([w.s0 for w in worlds]),
        w0.ref_mode, w0.alg_mode, 0 if tm.integrator == "rk4" else 1,
        tm.dt, tm.substeps, n_ctrl, k_steady, logs, acc, status,
        slopes, rough, wet, payload,
        np.stack([w.xp for w in worlds]), xi,
    )  # fmt: skip
    t = np.arange(n_ctrl + 1) * tm.control_period
    results = []
    for i, (w, c) in enumerate(zip(worlds, controllers, strict=True)):
        res = RunResult(
            scenario=w.scenario.name, controller=c.name, engine="embedded", robots=w.names,
            t=t, log=logs[i, :, :, :] if log else None, acc=acc[i], zone_names=w.zone_names,
            n_bumps=w.bumps.shape[0], state_names=c.state_names[: zr[i]],
            gap=float(w.plat_p[0]), duration=tm.duration,
        )  # fmt: skip
        if status[i, 0] != kernel.OK:
            err = _diverged(w, status[i], tm.control_period)
            if raise_on_divergence:
                raise err
            res.extra["diverged"] = np.array([status[i, 0], status[i, 1], status[i, 2]])
        results.append(res)
    return results


def _diverged(w: CompiledScenario, st: np.ndarray, period: float) -> SimulationDiverged:
    lim = w.scenario.limits
    cause = _CAUSES[int(st[0])].format(
        maxv=lim.max_speed, maxw=lim.max_yaw_rate, maxe=lim.max_tracking_error
    )
    return SimulationDiverged(w.names[int(st[1])], float(st[2]) * period, cause)


def run(
    world: CompiledScenario, controller: DynamicController | str, *, log: bool = True
) -> RunResult:
    """Run one scenario with one controller (by object or by its scenario name)."""
    if isinstance(controller, str):
        controller = world.controller(controller)
    if not isinstance(controller, DynamicController):
        raise ScenarioError(f"not a controller: {controller!r}")
    return run_batch([world], [controller], log=log)[0]
