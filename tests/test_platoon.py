"""Paths and the references of paper Algorithm 1 (docs/model.md §8)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.metrics import summarize
from platoonlab.platoon.path import circle, from_csv, from_points, lemniscate


def test_lemniscate_length_and_start() -> None:
    p = lemniscate(10.0, 0.05)
    assert p.length == pytest.approx(74.16, abs=0.05)
    assert p.ds <= 0.05
    assert (p.x[0], p.y[0]) == pytest.approx((10 * math.sqrt(2), 0.0), abs=1e-9)
    # direction of increasing t: from (14.14, 0) towards +y
    assert p.y[5] > 0 and p.heading[0] == pytest.approx(math.pi / 2, abs=1e-3)
    # tightest turn of the figure-eight: radius about 4.7 m
    assert 1 / np.max(np.abs(p.curvature)) == pytest.approx(4.71, abs=0.05)


def test_circle_geometry() -> None:
    p = circle(5.0, 0.05)
    assert p.length == pytest.approx(2 * math.pi * 5.0, rel=1e-6)
    assert np.allclose(p.curvature, 0.2, atol=1e-4)


def test_csv_path(tmp_path) -> None:
    f = tmp_path / "p.csv"
    f.write_text("x,y\n0,0\n3,0\n3,4\n")
    p = from_csv(f, closed=False, spacing=0.05)
    # the waypoints are joined by a spline (tests/test_waypoint_spline.py): it passes each one
    assert np.hypot(p.x - 3.0, p.y).min() < p.ds
    assert (float(p.x[-1]), float(p.y[-1])) == pytest.approx((3.0, 4.0))
    assert 7.0 < p.length < 7.5


@pytest.mark.parametrize(
    ("points", "match"),
    [
        ([[0, 0]], "at least two points"),
        ([[0, 0], [1, 1], [1, 1], [2, 0]], "repeats point"),
        ([[0, 0], [float("nan"), 1]], "finite"),
    ],
)
def test_bad_paths_are_rejected(points, match) -> None:
    with pytest.raises(ScenarioError, match=match):
        from_points(np.array(points, float), closed=False)


def _reference_world(**changes):
    """The paper scenario cut to 6 s, in predecessor_target mode unless told otherwise
    (its references are then rigid: exactly one gap of arc apart)."""
    changes.setdefault("platoon__reference", "predecessor_target")
    return world_from(scenario_dict("paper", timing__duration=6.0, **changes))


def test_followers_references_are_exactly_one_gap_apart_along_the_path() -> None:
    world = _reference_world()
    res = embedded.run(world, "proposed")
    s_ref = res.channel("s_ref")
    L = world.path.length
    for r in (1, 2):
        d = np.mod(s_ref[r - 1] - s_ref[r], L)
        assert np.max(np.abs(d - 1.0)) < 1e-9
    # and the reference points themselves lie on the path 1 m of arc apart
    assert np.allclose(res.channel("x_ref")[0, 0], world.path.x[0])


def _algorithm1(cx, cy, index_leader, gap):
    """Paper Algorithm 1, literally: walk back from the leader's index."""
    d, i = 0.0, index_leader
    n = len(cx)
    while d < gap:
        d += math.hypot(cx[i % n] - cx[(i - 1) % n], cy[i % n] - cy[(i - 1) % n])
        i -= 1
    return i % n


def test_index_stepping_matches_the_literal_algorithm() -> None:
    world = _reference_world(platoon__algorithm="index")
    res = embedded.run(world, "proposed")
    p = world.path
    s_ref = res.channel("s_ref")
    for k in range(0, res.t.size, 37):
        lead_idx = int(math.floor(s_ref[0, k] / p.ds + 1e-9)) % p.n
        i1 = _algorithm1(p.x, p.y, lead_idx, 1.0)
        i2 = _algorithm1(p.x, p.y, i1, 1.0)
        assert res.channel("x_ref")[1, k] == pytest.approx(p.x[i1], abs=1e-12)
        assert res.channel("x_ref")[2, k] == pytest.approx(p.x[i2], abs=1e-12)
        assert res.channel("y_ref")[2, k] == pytest.approx(p.y[i2], abs=1e-12)


def test_predecessor_position_mode_walks_back_from_the_actual_position() -> None:
    world = _reference_world(platoon__reference="predecessor_position")
    res = embedded.run(world, "proposed")
    d = np.mod(res.channel("s_path")[0] - res.channel("s_ref")[1], world.path.length)
    assert np.max(np.abs(d - 1.0)) < 1e-9


def test_gap_along_path_and_projection() -> None:
    world = _reference_world()
    res = embedded.run(world, "proposed")
    # robots start exactly on the path, 1 m apart: zero gap error at t = 0
    s = res.channel("s_path")[:, 0]
    assert np.mod(s[0] - s[1], world.path.length) == pytest.approx(1.0, abs=1e-6)
    assert np.mod(s[1] - s[2], world.path.length) == pytest.approx(1.0, abs=1e-6)


def test_open_path_reference_stops_at_the_end() -> None:
    data = scenario_dict(
        "paper",
        timing__duration=12.0,
        timing__steady_after=1.0,
        path={"kind": "points", "points": [[0.0, 0.0], [10.0, 0.0]], "closed": False},
        platoon__start_s=2.0,
        arena={"zones": [], "bumps": []},
        platoon__reference="predecessor_target",
    )
    res = embedded.run(world_from(data), "proposed")
    # the leader's reference reaches x = 10 m at t = 4 s and stays; the robots stop behind it
    assert res.channel("x_ref")[0, -1] == pytest.approx(10.0, abs=1e-9)
    assert res.channel("x_ref")[2, -1] == pytest.approx(8.0, abs=1e-9)
    assert abs(res.channel("v")[0, -1]) < 0.05
    assert res.channel("x")[0, -1] == pytest.approx(10.0, abs=0.1)


def test_ramp_up_starts_the_references_from_rest() -> None:
    from platoonlab.platoon.reference import leader_progress

    assert leader_progress(1.0, 2.0, 4.0) == pytest.approx((0.25, 0.5))
    assert leader_progress(6.0, 2.0, 4.0) == pytest.approx((8.0, 2.0))
    assert leader_progress(6.0, 2.0, 0.0) == pytest.approx((12.0, 2.0))
    res = embedded.run(world_from(scenario_dict("soft-start", timing__duration=8.0)), "standard")
    s_ref = res.channel("s_ref")[0]  # < 11 m in 8 s: no wrap on the 74 m loop
    assert s_ref[100] == pytest.approx(0.5 * 2.0 * 1.0**2 / 5.0, abs=1e-9)  # t = 1 s
    assert s_ref[700] == pytest.approx(2.0 * (7.0 - 2.5), abs=1e-9)  # t = 7 s
    # a smaller start-up transient than the paper's step start (0.48 m for the standard law)
    step = summarize(embedded.run(world_from(scenario_dict("paper", timing__duration=8.0)), "standard"))
    soft = summarize(res)
    assert soft["robots"][0]["max_pos"] < 0.5 * step["robots"][0]["max_pos"]
