"""The paper's tables and the per-region summaries, against direct computations."""

from __future__ import annotations

import numpy as np
import pytest

from platoonlab.engine import embedded
from platoonlab.metrics import summarize
from platoonlab.report import tables


def test_tables_match_the_runs(paper_world) -> None:
    results = {c: embedded.run(paper_world, c) for c in ("standard", "proposed")}
    metrics = {"controllers": {c: summarize(r) for c, r in results.items()}}
    t1 = tables.table1(metrics)
    assert list(t1["robot"]) == ["robot1", "robot1", "robot2", "robot2", "robot3", "robot3"]
    assert t1.loc[5, "paper proposed"] == 0.056 and t1.loc[0, "paper standard"] == 0.081
    t2 = tables.table2(metrics)
    assert t2.loc[1, "paper standard"] == 0.050
    zs = tables.region_summary(metrics, "zones")
    assert list(zs["region"]) == ["Q1", "Q2", "Q3", "Q4"]  # 'default' has no sample: dropped
    # pooled RMS y in Q3 over the three robots, straight from the time series
    r = results["proposed"]
    ey = r.channel("y_ref") - r.channel("y")
    in_q3 = r.channel("zone") == paper_world.zone_names.index("Q3")
    direct = float(np.sqrt(np.mean(ey[in_q3] ** 2)))
    assert zs.loc[zs["region"] == "Q3", "rms_y proposed"].item() == pytest.approx(direct, rel=1e-10)
    bs = tables.region_summary(metrics, "bumps")
    assert list(bs["region"]) == ["bump1", "bump2"] and (bs["robot-samples"] > 0).all()


def _metrics(rms: dict[str, tuple[float, float, float]], gaps: dict[str, tuple[float, float]]) -> dict:
    """Hand-made metrics: per controller robot rms (x = y = value) and pair gaps (whole, steady)."""
    out = {}
    for c in ("standard", "proposed"):
        robots = [
            {"name": f"robot{i + 1}", "rms_x": v, "rms_y": v, "rms_x_steady": v / 2, "rms_y_steady": v / 2}
            for i, v in enumerate(rms[c])
        ]
        pairs = [
            {
                "name": f"robot{i + 1}-robot{i + 2}",
                "rms_gap": g[0],
                "rms_gap_steady": g[1],
                "rms_gap_euclid": g[0],
                "rms_gap_euclid_steady": g[1],
            }
            for i, g in enumerate(gaps[c])
        ]
        out[c] = {"robots": robots, "pairs": pairs}
    return {"controllers": out}


def test_ratios_whole_and_steady_beside_the_papers() -> None:
    m = _metrics(
        {"standard": (0.02, 0.04, 0.08), "proposed": (0.01, 0.04, 0.10)},
        {"standard": [(0.02, 0.01), (0.04, 0.03)], "proposed": [(0.01, 0.02), (0.03, 0.03)]},
    )
    t1 = tables.table1(m)
    assert list(t1["proposed/standard"]) == pytest.approx([0.5, 0.5, 1.0, 1.0, 1.25, 1.25])
    assert list(t1["proposed/standard steady"]) == pytest.approx([0.5, 0.5, 1.0, 1.0, 1.25, 1.25])
    assert t1.loc[0, "paper proposed/standard"] == pytest.approx(0.076 / 0.081)
    t2 = tables.table2(m)
    assert list(t2["pair"]) == ["robot1-robot2", "robot2-robot3", "robot2-robot3 / robot1-robot2"]
    growth = t2.iloc[2]
    assert growth["standard"] == pytest.approx(2.0) and growth["proposed"] == pytest.approx(3.0)
    assert growth["standard steady"] == pytest.approx(3.0) and growth["proposed steady"] == pytest.approx(1.5)
    assert growth["paper standard"] == pytest.approx(0.050 / 0.026)
    assert growth["paper proposed/standard"] == pytest.approx((0.036 / 0.014) / (0.050 / 0.026))
    assert list(t2["proposed/standard steady"][:2]) == pytest.approx([2.0, 1.0])
    plain = tables.table2(m, with_paper=False)
    assert not any(c.startswith("paper") for c in plain.columns)


def test_paper_columns_only_for_the_papers_own_run() -> None:
    assert tables.paper_comparable("paper", 75.0, 3)
    assert not tables.paper_comparable("paper-short", 10.0, 3)
    assert not tables.paper_comparable("paper", 10.0, 3)
    assert not tables.paper_comparable("paper-target", 75.0, 3)
    assert not tables.paper_comparable("paper", 75.0, 10)


def test_gap_error_grows_down_the_platoon_in_the_papers_mode(paper_world) -> None:
    """predecessor_position (the paper's Algorithm 1): pair 2–3's RMS gap error exceeds
    pair 1–2's, as in the paper's Table II; predecessor_target makes them equal."""
    from platoonlab.scenario import builtin
    from platoonlab.scenario.compile import compile_scenario

    assert paper_world.scenario.platoon.reference == "predecessor_position"
    target = compile_scenario(builtin("paper-target"))
    for c in ("standard", "proposed"):
        pairs = summarize(embedded.run(paper_world, c, log=False))["pairs"]
        for key in ("rms_gap", "rms_gap_steady"):
            assert pairs[1][key] > 1.3 * pairs[0][key], (c, key)
        flat = summarize(embedded.run(target, c, log=False))["pairs"]
        assert flat[1]["rms_gap"] == pytest.approx(flat[0]["rms_gap"], rel=0.05)
