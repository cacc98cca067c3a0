"""Waypoint paths (``points``, ``csv``) through a cubic spline: true curvature, uniform spacing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.platoon.path import from_csv, from_points, from_waypoints


def _ring(n: int = 24, radius: float = 5.0) -> np.ndarray:
    t = np.arange(n) * 2 * math.pi / n
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def test_24_point_circle_has_its_true_curvature_everywhere() -> None:
    p = from_waypoints(_ring(), closed=True, spacing=0.05)
    assert np.all(np.abs(p.curvature - 0.2) <= 0.01 * 0.2)
    assert p.length == pytest.approx(2 * math.pi * 5.0, rel=1e-4)
    assert np.allclose(np.hypot(p.x, p.y), 5.0, atol=1e-3)
    # the old linear resampling of the same points: κ from 0 to 2.6 1/m at the corners
    lin = from_points(_ring(), closed=True, spacing=0.05)
    assert lin.curvature.max() > 2.0


def test_closed_spline_is_periodic_and_passes_the_waypoints() -> None:
    p = from_waypoints(_ring(), closed=True, spacing=0.05)
    # heading keeps turning at the seam: one full turn over the loop, no jump
    step = np.diff(np.append(p.heading, p.heading[0] + 2 * math.pi))
    assert np.allclose(step, p.ds * 0.2, rtol=0.02)
    # every waypoint lies on the resampled path (within the spacing's chord sagitta)
    dist = np.hypot(p.x[None, :] - _ring()[:, :1], p.y[None, :] - _ring()[:, 1:]).min(axis=1)
    assert dist.max() < p.ds


def test_straight_waypoints_have_zero_curvature_at_uniform_spacing() -> None:
    p = from_waypoints(np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [4.0, 4.0]]), closed=False)
    assert np.max(np.abs(p.curvature)) < 1e-9
    assert np.allclose(p.heading, math.pi / 4, atol=1e-12)
    assert p.length == pytest.approx(4 * math.sqrt(2), rel=1e-12)
    steps = np.hypot(np.diff(p.x), np.diff(p.y))
    assert np.allclose(steps, p.ds, rtol=1e-9) and p.ds <= 0.05


def test_open_spline_spacing_is_uniform_in_arc_length(tmp_path) -> None:
    f = tmp_path / "p.csv"
    f.write_text("x,y\n0,0\n3,0\n3,4\n")
    p = from_csv(f, closed=False, spacing=0.05)
    assert (p.x[0], p.y[0], p.x[-1], p.y[-1]) == pytest.approx((0.0, 0.0, 3.0, 4.0), abs=1e-12)
    steps = np.hypot(np.diff(p.x), np.diff(p.y))
    assert np.allclose(steps, p.ds, rtol=1e-3)
    # natural end conditions: no curvature at either end; the corner is rounded, not a spike
    assert abs(p.curvature[0]) < 1e-2 and abs(p.curvature[-1]) < 1e-2
    assert np.max(np.abs(p.curvature)) < 2.0


def test_points_scenarios_use_the_spline() -> None:
    path = {"kind": "points", "points": _ring().tolist(), "closed": True, "spacing": 0.05}
    world = world_from(scenario_dict("circle", path=path))
    assert np.all(np.abs(world.path.curvature - 0.2) <= 0.002)
