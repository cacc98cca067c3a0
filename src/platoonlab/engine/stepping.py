"""The step API: the shared control step with the dynamic law replaced by given actuation.

A Python controller (a plain function, a PyTorch or JAX policy, a Gymnasium agent) sits
where the compiled law sits in the embedded engine's loop (``docs/model.md`` §4–§8):

1. :func:`observe_phase` — :func:`platoonlab.engine.control_step.observe` for every
   world and robot at instant k, leader first (a follower's reference uses what its
   predecessor communicated at the same instant); the law inputs land in
   ``batch.rec.inp`` and the observation (posture errors, measured state, references,
   gap errors — never the true friction) in ``batch.rec.obs``;
2. the caller computes the actuation of instant k from those arrays;
3. the act phase (:func:`act_phase_for`) — the given (F, τ) or wheel torques are
   saturated and held (:func:`~platoonlab.engine.control_step.actuate`), the sample is
   recorded (:func:`~platoonlab.engine.control_step.record`), the plant advances over the
   period (the kernel's block plant), and instant k + 1 is observed.

The actuation of instant k changes no observation of instant k, so observing every
robot first and actuating every robot afterwards gives exactly what the compiled loop
gives with the same actuation. :class:`StepBatch` wraps the two phases.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np

from platoonlab.engine import kernel, scratch
from platoonlab.engine.batch import RK4, Batch
from platoonlab.engine.control_step import actuate, fail, observe, output_fault
from platoonlab.engine.embedded import EmbeddedBatch
from platoonlab.engine.features import Channel, ExtendedPlant, Payload, Sensing
from platoonlab.engine.jit import entry, rebind
from platoonlab.engine.lanes import block_width
from platoonlab.engine.layout import NZ, OK, STATUS_CAUSE, Z0
from platoonlab.engine.loop import delay_actuation
from platoonlab.engine.recording import record
from platoonlab.engine.result import RunResult
from platoonlab.engine.step_laws import placeholder
from platoonlab.engine.vecmath import LANES
from platoonlab.model.robot import body_wrench
from platoonlab.scenario.compile import CompiledScenario

#: Actuation modes: body force and torque (F, τ), or right and left wheel torques.
FORCE_TORQUE, WHEELS = 0, 1


# No reference counting (as in the kernel): the bundles are records of many arrays, and
# counting each at every inlined helper costs more than the arithmetic.
@entry(nogil=True)
def observe_phase(b: Batch, k: int, sensing: Sensing | None, channel: Channel | None) -> None:
    """Observe instant k for every world that has not diverged, robots leader first.

    A robot whose state diverges marks its world failed (cause, robot, sample k); the act
    phase (:func:`act_phase_for`) then records no robot of that world at t_k, so that its
    metrics cover the samples before the divergence (docs/model.md §9.10). This is the
    first half of the control step of docs/model.md §10.1 (measure, project, receive,
    reference, kinematic law).

    Parameters
    ----------
    b : Batch
        The batch's arrays (:class:`platoonlab.engine.batch.Batch`); the law inputs of
        instant k are written to ``b.rec.inp``, the observation to ``b.rec.obs``.
    k : int
        The control instant observed (t_k = k·T_c), 0 … n_ctrl.
    sensing : Sensing or None
        Measurement noise of the batch's worlds (docs/model.md §5.3); ``None`` when no
        world has sensing noise (the measured state is the true one).
    channel : Channel or None
        The predecessor channel of the batch's worlds (docs/model.md §5.4); ``None``
        when no world has one (the ideal channel: each follower gets its predecessor's
        message of the same instant).
    """
    rec = b.rec
    for w in range(b.n_worlds):
        if rec.status[w, STATUS_CAUSE] != OK:
            continue
        for r in range(b.state.x.shape[0]):
            cause = observe(
                w, r, k, b.state, b.path, b.platoon, b.mem, rec, b.timing, sensing, channel, b.loop
            )
            if cause != OK:
                fail(rec, w, r, k, cause)
                break


def _act_phase_py(
    b: Batch,
    k: int,
    u0: np.ndarray,
    u1: np.ndarray,
    mode: int,
    diag: np.ndarray,
    z: np.ndarray,
    scratch: np.ndarray,
    sensing: Sensing | None,
    channel: Channel | None,
    payload: Payload | None,
    ext: ExtendedPlant | None,
) -> None:
    """Actuate and record instant k, advance the plant over period k, observe k + 1.

    ``u0``, ``u1`` (W, R): (F, τ) for ``mode`` :data:`FORCE_TORQUE`, (τ_r, τ_l) for
    :data:`WHEELS` (saturated at the torque limit either way). ``diag`` (W, R, ≥ 0) and
    ``z`` (W, R, ≥ 0) are the law diagnostics (s_v, s_ω, ρ_v, ρ_ω) and controller state
    written to the time series (their leading entries; missing ones are 0).
    ``scratch`` (blocks, NSCRATCH) is the plant's working memory of each block.
    """
    rec, tm, rob, mem = b.rec, b.timing, b.robots, b.mem
    logged = rec.log.shape[2] > 0
    n_r = b.state.x.shape[0]
    nd = min(diag.shape[2], 4)
    nz = min(z.shape[2], NZ)
    for w in range(b.n_worlds):
        if rec.status[w, STATUS_CAUSE] != OK:
            # Diverged at t_k or before: nothing of t_k is recorded, so the metric sums
            # cover the samples before the divergence (docs/model.md §9.10).
            continue
        # An actuation that is not finite stops the world at t_k, as a compiled law's does.
        for r in range(n_r):
            out = rec.out[w, r]
            out[0] = u0[w, r]
            out[1] = u1[w, r]
            for q in range(nd):
                out[2 + q] = diag[w, r, q]
            cause = output_fault(out)
            if cause != OK:
                fail(rec, w, r, k, cause)
                break
        if rec.status[w, STATUS_CAUSE] != OK:
            continue
        for r in range(n_r):
            if logged:
                for q in range(nz):
                    rec.log[w, r, k, Z0 + q] = z[w, r, q]
            out = rec.out[w, r]
            if mode == FORCE_TORQUE:
                actuate(w, r, u0[w, r], u1[w, r], rob, mem)
            else:
                lim = rob.torque_limit[r, w]
                mem.tq_r[r, w] = min(lim, max(-lim, u0[w, r]))
                mem.tq_l[r, w] = min(lim, max(-lim, u1[w, r]))
                rw = rob.wheel_radius[r, w]
                out[0], out[1] = body_wrench(mem.tq_r[r, w], mem.tq_l[r, w], rw, rob.half_track[r, w])
            delay_actuation(b.loop, w, r, k, mem)
            record(w, r, k, b.state, rob, mem, rec, b.arena, tm)
    if k >= tm.n_ctrl:
        return
    for blk in range(scratch.shape[0]):
        lo = blk * LANES
        alive = False
        for w in range(lo, min(lo + LANES, b.n_worlds)):
            alive = alive or rec.status[w, STATUS_CAUSE] == OK
        if alive:
            # Blocks across worlds: ``mode - mode`` is a run-time 0 (a literal would type, and
            # compile, the plant's callees a second time).
            _PLANT(b, lo, mode - mode, k, scratch[blk], payload, ext)
    observe_phase(b, k + 1, sensing, channel)


_PLANT = None  # rebound by act_phase_for


@functools.cache
def act_phase_for(
    scalar: bool = kernel.SCALAR,
    lanes: int = LANES,
    n_zones: int = 0,
    n_bumps: int = 0,
    integrator: int = RK4,
) -> Callable[..., None]:
    """The compiled :func:`_act_phase_py` for blocks of ``lanes`` worlds and a math path.

    Its plant is the very block plant the kernel of that width, arena shape, math path and
    integrator runs (:func:`platoonlab.engine.kernel.plant_for`, so the two never differ).

    Parameters
    ----------
    scalar : bool
        Use libm instead of the vector math library.
    lanes : int
        Worlds per block.
    n_zones, n_bumps : int
        Friction zones and bumps per world of the batch
        (:func:`platoonlab.engine.scratch.counts`).
    integrator : int
        The batch's ``timing.integrator`` (:data:`~platoonlab.engine.batch.RK4` or
        :data:`~platoonlab.engine.batch.EULER`).
    """
    plant = kernel.plant_for(scalar, lanes, n_zones, n_bumps, integrator)
    tag = plant.py_func.__name__.removeprefix("_plant_")
    return entry(nogil=True)(rebind(_act_phase_py, f"_act_phase_{tag}", _PLANT=plant, LANES=lanes))


def _as_field(u: object, shape: tuple[int, ...]) -> np.ndarray:
    """``u`` as a C-contiguous float64 array of ``shape`` (broadcast if need be)."""
    if (
        isinstance(u, np.ndarray)
        and u.dtype == np.float64
        and u.flags.c_contiguous
        and u.ndim == len(shape)
        and all(n in (-1, m) for n, m in zip(shape, u.shape, strict=True))
    ):
        return u
    arr = np.asarray(u, dtype=np.float64)
    if -1 in shape:
        return np.ascontiguousarray(arr.reshape(shape))
    return np.ascontiguousarray(np.broadcast_to(arr, shape))


class StepBatch:
    """W compatible worlds advanced one control period at a time with given actuation.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        Worlds sharing path, robot count, timing and modes (as for
        :func:`platoonlab.engine.embedded.run_batch`).
    name : str
        The controller label of the results.
    state_names : sequence of str
        Names of the controller state the caller passes to :meth:`step` (logged as
        z0…; at most 8).
    log : bool
        Keep full time series.
    scalar_math : bool, optional
        Force the scalar math path of the plant.

    Attributes
    ----------
    k : int
        The instant whose observation is current (the next to actuate).
    """

    def __init__(
        self,
        worlds: Sequence[CompiledScenario],
        *,
        name: str = "python",
        state_names: Sequence[str] = (),
        log: bool = False,
        scalar_math: bool | None = None,
    ) -> None:
        self.worlds = list(worlds)
        self._ctrl = placeholder(name, state_names)
        self._log = log
        self.lanes = block_width(len(self.worlds))
        self._scalar = bool(scalar_math) if scalar_math is not None else kernel.SCALAR
        self.n_worlds = len(self.worlds)
        self.n_robots = self.worlds[0].n_robots if self.worlds else 0
        self.reset()

    def reset(self) -> np.ndarray:
        """Back to t = 0 (fresh arrays); observe instant 0 and return :attr:`obs`."""
        self._eb = EmbeddedBatch(self.worlds, [self._ctrl] * len(self.worlds), log=self._log)
        self.batch: Batch = self._eb.batch
        f = self._eb.features
        n_blocks = -(-self.n_worlds // self.lanes)
        shape = scratch.counts(self.batch.arena)
        self._act = act_phase_for(self._scalar, self.lanes, *shape, self.batch.timing.integrator)
        work = np.zeros((n_blocks, scratch.layout(self.lanes, *shape)["NSCRATCH"]))
        self._feat = (work, f.sensing, f.channel, f.payload, f.plant)
        W, R = self.n_worlds, self.n_robots
        self._none = np.zeros((W, R, 0))
        self._entry: Callable[..., None] | None = None
        self.k = 0
        observe_phase(self.batch, 0, f.sensing, f.channel)
        return self.obs

    @property
    def n_ctrl(self) -> int:
        """The last control instant of a run (samples 0 … n_ctrl)."""
        return self.batch.timing.n_ctrl

    @property
    def period(self) -> float:
        """The control period T_c (s)."""
        return self.batch.timing.period

    @property
    def done(self) -> bool:
        """Whether every sample has been actuated."""
        return self.k > self.n_ctrl

    @property
    def obs(self) -> np.ndarray:
        """The observation of instant k, (W, R, NOBS) in the order of ``OBSERVATION`` (a view)."""
        return self.batch.rec.obs[: self.n_worlds]

    @property
    def inp(self) -> np.ndarray:
        """The law inputs of instant k, (W, R, NIN) in the order of ``LAW_INPUTS`` (a view)."""
        return self.batch.rec.inp[: self.n_worlds]

    @property
    def alive(self) -> np.ndarray:
        """(W,) bool: worlds that have not diverged."""
        return self.batch.rec.status[:, STATUS_CAUSE] == OK

    def step(
        self,
        u0: np.ndarray,
        u1: np.ndarray,
        *,
        wheels: bool = False,
        diag: np.ndarray | None = None,
        state: np.ndarray | None = None,
    ) -> None:
        """Actuate instant k with (F, τ) (or wheel torques with ``wheels``), advance to k + 1.

        Parameters
        ----------
        u0, u1 : ndarray, shape (W, R)
            Body force F (N) and torque τ (N·m), or right and left wheel torques (N·m).
        wheels : bool
            Whether ``u0``, ``u1`` are wheel torques.
        diag : ndarray, shape (W, R, ≤4), optional
            Diagnostics (s_v, s_ω, ρ_v, ρ_ω) for the time series.
        state : ndarray, shape (W, R, ≤8), optional
            The controller state used at instant k, for the time series.
        """
        if self.done:
            raise RuntimeError("the run is over; call reset()")
        shape = (self.n_worlds, self.n_robots)
        a, c = _as_field(u0, shape), _as_field(u1, shape)
        d = self._none if diag is None else _as_field(diag, (*shape, -1))
        z = self._none if state is None else _as_field(state, (*shape, -1))
        args = (self.batch, self.k, a, c, WHEELS if wheels else FORCE_TORQUE, d, z, *self._feat)
        if self._entry is None:
            self._act(*args)
            # Later calls skip the dispatcher's type resolution of the ~80 batch arrays.
            sig = tuple(self._act.typeof_pyval(x) for x in args)
            self._entry = self._act.overloads[sig].entry_point
        else:
            self._entry(*args)
        self.k += 1

    def results(self, *, raise_on_divergence: bool = True) -> list[RunResult]:
        """One :class:`RunResult` per world over the samples actuated so far.

        Parameters
        ----------
        raise_on_divergence : bool
            Raise :class:`~platoonlab.errors.SimulationDiverged` for the first world
            that diverged; ``False``: return its result too, with
            ``extra["diverged"]`` = (cause, robot, sample).
        """
        self._eb.k = self.k
        return self._eb.results(raise_on_divergence=raise_on_divergence)
