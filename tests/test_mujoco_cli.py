"""The MuJoCo commands end to end: compare-engines and render (short runs)."""

from __future__ import annotations

import json

import pytest

from platoonlab.engine.render import RenderBackendError, choose_gl_backend  # noqa: E402

try:  # before mujoco is first imported: it reads MUJOCO_GL once (render tests need it)
    choose_gl_backend()
except RenderBackendError:
    pass
pytest.importorskip("mujoco")

from typer.testing import CliRunner  # noqa: E402

from platoonlab.cli import app  # noqa: E402
from platoonlab.scenario.builtins import BUILTINS  # noqa: E402
from platoonlab.scenario.load import to_toml, validate  # noqa: E402


@pytest.fixture(scope="module")
def short_toml(tmp_path_factory):
    data = BUILTINS["paper-slow"][0]()
    data["timing"]["duration"] = 3.0
    data["timing"]["steady_after"] = 1.0
    path = tmp_path_factory.mktemp("scen") / "slow3.toml"
    path.write_text(to_toml(validate(data)))
    return path


def test_compare_engines_writes_report(short_toml, tmp_path):
    out = tmp_path / "cmp"
    res = CliRunner().invoke(app, ["compare-engines", str(short_toml), "--out", str(out), "-c", "proposed"])
    assert res.exit_code == 0, res.output
    rep = json.loads((out / "compare.json").read_text())
    import importlib.util

    # Without --engines every installed contact engine runs beside the embedded one.
    dart = {"dart"} if importlib.util.find_spec("dartpy") else set()
    assert {r["engine"] for r in rep["runs"]} == {"embedded", "mujoco"} | dart == set(rep["engines"])
    assert (out / "table1_tracking.csv").is_file() and (out / "figures" / "contact.png").is_file()
    assert "data:image/png;base64," in (out / "report.html").read_text()


def test_render_gif_matplotlib_and_mujoco(short_toml, tmp_path):
    pytest.importorskip("imageio")
    run_dir = tmp_path / "run"
    res = CliRunner().invoke(
        app,
        [
            "run",
            str(short_toml),
            "--engine",
            "mujoco",
            "--no-figures",
            "-c",
            "proposed",
            "--out",
            str(run_dir),
        ],
    )
    assert res.exit_code == 0, res.output
    gif = tmp_path / "a.gif"
    res = CliRunner().invoke(
        app,
        [
            "render",
            str(run_dir),
            "--video",
            str(gif),
            "--backend",
            "matplotlib",
            "--fps",
            "5",
            "--duration",
            "1",
        ],
    )
    assert res.exit_code == 0, res.output
    assert gif.stat().st_size > 0
    from platoonlab.engine.render import RenderBackendError, choose_gl_backend

    try:
        choose_gl_backend()
    except RenderBackendError:
        pytest.skip("no offscreen OpenGL backend")
    gif2 = tmp_path / "b.gif"
    res = CliRunner().invoke(
        app,
        ["render", str(run_dir), "--video", str(gif2), "--follow", "robot2", "--fps", "5", "--duration", "1"],
    )
    if res.exit_code != 0 and "offscreen context" in str(res.exception or res.output):
        pytest.skip("offscreen OpenGL context unavailable")
    assert res.exit_code == 0, res.output
    assert gif2.stat().st_size > 0
