"""Robustness margins: the search against brute force, the CLI, the mechanism and the fixes."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hostile import invoke
from hypothesis import given, settings
from hypothesis import strategies as st

import platoonlab as pl
from platoonlab.control.asmc import adapt
from platoonlab.margins.axes import parse_axis
from platoonlab.margins.judge import Judge, LawVariant
from platoonlab.margins.search import FAILS_AT_NOMINAL, MARGIN, NO_FAILURE, Verdict, k_section
from platoonlab.scenario.load import load_scenario

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]


def _threshold(thr: float, up: bool = True):  # type: ignore[no-untyped-def]
    def evaluate(values):  # type: ignore[no-untyped-def]
        return [
            Verdict(v < thr if up else v > thr, "" if (v < thr if up else v > thr) else "over")
            for v in values
        ]

    return evaluate


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    thr=st.floats(0.001, 1.5),
    k=st.integers(1, 12),
    res=st.floats(1e-4, 0.05),
    up=st.booleans(),
)
def test_k_section_brackets_a_threshold_to_its_resolution(thr: float, k: int, res: float, up: bool) -> None:
    nominal, bound = (0.0, 1.0) if up else (1.0, 0.0)
    t = thr if up else 1.0 - thr
    m = k_section(_threshold(t, up), nominal, bound, res, k=k)
    if thr >= 1.0:
        assert m.status == NO_FAILURE and m.margin == bound and m.first_failure is None
        return
    assert m.status == MARGIN
    assert m.width is not None and m.width <= res + 1e-12
    lo, hi = sorted((m.margin, m.first_failure))
    assert lo < t <= hi if up else lo <= t < hi


def test_k_section_reports_a_failing_nominal_and_no_failure_up_to_the_bound() -> None:
    m = k_section(_threshold(-1.0), 0.0, 1.0, 0.01)
    assert m.status == FAILS_AT_NOMINAL and m.margin is None and m.first_failure == 0.0
    m = k_section(_threshold(5.0), 0.0, 1.0, 0.01)
    assert m.status == NO_FAILURE and m.margin == 1.0 and m.first_failure is None and m.evaluations == 9


def test_k_section_takes_the_first_failure_walking_out_from_the_nominal() -> None:
    # Fails in a pocket [0.3, 0.4) and again beyond 0.8: the margin is the pocket's edge.
    def evaluate(values):  # type: ignore[no-untyped-def]
        return [Verdict(not (0.3 <= v < 0.4 or v >= 0.8)) for v in values]

    m = k_section(evaluate, 0.0, 1.0, 0.001, k=8)
    assert m.status == MARGIN and m.margin < 0.3 <= m.first_failure and m.width <= 0.001


def test_axis_parsing_names_the_field_and_checks_the_range() -> None:
    sc, _ = load_scenario("paper")
    data = sc.model_dump(mode="json")
    a = parse_axis("arena.zones.Q3.mu:0.05:0.6", data)
    assert (a.nominal, a.lo, a.hi) == (0.13, 0.05, 0.6) and [d for d, _ in a.directions()] == ["up", "down"]
    assert parse_axis("payload", data).hi == 1.0
    p = parse_axis("timing.control_period:0.005:0.05", data)
    assert p.snap(0.0123) == 0.012 and p.overrides(0.013, data)["timing.duration"] == pytest.approx(74.997)
    assert parse_axis("sensing.position:0:0.1", data).nominal == 0.0
    rate = parse_axis("sensing.rate:10:100", data)
    assert rate.nominal == 100.0 and rate.snap(60.0) == 50.0 and rate.snap(30.0) == pytest.approx(100 / 3)
    bad = [
        ("arena.zones.Q9.mu", "no item 'Q9'"),
        ("payload:0:x", "HI is not a number"),
        ("arena.zones.Q3.mu:0.2:0.6", "must hold the scenario's value 0.13"),
        ("disturbance.frequency", "give a range"),
        ("path.kind", "not a number"),
    ]
    for spec, words in bad:
        with pytest.raises(Exception, match=words):
            parse_axis(spec, sc.model_dump(mode="json"))


def test_a_bisected_margin_matches_a_brute_force_grid_on_the_engine() -> None:
    """On paper-short (10 s) the proposed law's payload margin, bisected, brackets the
    first failure of a 41-point grid of the same runs, and every grid point below the
    margin passes."""
    sc, base = load_scenario("paper-short")
    judge = Judge(sc, base, accuracy=0.5)
    law = LawVariant("proposed")
    axis = parse_axis("payload:0:0.2", sc.model_dump(mode="json"))
    m = k_section(lambda v: judge.along(law, axis, v), 0.0, 0.2, 0.002, k=8)
    grid = np.linspace(0.0, 0.2, 41)
    passed = np.array([v.passed for v in judge.along(law, axis, grid)])
    assert m.status == MARGIN and not passed.all()
    g_star = grid[np.argmin(passed)]
    step = grid[1] - grid[0]
    assert m.margin < g_star <= m.first_failure + step
    assert passed[grid <= m.margin].all()
    assert 0.0 < m.margin < 0.1


def test_gain_ceiling_projects_every_gain() -> None:
    assert adapt(1.0, 1e3, 1.0, 0.01, 1e-6, 2.0) == 2.0
    assert adapt(1.0, 0.0, 1.0, 0.01, 1e-6, math.inf) == pytest.approx(math.exp(-0.01))
    assert adapt(math.nan, 0.0, 1.0, 0.01, 1e-6, 2.0) == adapt(math.nan, 0.0, 1.0, 0.01, 1e-6, math.inf)
    sc, base = load_scenario("paper-short")
    judge = Judge(sc, base, accuracy=0.5)
    law = LawVariant("proposed", "ceiling", {"controllers.proposed.gain_ceiling": 0.5})
    ((_, res),) = judge.run(law, [()], log=True)[0]
    gains = np.stack([res.channel(n) for n in res.state_names if n.startswith("K_")])
    assert gains.max() == pytest.approx(0.5) and (gains <= 0.5).all()
    ((_, free),) = judge.run(LawVariant("proposed"), [()], log=True)[0]
    assert np.stack([free.channel(n) for n in free.state_names if n.startswith("K_")]).max() > 1.0


@pytest.fixture(scope="module")
def paper_margins(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, object]:
    out = tmp_path_factory.mktemp("m") / "paper"
    args = [
        "margins",
        "paper",
        "--axis",
        "platoon.robot.payload:0:1",
        "--axis",
        "arena.zones.Q3.mu:0.05:0.6",
        "--map",
        "payload,arena.zones.Q3.mu",
        "--map-points",
        "4",
        "--out",
        str(out),
    ]
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=900), out


def test_margins_of_the_paper_scenario(paper_margins: tuple[object, object]) -> None:
    """The issue's command: both laws' margins with their resolution; the proposed law's
    payload margin lies between 0 and 0.1 kg, the standard's beyond 0.4 kg."""
    r, out = paper_margins
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(out / "margins.csv")
    given = table[table["variant"] == "as given"].set_index(["controller", "axis", "direction"])
    prop = given.loc[("proposed", "platoon.robot.payload", "up")]
    assert prop["status"] == MARGIN and 0.0 < prop["margin"] < prop["first_failure"] < 0.1
    assert prop["first_failure"] - prop["margin"] <= prop["resolution"] == pytest.approx(0.01)
    std = given.loc[("standard", "platoon.robot.payload", "up")]
    # Never bracketed: the status says so, and no number stands in the margin's column.
    assert std["status"] == NO_FAILURE and std["bound"] == 1.0
    assert np.isnan(std["margin"]) and np.isnan(std["first_failure"])
    assert "standard: no failure up to the bound 1" in r.stdout
    # Every axis has at least one fix candidate measured, with its nominal accuracy.
    fixes = table[table["variant"] != "as given"]
    assert set(fixes["axis"]) == set(table["axis"]) and fixes["nominal_worst_rms_pos"].notna().all()
    doc = json.loads((out / "margins.json").read_text())
    mech = [
        m for m in doc["mechanisms"] if m["variant"] == "as given" and m["axis"] == "platoon.robot.payload"
    ]
    assert len(mech) == 1 and "yaw-rate error e_ω" in mech[0]["mechanism"]
    assert "limit cycle at the control rate" in mech[0]["mechanism"]
    assert (out / mech[0]["figure"]).is_file() and (out / "figures" / "margins.png").is_file()
    assert "Margins of paper" in (out / "report.html").read_text()
    grid = pd.read_csv(out / "margins_map.csv")
    assert len(grid) == 2 * 4 * 4 and set(grid["variant"]) == {"as given"}
    assert (out / "figures" / "map.png").is_file()
    assert ((grid["failed_first"].fillna("") == "") == grid["passed"]).all()
    # The map's column at payload 0 agrees with the Q3 margin: μ 0.05 passes, μ ≥ 0.35 fails.
    col = grid[(grid["controller"] == "proposed") & (grid["platoon.robot.payload"] == 0.0)]
    q3 = given.loc[("proposed", "arena.zones.Q3.mu", "up")]
    for _, r in col.iterrows():
        if r["arena.zones.Q3.mu"] <= 0.13 or r["arena.zones.Q3.mu"] > q3["first_failure"]:
            assert r["passed"] == (r["arena.zones.Q3.mu"] <= 0.13), r.to_dict()
    loaded = pl.load_run(out)
    assert loaded.kind == "margins" and loaded.metrics["answer"] == doc["answer"]
    pd.testing.assert_frame_equal(loaded.tables["margins"], table)


def test_bad_margins_input_is_one_line_and_writes_nothing(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    for args, words in [
        (["--axis", "arena.zones.Q3.mu:0.05:9"], "range end 9 is refused"),
        (["--axis", "payload", "-c", "nope"], "--controller: 'nope'"),
        (["--axis", "payload", "--accuracy", "0"], "--accuracy"),
        (["--axis", "payload", "--map", "payload,speed"], "--map"),
        (["--axis", "payload", "--resolution", "2"], "--resolution: must lie in (0, 1)"),
        (["--axis", "payload", "--points", "0"], "--points: must be an integer in [1, 64]"),
        (["--axis", "payload", "--replicas", "100"], "--replicas: must be an integer in [1, 64]"),
        (["--axis", "payload", "--map", "payload,payload", "--map-points", "1"], "--map-points"),
        (["--axis", "payload:0"], "expected PATH or PATH:LO:HI"),
    ]:
        out = tmp_path / "o"
        rc, _, err = invoke(["margins", "paper-short", *args, "--out", str(out)], capsys)
        assert rc == 2 and words in err and len(err.strip().splitlines()) == 1, err
        assert not out.exists()


def test_margins_page_opens_cleanly_in_chromium(paper_margins: tuple[object, object]) -> None:
    from browser import find_chromium, probe_page

    if find_chromium() is None:
        pytest.skip("no chromium installed (apt-get install chromium)")
    _, out = paper_margins
    found = probe_page(out / "report.html")
    assert found["errors"] == [] and found["bad_images"] == [] and found["images"] >= 3
    assert not found["overflow"], "the page is wider than a 1280 px window"
    assert "None" not in found["td"] and "nan" not in found["td"]
    assert "nominal worst RMS (m)" in found["th"]


def test_replicas_must_all_pass() -> None:
    """With replicas, a point fails when any replica does, and the reason counts them."""
    sc, base = load_scenario("paper-short")
    axis = parse_axis("payload:0:0.3", sc.model_dump(mode="json"))
    one = Judge(sc, base, accuracy=0.5).along(LawVariant("proposed"), axis, [0.0, 0.065, 0.3])
    four = Judge(sc, base, accuracy=0.5, replicas=4)
    many = four.along(LawVariant("proposed"), axis, [0.0, 0.065, 0.3])
    assert four.runs == 12 and [v.passed for v in one][::2] == [v.passed for v in many][::2] == [True, False]
    assert "of 4 replicas fail" in many[2].reason and many[2].detail["failed_replicas"] >= 1


def test_every_kind_of_axis_runs_a_search() -> None:
    """Payload, a zone's μ and viscous c, the control period, sensing noise, a disturbance,
    the start offset and a controller gain by its dotted path: each searched on
    paper-short, with a verdict for each direction and values the scenario can hold."""
    from platoonlab.margins.run import margins_study, prepare

    sc, base = load_scenario("paper-short")
    specs = [
        "payload:0:0.3",
        "arena.zones.Q3.c:0.1:2",
        "timing.control_period:0.005:0.03",
        "sensing.position:0:0.05",
        "disturbance.force:0:3",
        "start_offset:0:1",
        "controllers.proposed.lambda_v:1:12",
        "delay",
        "sensing.rate:10:100",
    ]
    setup = prepare(sc, base, specs, ["proposed"], fixes=False, resolution=0.05, points=4)
    plan = margins_study(setup)
    table = plan.study.table()
    assert set(table["axis"]) == {a.path for a in setup.axes} and len(table) == 12
    assert set(table["status"]) <= {MARGIN, NO_FAILURE, FAILS_AT_NOMINAL}
    assert FAILS_AT_NOMINAL not in set(table["status"])
    period = table[table["axis"] == "timing.control_period"]
    for v in period[["margin", "first_failure"]].to_numpy().ravel():
        assert np.isnan(v) or abs(v * 1000 - round(v * 1000)) < 1e-9
    got = table.set_index(["axis", "direction"])
    delay = got.loc[("actuation.delay", "up")]
    assert delay["status"] == MARGIN and delay["margin"] in (0, 1, 2, 3, 4)
    assert delay["first_failure"] == delay["margin"] + 1
    assert got.loc[("timing.control_period", "up"), "status"] == MARGIN  # 15-20 ms diverges
    for _, r in table[table["status"] == MARGIN].iterrows():
        assert abs(r["first_failure"] - r["margin"]) <= r["resolution"] + 1e-12 and r["failed_first"]
