"""The leader's reference along the path (DESIGN.md §3), shared by every engine."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def leader_progress(t: float, speed: float, ramp: float) -> tuple[float, float]:
    """Arc length travelled by the leader's reference at time ``t``, and its speed.

    The paper's reference moves at ``speed`` from t = 0 (``ramp = 0``). With
    ``ramp > 0`` it starts from rest and its speed rises linearly to ``speed`` over
    ``ramp`` seconds (a soft start), then stays there.
    """
    if ramp > 0.0 and t < ramp:
        return 0.5 * speed * t * t / ramp, speed * t / ramp
    return speed * (t - 0.5 * ramp), speed


@njit(cache=True)
def follower_reference(
    base: float, i_pred: int, gap: float, ds: float, n: int, length: float, closed: bool,
    index_stepping: bool,
) -> tuple[float, int, bool]:
    """A follower's reference arc length, paper Algorithm 1 (DESIGN.md §3).

    ``base`` is the predecessor's reference (or projected position) arc length and
    ``i_pred`` its waypoint index. Interpolated mode: exactly ``gap`` behind. Index
    stepping (the literal algorithm): walk back from ``i_pred``, summing segments of
    length ``ds``, until the gap is reached, i.e. ``ceil(gap / ds)`` segments, and snap
    to that waypoint. Returns (arc length wrapped or clamped to the path, waypoint
    index, whether it snapped).
    """
    sr = base - gap
    idx = 0
    snap = False
    if index_stepping:
        idx = i_pred - int(math.ceil(gap / ds - 1e-9))
        if closed:
            idx = idx % n
        sr = idx * ds
        snap = True
    return clamp_arc(sr, length, closed, n, ds), idx, snap


@njit(cache=True)
def clamp_arc(s: float, length: float, closed: bool, n: int, ds: float) -> float:
    """Arc length wrapped to [0, length) on a closed path, clamped to it on an open one."""
    if closed:
        return s % length
    return min(max(s, 0.0), (n - 1) * ds)
