"""The control loop's jitter: torques that take effect some physics steps into a period.

The saturated wheel torques of t_k (after the actuator delay, :mod:`platoonlab.engine.loop`)
take effect j_{k,r} physics steps later still, j drawn per robot and period from
{0, …, J} (:func:`jitter_steps`, :func:`period_jitter`); until then the wheels keep the
torques of the period before (``docs/model.md`` §5.6). :func:`jitter_span` splits the
embedded plant's period at the block's jitter steps, :func:`jitter_before` gives a
point-wise robot's, :func:`platoonlab.engine.contact.split_period` a contact engine's;
:func:`keep_applied` keeps the torques for the next period.

Each helper takes ``Batch.loop`` (:class:`platoonlab.engine.loop.Loop`), ``None`` when
no world of the batch uses the loop's timing, so that numba prunes its body.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from platoonlab.engine.features import hash_uniform
from platoonlab.engine.jit import inner, njit
from platoonlab.engine.lanes import is_stored, lane
from platoonlab.model.robot import body_wrench

if TYPE_CHECKING:
    from platoonlab.engine.batch import Memory, Robots
    from platoonlab.engine.loop import Loop


@njit(cache=True)
def jitter_steps(seed: np.uint64, steps_max: int, r: int, k: int) -> int:
    """j_{k,r}: the physics steps by which robot r's torques of instant k take effect late (§5.6).

    Uniform on {0, …, J}: j = ⌊u (J + 1)⌋, u = (h + 1)/2 ∈ [0, 1), h the counter-based uniform of
    (seed, r, k) that the sensing noise draws too (:func:`~platoonlab.engine.features.hash_uniform`).

    Parameters
    ----------
    seed : uint64
        The world's jitter stream (``Loop.jitter_seed``).
    steps_max : int
        J, the largest jitter in physics steps (0 gives 0).
    r, k : int
        The robot and the control instant of the command (before the actuator delay).
    """
    u = 0.5 * (hash_uniform(seed, np.uint64(r), np.uint64(k)) + 1.0)
    return min(steps_max, int(u * (steps_max + 1)))


@njit(cache=True)
def period_jitter(lp: Loop, w: int, r: int, p: int) -> int:
    """j of robot r in period p: that of the command of instant p − D (0 before it, or without jitter).

    Parameters
    ----------
    lp : Loop
        The worlds' loop timing; reads ``jitter``, ``jitter_seed`` and ``delay``.
    w, r : int
        The world and the robot.
    p : int
        The control period being integrated (from t_p to t_p + T_c).
    """
    k = p - lp.delay[w]
    if lp.jitter[w] == 0 or k < 0:
        return 0
    return jitter_steps(lp.jitter_seed[w], lp.jitter[w], r, k)


@inner
def jitter_span(
    lp: Loop | None,
    s: np.ndarray,
    lo: int,
    across: int,
    lanes: int,
    r: int,
    p: int,
    a: int,
    n_sub: int,
    force: int,
    torque: int,
    mem: Memory,
    rob: Robots,
) -> int:
    """The end of the span of period p, from step a, over which the block's torques stay the same (§5.6).

    Each lane of the block with jitter gets the span's body force and torque in the
    scratch (as :func:`~platoonlab.engine.scratch.load_robot` writes them): those applied
    before (``lp.before``) while a < j, the period's (``mem``) from j on. The span ends at
    the block's next j past a, or ``n_sub``; the whole period when ``lp`` is None (pruned).

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing; writes ``lp.drawn`` at a = 0.
    s : ndarray
        The block's scratch; rows ``force`` and ``torque`` are written.
    lo, across, lanes, r, p : int
        The block (:mod:`platoonlab.engine.lanes`), its width and the control period.
    a, n_sub : int
        The span's first step (0 … n_sub − 1) and the physics steps per period.
    force, torque : int
        The scratch offsets of the body force and torque rows.
    mem : Memory
        The period's applied wheel torques ``tq_r``, ``tq_l`` (N·m).
    rob : Robots
        The wheel radius and half track (m).

    Returns
    -------
    int
        The step after the span's last.
    """
    if lp is None:
        return n_sub
    end = n_sub
    for i in range(lanes):
        q, w = lane(r, lo, i, across, mem.tq_r.shape[0])
        if lp.jitter[w] > 0:
            j = period_jitter(lp, w, q, p)
            if a == 0:
                lp.drawn[w, q] = j
            if a < j < end:
                end = j
            tr = lp.before[w, q, 0] if j > a else mem.tq_r[q, w]
            tl = lp.before[w, q, 1] if j > a else mem.tq_l[q, w]
            s[force + i], s[torque + i] = body_wrench(tr, tl, rob.wheel_radius[q, w], rob.half_track[q, w])
    return end


@inner
def jitter_before(lp: Loop | None, w: int, r: int, p: int, mem: Memory) -> tuple[int, float, float]:
    """(j, τ_r, τ_l): robot r's jitter in period p and the torques it keeps until then (§5.6).

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing (``None``: no jitter, j = 0); writes ``lp.drawn``.
    w, r, p : int
        The world, the robot and the control period.
    mem : Memory
        The period's applied wheel torques (returned with j = 0).
    """
    if lp is not None:
        if lp.jitter[w] > 0:
            j = period_jitter(lp, w, r, p)
            lp.drawn[w, r] = j
            return j, lp.before[w, r, 0], lp.before[w, r, 1]
    # A run-time 0, not a literal: a literal j would type the point plant's callees a
    # second time for the (dead) branch that integrates the first j steps.
    return np.int64(0), mem.tq_r[r, w], mem.tq_l[r, w]


@inner
def keep_applied(lp: Loop | None, lo: int, across: int, lanes: int, r: int, mem: Memory) -> None:
    """After a period: the block's torques become those applied before the next one (§5.6).

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing; writes ``lp.before`` (nothing when ``None``).
    lo, across, lanes, r : int
        The block (:mod:`platoonlab.engine.lanes`) and its width.
    mem : Memory
        The period's applied wheel torques (N·m).
    """
    if lp is not None:
        n_robots = mem.tq_r.shape[0]
        for i in range(lanes):
            if is_stored(r, i, across, n_robots):
                q, w = lane(r, lo, i, across, n_robots)
                lp.before[w, q, 0] = mem.tq_r[q, w]
                lp.before[w, q, 1] = mem.tq_l[q, w]
