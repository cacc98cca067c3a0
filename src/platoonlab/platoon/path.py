"""Paths as point arrays with arc length, tangent and curvature (docs/model.md §8.1).

Every path is resampled to uniform arc-length spacing so that the engines look a
point up by arc length in O(1) (index = s / ds) instead of searching.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np

from platoonlab.errors import ScenarioError


@dataclass(frozen=True)
class Path:
    """A planar path sampled at uniform arc-length spacing.

    Attributes
    ----------
    x, y : ndarray
        Point coordinates (m); for a closed path the last point is not repeated.
    heading : ndarray
        Unwrapped tangent angle (rad) at each point.
    curvature : ndarray
        Signed curvature κ = dθ/ds (1/m) at each point.
    ds : float
        Spacing between consecutive points (m).
    length : float
        Total arc length (m); for a closed path it includes the closing segment.
    closed : bool
        Whether the path is a loop.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    ds: float
    length: float
    closed: bool

    @property
    def n(self) -> int:
        """Number of points."""
        return int(self.x.size)

    @property
    def s(self) -> np.ndarray:
        """Arc length (m) of each point."""
        return np.arange(self.n) * self.ds

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The four float64 point tables the engines use."""
        return self.x, self.y, self.heading, self.curvature

    def point_at(self, s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Interpolated (x, y, heading) at arc length ``s`` (vectorised).

        Parameters
        ----------
        s : float or ndarray
            Arc length (m); wrapped on a closed path, clamped on an open one.
        """
        s = np.asarray(s, dtype=float)
        if self.closed:
            s = np.mod(s, self.length)
        else:
            s = np.clip(s, 0.0, self.length)
        u = s / self.ds
        i = np.minimum(np.floor(u).astype(int), self.n - 1)
        j = (i + 1) % self.n if self.closed else np.minimum(i + 1, self.n - 1)
        f = u - i
        heading_j = self.heading[j] + (_closing_turn(self) if self.closed else 0.0) * (j < i)
        return (
            self.x[i] + f * (self.x[j] - self.x[i]),
            self.y[i] + f * (self.y[j] - self.y[i]),
            self.heading[i] + f * (heading_j - self.heading[i]),
        )


def _closing_turn(path: Path) -> float:
    """Total turning of a closed path (a multiple of 2π) for heading continuity."""
    turn = path.heading[-1] - path.heading[0]
    return float(2 * np.pi * np.round(turn / (2 * np.pi)))


def _checked_points(points: np.ndarray, *, closed: bool, spacing: float, field: str) -> np.ndarray:
    """Validated ``(n, 2)`` points; a closed path's repeated end point is dropped."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ScenarioError(f"{field}: points must be an (n, 2) list of [x, y], got shape {pts.shape}")
    if pts.shape[0] < 2:
        raise ScenarioError(f"{field}: a path needs at least two points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise ScenarioError(f"{field}: points must be finite numbers (found NaN or infinity)")
    if not (np.isfinite(spacing) and spacing > 0):
        raise ScenarioError(f"{field}.spacing: must be a positive number of metres, got {spacing}")
    if closed and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    seg_pts = np.vstack([pts, pts[:1]]) if closed else pts
    seg = np.hypot(np.diff(seg_pts[:, 0]), np.diff(seg_pts[:, 1]))
    if np.any(seg <= 1e-12):
        k = int(np.argmax(seg <= 1e-12))
        raise ScenarioError(
            f"{field}: point {k + 1} repeats point {k} ({seg_pts[k, 0]:g}, {seg_pts[k, 1]:g});"
            " consecutive points must differ"
        )
    if closed and pts.shape[0] < 3:
        raise ScenarioError(f"{field}: a closed path needs at least three distinct points")
    return pts


def from_points(points: np.ndarray, *, closed: bool, spacing: float = 0.05, field: str = "path") -> Path:
    """Build a :class:`Path` from a dense ``(n, 2)`` polyline (analytic paths sampled finely).

    The polyline is resampled linearly to the largest uniform spacing not above
    ``spacing``; the tangent comes from central differences of the resampled points
    and the curvature from the derivative of the unwrapped tangent angle. That is
    exact enough only for points much closer than ``spacing``; sparse waypoints go
    through :func:`from_waypoints` instead (docs/model.md §8.1).

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        The polyline's points (m).
    closed : bool
        Whether the path is a loop (a repeated last point is dropped).
    spacing : float
        Largest spacing of the resampled points (m).
    field : str
        The scenario field named in error messages.

    Raises
    ------
    ScenarioError
        Fewer than two points, a repeated consecutive point, non-finite values or a
        non-positive spacing; the message names ``field``.
    """
    pts = _checked_points(points, closed=closed, spacing=spacing, field=field)
    seg_pts = np.vstack([pts, pts[:1]]) if closed else pts
    seg = np.hypot(np.diff(seg_pts[:, 0]), np.diff(seg_pts[:, 1]))
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(cum[-1])
    n_seg = max(int(np.ceil(length / spacing)), 1 if not closed else 3)
    ds = length / n_seg
    n_pts = n_seg if closed else n_seg + 1
    s = np.arange(n_pts) * ds
    x = np.interp(s, cum, seg_pts[:, 0])
    y = np.interp(s, cum, seg_pts[:, 1])
    heading, curvature = _tangent_and_curvature(x, y, ds, closed)
    return Path(x=x, y=y, heading=heading, curvature=curvature, ds=ds, length=length, closed=closed)


#: Dense samples per output point used to tabulate a spline's arc length.
_ARC_OVERSAMPLE = 16


def from_waypoints(points: np.ndarray, *, closed: bool, spacing: float = 0.05, field: str = "path") -> Path:
    """Build a :class:`Path` through sparse waypoints with a cubic spline.

    A cubic spline (periodic for a closed path, natural for an open one) is fitted
    through the waypoints over the chord-length parameter u, its arc length s(u) is
    tabulated, and the path is resampled at uniform arc-length spacing (the largest
    not above ``spacing``). Heading and curvature come from the spline's derivatives,
    ``κ = (x′y″ − y′x″) / (x′² + y′²)^{3/2}``, so they are continuous and free of
    the spikes finite differences give at the waypoints (docs/model.md §8.1).

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        The waypoints (m), in order.
    closed : bool
        Whether the path is a loop (a repeated last point is dropped).
    spacing : float
        Largest spacing of the resampled points (m).
    field : str
        The scenario field named in error messages.

    Raises
    ------
    ScenarioError
        As :func:`from_points`; the message names ``field``.
    """
    from scipy.integrate import cumulative_trapezoid
    from scipy.interpolate import CubicSpline

    pts = _checked_points(points, closed=closed, spacing=spacing, field=field)
    knots = np.vstack([pts, pts[:1]]) if closed else pts
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(knots, axis=0).T))])
    spline = CubicSpline(u, knots, bc_type="periodic" if closed else "natural")
    d1, d2 = spline.derivative(1), spline.derivative(2)
    n_dense = (max(int(np.ceil(u[-1] / spacing)), knots.shape[0]) * _ARC_OVERSAMPLE) + 1
    u_dense = np.linspace(0.0, u[-1], n_dense)
    s_dense = cumulative_trapezoid(np.hypot(*d1(u_dense).T), u_dense, initial=0.0)
    length = float(s_dense[-1])
    n_seg = max(int(np.ceil(length / spacing)), 1 if not closed else 3)
    ds = length / n_seg
    s = np.arange(n_seg if closed else n_seg + 1) * ds
    uk = np.interp(s, s_dense, u_dense)
    (x, y), (dx, dy), (ddx, ddy) = spline(uk).T, d1(uk).T, d2(uk).T
    heading = np.unwrap(np.arctan2(dy, dx))
    curvature = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
    return Path(
        x=x.copy(), y=y.copy(), heading=heading, curvature=curvature, ds=ds, length=length, closed=closed
    )


def _tangent_and_curvature(
    x: np.ndarray, y: np.ndarray, ds: float, closed: bool
) -> tuple[np.ndarray, np.ndarray]:
    if closed:
        dx = (np.roll(x, -1) - np.roll(x, 1)) / (2 * ds)
        dy = (np.roll(y, -1) - np.roll(y, 1)) / (2 * ds)
    else:
        dx = np.gradient(x, ds)
        dy = np.gradient(y, ds)
    heading = np.unwrap(np.arctan2(dy, dx))
    if closed:
        turn = 2 * np.pi * np.round((heading[-1] - heading[0]) / (2 * np.pi))
        nxt = np.append(heading[1:], heading[0] + turn)
        prv = np.insert(heading[:-1], 0, heading[-1] - turn)
        curvature = (nxt - prv) / (2 * ds)
    else:
        curvature = np.gradient(heading, ds) if x.size > 2 else np.zeros_like(x)
    return heading, curvature


def lemniscate(alpha: float = 10.0, spacing: float = 0.05) -> Path:
    """Lemniscate of Bernoulli, the paper's figure-eight (docs/model.md §11).

    ``x = α√2 cos t / (sin²t + 1)``, ``y = α√2 cos t sin t / (sin²t + 1)``, t ∈ [0, 2π),
    in the direction of increasing t, starting at (α√2, 0).

    Parameters
    ----------
    alpha : float
        Size parameter α (m); the path spans |x| ≤ α√2.
    spacing : float
        Largest point spacing (m).
    """
    if not (np.isfinite(alpha) and alpha > 0):
        raise ScenarioError(f"path.alpha: must be a positive number of metres, got {alpha}")
    t = np.linspace(0.0, 2 * np.pi, 200_000, endpoint=False)
    den = np.sin(t) ** 2 + 1
    pts = np.column_stack(
        [alpha * np.sqrt(2) * np.cos(t) / den, alpha * np.sqrt(2) * np.cos(t) * np.sin(t) / den]
    )
    return from_points(pts, closed=True, spacing=spacing)


def circle(radius: float = 5.0, spacing: float = 0.05, center: tuple[float, float] = (0, 0)) -> Path:
    """Counter-clockwise circle starting at (cx + radius, cy).

    Parameters
    ----------
    radius : float
        Radius (m).
    spacing : float
        Largest point spacing (m).
    center : tuple of float
        Centre (cx, cy) (m).
    """
    if not (np.isfinite(radius) and radius > 0):
        raise ScenarioError(f"path.radius: must be a positive number of metres, got {radius}")
    t = np.linspace(0.0, 2 * np.pi, 20_000, endpoint=False)
    pts = np.column_stack([center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)])
    return from_points(pts, closed=True, spacing=spacing)


def from_csv(file: str | FilePath, *, closed: bool, spacing: float = 0.05) -> Path:
    """Load waypoints from a CSV (two columns x, y; a header line is allowed) as a spline path.

    Parameters
    ----------
    file : str or pathlib.Path
        The CSV file.
    closed : bool
        Whether the path is a loop.
    spacing : float
        Largest point spacing (m).
    """
    from platoonlab.budget import check_path_points
    from platoonlab.input_files import read_input_text

    file = FilePath(file)
    text = read_input_text(file, "path.file:").strip().splitlines()
    rows = []
    for k, line in enumerate(text):
        cells = [c.strip() for c in line.replace(";", ",").split(",") if c.strip()]
        if not cells:
            continue
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            if k == 0:
                continue  # header
            raise ScenarioError(
                f"path.file: line {k + 1} of {file.name} is not two numbers: {line!r}"
            ) from None
        if len(vals) != 2:
            raise ScenarioError(
                f"path.file: line {k + 1} of {file.name} has {len(vals)} columns, expected 2 (x, y)"
            )
        rows.append(vals)
    pts = np.array(rows, dtype=float).reshape(-1, 2)
    if pts.shape[0] >= 2 and np.all(np.isfinite(pts)):
        check_path_points(float(np.hypot(*np.diff(pts, axis=0).T).sum()), spacing, 0, "path.file")
    return from_waypoints(pts, closed=closed, spacing=spacing, field="path.file")
