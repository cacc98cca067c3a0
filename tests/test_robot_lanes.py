"""A long platoon's plant runs LANES robots at a time (blocks across robots of one world).

Within a control period each robot's plant is independent of the others, so a block of
the plant may hold robots r … r + 15 of one world instead of robot r of 16 worlds. With
libm forced, that gives the bits of the robot-by-robot plant; with the vector library,
the last bits of the vector path (as a batch of worlds does).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded, lanes, vecmath

#: Every feature of the plant period that runs lane by lane: payload events, sinusoidal
#: and noisy disturbances, loop jitter; the bumps and zones of the paper's arena.
FEATURES = {
    "timing__duration": 6.0,
    "timing__steady_after": 1.0,
    "platoon__payload_events": [{"robot": 6, "at": 2.0, "delta_mass": 0.4, "delta_inertia": 0.004}],
    "disturbance": {"force_amplitude": 0.3, "frequency": 0.5, "force_noise": 0.2, "torque_noise": 0.02},
    "actuation": {"jitter": 0.002, "seed": 5},
}


def _world(n_robots: int = 20, **changes: object):  # noqa: ANN202
    data = scenario_dict("long-platoon", platoon__n_robots=n_robots, **{**FEATURES, **changes})
    return world_from(data)


def _run(world, across: bool, scalar: bool | None, monkeypatch: pytest.MonkeyPatch):  # noqa: ANN001, ANN202
    monkeypatch.setattr(lanes, "ACROSS_MIN_ROBOTS", 1 if across else 10**6)
    eb = embedded.EmbeddedBatch([world], [world.controller("proposed")], log=True, scalar_math=scalar)
    assert eb.across == across
    eb.advance()
    return eb.results(raise_on_divergence=False)[0]


@pytest.fixture(scope="module")
def world():  # noqa: ANN201
    return _world()


def test_a_long_platoon_alone_runs_its_plant_across_robots() -> None:
    assert lanes.robots_across(1, lanes.ACROSS_MIN_ROBOTS)
    assert not lanes.robots_across(1, 3)  # the paper's platoon keeps its one-world path
    assert not lanes.robots_across(vecmath.LANES, 50)  # a full block of worlds
    assert not lanes.robots_across(1, 50, extended=True)  # the point-wise plant
    eb = embedded.EmbeddedBatch([_world(50)], [_world(50).controller("proposed")])
    assert eb.across and eb.lanes == vecmath.LANES


def test_across_robots_with_libm_is_the_robot_by_robot_plant_to_the_bit(
    world, monkeypatch: pytest.MonkeyPatch
) -> None:  # noqa: ANN001
    # 20 robots: a full block and one of 4 robots and 12 repeated lanes.
    alone = _run(world, False, True, monkeypatch)
    across = _run(world, True, True, monkeypatch)
    assert "diverged" not in alone.extra
    np.testing.assert_array_equal(across.log, alone.log)
    np.testing.assert_array_equal(across.acc, alone.acc)
    # The features ran: robot 6 (robot7) got heavier at 2 s.
    assert not np.array_equal(alone.acc[6], alone.acc[5])


def test_across_robots_with_the_vector_library_differs_only_in_the_last_bits(
    world, monkeypatch: pytest.MonkeyPatch
) -> None:  # noqa: ANN001
    alone = _run(world, False, True, monkeypatch)
    across = _run(world, True, None, monkeypatch)
    np.testing.assert_allclose(across.acc, alone.acc, rtol=1e-9, atol=1e-12)


def test_a_platoon_with_plant_extensions_stays_robot_by_robot() -> None:
    w = _world(20, arena__friction_model="stribeck")
    eb = embedded.EmbeddedBatch([w], [w.controller("proposed")])
    assert not eb.across and eb.lanes == 1
