"""The Gymnasium env's frames: an RGB array of the platoon, a window only where a display exists."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import platoonlab.gym as pg  # noqa: E402


def test_rgb_array_frames_show_the_platoon() -> None:
    env = pg.PlatoonEnv(robot=2, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (360, 640, 3) and first.dtype == np.uint8
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50  # zones, path, robots, text
    for _ in range(100):
        env.step(np.zeros(2, np.float32))
    later = env.render()
    assert later.shape == first.shape and np.abs(later.astype(int) - first).sum() > 0
    env.close()
    env.close()  # idempotent


@pytest.mark.filterwarnings("ignore:FigureCanvasAgg is non-interactive")
def test_human_mode_needs_a_display(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match="needs a display"):
        pg.PlatoonEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_mode"):
        pg.PlatoonEnv(render_mode="ansi")
    # With a display, "human" draws into a pyplot window at every step (here Agg's, which shows nothing).
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr("matplotlib.pyplot.pause", lambda _: None)
    env = pg.PlatoonEnv(robot=2, render_mode="human")
    assert "human" in env.metadata["render_modes"]
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    assert env.render() is None and len(env._frames.history) == 3
    env.close()
