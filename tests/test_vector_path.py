"""The vector math path gives the pinned results of the scalar path (rtol 1e-9).

A batch of 16 worlds runs the block plant's vectorized world loop with libmvec's sin,
cos and tanh (where the platform has them, see :mod:`platoonlab.engine.vecmath`); one
world alone runs the scalar path (libm), which is what ``tests/data/builtin_pins.json``
holds. Each world of the batch must reproduce the pins to the tolerance of the pins, and
— so that the comparison is not of the scalar path with itself — differ from them in the
last bits somewhere.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pin_builtins as pins_script
import pytest

from platoonlab.engine import embedded, vecmath
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import compile_scenario

PINS = json.loads((Path(__file__).parent / "data" / "builtin_pins.json").read_text())
RTOL = 1e-9
LANES = vecmath.LANES

needs_libmvec = pytest.mark.skipif(vecmath.SCALAR, reason="no vector math library on this platform")


def _batch_fingerprints(world, ctrl: str, scalar: bool | None = None) -> list[dict]:  # noqa: ANN001
    runs = embedded.run_batch(
        [world] * LANES,
        [world.controller(ctrl)] * LANES,
        log=True,
        raise_on_divergence=False,
        scalar_math=scalar,
    )
    return [pins_script.fingerprint(r, r.extra.get("diverged")) for r in runs]


def _close(got: dict, want: dict, key: str) -> None:
    assert got["status"] == want["status"], f"{key}: divergence status"
    for field in ("acc", "last_state", "abs_sums"):
        np.testing.assert_allclose(
            np.array(got[field]), np.array(want[field]), rtol=RTOL, atol=1e-12, err_msg=f"{key}: {field}"
        )


def _bit_equal(a: dict, b: dict) -> bool:
    return all(np.array_equal(np.array(a[f]), np.array(b[f])) for f in ("acc", "last_state", "abs_sums"))


@needs_libmvec
@pytest.mark.parametrize(
    "key",
    [
        "paper-short/proposed",
        "paper-short/standard",
        "paper/proposed",
        "circle/proposed",
        "payload-start/proposed",
    ],
)
def test_vector_batch_reproduces_the_scalar_pins(key: str) -> None:
    name, ctrl = key.split("/")
    prints = _batch_fingerprints(compile_scenario(builtin(name)), ctrl)
    for p in prints[1:]:
        assert _bit_equal(p, prints[0]), f"{key}: worlds of one batch differ"
    _close(prints[0], PINS["embedded"][key], key)
    assert not _bit_equal(prints[0], PINS["embedded"][key]), f"{key}: no bit differs (vector path not run)"


def test_scalar_batch_is_the_single_world_bit_for_bit() -> None:
    """Forced libm, a world gives the same bits in a batch of 16 as alone.

    Compared with a run of the world alone on this machine, not with the pins: those hold
    to their measured tolerance on any x86-64, not to the bit (another CPU or libm moves
    the last bits of both alike).
    """
    world = compile_scenario(builtin("paper-short"))
    alone = embedded.run_batch([world], [world.controller("proposed")], log=True)[0]
    prints = _batch_fingerprints(world, "proposed", scalar=True)
    for p in prints:
        assert _bit_equal(p, pins_script.fingerprint(alone, None))


@needs_libmvec
def test_disturbed_world_vector_and_scalar_agree() -> None:
    """Periodic and noisy disturbances (no built-in has them) on both math paths."""
    data = builtin("paper-short").model_dump(mode="json")
    data["disturbance"].update(
        force=0.05,
        torque=-0.01,
        force_amplitude=0.2,
        torque_amplitude=0.02,
        frequency=0.7,
        force_noise=0.05,
        torque_noise=0.005,
    )
    world = compile_scenario(validate(data))
    vector = _batch_fingerprints(world, "proposed")[0]
    scalar = _batch_fingerprints(world, "proposed", scalar=True)[0]
    _close(vector, scalar, "disturbed paper-short")
    assert not _bit_equal(vector, scalar)
