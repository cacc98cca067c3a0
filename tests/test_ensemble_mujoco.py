"""The sensitivity probe and ensembles on MuJoCo (docs/model.md §12.1, §12.2)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("mujoco")

from platoonlab.pipeline import run_experiment, write_outputs  # noqa: E402
from platoonlab.scenario import builtin, validate  # noqa: E402
from platoonlab.scenario.compile import compile_scenario  # noqa: E402


def test_mujoco_paper_start_flags_the_proposed_law_sensitive_and_not_the_standard(tmp_path) -> None:  # noqa: ANN001
    data = builtin("paper").model_dump(mode="json")
    data["timing"].update(duration=2.0, steady_after=1.0)
    exp = run_experiment(compile_scenario(validate(data)), engine="mujoco", ensemble=3)
    sens = exp.metrics["sensitivity"]
    # measured: the proposed law's tables move by ~8 % under a 1e-9 m change of the start,
    # the standard law's by ~2e-7 (docs/model.md §12.1)
    assert sens["proposed"]["sensitive"] and sens["proposed"]["max_relative_change"] > 0.01
    assert not sens["standard"]["sensitive"] and sens["standard"]["max_relative_change"] < 1e-5
    out = write_outputs(exp, tmp_path / "mj")
    m = json.loads((out / "metrics.json").read_text())
    assert m["ensemble"]["runs"]["proposed"]["replicas"] == 3 and m["engine"] == "mujoco"
    assert "SENSITIVE" in (out / "report.html").read_text()


def test_mujoco_run_flags_lost_robots_and_stopped_tables(tmp_path) -> None:  # noqa: ANN001
    import pandas as pd

    data = builtin("paper-short").model_dump(mode="json")
    data["ensemble"] = {"sensitivity_twins": 0}
    exp = run_experiment(compile_scenario(validate(data)), ["proposed"], engine="mujoco")
    # measured: the step start loses the leader to wheel slip within 0.3 s; the run stops at 6.1 s
    flags = {f["robot"]: f for f in exp.metrics["contact_flags"]["proposed"]}
    assert flags["robot1"]["contact"].startswith("lost at") and flags["robot1"]["lost_at_s"] < 1.0
    out = write_outputs(exp, tmp_path / "mj", figures=False)
    summary = pd.read_csv(out / "summary.csv")
    assert summary["contact"].str.startswith("lost at").all()
    assert summary["stopped"].str.startswith("diverged at").all()
    assert pd.read_csv(out / "table1_tracking.csv")["stopped proposed"].str.contains("values cover t <").all()
