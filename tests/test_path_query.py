"""Path queries of the control step: projection against a brute-force nearest point, and
the compiled arc-length wrap against the array one."""

from __future__ import annotations

import numpy as np

from platoonlab.engine.packing import chord_reach, path_table
from platoonlab.platoon.geometry import wrap_arc
from platoonlab.platoon.query import nearest_waypoint, project, reach_steps, scan_window, wrap_gap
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


def _open_table(tab):  # noqa: ANN001, ANN202
    """The same waypoints as an open path (no wrap), half of them."""
    n = tab.x.shape[0] // 2
    x, y = tab.x[:n].copy(), tab.y[:n].copy()
    return tab._replace(
        x=x,
        y=y,
        heading=tab.heading[:n].copy(),
        curvature=tab.curvature[:n].copy(),
        length=(n - 1) * tab.ds,
        closed=False,
        reach=chord_reach(x, y, False, tab.window),
    )


def test_pruned_nearest_waypoint_is_the_full_scan() -> None:
    """Same index and squared distance as trying every waypoint of the window, bit for bit.

    Points near the path (where the pruning skips most of the window), far from it (where
    it falls back to the scan), at the crossing, on waypoints (ties at distance 0 between
    neighbours are impossible, but exact hits are not), hints far off, both path kinds.
    """
    tab = path_table(compile_scenario(builtin("paper")))
    rng = np.random.default_rng(11)
    for t in (tab, _open_table(tab)):
        n = t.x.shape[0]
        pruned = 0
        for case in range(6000):
            i = int(rng.integers(n))
            spread = (0.0, 0.01, 0.1, 0.5, 3.0)[case % 5]
            x = t.x[i] + rng.normal() * spread
            y = t.y[i] + rng.normal() * spread
            hint = (i + int(rng.integers(-30, 31))) % n
            want = scan_window(x, y, hint, t)
            got = nearest_waypoint(x, y, hint, t)
            assert got == want, (x, y, hint, got, want)
            pruned += reach_steps(t.reach, float(np.sqrt(want[1]))) > 0
        assert pruned > 3000  # the pruned search did run (not only its fallback)
    assert nearest_waypoint(float("nan"), 0.0, 5, tab) == scan_window(float("nan"), 0.0, 5, tab) == (5, 1e300)


def test_chord_reach_bounds_every_chord() -> None:
    tab = path_table(compile_scenario(builtin("paper")))
    n = tab.x.shape[0]
    assert tab.reach[0] == 0.0 and np.all(np.diff(tab.reach) >= 0.0)
    for k in range(1, 2 * tab.window + 1):
        chords = np.hypot(np.roll(tab.x, -k) - tab.x, np.roll(tab.y, -k) - tab.y)
        assert tab.reach[k] <= chords.min() + 1e-15
    # A 5 cm table: one step is about ds, 2·window steps about 2·window·ds (a lobe's bend).
    assert 0.9 * tab.ds < tab.reach[1] <= tab.ds * (1 + 1e-9)
    assert tab.reach[-1] > 0.9 * 2 * tab.window * tab.ds
    assert n > 2 * tab.window


def test_pruned_nearest_waypoint_keeps_the_first_of_a_tie() -> None:
    """Halfway between two waypoints (exact in binary), the earlier one in the window wins."""
    tab = path_table(compile_scenario(builtin("paper")))
    x = np.arange(40) * 0.5
    y = np.zeros(40)
    t = tab._replace(
        x=x,
        y=y,
        heading=y,
        curvature=y,
        ds=0.5,
        length=19.5,
        closed=False,
        window=4,
        reach=chord_reach(x, y, False, 4),
    )
    for hint in (10, 11, 12):
        want = scan_window(5.25, 0.1, hint, t)
        assert want[0] == 10  # waypoints 10 and 11 are equally near: the first is taken
        assert nearest_waypoint(5.25, 0.1, hint, t) == want
