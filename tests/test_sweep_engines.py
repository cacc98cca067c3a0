"""Sweeps on the contact engines: MuJoCo and DART rows are the embedded engine's rows.

A 2-run sweep of 1 s (one run that completes, one that exceeds a tight tracking-error
limit at once) on each engine, serial: the same columns in the same order, the engine
in every row, the diverged run recorded with its robot, time and cause; a sweep asking
for an engine whose extra is missing is refused in one line before any run.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from conftest import cli_exit

from platoonlab.sweep import expand, load_results, parse_sweep, run_sweep

#: One variant that completes, one that diverges at its first control instants.
LIMITS = {"limits.max_tracking_error": {"values": [10.0, 0.02]}}


def sweep_data(engine: str) -> dict[str, Any]:
    """paper-short cut to 1 s, the proposed ASMC, the two tracking-error limits."""
    return {
        "name": "engines",
        "base": "paper-short",
        "engine": engine,
        "controllers": ["proposed"],
        "fixed": {"timing.duration": 1.0, "timing.steady_after": 0.5},
        "factors": LIMITS,
    }


def rows_of(engine: str, out: Path) -> pd.DataFrame:
    run_sweep(expand(parse_sweep(sweep_data(engine))), out, serial=True)
    return load_results(out).sort_values("limits.max_tracking_error", ascending=False).reset_index(drop=True)


@pytest.fixture(scope="module")
def embedded_rows(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    return rows_of("embedded", tmp_path_factory.mktemp("embedded"))


@pytest.mark.parametrize("engine, package", [("mujoco", "mujoco"), ("dart", "dartpy")])
def test_a_contact_sweep_has_the_embedded_columns_and_keeps_its_divergence(
    engine: str, package: str, embedded_rows: pd.DataFrame, tmp_path: Path
) -> None:
    pytest.importorskip(package)
    df = rows_of(engine, tmp_path)
    assert list(df.columns) == list(embedded_rows.columns)
    assert len(df) == 2 and (df["engine"] == engine).all()
    # the engine is part of the run hash: one folder keeps each engine's runs apart
    assert not set(df["run_hash"]) & set(embedded_rows["run_hash"])
    ok, div = df.iloc[0], df.iloc[1]
    assert ok["status"] == "ok" and ok["message"] == ""
    assert 0 < ok["robot1.rms_x"] < 1 and ok["string_verdict"] != ""
    assert div["status"] == "diverged", div["message"]
    assert div["message"].startswith("simulation diverged: robot1 at t = 0.0")
    assert "limits.max_tracking_error = 0.02 m" in div["message"]
    # a diverged row keeps the metrics of its samples before the divergence
    assert div["robot1.rms_x"] == div["robot1.rms_x"]  # not NaN


def test_a_sweep_on_an_engine_without_its_extra_is_one_line(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "dartpy", None)
    for mod in ("platoonlab.engine.dart_engine", "platoonlab.engine.dart_model"):
        monkeypatch.delitem(sys.modules, mod, raising=False)
    toml = tmp_path / "s.toml"
    toml.write_text(
        'base = "paper-short"\nengine = "dart"\n[fixed]\n"timing.duration" = 1.0\n'
        '"timing.steady_after" = 0.5\n[factors."platoon.gap"]\nvalues = [1.0, 1.2]\n'
    )
    out = tmp_path / "out"
    assert cli_exit("sweep", str(toml), "--serial", "--out", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'dartpy'" in err[0] and "platoonlab[dart]" in err[0], err
    assert not out.exists()


def test_engine_option_overrides_the_file(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    toml = tmp_path / "s.toml"
    toml.write_text(
        'base = "paper-short"\ncontrollers = ["standard"]\n[fixed]\n"timing.duration" = 0.5\n'
        '"timing.steady_after" = 0.25\n[factors."platoon.gap"]\nvalues = [1.0, 1.2]\n'
    )
    out = tmp_path / "out"
    assert cli_exit("sweep", str(toml), "--serial", "--engine", "mujoco", "--out", str(out)) == 0
    df = load_results(out)
    assert len(df) == 2 and (df["engine"] == "mujoco").all() and (df["status"] == "ok").all()


def _cells(
    rms_x: dict[tuple[str, int, float], float], status: dict[Any, str] | None = None, y_over_x: float = 2.0
) -> pd.DataFrame:
    """Synthetic rows of the magnitude-engines sweep, standard ASMC only."""
    return pd.DataFrame(
        [
            {
                "engine": e,
                "actuation.delay": d,
                "sensing.rate": r,
                "controller": "standard",
                "status": (status or {}).get((e, d, r), "ok"),
                "rms_x": v,
                "rms_y": y_over_x * v,
            }
            for (e, d, r), v in rms_x.items()
        ]
    )


def test_effect_says_which_factor_moves_the_leader_toward_the_paper() -> None:
    from platoonlab.findings.magnitude_engines import effect

    factors = ["engine", "actuation.delay", "sensing.rate"]
    ref = {"engine": "embedded", "actuation.delay": 0, "sensing.rate": 100.0}

    def _effect(df: pd.DataFrame, factor: str, level: Any) -> dict[str, Any]:
        return effect(df, factor, level, ref[factor], factors)

    grid = {(e, d, r): 0.01 for e in ("embedded", "mujoco") for d in (0, 1) for r in (100.0, 30.0)}
    # the delay quadruples the leader's error, toward the paper's 0.081 / 0.063 m in x and y
    # (0.01 -> 0.04, 0.02 -> 0.08); the engine changes nothing
    df = _cells({k: v * (4 if k[1] == 1 else 1) for k, v in grid.items()})
    delay = _effect(df, "actuation.delay", 1)
    assert (delay["compared"], delay["toward"], delay["away"]) == (8, 8, 0)
    assert delay["ratio"] == [4.0, 4.0] and delay["median_ratio"] == 4.0 and delay["verdict"] == "toward"
    engine = _effect(df, "engine", "mujoco")
    assert engine["verdict"] == "no change" and engine["toward"] == engine["away"] == 0
    # ×10 with y = 5 x: x comes to 0.1 (closer), y overshoots to 0.5 (farther than 0.05 was)
    both = _effect(
        _cells({k: v * (10 if k[1] == 1 else 1) for k, v in grid.items()}, y_over_x=5.0), "actuation.delay", 1
    )
    assert (both["toward"], both["away"], both["verdict"]) == (4, 4, "both ways")
    # a cell that diverges only with the factor is counted, not compared
    df = _cells(grid, {("mujoco", 0, 30.0): "diverged"})
    rate = _effect(df, "sensing.rate", 30.0)
    assert rate["diverged_only_here"] == 1 and rate["compared"] == 6 and rate["verdict"] == "no change"
    alone = _cells({k: v for k, v in grid.items() if k[0] == "embedded"})
    assert _effect(alone, "engine", "dart")["verdict"] == "none"


def test_the_magnitude_block_adds_the_engines_sentence_only_with_its_section() -> None:
    import copy

    from platoonlab.findings import read_findings, render_block

    doc = read_findings(Path(__file__).resolve().parents[1] / "docs" / "findings.json")
    doc["sections"].pop("sweep_magnitude_engines", None)  # the block as a findings run without it
    before = render_block("magnitude", doc)
    assert "sweep_magnitude_engines" not in before
    eff = {
        "label": "DART instead of the embedded engine",
        "compared": 4,
        "toward": 3,
        "away": 1,
        "ratio": [0.5, 4.0],
        "median_ratio": 2.0,
        "verdict": "toward",
        "diverged_only_here": 1,
    }
    sec = {
        "command": "platoonlab sweep examples/sweep_magnitude_engines.toml",
        "runs": 24,
        "crosses": ["an actuator delay of 0 / 1 control period", "a sensing rate of 100 / 30 Hz"],
        "duration_s": 30.0,
        "wall_s": 70.0,
        "engines": ["embedded", "mujoco", "dart"],
        "missing": {},
        "effects": [
            {"factor": "engine", "level": "dart", **eff},
            {
                "factor": "sensing.rate",
                "level": 30.0,
                **eff,
                "verdict": "no change",
                "label": "sensing at 30 Hz instead of 100 Hz",
            },
        ],
        "paper_leader": [0.056, 0.063, 0.076, 0.081],
        "completed": 13,
        "near_paper": 0,
        "past_paper": 1,
    }
    with_engines = copy.deepcopy(doc)
    with_engines["sections"]["sweep_magnitude_engines"] = sec
    text = render_block("magnitude", with_engines)
    assert text.startswith(before.rstrip("\n"))
    assert "On the embedded engine, MuJoCo and DART, `platoonlab sweep" in text
    assert (
        "DART instead of the embedded engine **moves the leader's RMS toward the paper** (3 of the 4"
        " RMS x and y values of completed pairs closer to it, 1 farther; ×2.0 in the median, ×0.50–4.0"
        " in all; 1 run diverges only with it)"
    ) in text
    assert "sensing at 30 Hz instead of 100 Hz **does not move it**" in text
    crosses = "crosses an actuator delay of 0 / 1 control period × a sensing rate of 100 / 30 Hz for both"
    assert crosses in text
    assert "0 of the 13 completed runs put the leader within 25 %" in text


def test_an_engine_list_runs_every_variant_on_each_engine_as_one_more_factor(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    data = {
        **sweep_data("embedded"),
        "engine": ["embedded", "mujoco"],
        "factors": {"platoon.gap": {"values": [1.0, 1.2]}},
    }
    plan = expand(parse_sweep(data))
    assert plan.factor_values["engine"] == ["embedded", "mujoco"]
    assert [r.engine for r in plan.runs] == ["embedded", "mujoco"] * 2
    run_sweep(plan, tmp_path / "out", serial=True)
    df = load_results(tmp_path / "out")
    assert len(df) == 4 and sorted(df["engine"]) == ["embedded", "embedded", "mujoco", "mujoco"]
    # each row equals the one-engine sweep's row of the same engine and variant
    for engine in ("embedded", "mujoco"):
        one = {**sweep_data(engine), "factors": data["factors"]}
        run_sweep(expand(parse_sweep(one)), tmp_path / engine, serial=True)
        ref = load_results(tmp_path / engine).set_index("platoon.gap").sort_index()
        got = df[df["engine"] == engine].set_index("platoon.gap").sort_index()
        assert list(got["run_hash"]) == list(ref["run_hash"])
        assert np.array_equal(got["robot1.rms_x"].to_numpy(), ref["robot1.rms_x"].to_numpy())
    # the report never pools the engines: one group per controller and engine, n = 2 each
    from platoonlab.sweep.report import write_report

    rep = write_report(tmp_path / "out")
    groups = rep.status.reset_index()
    assert sorted(groups["controller"]) == ["proposed on embedded", "proposed on mujoco"]
    assert list(groups["runs"]) == [2, 2]
    rms = rep.summary[rep.summary["metric"] == "mean_rms_x"].set_index("controller")["mean"]
    robots = [c for c in df.columns if c.startswith("robot") and c.endswith(".rms_x")]
    for engine in ("embedded", "mujoco"):  # the mean over this engine's runs of the mean over robots
        by_hand = df[df["engine"] == engine][robots].mean(axis=1).mean()
        assert rms[f"proposed on {engine}"] == pytest.approx(by_hand, rel=1e-12)


@pytest.mark.parametrize(
    "engine, needle",
    [
        ([], "engine: a list of distinct engines"),
        (["mujoco", "mujoco"], "engine: a list of distinct engines"),
        (["embedded", "ode"], "engine"),
    ],
)
def test_a_bad_engine_list_is_one_line_naming_engine(engine: list[str], needle: str) -> None:
    from platoonlab.errors import ScenarioError

    with pytest.raises(ScenarioError, match=needle) as exc:
        parse_sweep({**sweep_data("embedded"), "engine": engine})
    assert "\n" not in str(exc.value)


def test_a_contact_factor_is_compared_on_the_contact_engines_only() -> None:
    from platoonlab.findings.magnitude_engines import effect

    rows = []
    for e in ("embedded", "mujoco", "dart"):
        for p in ("default", "turtlebot3"):
            # the embedded engine ignores [contact]: its two profiles are the same run
            v = 0.01 * (4 if p == "turtlebot3" and e != "embedded" else 1)
            rows.append(
                {
                    "engine": e,
                    "contact.profile": p,
                    "controller": "standard",
                    "status": "ok",
                    "rms_x": v,
                    "rms_y": 2 * v,
                }
            )
    factors = ["engine", "contact.profile"]
    eff = effect(pd.DataFrame(rows), "contact.profile", "turtlebot3", "default", factors)
    assert (eff["compared"], eff["toward"], eff["verdict"]) == (4, 4, "toward")
    assert eff["label"] == "the turtlebot3 contact profile instead of the default one (MuJoCo and DART)"
