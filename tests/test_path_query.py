"""Path queries of the control step: projection against a brute-force nearest point, and
the compiled arc-length wrap against the array one."""

from __future__ import annotations

import numpy as np

from platoonlab.engine.batch import path_table
from platoonlab.platoon.geometry import wrap_arc
from platoonlab.platoon.query import project, wrap_gap
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario


def _brute_force(x: float, y: float, px: np.ndarray, py: np.ndarray, ds: float, length: float) -> float:
    """Arc length of the nearest point on the closed polyline (every segment tried)."""
    ax, ay = px, py
    bx, by = np.roll(px, -1), np.roll(py, -1)
    ex, ey = bx - ax, by - ay
    t = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    d2 = (ax + t * ex - x) ** 2 + (ay + t * ey - y) ** 2
    i = int(np.argmin(d2))
    return float((i + t[i]) * ds) % length


def test_projection_is_the_nearest_point_of_the_path() -> None:
    w = compile_scenario(builtin("paper"))
    tab = path_table(w)
    rng = np.random.default_rng(3)
    n = tab.x.shape[0]
    worst = 0.0
    tested = 0
    while tested < 400:
        i = int(rng.integers(n))
        if np.hypot(tab.x[i], tab.y[i]) < 1.5:
            continue  # the crossing: there the local search keeps the robot's own branch
        tested += 1
        # Points within 0.3 m of the path, the hint a few waypoints off (as between periods).
        x = tab.x[i] + rng.uniform(-0.3, 0.3)
        y = tab.y[i] + rng.uniform(-0.3, 0.3)
        s, _ = project(x, y, (i + int(rng.integers(-3, 4))) % n, tab)
        want = _brute_force(x, y, tab.x, tab.y, tab.ds, tab.length)
        diff = abs(wrap_gap(s - want, tab.length, True))
        worst = max(worst, diff)
    # Exact up to rounding: a one-segment slip (ds = 5 cm) fails this by orders of magnitude.
    assert worst < 1e-9


def test_compiled_wrap_equals_the_array_wrap() -> None:
    L = 74.16
    d = np.array([-80.0, -37.08, -37.0, -1.0, 0.0, 0.5, 37.08, 37.1, 75.0, 150.0])
    got = np.array([wrap_gap(float(v), L, True) for v in d])
    np.testing.assert_allclose(got, wrap_arc(d, L), rtol=0, atol=1e-12)
    assert wrap_gap(5.0, L, False) == 5.0
