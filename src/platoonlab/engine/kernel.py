"""The embedded engine's compiled loop: blocks of worlds, the shared control step, the plant.

A batch (:mod:`platoonlab.engine.batch`) is cut into blocks of
:data:`~platoonlab.engine.vecmath.LANES` consecutive worlds; blocks run in parallel
(threads over disjoint block ranges) and each advances, for k = k0 … k1:

1. the control step (:mod:`platoonlab.engine.control_step`) for each world of the block
   and each robot, leader first, with the dynamic law called in between its halves;
2. unless k is the last sample, the plant over the control period, robot by robot, for the
   whole block at once (:mod:`platoonlab.engine.plant`), or world by world with the
   point-wise extended plant when a world uses a plant extension.

One source, compiled per specialisation: the dynamic law (every built-in behind one
switch on the world's law number, :mod:`platoonlab.engine.builtin_laws`, so one loop serves
them all; a user law gets a loop of its own), the math path (libmvec vector calls or libm),
and the optional features (``None`` arguments prune their code). Nothing is allocated per
step.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from platoonlab.engine import period
from platoonlab.engine.batch import RK4, Batch
from platoonlab.engine.builtin_laws import BUILTIN_LAWS, builtin_law
from platoonlab.engine.control_step import actuate, fail, observe, output_fault
from platoonlab.engine.features import (
    Channel,
    ExtendedPlant,
    Payload,
    Sensing,
)
from platoonlab.engine.jit import entry, inner, law_key, rebind, source_digest
from platoonlab.engine.layout import NZ, OK, STATUS_CAUSE, STATUS_ROBOT, STATUS_SAMPLE, Z0
from platoonlab.engine.loop import delay_actuation
from platoonlab.engine.plant_variant import variant as plant_variant
from platoonlab.engine.recording import record
from platoonlab.engine.scratch import counts
from platoonlab.engine.scratch import layout as scratch_layout
from platoonlab.engine.vecmath import LANES, SCALAR, WIDTH


def _control_block_py(
    b: Batch, lo: int, hi: int, k: int, sensing: Sensing | None, channel: Channel | None
) -> None:
    """The control step at instant k for worlds lo…hi−1 that have not diverged."""
    rec, ctrl, tm = b.rec, b.ctrl, b.timing
    # Taken out once, not in the loop: each use of the batch loads its whole record, which
    # LLVM must then take apart (about a quarter of the step's optimisation time).
    st, path, plat, mem, rob, arena, loop = b.state, b.path, b.platoon, b.mem, b.robots, b.arena, b.loop
    logged = rec.log.shape[2] > 0
    for w in range(lo, hi):
        if rec.status[w, STATUS_CAUSE] != OK:
            continue
        law = ctrl.law[w]
        # Every robot is observed before any is recorded (the law of instant k changes no
        # observation of instant k): a world that diverges at t_k records no robot at t_k,
        # so its metric sums cover the samples before the divergence (docs/model.md §9.10).
        for r in range(ctrl.state.shape[1]):
            cause = observe(w, r, k, st, path, plat, mem, rec, tm, sensing, channel, loop)
            if cause != OK:
                fail(rec, w, r, k, cause)
                break
        if rec.status[w, STATUS_CAUSE] != OK:
            continue
        # Likewise every law runs before any robot is recorded: a law whose output is not
        # finite stops the world at t_k with nothing of t_k recorded.
        for r in range(ctrl.state.shape[1]):
            z = ctrl.state[w, r]
            if logged:
                # The controller state the law uses at t_k, before it updates it.
                for q in range(NZ):
                    rec.log[w, r, k, Z0 + q] = z[q]
            out = rec.out[w, r]
            if _TRACK:
                # A user law: where it runs, so that an exception it raises names the robot
                # and the instant (platoonlab.engine.law_guard); cleared when it returns.
                rec.status[w, STATUS_ROBOT] = r
                rec.status[w, STATUS_SAMPLE] = k + 1
            _LAW(law, ctrl.params[w, r], z, rec.inp[w, r], tm.period, out)
            if _TRACK:
                rec.status[w, STATUS_SAMPLE] = 0
            cause = output_fault(out)
            if cause != OK:
                fail(rec, w, r, k, cause)
                break
        if rec.status[w, STATUS_CAUSE] != OK:
            continue
        for r in range(ctrl.state.shape[1]):
            out = rec.out[w, r]
            actuate(w, r, out[0], out[1], rob, mem)
            delay_actuation(loop, w, r, k, mem)
            record(w, r, k, st, rob, mem, rec, arena, tm)


def _run_py(
    b: Batch,
    blocks: tuple[int, int],
    k0: int,
    k1: int,
    scratch: np.ndarray,
    across: int,
    sensing: Sensing | None,
    channel: Channel | None,
    payload: Payload | None,
    ext: ExtendedPlant | None,
) -> None:
    """Advance blocks [blocks[0], blocks[1]) from sample k0 through sample k1.

    The control step at each sample, the plant between samples; with k1 < n_ctrl the
    plant of period k1 runs too, so that a later call can start at k1 + 1:
    ``_run(b, blocks, k, k, …)`` is one control period. Releases the GIL, so that
    threads can run disjoint block ranges (:func:`run_blocks`). ``scratch`` (blocks,
    NSCRATCH) is the plant's working memory of each block. A block is ``LANES`` worlds
    (``across`` = 0), or one world whose plant runs ``LANES`` robots at a time (1).
    """
    n_ctrl = b.timing.n_ctrl
    width = 1 if across else LANES
    for blk in range(blocks[0], blocks[1]):
        lo = blk * width
        hi = min(lo + width, b.n_worlds)
        if lo < hi:
            scr = scratch[blk]
            for k in range(k0, k1 + 1):
                _control_block(b, lo, hi, k, sensing, channel)
                alive = False
                for w in range(lo, hi):
                    alive = alive or b.rec.status[w, STATUS_CAUSE] == OK
                if not alive or k == n_ctrl:
                    break
                _plant_block(b, lo, across, k, scr, payload, ext)


def _user_law_py(law: int, p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """A user law called as the step calls :func:`~platoonlab.engine.builtin_laws.builtin_law`."""
    _USER(p, z, inp, dt, out)


_LAW = builtin_law
_USER = None  # the user law, in the copies of _user_law_py
_TRACK = False  # True in the copies that call a user law (a constant: pruned from the others)
# Rebound by kernel_for: the law's control step and the plant of a block width and math path.
_control_block = _plant_block = None


def control_for(law: Callable[..., None], from_python: bool = True) -> Callable[..., None]:
    """The compiled control step of a law for worlds lo…hi−1 at one instant.

    ``control(batch, lo, hi, k, sensing, channel)``: what every engine calls at t_k.

    Parameters
    ----------
    law : callable
        The dynamic law ``law(p, z, inp, dt, out)``: a built-in of :data:`BUILTIN_LAWS`,
        or a user's numba-compilable function (bounds-checked; cached on disk, stamped with
        its file's digest).
    from_python : bool
        Whether Python calls it (the MuJoCo engine; the default) or only compiled code
        (the embedded kernel, which then skips compiling the Python wrapper).
    """
    return _control_of(None if law in BUILTIN_LAWS else law, from_python)


@functools.cache
def _control_of(law: Callable[..., None] | None, from_python: bool) -> Callable[..., None]:
    """The control step of a user law, or of every built-in law (``law`` None)."""
    wrap = entry if from_python else inner
    where = "" if from_python else "_inner"
    if law is not None:
        # A copy of the user's law, bounds-checked (an index past its arrays raises
        # IndexError instead of writing over another robot's state), with numba's runtime
        # (a law may make arrays, or raise with run-time values), inlined into a copy of
        # the step named after the law and stamped with its source (engine/jit.py).
        user = inner(boundscheck=True, forceinline=True, cache=False, _nrt=True)(law.py_func)
        source = _user_source(law)
        key = law_key(law)
        call = inner(forceinline=True, cache=False)(rebind(_user_law_py, f"_call_{key}", _USER=user))
        step = rebind(_control_block_py, f"_control_{key}{where}", _LAW=call, _TRACK=True)
        step.__platoonlab_source__ = source or ""  # type: ignore[attr-defined]
        return wrap(cache=source is not None)(step)
    # The built-in laws inlined into the step behind one switch (a call through their array
    # arguments costs more than a law's own arithmetic).
    return wrap(rebind(_control_block_py, f"_control_builtin{where}"))


def _user_source(law: Callable[..., None]) -> str | None:
    """The digest that stamps a user law's cached kernels; None: compile it in each process.

    None for a law whose source is not a file, and for a closure (its captured values
    are compiled in, and the file alone does not say what they were).
    """
    if getattr(law.py_func, "__closure__", None):
        return None
    return source_digest(law)


def kernel_for(
    law: Callable[..., None],
    scalar: bool = SCALAR,
    lanes: int = LANES,
    n_zones: int = 0,
    n_bumps: int = 0,
    integrator: int = RK4,
) -> Callable[..., None]:
    """The compiled run loop for a dynamic law, a block width, an arena shape, a math path and an integrator.

    Every built-in law shares one loop (it runs the law of each world's number); a user
    law gets its own. Every loop is cached on disk (compiled once per machine): the
    built-ins' under the package's stamp, a user law's under the package's and its file's
    (:func:`~platoonlab.engine.jit.source_digest`; a law typed at a prompt is compiled in
    each process). Blocks narrower than the vector width use scalar math.

    Parameters
    ----------
    law : callable
        The dynamic law (see :func:`control_for`).
    scalar : bool
        Use libm's scalar sin, cos and tanh (default: the platform's choice,
        :data:`~platoonlab.engine.vecmath.SCALAR`).
    lanes : int
        Worlds per block (:func:`platoonlab.engine.lanes.block_width`).
    n_zones, n_bumps : int
        Friction zones and bumps per world of the batch
        (:func:`platoonlab.engine.scratch.counts`): the plant is compiled for them.
    integrator : int
        The batch's ``timing.integrator`` (:data:`~platoonlab.engine.batch.RK4` or
        :data:`~platoonlab.engine.batch.EULER`): only its step is compiled.

    Returns
    -------
    callable
        ``run(batch, (first_block, end_block), k0, k1, scratch, across, sensing, channel,
        payload, plant)``, compiled (see :func:`_run_py`).
    """
    user = None if law in BUILTIN_LAWS else law
    return _kernel_of(user, scalar, lanes, n_zones, n_bumps, integrator)


@functools.cache
def _kernel_of(
    law: Callable[..., None] | None,
    scalar: bool,
    lanes: int,
    n_zones: int,
    n_bumps: int,
    integrator: int,
) -> Callable[..., None]:
    """:func:`kernel_for` of a user law, or of every built-in law (``law`` None)."""
    source = None if law is None else _user_source(law)
    cache = law is None or source is not None
    plant = plant_for(scalar, lanes, n_zones, n_bumps, integrator)
    control = _control_of(law, False)
    tag = f"{'builtin' if law is None else law_key(law)}_{plant.py_func.__name__.removeprefix('_plant_')}"
    # No reference counting in the hot loop: the bundles are records of many arrays, and
    # counting each of them at every inlined helper costs more than the arithmetic.
    run = rebind(_run_py, f"run_{tag}", _control_block=control, _plant_block=plant, LANES=lanes)
    run.__platoonlab_source__ = source or ""  # type: ignore[attr-defined]
    return entry(cache=cache, nogil=True)(run)


@functools.cache
def plant_for(
    scalar: bool = SCALAR,
    lanes: int = LANES,
    n_zones: int = 0,
    n_bumps: int = 0,
    integrator: int = RK4,
) -> Callable[..., None]:
    """The plant over one control period for a block (:func:`platoonlab.engine.period.plant_period`).

    What :func:`kernel_for` runs between control steps and the step API's act phase runs
    after the given actuation: ``plant(batch, lo, k, scratch, payload, ext)``, inlined in
    numba's IR into its caller (not compiled on its own). The parameters are those of
    :func:`kernel_for`.

    Parameters
    ----------
    scalar : bool
        Use libm's scalar sin, cos and tanh.
    lanes : int
        Worlds per block.
    n_zones, n_bumps : int
        Friction zones and bumps per world of the batch.
    integrator : int
        The batch's ``timing.integrator``.
    """
    v = plant_variant(lanes, scalar, n_zones, n_bumps, integrator)
    math_path = "scalar" if scalar or SCALAR or lanes % max(WIDTH, 1) else "vector"
    method = "rk4" if integrator == RK4 else "euler"
    tag = f"{lanes}_{n_zones}_{n_bumps}_{math_path}_{method}"
    # The plant period and near_bumps have one call site each: inlined in numba's IR they
    # are not compiled (optimised, code-generated) once alone and again inside the loop.
    near = inner(inline="always")(rebind(period.near_bumps, f"near_bumps_{lanes}", LANES=lanes))
    point = inner(rebind(period.point_period, f"_plant_point_{lanes}", LANES=lanes))
    rows = scratch_layout(lanes, n_zones, n_bumps)
    return inner(inline="always")(
        rebind(
            period.plant_period,
            f"_plant_{tag}",
            _ADVANCE=v.advance,
            _LOAD=v.load_robot,
            _LOAD_WORLD=v.load_world,
            _STORE=v.store_robot,
            _DISTURB=v.disturbances,
            _NEAR=near,
            _POINT=point,
            _SHARP=v.start_sharp,
            _SLOW=v.restore_if_slow,
            _FORCE=rows["FORCE"],
            _TORQUE=rows["TORQUE"],
            LANES=lanes,
        )
    )


def run_blocks(
    run: Callable[..., None],
    b: Batch,
    k0: int,
    k1: int,
    features: tuple,
    threads: int | None = None,
    lanes: int = LANES,
    across: bool = False,
) -> None:
    """Run samples k0…k1 of every block of ``lanes`` worlds, split over ``threads`` threads.

    Worlds are independent, so the split changes nothing in the results. The default
    is numba's thread count (:func:`numba.get_num_threads`), never more threads than blocks.

    Parameters
    ----------
    run : callable
        The compiled run loop of :func:`kernel_for` (built for ``lanes``).
    b : Batch
        The batch, advanced in place (state, memory, records).
    k0, k1 : int
        The first and the last control sample to run; with k1 < n_ctrl the plant of
        period k1 runs too, so that the next call starts at k1 + 1.
    features : tuple
        The optional bundles ``(sensing, channel, payload, plant)`` of
        :class:`~platoonlab.engine.features.Features`, ``None`` where unused.
    threads : int, optional
        Threads over blocks (default: numba's thread count).
    lanes : int
        Worlds per block, as ``run`` was compiled for.
    across : bool
        Run each world as a block of its own, its plant ``lanes`` robots at a time
        (:func:`platoonlab.engine.lanes.robots_across`).
    """
    n_blocks = b.n_worlds if across else -(-b.n_worlds // lanes)
    n = min(max(1, threads or numba.get_num_threads()), n_blocks)
    scratch = np.zeros((n_blocks, scratch_layout(lanes, *counts(b.arena))["NSCRATCH"]))
    if n == 1:
        run(b, (0, n_blocks), k0, k1, scratch, int(across), *features)
        return
    edges = np.linspace(0, n_blocks, n + 1).round().astype(int)
    with ThreadPoolExecutor(n) as pool:
        jobs = [
            pool.submit(run, b, (int(edges[i]), int(edges[i + 1])), k0, k1, scratch, int(across), *features)
            for i in range(n)
        ]
        for job in jobs:
            job.result()
