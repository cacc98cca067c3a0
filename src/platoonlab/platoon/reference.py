"""The leader's reference along the path (DESIGN.md §3), shared by every engine."""

from __future__ import annotations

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
