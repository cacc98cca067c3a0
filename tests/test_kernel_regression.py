"""Regression pins of the embedded kernel on ``paper-short``, per controller.

The per-robot RMS, maximum-error and effort metrics and the per-pair gap metrics of a
``paper-short`` run are pinned to a relative tolerance of 1e-9, and a batched run must
give the same numbers as single runs. A change meant only to make the kernel faster
must reproduce them (they are meant to be bit-identical). If a deliberate model change
moves them, regenerate the numbers and say so in the commit message.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded
from platoonlab.metrics import summarize

RTOL = 1e-9

PINNED: dict[str, dict[str, list]] = {
    "proposed": {
        "rms_x": [0.02032298407556915, 0.020476173706333065, 0.03277420859562925],
        "rms_y": [0.08746318042524774, 0.0871715029627188, 0.08333607269468113],
        "max_pos": [0.41397877370837094, 0.41399240444116536, 0.41403860175779117],
        "effort": [0.2799184510602123, 0.2787523108272744, 0.27880246354930616],
        "chattering": [87.79306886655361, 87.21725675283678, 87.21935749302368],
        "rms_gap": [0.006412597894294639, 0.00035326125851003543],
        "final_state": [
            [
                -1.0045904968671773,
                -0.9944375484294568,
                3.9112721725515995,
                1.9599201868776661,
                -0.47703455174312825,
            ],
            [
                -0.32043919027453444,
                -0.32042785513290384,
                3.9254089916833226,
                1.9365982539030204,
                -0.34042708161831303,
            ],
            [
                0.3831564682614511,
                0.3822660408979968,
                3.9247987715425445,
                2.0018445771738933,
                -0.3046871921192631,
            ],
        ],
    },
    "standard": {
        "rms_x": [0.02508048151984993, 0.02364700923449082, 0.040334117934668755],
        "rms_y": [0.11521410165523678, 0.11531317524746283, 0.11060756214167405],
        "max_pos": [0.4840500856692, 0.4840676857578472, 0.48413359215538915],
        "effort": [0.06092744478427037, 0.060339283444067256, 0.06030944956862257],
        "chattering": [0.10190008633862753, 0.09927814735747983, 0.098509648614164],
        "rms_gap": [0.00674023843819634, 0.0003568697810202591],
        "final_state": [
            [
                -1.00194101838133,
                -0.9918484098049245,
                3.91128639809396,
                1.937660244289972,
                -0.04244625693491329,
            ],
            [
                -0.3205528176045872,
                -0.32054122157120674,
                3.9254308805622617,
                1.933812651635117,
                -0.013731247363998842,
            ],
            [
                0.3830199273816091,
                0.3821511453639092,
                3.9248155874042516,
                1.9995255543398727,
                0.016245901196887274,
            ],
        ],
    },
}


@pytest.fixture(scope="module")
def world():  # noqa: ANN201
    # The pins predate predecessor_position as the paper's default: keep their mode.
    return world_from(scenario_dict("paper-short", platoon__reference="predecessor_target"))


@pytest.mark.parametrize("controller", sorted(PINNED))
def test_paper_short_metrics_pinned(world, controller: str) -> None:  # noqa: ANN001
    res = embedded.run(world, controller, log=True)
    s = summarize(res)
    got = {
        "rms_x": [r["rms_x"] for r in s["robots"]],
        "rms_y": [r["rms_y"] for r in s["robots"]],
        "max_pos": [r["max_pos"] for r in s["robots"]],
        "effort": [r["effort"] for r in s["robots"]],
        "chattering": [r["chattering"] for r in s["robots"]],
        "rms_gap": [p["rms_gap"] for p in s["pairs"]],
        "final_state": res.log[:, -1, :5].tolist(),
    }
    for key, want in PINNED[controller].items():
        np.testing.assert_allclose(got[key], want, rtol=RTOL, atol=1e-14, err_msg=f"{controller}: {key}")


@pytest.mark.parametrize("controller", sorted(PINNED))
def test_batch_matches_single(world, controller: str) -> None:  # noqa: ANN001
    """A world gives the same sums alone and inside a batch (one code path)."""
    c = world.controller(controller)
    single = embedded.run(world, c, log=False)
    batch = embedded.run_batch([world] * 3, [c] * 3, log=False)
    for r in batch:
        np.testing.assert_array_equal(r.acc, single.acc)
