"""Every built-in scenario reproduces its pinned results on both engines (rtol 1e-9).

The pins (``tests/data/builtin_pins.json``, written by ``python tests/pin_builtins.py``) are the
metric accumulators, divergence status, last state and per-channel sums of |log| of each
built-in and controller. An engine refactor must not move them; a change that is meant
to move them regenerates the file and says why in its commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pin_builtins as pins_script
import pytest

from platoonlab.engine.layout import Z0

PINS = json.loads((Path(__file__).parent / "data" / "builtin_pins.json").read_text())
RTOL = 1e-9


def _compare(got: dict, want: dict, key: str, channels: slice = slice(None)) -> None:
    assert got["status"] == want["status"], f"{key}: divergence status"
    for field in ("acc", "last_state", "abs_sums"):
        g, e = np.array(got[field], dtype=float), np.array(want[field], dtype=float)
        if field == "abs_sums":
            g, e = g[:, channels], e[:, channels]
        np.testing.assert_allclose(g, e, rtol=RTOL, atol=1e-12, err_msg=f"{key}: {field}")


@pytest.mark.parametrize("key", sorted(PINS["embedded"]))
def test_embedded_builtin_pinned(key: str) -> None:
    name, ctrl = key.split("/")
    _compare(pins_script.embedded_pin(name, ctrl), PINS["embedded"][key], key)


@pytest.mark.parametrize("key", sorted(PINS["mujoco"]))
def test_mujoco_builtin_pinned(key: str) -> None:
    pytest.importorskip("mujoco")
    name, ctrl = key.split("/")
    # The MuJoCo engine used to log the controller state after the law's update; the
    # shared control step logs the state the law used at t_k, as the embedded engine
    # always did, so those channels are not compared (every metric is).
    _compare(pins_script.mujoco_pin(name, ctrl), PINS["mujoco"][key], key, slice(0, Z0))
