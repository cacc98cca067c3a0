"""What a robot measures and what it hears: sensing noise and the predecessor channel.

Called by the control step (:mod:`platoonlab.engine.control_step`) of every engine
(``docs/model.md`` §5.3, §5.4): counter-based draws, so that a world's noise and message
losses are the same whatever the batch, the thread or the engine.
"""

from __future__ import annotations

import numpy as np

from platoonlab.engine.batch import (
    OB_KR,
    OB_VM,
    Memory,
    Records,
)
from platoonlab.engine.features import (
    MSG_CURV,
    MSG_INDEX,
    MSG_SMEAS,
    MSG_SPEED,
    MSG_SREF,
    NMSG,
    Channel,
    Sensing,
    gauss,
    hash_uniform,
)
from platoonlab.engine.jit import inner


@inner
def noisy(
    x: float, y: float, th: float, v: float, om: float, r: int, w: int, k: int, sn: Sensing
) -> tuple[float, float, float, float, float]:
    """What robot r's controller measures at sample k: the state plus seeded noise.

    Gaussian noise of the ``[sensing]`` standard deviations on position, heading, speed
    and yaw rate, counter-based (the same draws whatever the batching or the engine;
    ``docs/model.md`` §5.3):

        x_m = x + σ_pos n_1,  y_m = y + σ_pos n_2,  θ_m = θ + σ_θ n_3,
        v_m = v + σ_v n_4,  ω_m = ω + σ_ω n_5,

    each n_i standard normal by Box–Muller from two counter-based uniforms
    (:func:`~platoonlab.engine.features.gauss`, counters 16 r + 1 … 16 r + 10 and k).

    Parameters
    ----------
    x, y, th, v, om : float
        The state the noise is added to: the true one, or the odometry's (§5.5).
    r, w, k : int
        The robot, the world and the control sample.
    sn : Sensing
        The worlds' noise: standard deviations ``position`` (m), ``heading`` (rad),
        ``speed`` (m/s), ``yaw_rate`` (rad/s) and the noise stream ``seed``, each ``(Wp,)``.

    Returns
    -------
    tuple of float
        The measured (x, y, θ, v, ω).
    """
    seed = sn.seed[w]
    nz = np.uint64(k)
    a0 = np.uint64(16 * r + 1)
    # The counters exactly as the project has always drawn them (a0 + 2 … promote the
    # same way in every engine), so that seeded runs reproduce.
    return (
        x + sn.position[w] * gauss(hash_uniform(seed, a0, nz), hash_uniform(seed, a0 + 1, nz)),
        y + sn.position[w] * gauss(hash_uniform(seed, a0 + 2, nz), hash_uniform(seed, a0 + 3, nz)),
        th + sn.heading[w] * gauss(hash_uniform(seed, a0 + 4, nz), hash_uniform(seed, a0 + 5, nz)),
        v + sn.speed[w] * gauss(hash_uniform(seed, a0 + 6, nz), hash_uniform(seed, a0 + 7, nz)),
        om + sn.yaw_rate[w] * gauss(hash_uniform(seed, a0 + 8, nz), hash_uniform(seed, a0 + 9, nz)),
    )


@inner
def send(ch: Channel, w: int, r: int, k: int, sr: float, sm: float, idx: int, v: float, kap: float) -> None:
    """Robot r's message at instant k into the channel's ring (``docs/model.md`` §5.4).

    (reference arc length, measured projection, reference index, measured speed,
    curvature at the reference); the ring has ``delay + 1`` slots, and instant k writes
    slot k mod (delay + 1).

    Parameters
    ----------
    ch : Channel
        The worlds' channels; writes ``ch.history[w, r, k % (delay + 1)]``.
    w, r, k : int
        The world, the sending robot and the control instant.
    sr : float
        The robot's reference arc length s_r (m).
    sm : float
        The arc length of its measured projection on the path (m).
    idx : int
        Its reference's waypoint index (index stepping, §8.3).
    v : float
        Its measured speed (m/s), for the feed-forward of §8.6.
    kap : float
        The path's curvature at its reference (1/m).
    """
    slot = ch.history[w, r, k % (ch.delay[w] + 1)]
    slot[MSG_SREF] = sr
    slot[MSG_SMEAS] = sm
    slot[MSG_INDEX] = idx
    slot[MSG_SPEED] = v
    slot[MSG_CURV] = kap


@inner
def _deliver(ch: Channel, w: int, src: int, k: int, held: np.ndarray, draw: np.uint64) -> None:
    """Copy the message ``src`` sent at k − delay into ``held`` if it was broadcast and not lost."""
    d = ch.delay[w]
    ks = k - d
    if k == 0:
        first = ch.history[w, src, 0]
        for q in range(held.shape[0]):
            held[q] = first[q]
    if ks >= 0 and ks % ch.period[w] == 0:
        lost = False
        if ch.loss[w] > 0.0:
            lost = 0.5 * (hash_uniform(ch.seed[w], draw, np.uint64(ks)) + 1.0) < ch.loss[w]
        if not lost:
            sent = ch.history[w, src, ks % (d + 1)]
            for q in range(held.shape[0]):
                held[q] = sent[q]


@inner
def receive(ch: Channel, w: int, r: int, k: int, leader: bool) -> None:
    """Follower r's view of its predecessor (and leader) through the channel (``docs/model.md`` §5.4).

    The messages robots sent (:func:`send`) enter a ring of ``delay + 1`` slots; the
    message sent at k − delay arrives if it was a broadcast instant ((k − delay) %
    period == 0) and was not lost (probability ``loss``, a counter-based draw per
    receiver, source and instant); otherwise the follower holds the last one (at k = 0
    the current one). Delay 0, period 1, loss 0 passes the current messages unchanged.

    Updates the held row ``ch.held[w, r]``: the predecessor's message (``NMSG`` slots),
    then the leader's (updated only when ``leader``).

    Parameters
    ----------
    ch : Channel
        The worlds' channels: ``delay``, ``period`` (control periods), ``loss``
        (probability) and ``seed`` per world; reads ``history``, writes ``held``.
    w, r, k : int
        The world, the receiving follower (r ≥ 1) and the control instant.
    leader : bool
        Whether the leader's broadcast is received too (a platoon with leader
        information, §8.5).
    """
    h = ch.held[w, r]
    _deliver(ch, w, r - 1, k, h[:NMSG], np.uint64(r))
    if leader:
        _deliver(ch, w, 0, k, h[NMSG:], np.uint64(r) + np.uint64(1 << 32))


@inner
def heard(
    w: int, r: int, k: int, mem: Memory, rec: Records, channel: Channel | None, leader: bool
) -> tuple[float, float, int, float, float, float, float, float]:
    """What follower r knows at k: predecessor (s_ref, s_meas, index, v, κ), leader (s_ref, s_meas, v).

    Straight from the senders without a channel (or where the world's channel is off),
    else what the channel delivered (:func:`receive`, ``docs/model.md`` §5.4).

    Parameters
    ----------
    w, r, k : int
        The world, the follower (r ≥ 1) and the control instant.
    mem : Memory
        Read without a channel: the predecessor's and the leader's ``s_ref``, ``s_meas``
        and ``ref_idx`` of this instant.
    rec : Records
        Read without a channel: the measured speed and the curvature in ``rec.obs``.
    channel : Channel or None
        The worlds' channels, or ``None`` when no world of the batch has one.
    leader : bool
        Whether the leader's message is received through the channel too (otherwise its
        held slots are returned as they are).

    Returns
    -------
    tuple
        (s_ref (m), s_meas (m), index, v (m/s), κ (1/m)) of the predecessor, then
        (s_ref, s_meas, v) of the leader.
    """
    if channel is not None:
        if channel.on[w]:
            receive(channel, w, r, k, leader)
            h = channel.held[w, r]
            return (
                h[MSG_SREF],
                h[MSG_SMEAS],
                int(h[MSG_INDEX]),
                h[MSG_SPEED],
                h[MSG_CURV],
                h[NMSG + MSG_SREF],
                h[NMSG + MSG_SMEAS],
                h[NMSG + MSG_SPEED],
            )
    p = r - 1
    return (
        mem.s_ref[p, w],
        mem.s_meas[p, w],
        int(mem.ref_idx[p, w]),
        rec.obs[w, p, OB_VM],
        rec.obs[w, p, OB_KR],
        mem.s_ref[0, w],
        mem.s_meas[0, w],
        rec.obs[w, 0, OB_VM],
    )
