"""Pure-numpy geometry shared by metrics, figures and reports: arc wrapping, bump regions.

The engine's compiled kernels keep their own scalar versions (they run inside numba);
everything outside the engine uses these, so a metric, a figure and a report always
measure the same region (docs/model.md §9.4, §9.5).
"""

from __future__ import annotations

import numpy as np


def wrap_arc(d: np.ndarray, length: float | None) -> np.ndarray:
    """Wrap arc-length differences to (−L/2, L/2] on a closed path of length L.

    Parameters
    ----------
    d : array_like
        Arc-length differences (m).
    length : float or None
        Length L (m) of the closed path; ``None`` for an open path, where ``d`` is
        returned unchanged.

    Returns
    -------
    numpy.ndarray
        The wrapped differences (m), same shape as ``d``.
    """
    d = np.asarray(d, dtype=float)
    if length is None:
        return d
    d = np.mod(d, length)
    return np.where(d > 0.5 * length, d - length, d)


def near_bump_mask(x: np.ndarray, y: np.ndarray, bump: np.ndarray, window: float) -> np.ndarray:
    """Samples within ``window`` of a bump's axis segment: the "near a bump" region.

    Parameters
    ----------
    x, y : array_like
        Positions (m), any matching shapes.
    bump : array_like
        One row of the compiled bumps: ``(cx, cy, ax, ay, r, h, half)`` — centre (m),
        unit axis, radius (m), height (m) and half-length (m) of the axis segment.
    window : float
        Distance (m) from the axis segment; the metrics use ``arena.bump_window``.

    Returns
    -------
    numpy.ndarray of bool
        True where the distance to the segment is at most ``window``.
    """
    cx, cy, ax, ay, _r, _h, half = np.asarray(bump, dtype=float)
    dx, dy = np.asarray(x, dtype=float) - cx, np.asarray(y, dtype=float) - cy
    along = np.clip(dx * ax + dy * ay, -half, half)
    return (dx - along * ax) ** 2 + (dy - along * ay) ** 2 <= window**2


def near_any_bump(x: np.ndarray, y: np.ndarray, bumps: np.ndarray, window: float) -> np.ndarray:
    """Samples within ``window`` of any bump (see :func:`near_bump_mask`).

    Parameters
    ----------
    x, y : array_like
        Positions (m), any matching shapes.
    bumps : array_like
        Compiled bumps, shape (B, 7).
    window : float
        Distance (m) from each bump's axis segment.

    Returns
    -------
    numpy.ndarray of bool
        Shape of ``x``; all False without bumps.
    """
    out = np.zeros(np.shape(x), dtype=bool)
    for bump in np.asarray(bumps, dtype=float).reshape(-1, 7):
        out |= near_bump_mask(x, y, bump, window)
    return out
