"""Every built-in scenario reproduces its pinned results on both engines, on any x86-64.

The pins (``tests/data/builtin_pins.json``, written by ``python tests/pin_builtins.py``)
carry their own tolerances, measured when they were written (docs/model.md §12.5): a
well-conditioned run is compared field by field to the relative change that a 1e-9 m
change of its start causes (at least 1e-9); a hypersensitive one, which another CPU's
rounding moves as much as any such change, is compared as an ensemble: the mean of each
claim metric over 8 replicas 1e-9 m apart, within ``Z`` standard errors of the difference
of two such means, and the number of diverged replicas within a binomial bound.

An engine refactor must not move them; a change that is meant to move them regenerates
the file and says why in its commit.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pin_builtins as pb
import pytest

PINS = json.loads((Path(__file__).parent / "data" / "builtin_pins.json").read_text())
#: Standard errors of a difference of two ensemble means that a pin allows.
Z = 6.0
#: Values compared absolutely below this (m).
VALUE_ATOL = 1e-9


def _keys(engine: str) -> list[str]:
    return sorted(PINS[engine])


def _world(engine: str, name: str):  # noqa: ANN202
    return pb.embedded_world(name) if engine == "embedded" else pb.mujoco_world(name)


def compare_exact(got: dict, want: dict, key: str, engine: str) -> None:
    """Status equal; every compared field within the pin's measured tolerance."""
    assert got["status"] == want["status"], f"{key}: divergence status"
    for field in pb.FIELDS:
        g, e = pb.compared(got, field, engine), pb.compared(want, field, engine)
        np.testing.assert_allclose(g, e, rtol=want["rtol"][field], atol=pb.ATOL, err_msg=f"{key}: {field}")


def compare_ensemble(got: dict, want: dict, key: str) -> None:
    """Diverged replicas within a binomial bound; each value's mean within Z standard errors."""
    k = want["replicas"]
    p = (got["diverged"] + want["diverged"]) / (2 * k)
    bound = 3 * math.sqrt(2 * k * p * (1 - p)) + 1
    assert abs(got["diverged"] - want["diverged"]) <= bound, (
        f"{key}: {got['diverged']} of {k} replicas diverged, pinned {want['diverged']}"
    )
    for label, w in want["values"].items():
        g = got["values"].get(label)
        assert g is not None, f"{key}: {label} missing"
        se = math.sqrt((g["sd"] ** 2 + w["sd"] ** 2) / k)
        assert abs(g["mean"] - w["mean"]) <= Z * se + VALUE_ATOL, (
            f"{key}: {label} mean {g['mean']:.6g}, pinned {w['mean']:.6g} ± {Z:g}·{se:.3g}"
        )


def check(engine: str, key: str) -> None:
    name, ctrl = key.split("/")
    want = PINS[engine][key]
    world = _world(engine, name)
    if want["mode"] == "exact":
        compare_exact(pb.fingerprint(*pb.run(world, ctrl, engine)), want, key, engine)
    else:
        compare_ensemble(pb.ensemble_values(world, ctrl, engine), want, key)


@pytest.mark.parametrize("key", _keys("embedded"))
def test_embedded_builtin_pinned(key: str) -> None:
    check("embedded", key)


@pytest.mark.parametrize("key", _keys("mujoco"))
def test_mujoco_builtin_pinned(key: str) -> None:
    pytest.importorskip("mujoco")
    check("mujoco", key)


def test_pins_see_a_one_percent_change_of_a_gain() -> None:
    """The measured tolerances are tight enough to see a realistic refactor mistake."""
    want = PINS["embedded"]["paper-short/standard"]
    assert want["mode"] == "exact"
    world = pb.embedded_world("paper-short")
    cfg = world.scenario.controllers["standard"]
    sc = world.scenario.model_copy(
        update={
            "controllers": {
                **world.scenario.controllers,
                "standard": cfg.model_copy(update={"lambda_v": cfg.lambda_v * 1.01}),
            }
        }
    )
    import dataclasses

    from platoonlab.scenario.compile import compile_scenario

    changed = compile_scenario(sc)
    got = pb.fingerprint(*pb.run(dataclasses.replace(changed), "standard", "embedded"))
    with pytest.raises(AssertionError):
        compare_exact(got, want, "paper-short/standard (Λ_v + 1 %)", "embedded")
