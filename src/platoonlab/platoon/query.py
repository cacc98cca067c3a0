"""Path queries the engines make every control period: lookup, projection, gap wrap."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from numba import njit

if TYPE_CHECKING:
    from platoonlab.engine.batch import PathTable


@njit(cache=True)
def path_point(s: float, path: PathTable, snap: bool) -> tuple[float, float, float, float]:
    """(x, y, θ, κ) at arc length s: O(1) lookup on the uniform table, linear inside.

    Parameters
    ----------
    s : float
        Arc length (m), wrapped on a closed path, clamped on an open one.
    path : PathTable
        The path tables (:class:`platoonlab.engine.batch.PathTable`).
    snap : bool
        Return the waypoint at or before s instead of interpolating (index stepping).
    """
    px, py, pth, pk = path.x, path.y, path.heading, path.curvature
    ds, length, closed, turn = path.ds, path.length, path.closed, path.turn
    n = px.shape[0]
    if closed:
        s = s % length
    else:
        s = min(max(s, 0.0), (n - 1) * ds)
    u = s / ds
    i = int(math.floor(u))
    if i >= n:
        i = n - 1
    if snap:
        return px[i], py[i], pth[i], pk[i]
    f = u - i
    j = i + 1
    thj = 0.0
    if j >= n:
        if closed:
            j = 0
            thj = turn
        else:
            j = n - 1
    thj += pth[j]
    return (px[i] + f * (px[j] - px[i]), py[i] + f * (py[j] - py[i]),
            pth[i] + f * (thj - pth[i]), pk[i] + f * (pk[j] - pk[i]))  # fmt: skip


@njit(cache=True)
def project(x: float, y: float, hint: int, path: PathTable) -> tuple[float, int]:
    """Arc length of the projection of (x, y) on the path, searched near ``hint``.

    A local search (±window points) keeps the projection on the branch the robot is
    on where the figure-eight crosses itself.

    Parameters
    ----------
    x, y : float
        The point (m).
    hint : int
        Waypoint index to search around (the robot's nearest waypoint last time).
    path : PathTable
        The path tables (:class:`platoonlab.engine.batch.PathTable`).

    Returns
    -------
    tuple of (float, int)
        Arc length of the projection (m) and the nearest waypoint's index.
    """
    px, py, ds, closed, window = path.x, path.y, path.ds, path.closed, path.window
    n = px.shape[0]
    best = hint
    best_d = 1e300
    # Candidates hint − window … hint + window in that order (the first nearest wins); on
    # a closed path the index wraps by a comparison, not a division per candidate.
    lo = hint - window
    hi = hint + window + 1
    if closed:
        i = lo % n
    else:
        i = max(lo, 0)
        hi = min(hi, n)
    for _ in range(max(hi - (lo if closed else i), 0)):
        d = (px[i] - x) ** 2 + (py[i] - y) ** 2
        if d < best_d:
            best_d = d
            best = i
        i += 1
        if i == n:
            i = 0
    # Refine on the two segments around the nearest point.
    s_best = best * ds
    d_best = best_d
    for a_off in (-1, 0):
        a = best + a_off
        b = a + 1
        if closed:
            a = a % n
            b = b % n
        elif a < 0 or b >= n:
            continue
        ex = px[b] - px[a]
        ey = py[b] - py[a]
        seg2 = ex * ex + ey * ey
        t = ((x - px[a]) * ex + (y - py[a]) * ey) / seg2
        t = min(max(t, 0.0), 1.0)
        qx = px[a] + t * ex - x
        qy = py[a] + t * ey - y
        d = qx * qx + qy * qy
        if d < d_best:
            d_best = d
            s_best = (best + a_off + t) * ds
    if closed:
        s_best = s_best % (n * ds)
    return s_best, best


@njit(cache=True)
def wrap_gap(g: float, length: float, closed: bool) -> float:
    """Wrap an arc-length difference to (−length/2, length/2] on a closed path.

    The compiled twin of :func:`platoonlab.platoon.geometry.wrap_arc` (same rule).

    Parameters
    ----------
    g : float
        Arc-length difference (m).
    length : float
        Path length (m).
    closed : bool
        Whether the path is a loop (an open path leaves ``g`` unchanged).
    """
    if closed:
        g = g % length
        if g > 0.5 * length:
            g -= length
    return g


