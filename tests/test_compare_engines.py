"""compare-engines on N engines: embedded, MuJoCo and DART side by side (short runs)."""

from __future__ import annotations

import json
import sys

import pandas as pd
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("dartpy")

from hostile import invoke  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from platoonlab.cli import app  # noqa: E402
from platoonlab.scenario.builtins import BUILTINS  # noqa: E402
from platoonlab.scenario.load import to_toml, validate  # noqa: E402

THREE = ["embedded", "mujoco", "dart"]


@pytest.fixture(scope="module")
def bump_toml(tmp_path_factory):
    """paper-slow cut to 1.5 s, with a 15 mm bump across the leader's path just ahead of it.

    The ground grips at μ 0.5: at the paper's μ 0.1 the bump's flank (up to 10°) is steeper
    than the grip lets a robot climb, and the leader's wheels spin on it on both engines.
    """
    data = BUILTINS["paper-slow"][0]()
    data["arena"]["zones"], data["arena"]["default"]["mu"] = [], 0.5
    data["timing"]["duration"] = 1.5
    data["timing"]["steady_after"] = 0.5
    data["arena"]["bumps"] = [
        {"center": [14.14, 0.35], "axis": [1.0, 0.0], "radius": 1.0, "height": 0.015, "length": 1.0}
    ]
    path = tmp_path_factory.mktemp("scen") / "bump.toml"
    path.write_text(to_toml(validate(data)))
    return path


@pytest.fixture(scope="module")
def three(bump_toml, tmp_path_factory):
    """One three-engine comparison, shared by the checks below."""
    out = tmp_path_factory.mktemp("cmp") / "three"
    res = CliRunner().invoke(
        app,
        [
            "compare-engines",
            str(bump_toml),
            "--out",
            str(out),
            "-c",
            "proposed",
            "--engines",
            "embedded,mujoco,dart",
        ],
    )
    assert res.exit_code == 0, res.output
    return out


def test_three_engines_write_every_engines_tables_and_figures(three):
    rep = json.loads((three / "compare.json").read_text())
    assert rep["engines"] == THREE
    assert [r["engine"] for r in rep["runs"]] == THREE
    assert set(rep["metrics"]) == {f"{e}/proposed" for e in THREE}
    assert set(rep["answers"]) == set(THREE)
    for name in ("table1_tracking", "table2_gap"):
        cols = pd.read_csv(three / f"{name}.csv").columns
        assert [c for c in cols if c.startswith("proposed ")] == [f"proposed {e}" for e in THREE]
    for e in THREE:
        assert (three / f"claims_{e}.csv").is_file()
    assert set(pd.read_csv(three / "runs.csv")["engine"]) == set(THREE)
    assert set(pd.read_parquet(three / "timeseries.parquet", columns=["engine"])["engine"]) == set(THREE)
    for fig in ("trajectories", "errors", "contact"):
        assert (three / "figures" / f"{fig}.png").stat().st_size > 10_000
    page = (three / "report.html").read_text()
    assert "embedded vs MuJoCo vs DART" in page and "Verdict on DART" in page


def test_contact_diagnostics_for_both_contact_engines(three):
    contact = pd.read_csv(three / "contact.csv")
    assert list(contact.columns[:2]) == ["engine", "controller"]
    assert set(contact["engine"]) == {"mujoco", "dart"}
    assert len(contact) == 2 * 3  # two contact engines, three robots
    for col in ("wheel_slip_rms", "wheel_slip_max", "pitch_max_deg", "bump_lift_max", "contact"):
        assert col in contact.columns
    flagged = contact["contact"] != "ok"  # a flag names its time, which the table also holds
    assert (contact.loc[flagged, "lost_at_s"].notna() | contact.loc[flagged, "flipped_at_s"].notna()).all()
    assert contact.loc[~flagged, ["lost_at_s", "flipped_at_s"]].isna().all().all()
    lead = contact[contact["robot"] == "robot1"].set_index("engine")
    for e in ("mujoco", "dart"):  # the leader rolls over the 15 mm bump on both
        assert 0.005 < lead.loc[e, "bump_lift_max"] < 0.03, lead
    rep = json.loads((three / "compare.json").read_text())
    assert {r["engine"] for r in rep["contact"]} == {"mujoco", "dart"}


def _without_dart(monkeypatch):
    """dartpy not importable, as without the ``dart`` extra."""
    monkeypatch.setitem(sys.modules, "dartpy", None)
    for mod in ("platoonlab.engine.dart_engine", "platoonlab.engine.dart_model"):
        monkeypatch.delitem(sys.modules, mod, raising=False)


def test_an_engine_asked_for_without_its_extra_is_refused(bump_toml, tmp_path, monkeypatch, capsys):
    _without_dart(monkeypatch)
    out = tmp_path / "sub" / "cmp"
    args = ["compare-engines", str(bump_toml), "--out", out, "--engines", "embedded,dart"]
    rc, _, err = invoke(args, capsys)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--engines" in lines[0] and "platoonlab[dart]" in lines[0], err
    assert not (tmp_path / "sub").exists()


def test_a_defaulted_engine_without_its_extra_is_skipped_with_a_note(
    bump_toml, tmp_path, monkeypatch, capsys
):
    _without_dart(monkeypatch)
    out = tmp_path / "cmp"
    rc, _, err = invoke(["compare-engines", str(bump_toml), "--out", out, "-c", "proposed"], capsys)
    assert rc == 0, err
    notes = [ln for ln in err.splitlines() if "note:" in ln]
    assert len(notes) == 1 and "dart" in notes[0] and "platoonlab[dart]" in notes[0], err
    rep = json.loads((out / "compare.json").read_text())
    assert rep["engines"] == ["embedded", "mujoco"]
    assert any("dart" in n and "not installed" in n for n in rep["notes"])
    cols = list(pd.read_csv(out / "table1_tracking.csv").columns)
    assert cols == ["robot", "position", "proposed embedded", "proposed mujoco"]
    assert set(pd.read_csv(out / "contact.csv")["engine"]) == {"mujoco"}


@pytest.mark.parametrize(
    ("engines", "words"),
    [
        ("embedded", "at least two"),
        ("embedded,bullet", "accepted: embedded, mujoco, dart"),
        ("mujoco,mujoco", "twice"),
        ("embedded,,mujoco", "empty"),
    ],
)
def test_bad_engines_give_one_line_and_write_nothing(bump_toml, tmp_path, engines, words, capsys):
    out = tmp_path / "sub" / "cmp"
    rc, _, err = invoke(["compare-engines", str(bump_toml), "--out", out, "--engines", engines], capsys)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--engines" in lines[0] and words in lines[0], err
    assert not (tmp_path / "sub").exists()


def test_three_engine_page_opens_cleanly(three):
    from browser import find_chromium, probe_page

    if find_chromium() is None:
        pytest.skip("no chromium installed (apt-get install chromium)")
    found = probe_page(three / "report.html")
    assert found["errors"] == [] and found["bad_images"] == []
    assert found["images"] == 3 and not found["overflow"]
    assert "None" not in found["td"] and "nan" not in found["td"]
    assert any("dart" in h for h in found["th"]) and any("mujoco" in h for h in found["th"])


def test_an_ensemble_puts_each_engines_intervals_side_by_side(bump_toml, tmp_path, capsys):
    """--ensemble 2: Tables I and II over each engine's replicas, mean ± half-width, one column each."""
    out = tmp_path / "ens"
    args = [
        "compare-engines",
        str(bump_toml),
        "--out",
        out,
        "-c",
        "proposed",
        "--ensemble",
        "2",
        "--engines",
        "embedded,mujoco,dart",
    ]
    rc, printed, err = invoke(args, capsys)
    assert rc in (0, 3), err
    assert "Table I over the ensemble" in printed
    for e in THREE:
        assert pd.read_csv(out / f"ensemble_values_{e}.csv")["n"].max() >= 1
    rep = json.loads((out / "compare.json").read_text())
    assert {e: a["ensemble"]["size"] for e, a in rep["answers"].items()} == dict.fromkeys(THREE, 2)
    page = (out / "report.html").read_text()
    assert "Table I over the ensemble — RMS position tracking error, embedded vs MuJoCo vs DART" in page
    for e in THREE:
        assert f"proposed {e} (m)" in page
    assert page.count("±") >= 3 * 6  # Table I: three engines, six rows


def test_each_engine_has_its_shade_of_the_controller_colour(bump_toml):
    """Full colour on embedded, light on MuJoCo, dark on DART, in the trajectory and error figures."""
    from matplotlib.colors import to_rgb

    from platoonlab.cli.common import load_world
    from platoonlab.engine import embedded
    from platoonlab.report import compare
    from platoonlab.report.palette import controller_colour, engine_colour

    world = load_world(str(bump_toml))
    run = embedded.run(world, world.controller("proposed"))
    results = {(e, "proposed"): run for e in THREE}  # one run drawn as each engine's
    shades = {e: tuple(round(v, 6) for v in engine_colour("proposed", e)) for e in THREE}
    assert shades["embedded"] == tuple(round(v, 6) for v in controller_colour("proposed"))
    assert len(set(shades.values())) == 3
    assert sum(shades["dart"]) < sum(shades["embedded"]) < sum(shades["mujoco"])
    for fig in (
        compare.trajectories_figure(world, results, ["proposed"]),
        compare.errors_figure(world, results, ["proposed"]),
    ):
        for e in THREE:
            got = {
                tuple(round(v, 6) for v in to_rgb(ln.get_color()))
                for ax in fig.axes
                for ln in ax.lines
                if ln.get_label().endswith(f", {e}")
            }
            assert got == {shades[e]}, (e, got)


def test_no_contact_engine_installed_is_one_line_when_defaulted(bump_toml, tmp_path, monkeypatch, capsys):
    _without_dart(monkeypatch)
    monkeypatch.setitem(sys.modules, "mujoco", None)
    monkeypatch.delitem(sys.modules, "platoonlab.engine.mujoco_engine", raising=False)
    out = tmp_path / "sub" / "cmp"
    rc, _, err = invoke(["compare-engines", str(bump_toml), "--out", out], capsys)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--engines: no contact engine" in lines[0], err
    assert "platoonlab[mujoco]" in lines[0] and "platoonlab[dart]" in lines[0]
    assert not (tmp_path / "sub").exists()
