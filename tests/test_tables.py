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
