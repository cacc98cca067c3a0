"""The residual policy that examples/train_residual_policy.py trains beats the standard ASMC."""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import platoonlab.gym as pg  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_residual_policy.py"


def _example():  # noqa: ANN202
    spec = importlib.util.spec_from_file_location("train_residual_policy", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_trained_residual_policy_beats_the_standard_asmc() -> None:
    t0 = time.perf_counter()
    out = _example().train(duration=2.0, generations=3, population=12, elite=4, seed=0)
    wall = time.perf_counter() - t0
    # The baseline measured on its own: the zero residual on a single env, the same episode.
    env = pg.PlatoonEnv(robot=2, residual="standard", duration=2.0)
    env.reset(seed=0)
    base, done = 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(np.zeros(2, np.float32))
        base, done = base + r, term or trunc
    assert out.baseline_return == pytest.approx(base, rel=1e-9)
    assert out.trained_return > out.baseline_return + 5.0, (out.trained_return, out.baseline_return)
    print(
        f"trained {out.trained_return:.3f} vs standard ASMC {out.baseline_return:.3f}, "
        f"{out.episodes} episodes, {wall:.1f} s"
    )
