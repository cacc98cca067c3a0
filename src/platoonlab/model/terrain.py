"""Arena queries: friction zone under a point and the terrain gradient (docs/model.md §3.3, §4).

Zones are packed as rows ``(xmin, xmax, ymin, ymax, mu, c)``; the first zone that
contains the point wins, otherwise the default surface applies. Bumps are packed as
rows ``(cx, cy, ax, ay, radius, height, half_length)``: a cylinder of ``radius``
whose top protrudes ``height`` above the road, axis along the unit vector (ax, ay).

Slopes and ramps are oriented rectangles of constant gradient, packed as rows
``(cx, cy, ux, uy, half_length, half_width, gx, gy)`` with (ux, uy) the unit uphill
direction and (gx, gy) = tan β (ux, uy) the gradient ∇h inside. The rough road is a
sum of plane sinusoids ``h = Σ a_i sin(kx_i x + ky_i y + φ_i)``, rows
``(a, kx, ky, φ)``, whose gradient is analytic.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.jit import njit

ZONE_FIELDS = ("x0", "x1", "y0", "y1", "mu", "c")
ZONE_X0, ZONE_X1, ZONE_Y0, ZONE_Y1, ZONE_MU, ZONE_C = range(6)
ZONE_NP = len(ZONE_FIELDS)
#: A zone that contains no point (padding of a batch's zone tables).
ZONE_PAD = np.zeros(ZONE_NP)
BUMP_FIELDS = ("cx", "cy", "ax", "ay", "radius", "height", "half_length")
BUMP_CX, BUMP_CY, BUMP_AX, BUMP_AY, BUMP_RADIUS, BUMP_HEIGHT, BUMP_HALF = range(7)
BUMP_NP = len(BUMP_FIELDS)
#: A bump with a negative half length: never near anything (padding).
BUMP_PAD = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0])
#: The default surface vector (μ, c).
SURF_MU, SURF_C = 0, 1
SLOPE_NP = 8
ROUGH_NP = 4


@njit(cache=True)
def zone_index(x: float, y: float, zones: np.ndarray) -> int:
    """Index of the first zone containing (x, y), or -1 for the default surface.

    Zones are half-open rectangles ``[xmin, xmax) × [ymin, ymax)`` (docs/model.md §3.3).

    Parameters
    ----------
    x, y : float
        The point (m).
    zones : ndarray, shape (Z, ZONE_NP)
        Packed zones ``(xmin, xmax, ymin, ymax, mu, c)``.
    """
    for z in range(zones.shape[0]):
        if zones[z, ZONE_X0] <= x < zones[z, ZONE_X1] and zones[z, ZONE_Y0] <= y < zones[z, ZONE_Y1]:
            return z
    return -1


@njit(cache=True)
def bump_gradient(x: float, y: float, bumps: np.ndarray) -> tuple[float, float]:
    """Gradient (∂h/∂x, ∂h/∂y) of the bumps' height at (x, y) (docs/model.md §4.2).

    Across a bump the height is ``sqrt(r² - d²) - (r - h)`` for the perpendicular
    distance d from its axis, where positive; its gradient is ``-d / sqrt(r² - d²)``
    along the axis normal.

    Parameters
    ----------
    x, y : float
        The point (m).
    bumps : ndarray, shape (B, BUMP_NP)
        Packed bumps ``(cx, cy, ax, ay, radius, height, half_length)``.
    """
    gx = 0.0
    gy = 0.0
    for b in range(bumps.shape[0]):
        dx = x - bumps[b, BUMP_CX]
        dy = y - bumps[b, BUMP_CY]
        ax = bumps[b, BUMP_AX]
        ay = bumps[b, BUMP_AY]
        along = dx * ax + dy * ay
        if abs(along) > bumps[b, BUMP_HALF]:
            continue
        perp = -dx * ay + dy * ax  # coordinate along the normal n = (-ay, ax)
        r = bumps[b, BUMP_RADIUS]
        sink = r - bumps[b, BUMP_HEIGHT]
        root2 = r * r - perp * perp
        if root2 <= sink * sink:
            continue
        slope = -perp / math.sqrt(root2)
        gx += slope * -ay
        gy += slope * ax
    return gx, gy


def bump_height(x: np.ndarray, y: np.ndarray, bumps: np.ndarray) -> np.ndarray:
    """Terrain height h(x, y) of the bumps (vectorised, for plots and tests), docs/model.md §4.2.

    Parameters
    ----------
    x, y : ndarray
        Points (m), broadcast against each other.
    bumps : ndarray, shape (B, BUMP_NP)
        Packed bumps ``(cx, cy, ax, ay, radius, height, half_length)``.
    """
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


@njit(cache=True)
def terrain_gradient(
    x: float, y: float, bumps: np.ndarray, slopes: np.ndarray, rough: np.ndarray
) -> tuple[float, float]:
    """Gradient ∇h of the whole terrain: bumps + constant slopes + rough road (docs/model.md §4).

    The slope and rough-road terms are added onto :func:`bump_gradient`; with no slopes
    and no rough-road components the result is bit-identical to it.

    Parameters
    ----------
    x, y : float
        The point (m).
    bumps : ndarray, shape (B, BUMP_NP)
        Packed bumps.
    slopes : ndarray, shape (S, SLOPE_NP)
        Packed slopes ``(cx, cy, ux, uy, half_length, half_width, gx, gy)``.
    rough : ndarray, shape (M, ROUGH_NP)
        Rough-road components ``(a, kx, ky, φ)``.
    """
    gx, gy = bump_gradient(x, y, bumps)
    for i in range(slopes.shape[0]):
        dx = x - slopes[i, 0]
        dy = y - slopes[i, 1]
        along = dx * slopes[i, 2] + dy * slopes[i, 3]
        across = -dx * slopes[i, 3] + dy * slopes[i, 2]
        if abs(along) <= slopes[i, 4] and abs(across) <= slopes[i, 5]:
            gx += slopes[i, 6]
            gy += slopes[i, 7]
    for i in range(rough.shape[0]):
        a = rough[i, 0] * math.cos(rough[i, 1] * x + rough[i, 2] * y + rough[i, 3])
        gx += a * rough[i, 1]
        gy += a * rough[i, 2]
    return gx, gy


def rough_height(x: np.ndarray, y: np.ndarray, rough: np.ndarray) -> np.ndarray:
    """Height of the rough-road profile ``Σ a_i sin(kx_i x + ky_i y + φ_i)`` (vectorised).

    See docs/model.md §4.4.

    Parameters
    ----------
    x, y : ndarray
        Points (m), broadcast against each other.
    rough : ndarray, shape (M, ROUGH_NP)
        Rough-road components ``(a, kx, ky, φ)``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    h = np.zeros(np.broadcast(x, y).shape)
    for a, kx, ky, ph in np.asarray(rough, dtype=float).reshape(-1, ROUGH_NP):
        h += a * np.sin(kx * x + ky * y + ph)
    return h


def rough_components(
    amplitude: float, wavelength: tuple[float, float], n_waves: int, seed: int
) -> np.ndarray:
    """Seeded rough-road components, rows ``(a, kx, ky, φ)``.

    Wavelengths log-uniform in ``wavelength``, directions and phases uniform; each
    component has amplitude ``amplitude·sqrt(2/n)`` so the RMS height is ``amplitude``
    (docs/model.md §4.4).

    Parameters
    ----------
    amplitude : float
        RMS height of the profile (m).
    wavelength : tuple of float
        ``(min, max)`` wavelength (m).
    n_waves : int
        Number of components.
    seed : int
        Seed of the random generator.
    """
    rng = np.random.default_rng(seed)
    lo, hi = wavelength
    lam = np.exp(rng.uniform(np.log(lo), np.log(hi), n_waves))
    ang = rng.uniform(0.0, 2.0 * np.pi, n_waves)
    phase = rng.uniform(0.0, 2.0 * np.pi, n_waves)
    k = 2.0 * np.pi / lam
    a = np.full(n_waves, amplitude * np.sqrt(2.0 / n_waves))
    return np.column_stack([a, k * np.cos(ang), k * np.sin(ang), phase]).reshape(-1, ROUGH_NP)
