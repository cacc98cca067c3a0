"""Pins of ``paper-short`` metrics without optional features: they are off by default.

A scenario that names none of the optional plant, terrain, sensing and channel features
(docs/model.md §3.4–§3.7, §4.3, §4.4, §5) runs the base model; its metrics are pinned to a
relative tolerance of 1e-9.
"""

from __future__ import annotations

import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine.embedded import run
from platoonlab.metrics import summarize

PINS = {
    "proposed": {
        "rms_x": [0.02032298407556915, 0.020476173706333065, 0.03277420859562925],
        "rms_y": [0.08746318042524774, 0.0871715029627188, 0.08333607269468113],
        "effort": [0.2799184510602123, 0.2787523108272744, 0.27880246354930616],
        "rms_gap": [0.006412597894294639, 0.00035326125851003543],
        "max_gap": [0.040049239516271484, 0.005602648894836193],
    },
    "standard": {
        "rms_x": [0.02508048151984993, 0.02364700923449082, 0.040334117934668755],
        "rms_y": [0.11521410165523678, 0.11531317524746283, 0.11060756214167405],
        "effort": [0.06092744478427037, 0.060339283444067256, 0.06030944956862257],
        "rms_gap": [0.00674023843819634, 0.0003568697810202591],
        "max_gap": [0.04347775373300422, 0.0056199636252998175],
    },
}


@pytest.mark.parametrize("controller", ["proposed", "standard"])
def test_paper_short_unchanged_with_features_off(controller: str) -> None:
    # The pins are of the predecessor_target reference mode (docs/model.md §8.4).
    world = world_from(scenario_dict("paper-short", platoon__reference="predecessor_target"))
    m = summarize(run(world, controller, log=False))
    got = {
        "rms_x": [r["rms_x"] for r in m["robots"]],
        "rms_y": [r["rms_y"] for r in m["robots"]],
        "effort": [r["effort"] for r in m["robots"]],
        "rms_gap": [p["rms_gap"] for p in m["pairs"]],
        "max_gap": [p["max_gap"] for p in m["pairs"]],
    }
    for key, want in PINS[controller].items():
        assert got[key] == pytest.approx(want, rel=1e-9), key
