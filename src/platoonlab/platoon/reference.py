"""References along the path: the leader's and Algorithm 1's (docs/model.md §8), shared by every engine."""

from __future__ import annotations

import math

from platoonlab.engine.jit import njit


@njit(cache=True)
def leader_progress(t: float, speed: float, ramp: float) -> tuple[float, float]:
    """Arc length travelled by the leader's reference at time ``t``, and its speed.

    The paper's reference moves at ``speed`` from t = 0 (``ramp = 0``). With
    ``ramp > 0`` it starts from rest and its speed rises linearly to ``speed`` over
    ``ramp`` seconds (a soft start), then stays there (docs/model.md §8.2).

    Parameters
    ----------
    t : float
        Time (s).
    speed : float
        Reference speed v_d (m/s).
    ramp : float
        Duration of the soft start (s); 0 for the paper's step start.
    """
    if ramp > 0.0 and t < ramp:
        return 0.5 * speed * t * t / ramp, speed * t / ramp
    return speed * (t - 0.5 * ramp), speed


@njit(cache=True)
def follower_reference(
    base: float,
    i_pred: int,
    gap: float,
    ds: float,
    n: int,
    length: float,
    closed: bool,
    index_stepping: bool,
) -> tuple[float, int, bool]:
    """A follower's reference arc length, paper Algorithm 1 (docs/model.md §8.3, §8.4).

    ``base`` is the predecessor's reference (or projected position) arc length and
    ``i_pred`` its waypoint index. Interpolated mode: exactly ``gap`` behind. Index
    stepping (the literal algorithm): walk back from ``i_pred``, summing segments of
    length ``ds``, until the gap is reached, i.e. ``ceil(gap / ds)`` segments, and snap
    to that waypoint. Returns (arc length wrapped or clamped to the path, waypoint
    index, whether it snapped).

    Parameters
    ----------
    base : float
        Arc length the walk starts from (m).
    i_pred : int
        Waypoint index of the predecessor (used by index stepping).
    gap : float
        Desired gap d (m).
    ds : float
        Waypoint spacing (m).
    n : int
        Number of waypoints.
    length : float
        Path length (m).
    closed : bool
        Whether the path is a loop.
    index_stepping : bool
        Walk whole segments and snap to a waypoint (the literal algorithm).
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
    """Arc length wrapped to [0, length) on a closed path, clamped to it on an open one.

    Parameters
    ----------
    s : float
        Arc length (m).
    length : float
        Path length (m).
    closed : bool
        Whether the path is a loop.
    n : int
        Number of waypoints (an open path ends at (n − 1)·ds).
    ds : float
        Waypoint spacing (m).
    """
    if closed:
        return s % length
    return min(max(s, 0.0), (n - 1) * ds)
