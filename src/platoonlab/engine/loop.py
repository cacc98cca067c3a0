"""The control loop's timing: sensing rate, wheel-encoder odometry, actuator delay and jitter.

The ROS/Gazebo timing of a control loop as features of the shared control step
(:mod:`platoonlab.engine.control_step`), so that every engine that calls the step has
them (``docs/model.md`` §5.5, §5.6):

- **odometry** — the measured pose is dead reckoning from the wheel speeds with the
  calibrated radii and half track (:func:`dead_reckon`), integrated every control period;
- **sensing rate** — the measured state (after odometry and noise) is refreshed every M-th
  control period and held in between (:func:`recall`, :func:`keep`);
- **actuator delay** — the saturated wheel torques of t_k are applied from t_k + D·T_c
  (:func:`delay_actuation`, a ring of D + 1 slots in the world's memory);
- **jitter** — those torques take effect j_{k,r} physics steps later still, j drawn per
  robot and period from {0, …, J}; until then the wheels keep the torques of the period
  before (:mod:`platoonlab.engine.jitter`).

The bundle :class:`Loop` is ``Batch.loop``; ``None`` when no world of the batch uses any
of them, so that their code is not compiled (the helpers are called with ``None`` and
numba prunes their bodies).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from platoonlab.engine.features import _stream
from platoonlab.engine.jit import inner

if TYPE_CHECKING:
    from platoonlab.engine.batch import Memory
    from platoonlab.scenario.compile import CompiledScenario

#: Slots of the held measurement of a robot: (x, y, θ, v, ω, projection on the path).
HELD = ("x", "y", "theta", "v", "omega", "s_meas")
NHELD = len(HELD)
#: Slots of a robot's odometry: the integrated pose and the wheel-speed estimate of the last instant.
ODO = ("x", "y", "theta", "v", "omega")
NODO = len(ODO)
#: Multiplier that mixes ``[actuation] seed`` into the scenario's seed (the jitter's stream).
JITTER_STREAM = 0xA0761D6478BD642F


class Loop(NamedTuple):
    """The control loop's timing per world (``docs/model.md`` §5.5, §5.6)."""

    every: np.ndarray  # (Wp,) int64: M, control periods a measurement is held (1: always fresh)
    odometry: np.ndarray  # (Wp,) bool
    gain_r: np.ndarray  # (Wp,) 1 + ε_r
    gain_l: np.ndarray  # (Wp,) 1 + ε_l
    gain_b: np.ndarray  # (Wp,) 1 + ε_b
    half_track: np.ndarray  # (Wp, R) the true half track L, m
    delay: np.ndarray  # (Wp,) int64: D, control periods
    held: np.ndarray  # (Wp, R, NHELD) the held measurement
    odo: np.ndarray  # (Wp, R, NODO) the odometry state
    ring: np.ndarray  # (Wp, R, max D + 1, 2) commanded (τ_r, τ_l) of the last D + 1 instants
    jitter: np.ndarray  # (Wp,) int64: J, the largest jitter in physics steps (0: off)
    jitter_seed: np.ndarray  # (Wp,) uint64: the jitter's stream
    before: np.ndarray  # (Wp, R, 2) the (τ_r, τ_l) applied at the end of the last period
    drawn: np.ndarray  # (Wp, R) int64: j of the last period integrated


def uses_loop(world: CompiledScenario) -> bool:
    """Whether a world uses any of the loop-timing features.

    Parameters
    ----------
    world : CompiledScenario
        The world: a sensing rate below the control rate, odometry, an actuator delay or
        a jitter of at least half a physics step each count.
    """
    sc = world.scenario
    sn, ac = sc.sensing, sc.actuation
    sensed = sn is not None and (sn.hold_periods(sc.timing.control_period) > 1 or sn.odometry is not None)
    return bool(sensed or (ac is not None and (ac.delay > 0 or ac.jitter_steps(sc.timing.dt) > 0)))


def pack_loop(worlds: Sequence[CompiledScenario], wp: int, n_robots: int) -> Loop | None:
    """The :class:`Loop` bundle of a batch (padded to ``wp`` worlds), or ``None`` if unused.

    Padding worlds copy world 0. The odometry starts at each robot's true initial pose;
    the torques applied before the first period are zero.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The batch's worlds, in order.
    wp : int
        The padded world count.
    n_robots : int
        Robots per world.
    """
    if not any(uses_loop(w) for w in worlds):
        return None
    ws = list(worlds) + [worlds[0]] * (wp - len(worlds))
    every = np.ones(wp, dtype=np.int64)
    delay = np.zeros(wp, dtype=np.int64)
    odometry = np.zeros(wp, dtype=np.bool_)
    gains = np.ones((3, wp))
    odo = np.zeros((wp, n_robots, NODO))
    jitter = np.zeros(wp, dtype=np.int64)
    jseed = np.zeros(wp, dtype=np.uint64)
    for i, w in enumerate(ws):
        sc = w.scenario
        sn, ac = sc.sensing, sc.actuation
        if sn is not None:
            every[i] = sn.hold_periods(sc.timing.control_period)
            if sn.odometry is not None:
                od = sn.odometry
                odometry[i] = True
                gains[:, i] = [1.0 + od.right_radius_error, 1.0 + od.left_radius_error, 1.0 + od.track_error]
        if ac is not None:
            delay[i] = ac.delay
            jitter[i] = ac.jitter_steps(sc.timing.dt)
            jseed[i] = _stream(sc.seed, ac.seed, JITTER_STREAM)
        odo[i] = w.state0
    from platoonlab.model import robot as rb

    track = np.stack([w.robot_p[:, rb.HALF_TRACK] for w in ws])
    return Loop(
        every,
        odometry,
        gains[0].copy(),
        gains[1].copy(),
        gains[2].copy(),
        np.ascontiguousarray(track),
        delay,
        np.zeros((wp, n_robots, NHELD)),
        odo,
        np.zeros((wp, n_robots, int(delay.max()) + 1, 2)),
        jitter,
        jseed,
        np.zeros((wp, n_robots, 2)),
        np.zeros((wp, n_robots), dtype=np.int64),
    )


@inner
def dead_reckon(
    lp: Loop, w: int, r: int, k: int, v: float, om: float, period: float
) -> tuple[float, float, float, float, float]:
    """Robot r's odometry at instant k from its wheel speeds (``docs/model.md`` §5.5).

    The encoders give the rim speeds v_r = v + ωL, v_l = v − ωL (rolling wheels, the true
    half track L); read with the calibrated radii and half track,

        v̂ = ((1 + ε_r) v_r + (1 + ε_l) v_l)/2,   ω̂ = ((1 + ε_r) v_r − (1 + ε_l) v_l)/(2L(1 + ε_b)),

    and the pose is integrated by the trapezoid rule over the period from t_{k−1}:

        θ̂_k = θ̂_{k−1} + T_c (ω̂_{k−1} + ω̂_k)/2,
        x̂_k = x̂_{k−1} + T_c (v̂_{k−1} + v̂_k)/2 · cos((θ̂_{k−1} + θ̂_k)/2)   (ŷ with sin),

    from the true pose at k = 0.

    Parameters
    ----------
    lp : Loop
        The worlds' loop timing; reads the gains and half track, updates ``lp.odo[w, r]``.
    w, r, k : int
        The world, the robot and the control instant.
    v, om : float
        The robot's true speed (m/s) and yaw rate (rad/s) at t_k.
    period : float
        The control period T_c (s).

    Returns
    -------
    tuple of float
        The odometry's (x̂, ŷ, θ̂, v̂, ω̂).
    """
    L = lp.half_track[w, r]
    vr = lp.gain_r[w] * (v + om * L)
    vl = lp.gain_l[w] * (v - om * L)
    vh = 0.5 * (vr + vl)
    wh = (vr - vl) / (2.0 * L * lp.gain_b[w])
    o = lp.odo[w, r]
    if k > 0:
        th = o[2] + 0.5 * period * (o[4] + wh)
        ds = 0.5 * period * (o[3] + vh)
        mid = 0.5 * (o[2] + th)
        o[0] += ds * math.cos(mid)
        o[1] += ds * math.sin(mid)
        o[2] = th
    o[3] = vh
    o[4] = wh
    return o[0], o[1], o[2], vh, wh


@inner
def hold(
    lp: Loop | None,
    w: int,
    r: int,
    k: int,
    xm: float,
    ym: float,
    thm: float,
    vm: float,
    omm: float,
    spm: float,
) -> tuple[bool, float, float, float, float, float, float]:
    """Whether instant k refreshes robot r's measurement, and the measurement it uses then.

    A measurement is fresh at the instants k ≡ 0 (mod M) and held in between
    (``docs/model.md`` §5.5): on a fresh instant the given values come back, otherwise
    those :func:`keep` stored at the last fresh one.

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing (``None``: every instant is fresh).
    w, r, k : int
        The world, the robot and the control instant.
    xm, ym, thm, vm, omm : float
        The measured pose (m, m, rad), speed (m/s) and yaw rate (rad/s) of this instant.
    spm : float
        The arc length of the measured position's projection on the path (m).

    Returns
    -------
    tuple
        (fresh, x, y, θ, v, ω, s_meas).
    """
    if lp is not None:
        if k % lp.every[w] != 0:
            h = lp.held[w, r]
            return False, h[0], h[1], h[2], h[3], h[4], h[5]
    return True, xm, ym, thm, vm, omm, spm


@inner
def keep(
    lp: Loop | None, w: int, r: int, xm: float, ym: float, thm: float, vm: float, omm: float, spm: float
) -> None:
    """Keep robot r's fresh measurement, to be held until the next refresh (``docs/model.md`` §5.5).

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing; writes ``lp.held[w, r]`` (nothing when ``None``).
    w, r : int
        The world and the robot.
    xm, ym, thm, vm, omm : float
        The measured pose (m, m, rad), speed (m/s) and yaw rate (rad/s).
    spm : float
        The arc length of the measured position's projection on the path (m).
    """
    if lp is not None:
        h = lp.held[w, r]
        h[0] = xm
        h[1] = ym
        h[2] = thm
        h[3] = vm
        h[4] = omm
        h[5] = spm


@inner
def delay_actuation(lp: Loop | None, w: int, r: int, k: int, mem: Memory) -> None:
    """Apply the wheel torques commanded D periods ago; keep those of instant k (§5.6).

    The saturated torques of t_k go into slot k mod (D + 1) of the ring and those of
    t_{k−D} come out of slot (k + 1) mod (D + 1): τ_applied(t_k) = τ_cmd(t_{k−D}), and 0
    for k < D (the ring starts empty). D = 0 changes nothing.

    Parameters
    ----------
    lp : Loop or None
        The worlds' loop timing (``None``: no delay anywhere); updates ``lp.ring[w, r]``.
    w, r, k : int
        The world, the robot and the control instant.
    mem : Memory
        ``mem.tq_r[r, w]``, ``mem.tq_l[r, w]`` hold the commanded torques (N·m) on entry
        and the applied ones on return.
    """
    if lp is not None:
        d = lp.delay[w]
        if d > 0:
            ring = lp.ring[w, r]
            n = d + 1
            slot = ring[k % n]
            slot[0] = mem.tq_r[r, w]
            slot[1] = mem.tq_l[r, w]
            out = ring[(k + 1) % n]
            mem.tq_r[r, w] = out[0]
            mem.tq_l[r, w] = out[1]
