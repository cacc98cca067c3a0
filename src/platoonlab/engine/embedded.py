"""The embedded engine: the model of ``docs/model.md`` integrated by the compiled kernel.

:func:`run` runs one scenario with one controller; :func:`run_batch` runs many compatible
worlds (same path, robot count and timing) in one kernel call; :class:`EmbeddedBatch`
advances a batch one control period at a time (the stepping API that the Gymnasium
environment and Python controllers use), through the same compiled control step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine import kernel, lanes, law_guard, scratch
from platoonlab.engine.layout import (
    CONTROL_DIAG,
    CONTROL_INF,
    CONTROL_NAN,
    NONFINITE,
    OK,
    SPEED,
    STATUS_CAUSE,
    STATUS_ROBOT,
    STATUS_SAMPLE,
    TRACKING,
    YAW_RATE,
)
from platoonlab.engine.packing import pack
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError, SimulationDiverged
from platoonlab.scenario.compile import PLAT, CompiledScenario

_CAUSES = {
    NONFINITE: "state became non-finite (NaN or infinity)",
    SPEED: "speed exceeds the runaway limit limits.max_speed = {maxv:g} m/s",
    YAW_RATE: "yaw rate exceeds the runaway limit limits.max_yaw_rate = {maxw:g} rad/s",
    TRACKING: "distance to its reference exceeds limits.max_tracking_error = {maxe:g} m",
    CONTROL_NAN: "the controller's torque output is not finite (NaN)",
    CONTROL_INF: "the controller's torque output is not finite (infinite)",
    CONTROL_DIAG: "the controller's diagnostics (s_v, s_ω, ρ_v, ρ_ω) are not finite",
}


def _check_compatible(worlds: Sequence[CompiledScenario], controllers: Sequence[DynamicController]) -> None:
    if len(controllers) != len(worlds):
        raise ValueError("one controller per world is required")
    w0, c0 = worlds[0], controllers[0]
    tm = w0.scenario.timing
    for w, c in zip(worlds, controllers, strict=True):
        if c.law is not c0.law and (law_guard.is_user_law(c.law) or law_guard.is_user_law(c0.law)):
            raise ValueError("a batch runs built-in laws or one user law; split the batch by law")
        if (w.path is not w0.path and not np.array_equal(w.path.x, w0.path.x)) or (
            w.n_robots != w0.n_robots
            or w.scenario.timing != tm
            or (w.ref_mode, w.alg_mode) != (w0.ref_mode, w0.alg_mode)
        ):
            raise ValueError("batched worlds must share path, robot count, timing and modes")


class EmbeddedBatch:
    """A batch of worlds on the embedded engine that can be advanced period by period.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        Worlds sharing path, robot count, timing, reference modes and integrator.
    controllers : sequence of DynamicController
        One per world: any built-in laws, or one user law for all.
    log : bool
        Keep full time series (memory ∝ worlds × robots × samples × 31 floats).
    scalar_math : bool, optional
        Force libm's scalar sin/cos/tanh instead of the vector library (default: the
        platform's choice, :data:`platoonlab.engine.vecmath.SCALAR`).
    threads : int, optional
        Threads over blocks of worlds (default: numba's thread count).
    shortcut : bool
        Run a period without tanh(v_j/ε) where every wheel rolls fast enough that it is
        exactly ±1 (docs/model.md §10.4; the default); False always evaluates it, which
        changes no bit (a check of the shortcut).

    Attributes
    ----------
    batch : platoonlab.engine.batch.Batch
        The arrays (worlds innermost); ``batch.rec.inp`` / ``batch.rec.obs`` hold the
        latest observation of every robot, ``batch.state`` the true plant state.
    k : int
        The next control sample to run (0 after construction).
    """

    def __init__(
        self,
        worlds: Sequence[CompiledScenario],
        controllers: Sequence[DynamicController],
        *,
        log: bool = False,
        scalar_math: bool | None = None,
        threads: int | None = None,
        shortcut: bool = True,
    ) -> None:
        if not worlds:
            raise ValueError("a batch needs at least one world")
        _check_compatible(worlds, controllers)
        self.worlds = list(worlds)
        self.controllers = list(controllers)
        self.batch, self.features = pack(worlds, controllers, log=log)
        if not shortcut:
            self.batch = self.batch._replace(timing=self.batch.timing._replace(shortcut=False))
        law = controllers[0].law
        self.across = lanes.robots_across(len(worlds), worlds[0].n_robots, self.features.plant is not None)
        self.lanes = lanes.LANES if self.across else lanes.block_width(len(worlds))
        scalar = bool(scalar_math) if scalar_math is not None else kernel.SCALAR
        self._run = kernel.kernel_for(
            law, scalar, self.lanes, *scratch.counts(self.batch.arena), self.batch.timing.integrator
        )
        self.k = 0
        self.threads = threads

    @property
    def n_samples(self) -> int:
        """Control samples of a whole run (n_ctrl + 1)."""
        return self.batch.timing.n_ctrl + 1

    @property
    def done(self) -> bool:
        """Whether the last sample has been run."""
        return self.k > self.batch.timing.n_ctrl

    def advance(self, periods: int | None = None) -> None:
        """Run the next ``periods`` control samples (all remaining ones by default).

        Each sample is the shared control step at t_k for every world and robot, then
        the plant over the period (none after the last sample).

        Parameters
        ----------
        periods : int, optional
            Control samples to run (at least 1); ``None`` runs to the end of the run.
        """
        last = self.batch.timing.n_ctrl
        if self.done:
            return
        k1 = last if periods is None else min(last, self.k + max(int(periods), 1) - 1)
        f, b, tc = self.features, self.batch, self.worlds[0].scenario.timing.control_period
        names = [w.names for w in self.worlds]
        with law_guard.guarded(self.controllers, names, b.rec.status, tc):
            kernel.run_blocks(
                self._run,
                b,
                self.k,
                k1,
                (f.sensing, f.channel, f.payload, f.plant),
                self.threads,
                self.lanes,
                self.across,
            )
        law_guard.check_state_slots(self.controllers, names, b.ctrl.state)
        self.k = k1 + 1

    def results(self, *, raise_on_divergence: bool = True) -> list[RunResult]:
        """One :class:`RunResult` per world, covering the samples run so far.

        Parameters
        ----------
        raise_on_divergence : bool
            Raise :class:`SimulationDiverged` for the first diverged world; otherwise its
            result carries ``extra["diverged"]`` = (cause, robot, sample).
        """
        b = self.batch
        tm = self.worlds[0].scenario.timing
        n = min(self.k, b.timing.n_ctrl + 1)
        t = np.arange(b.timing.n_ctrl + 1) * tm.control_period
        logged = b.rec.log.shape[2] > 0
        out = []
        for i, (w, c) in enumerate(zip(self.worlds, self.controllers, strict=True)):
            res = RunResult(
                scenario=w.scenario.name,
                controller=c.name,
                engine="embedded",
                robots=w.names,
                t=t,
                log=b.rec.log[i] if logged else None,
                acc=b.rec.acc[i],
                zone_names=w.zone_names,
                n_bumps=w.bumps.shape[0],
                state_names=c.state_names[: c.state0.size],
                gap=float(w.plat_p[PLAT["gap"]]),
                duration=tm.duration if n == b.timing.n_ctrl + 1 else (n - 1) * tm.control_period,
            )
            st = b.rec.status[i]
            if st[STATUS_CAUSE] != OK:
                err = diverged_error(w, st, tm.control_period, i)
                if raise_on_divergence:
                    raise err
                res.extra["diverged"] = np.array([st[STATUS_CAUSE], st[STATUS_ROBOT], st[STATUS_SAMPLE]])
            out.append(res)
        return out


def run_batch(
    worlds: Sequence[CompiledScenario],
    controllers: Sequence[DynamicController],
    *,
    log: bool = False,
    raise_on_divergence: bool = True,
    scalar_math: bool | None = None,
    threads: int | None = None,
) -> list[RunResult]:
    """Run compatible worlds, world i with ``controllers[i]``, in one kernel call.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        Worlds sharing path, robot count, timing, reference modes and integrator.
    controllers : sequence of DynamicController
        One per world: any built-in laws (one compiled loop serves them), or one user law
        for all (compiled for it).
    log : bool
        Keep full time series (memory ∝ worlds × robots × samples × 31 floats).
    raise_on_divergence : bool
        Raise :class:`SimulationDiverged` for the first diverged world; otherwise the
        results of diverged worlds carry ``extra["diverged"]`` and their metrics cover
        the samples before the divergence.
    scalar_math : bool, optional
        Force the scalar math path (see :class:`EmbeddedBatch`).
    threads : int, optional
        Threads over blocks of worlds (default: numba's thread count).
    """
    if not worlds:
        return []
    eb = EmbeddedBatch(worlds, controllers, log=log, scalar_math=scalar_math, threads=threads)
    eb.advance()
    return eb.results(raise_on_divergence=raise_on_divergence)


def diverged_error(w: CompiledScenario, st: np.ndarray, period: float, index: int = 0) -> SimulationDiverged:
    """The :class:`SimulationDiverged` of a world's status row (cause, robot, sample).

    Parameters
    ----------
    w : CompiledScenario
        The world (its robot names and divergence limits word the message).
    st : ndarray
        Its status row ``(NSTATUS,)`` int64: cause, robot, control sample.
    period : float
        The control period T_c (s), to turn the sample into a time.
    index : int
        The world's index in its batch (0 for a run on its own).
    """
    lim = w.scenario.limits
    cause = _CAUSES[int(st[STATUS_CAUSE])].format(
        maxv=lim.max_speed, maxw=lim.max_yaw_rate, maxe=lim.max_tracking_error
    )
    return SimulationDiverged(w.names[int(st[STATUS_ROBOT])], float(st[STATUS_SAMPLE]) * period, cause, index)


def run(world: CompiledScenario, controller: DynamicController | str, *, log: bool = True) -> RunResult:
    """Run one scenario with one controller (by object or by its scenario name).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    log : bool
        Keep the time series.
    """
    if isinstance(controller, str):
        controller = world.controller(controller)
    if not isinstance(controller, DynamicController):
        raise ScenarioError(f"not a controller: {controller!r}")
    return run_batch([world], [controller], log=log)[0]
