"""Arenas with fewer zones and bumps than the paper's run the paper's compiled plant.

The plant is compiled for a number of zones and bumps; every arena with at most the
paper's 4 and 2 is padded to them with never-matching rows (a zone of zero area, a bump
of negative half length), so it reuses the loop the paper's runs compiled and cached, and
the pads change no bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, straight_world, world_from

from platoonlab.engine import embedded, kernel, scratch


def _run(world, n_zones: int, n_bumps: int):  # noqa: ANN001, ANN202
    eb = embedded.EmbeddedBatch([world], [world.controller(sorted(world.scenario.controllers)[0])], log=True)
    eb._run = kernel.kernel_for(
        eb.controllers[0].law, True, eb.lanes, n_zones, n_bumps, eb.batch.timing.integrator
    )
    eb.advance()
    return eb.results(raise_on_divergence=False)[0]


def test_small_arenas_are_built_for_the_papers_shape() -> None:
    w = straight_world(duration=1.0)
    eb = embedded.EmbeddedBatch([w], [w.controller("open")])
    assert scratch.counts(eb.batch.arena) == (scratch.MIN_ZONES, scratch.MIN_BUMPS) == (4, 2)
    paper = world_from(scenario_dict("paper-short"))
    big = world_from(
        scenario_dict(
            "paper-short",
            arena__zones=[
                {"name": f"z{i}", "x": [i, i + 0.5], "y": [-1.0, 1.0], "mu": 0.2, "c": 0.1} for i in range(6)
            ],
        )
    )
    assert scratch.counts(embedded.EmbeddedBatch([paper], [paper.controller("proposed")]).batch.arena) == (
        4,
        2,
    )
    assert scratch.counts(embedded.EmbeddedBatch([big], [big.controller("proposed")]).batch.arena) == (6, 2)


ICE = {"name": "ice", "x": [5.0, 40.0], "y": [-1.0, 1.0], "mu": 0.05, "c": 0.1}
BUMP = {"center": [10.0, 0.0], "axis": [0.0, 1.0], "radius": 1.0, "height": 0.015, "length": 2.0}


@pytest.mark.parametrize(("zones", "bumps"), [([], []), ([ICE], [BUMP])])
def test_the_pads_change_no_bit(zones: list[dict], bumps: list[dict]) -> None:
    w = straight_world(duration=8.0, force=3.0, torque=0.0, zones=zones, arena__bumps=bumps)
    own = _run(w, len(zones), len(bumps))  # the plant built for the arena's own shape
    padded = _run(w, *scratch.counts(embedded.EmbeddedBatch([w], [w.controller("open")]).batch.arena))
    np.testing.assert_array_equal(padded.log, own.log)
    np.testing.assert_array_equal(padded.acc, own.acc)
