"""Path queries the engines make every control period: lookup, projection, gap wrap."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from platoonlab.engine.jit import njit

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
    return (
        px[i] + f * (px[j] - px[i]),
        py[i] + f * (py[j] - py[i]),
        pth[i] + f * (thj - pth[i]),
        pk[i] + f * (pk[j] - pk[i]),
    )


@njit(cache=True)
def scan_window(x: float, y: float, hint: int, path: PathTable) -> tuple[int, float]:
    """Nearest waypoint to (x, y) among hint − window … hint + window, every one tried.

    In that order, the first of equal distances wins.

    Parameters
    ----------
    x, y : float
        The point (m).
    hint : int
        Waypoint index the search window is centred on.
    path : PathTable
        The path tables (:class:`platoonlab.engine.batch.PathTable`).

    Returns
    -------
    tuple of (int, float)
        The waypoint's index and squared distance (m²); ``hint`` and 1e300 when no
        distance is finite.
    """
    px, py, window = path.x, path.y, path.window
    n = px.shape[0]
    best = hint
    best_d = 1e300
    lo = hint - window
    hi = hint + window + 1
    if path.closed:
        i = lo % n
    else:
        i = max(lo, 0)
        hi = min(hi, n)
    for _ in range(max(hi - (lo if path.closed else i), 0)):
        d = (px[i] - x) ** 2 + (py[i] - y) ** 2
        if d < best_d:
            best_d = d
            best = i
        i += 1
        if i == n:
            i = 0
    return best, best_d


@njit(cache=True)
def reach_steps(reach: np.ndarray, b: float) -> int:
    """Fewest steps m ≥ 1 whose waypoints are all farther than 2b apart, or 0 if none is.

    Parameters
    ----------
    reach : ndarray
        ``PathTable.reach``: lower bounds of the distance of waypoints m or more steps apart.
    b : float
        Distance of the nearest waypoint found so far (m).
    """
    lim = 2.0 * b * (1.0 + 1e-9) + 1e-12
    for m in range(1, reach.shape[0]):
        if reach[m] > lim:
            return m
    return 0


@njit(cache=True)
def nearest_waypoint(x: float, y: float, hint: int, path: PathTable) -> tuple[int, float]:
    """What :func:`scan_window` returns, from the few candidates that can be nearest.

    ``path.reach[m]`` bounds from below the distance between any two waypoints m or more
    steps apart (within the search window). With b the distance to the nearest waypoint
    found so far, one m steps from it is at least ``reach[m] − b`` away, farther than b once
    ``reach[m] > 2b`` (with a relative margin of 1e-9 for rounding): only the waypoints
    nearer in steps are tried, around the best so far until it stops improving, then the
    first of them at the nearest distance in the window's order is taken — the same index
    and distance as trying all of them. Far from the path, where no m qualifies, every
    candidate is tried.

    Parameters
    ----------
    x, y : float
        The point (m).
    hint : int
        Waypoint index the search window is centred on.
    path : PathTable
        The path tables, with ``reach`` (:func:`platoonlab.engine.packing.path_table`).

    Returns
    -------
    tuple of (int, float)
        The nearest waypoint's index and its squared distance (m²).
    """
    px, py, window = path.x, path.y, path.window
    n = px.shape[0]
    # Window positions q = 0 … cnt − 1 in the search order, waypoint first + q (mod n).
    if path.closed:
        first = (hint - window) % n
        cnt = 2 * window + 1
        if cnt > n:
            return scan_window(x, y, hint, path)
    else:
        first = max(hint - window, 0)
        cnt = min(hint + window + 1, n) - first
    if not 0 <= hint < n:
        return scan_window(x, y, hint, path)
    qb = hint - first if not path.closed else window
    i = first + qb - n if first + qb >= n else first + qb
    db = (px[i] - x) ** 2 + (py[i] - y) ** 2
    while True:
        m = reach_steps(path.reach, math.sqrt(db))
        if m == 0:
            return scan_window(x, y, hint, path)
        centre = qb
        for q in range(max(centre - m + 1, 0), min(centre + m, cnt)):
            i = first + q - n if first + q >= n else first + q
            d = (px[i] - x) ** 2 + (py[i] - y) ** 2
            if d < db:
                db = d
                qb = q
        if qb == centre:
            break
    # Every waypoint m or more steps from the nearest is farther: the first at db is within.
    for q in range(max(qb - m + 1, 0), qb + 1):
        i = first + q - n if first + q >= n else first + q
        if (px[i] - x) ** 2 + (py[i] - y) ** 2 == db:
            return i, db
    return first + qb - n if first + qb >= n else first + qb, db


@njit(cache=True)
def project(x: float, y: float, hint: int, path: PathTable) -> tuple[float, int]:
    """Arc length of the projection of (x, y) on the path, searched near ``hint``.

    A local search (±window points) keeps the projection on the branch the robot is
    on where the figure-eight crosses itself: the nearest waypoint of the window
    (:func:`nearest_waypoint`), then the nearest point of the two segments beside it.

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
    px, py, ds, closed = path.x, path.y, path.ds, path.closed
    n = px.shape[0]
    best, best_d = nearest_waypoint(x, y, hint, path)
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
