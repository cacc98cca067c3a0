"""Every HTML page, opened in headless Chromium: no console errors, every image decodes.

Screenshots are kept under ``results/ci-screenshots/`` (a CI artefact). Skipped, with
the reason, only when no Chromium is installed.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from browser import find_chromium, probe_page

from platoonlab.pipeline import run_experiment, write_outputs
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.load import to_toml, validate

pytestmark = pytest.mark.skipif(
    find_chromium() is None, reason="no chromium installed (apt-get install chromium)"
)

SHOTS = Path(__file__).resolve().parents[1] / "results" / "ci-screenshots"
#: Headings that are file or column names, not titles.
MACHINE_NAME = re.compile(r"^[a-z0-9]+(_[a-z0-9]+)+$|\.png$|\.csv$")


def _short(name: str, duration: float) -> dict:
    data = BUILTINS[name][0]()
    data["timing"]["duration"] = duration
    data["timing"]["steady_after"] = duration / 2
    return data


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, Path]:
    """Every kind of page, from short runs."""
    root = tmp_path_factory.mktemp("pages")
    out: dict[str, Path] = {}
    world = compile_scenario(validate(_short("paper-short", 4.0)))
    run_dir = write_outputs(run_experiment(world), root / "run")
    out["run"] = run_dir / "report.html"

    from platoonlab.analysis import bounds, bounds_report

    bworld, res = bounds.check_run(run_dir, ["proposed"])
    out["bounds"] = bounds_report.write_bounds(run_dir, bworld, res) / "report.html"

    try:
        import mujoco  # noqa: F401

        from platoonlab.cli.compare_cmds import compare_engines

        scen = root / "slow.toml"
        scen.write_text(to_toml(validate(_short("paper-slow", 2.0))))
        compare_engines(str(scen), ["proposed"], root / "compare")
        out["compare"] = root / "compare" / "report.html"
    except ModuleNotFoundError:
        pass
    try:
        from platoonlab.sweep import expand, parse_sweep, run_sweep
        from platoonlab.sweep.report import write_report

        spec = parse_sweep(
            {
                "name": "browser",
                "base": "paper-short",
                "fixed": {"timing.duration": 1.0, "timing.steady_after": 0.5},
                "factors": {
                    "arena.zones.Q3.mu": {"values": [0.1, 0.2]},
                    "platoon.robot.payload": {"values": [0.0, 0.3]},
                },
            }
        )
        run_sweep(expand(spec), root / "sweep", serial=True)
        out["sweep"] = write_report(root / "sweep").html
    except ModuleNotFoundError:
        pass
    try:
        import optuna  # noqa: F401

        from platoonlab.analysis import tune

        data = validate(_short("paper-short", 1.0)).model_dump(mode="json")
        tune.tune(data, "proposed", 2, folder=root / "tune", seed=1)
        out["tune"] = root / "tune" / "report.html"
    except ModuleNotFoundError:
        pass
    return out


KINDS = ("run", "bounds", "compare", "sweep", "tune")


@pytest.mark.parametrize("kind", KINDS)
def test_page_opens_cleanly_in_chromium(pages, kind):
    if kind not in pages:
        pytest.skip(f"the {kind} page needs an optional extra that is not installed")
    found = probe_page(pages[kind], SHOTS / f"{kind}.png")
    assert found["errors"] == []
    assert found["bad_images"] == []
    assert found["images"] >= 1
    assert found["viewport"] and found["scripts"] == 0
    assert not found["overflow"], "the page is wider than a 1280 px window"
    assert "None" not in found["td"] and "nan" not in found["td"]
    assert not [h for h in found["headings"] if MACHINE_NAME.search(h)], found["headings"]
    numeric = [h for h in found["th"] if "(" in h]
    assert numeric, "no heading carries a unit"
    assert (SHOTS / f"{kind}.png").stat().st_size > 10_000


def test_run_page_has_titles_units_and_contents(pages):
    found = probe_page(pages["run"])
    assert found["toc"]
    assert "Table I — RMS position tracking error" in found["headings"]
    assert {"standard (m)", "proposed (m)", "RMS wheel torque (N·m)"} <= set(found["th"])
    assert found["images"] == len(list((pages["run"].parent / "figures").glob("*.png")))


def test_probe_catches_a_broken_image_and_a_script_error(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><head><title>t</title></head><body>"
        '<img alt="broken" src="data:image/png;base64,iVBORw0KGgoAAAAA">'
        '<script>console.error("boom"); undefinedFunction();</script></body></html>'
    )
    found = probe_page(page)
    assert found["bad_images"] == ["broken"]
    assert any("boom" in e for e in found["errors"])
    assert any("undefinedFunction" in e for e in found["errors"])
    assert found["scripts"] == 1 and not found["viewport"]


@pytest.fixture(scope="module")
def paper_page(pages, tmp_path_factory) -> Path:
    """The run page with the paper's columns beside ours, as on the paper's own run."""
    import json

    from platoonlab.report.html import write_report
    from platoonlab.report.tables import table1, table2

    metrics = json.loads((pages["run"].parent / "metrics.json").read_text())
    tbl = {
        "table1_tracking": table1(metrics, with_paper=True),
        "table2_gap": table2(metrics, with_paper=True),
    }
    return write_report(
        tmp_path_factory.mktemp("paper"),
        "paper — embedded engine, with the paper's columns",
        metrics,
        tbl,
        {},
        "",
    )


@pytest.mark.parametrize("width", [390, 1280])
def test_pages_fit_phone_and_desktop_windows_with_the_paper_columns_in_view(pages, paper_page, width):
    """No page is wider than the window; the paper's cells are in view (desktop) or in their box."""
    for page in (paper_page, pages["run"], pages["bounds"]):
        found = probe_page(page, width=width, height=1600)
        assert found["inner_width"] == width
        assert found["scroll_width"] <= found["inner_width"], (page.name, width, found["scroll_width"])
        assert found["header_width"] <= width + 0.5, (page.name, width)
    refs = probe_page(paper_page, width=width, height=1600)["ref_cells"]
    assert len(refs) >= 3 * (1 + 6) + 3 * (1 + 2)  # Tables I and II: three paper columns, head and rows
    for r in refs:
        assert -0.5 <= r["box_left"] and r["box_right"] <= width + 0.5, r
        if width >= 1280:  # desktop: the paper's columns are on screen, inside their table's box
            assert r["right"] <= min(width, r["box_right"]) + 0.5, r
        else:  # phone: the table scrolls inside its own box, not the page
            assert r["box_scrolls"] in ("auto", "scroll"), r
