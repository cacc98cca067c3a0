"""GIF frame timing: the delays stored in the file match the requested frame rate."""

from __future__ import annotations

import pytest
from conftest import scenario_dict, world_from

pytest.importorskip("imageio")
from PIL import Image  # noqa: E402

from platoonlab.engine import render  # noqa: E402
from platoonlab.pipeline import run_experiment, write_outputs  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    world = world_from(scenario_dict("paper", timing__duration=1.0, timing__steady_after=0.5))
    out = tmp_path_factory.mktemp("gif") / "run"
    write_outputs(run_experiment(world, ["proposed"]), out, figures=False)
    return out, world


def _delays_ms(path) -> list[int]:
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(im.info["duration"])
    return out


@pytest.mark.parametrize("fps", [5.0, 10.0, 25.0])
def test_gif_frame_delays_match_fps(run_dir, tmp_path, fps) -> None:
    folder, world = run_dir
    _, poses = render.load_poses(folder, None)
    gif = tmp_path / "a.gif"
    n = render.render_matplotlib(world, poses, gif, fps=fps, duration=0.6, width=200, height=120)
    delays = _delays_ms(gif)
    # 0.6 s at fps frames per second, both ends included
    assert n == len(delays) == int(round(0.6 * fps)) + 1
    # GIF stores delays in 1/100 s: the requested 1000/fps ms rounded to 10 ms
    assert delays == [pytest.approx(1000.0 / fps, abs=10.0)] * n
    assert sum(delays) / 1000.0 == pytest.approx(n / fps, rel=0.05)
