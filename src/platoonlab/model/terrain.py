"""Arena queries: friction zone under a point and the terrain slope (bumps).

Zones are packed as rows ``(xmin, xmax, ymin, ymax, mu, c)``; the first zone that
contains the point wins, otherwise the default surface applies. Bumps are packed as
rows ``(cx, cy, ax, ay, radius, height, half_length)``: a cylinder of ``radius``
whose top protrudes ``height`` above the road, axis along the unit vector (ax, ay).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

ZONE_NP = 6
BUMP_NP = 7


@njit(cache=True)
def zone_index(x: float, y: float, zones: np.ndarray) -> int:
    """Index of the first zone containing (x, y), or -1 for the default surface."""
    for z in range(zones.shape[0]):
        if zones[z, 0] <= x < zones[z, 1] and zones[z, 2] <= y < zones[z, 3]:
            return z
    return -1


@njit(cache=True)
def bump_gradient(x: float, y: float, bumps: np.ndarray) -> tuple[float, float]:
    """Gradient (∂h/∂x, ∂h/∂y) of the terrain height at (x, y) (DESIGN.md §1).

    Across a bump the height is ``sqrt(r² - d²) - (r - h)`` for the perpendicular
    distance d from its axis, where positive; its gradient is ``-d / sqrt(r² - d²)``
    along the axis normal.
    """
    gx = 0.0
    gy = 0.0
    for b in range(bumps.shape[0]):
        dx = x - bumps[b, 0]
        dy = y - bumps[b, 1]
        ax = bumps[b, 2]
        ay = bumps[b, 3]
        along = dx * ax + dy * ay
        if abs(along) > bumps[b, 6]:
            continue
        perp = -dx * ay + dy * ax  # coordinate along the normal n = (-ay, ax)
        r = bumps[b, 4]
        sink = r - bumps[b, 5]
        root2 = r * r - perp * perp
        if root2 <= sink * sink:
            continue
        slope = -perp / math.sqrt(root2)
        gx += slope * -ay
        gy += slope * ax
    return gx, gy


def bump_height(x: np.ndarray, y: np.ndarray, bumps: np.ndarray) -> np.ndarray:
    """Terrain height h(x, y) of the bumps (vectorised, for plots and tests)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    h = np.zeros(np.broadcast(x, y).shape)
    for cx, cy, ax, ay, r, height, half in np.asarray(bumps, dtype=float).reshape(-1, BUMP_NP):
        dx, dy = x - cx, y - cy
        along = dx * ax + dy * ay
        perp = -dx * ay + dy * ax
        top = np.sqrt(np.clip(r * r - perp * perp, 0.0, None)) - (r - height)
        h += np.where(np.abs(along) <= half, np.clip(top, 0.0, None), 0.0)
    return h
