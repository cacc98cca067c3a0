"""The command line as a user meets it: outputs, exit codes, no half-written folders."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pytest
from conftest import scenario_dict

from platoonlab.scenario import builtin, to_toml, validate

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_paper_writes_every_output(tmp_path) -> None:
    out = tmp_path / "paper"
    p = cli("paper", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "Table I" in p.stdout and "Table II" in p.stdout
    for f in (
        "metrics.json",
        "table1_tracking.csv",
        "table2_gap.csv",
        "zones.csv",
        "bumps.csv",
        "timeseries.parquet",
        "scenario.toml",
        "report.html",
        "figures/arena.png",
        "figures/gap_error.png",
        "figures/trajectory_robot3.png",
        "figures/tracking_error_robot2.png",
        "figures/adaptive_gains.png",
        "figures/wheel_torques.png",
    ):
        assert (out / f).is_file(), f
    m = json.loads((out / "metrics.json").read_text())
    assert m["scenario"] == "paper" and m["engine"] == "embedded"
    rob = m["controllers"]["proposed"]["robots"][0]
    assert set(rob) >= {"name", "rms_x", "rms_y", "rms_x_steady", "rms_y_steady", "max_pos"}
    assert set(m["controllers"]["standard"]["pairs"][0]) >= {"name", "rms_gap", "rms_gap_euclid", "max_gap"}
    t1 = pd.read_csv(out / "table1_tracking.csv")
    assert list(t1.columns[:4]) == ["robot", "position", "standard", "proposed"]
    assert t1.loc[0, "proposed"] == pytest.approx(rob["rms_x"], rel=1e-9)
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert len(ts) == 2 * 3 * 7501 and {"x", "y", "x_ref", "K_v0"} <= set(ts.columns)
    # the scenario as run reloads to the built-in
    assert validate(tomllib.loads((out / "scenario.toml").read_text())) == builtin("paper")


def test_run_a_scenario_file_with_one_controller(tmp_path) -> None:
    f = tmp_path / "mine.toml"
    data = scenario_dict("paper-short", timing__duration=3.0, timing__steady_after=1.0)
    f.write_text(to_toml(validate(data)))
    p = cli("run", str(f), "--controller", "proposed", "--out", str(tmp_path / "o"), "--no-figures")
    assert p.returncode == 0, p.stderr
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert list(m["controllers"]) == ["proposed"]


def test_bad_input_exit_2_one_line_no_output(tmp_path) -> None:
    f = tmp_path / "bad.toml"
    data = scenario_dict("paper-short")
    data["platoon"]["robot"]["mass"] = -1.0
    f.write_text(
        to_toml(validate(scenario_dict("paper-short"))).replace(
            'preset = "paper"', 'preset = "paper"\nmass = -1.0'
        )
    )
    out = tmp_path / "never"
    p = cli("run", str(f), "--out", str(out))
    assert p.returncode == 2
    assert "platoon.robot.mass" in p.stderr and "greater than 0" in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.glob(".never*"))
    p = cli("run", "paper-short", "--controller", "nope", "--out", str(out))
    assert p.returncode == 2 and "controller 'nope' is not in this scenario" in p.stderr
    assert not out.exists()
    p = cli("run", "paper", "--engine", "warp", "--out", str(out))
    assert p.returncode == 2 and "'--engine'" in p.stderr
    assert "'warp' is not one of 'embedded', 'mujoco'" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_divergence_exit_3_names_the_robot(tmp_path) -> None:
    f = tmp_path / "fast.toml"
    f.write_text(to_toml(validate(scenario_dict("paper-short", limits__max_speed=1.0))))
    p = cli("run", str(f), "--out", str(tmp_path / "o"))
    assert p.returncode == 3
    assert "diverged: robot" in p.stderr and "limits.max_speed" in p.stderr
    # The folder keeps what was run: exactly the samples t < t_divergence, the metrics so
    # far, the cause, status = diverged, and the report says so at the top.
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["status"] == "diverged"
    ts = pd.read_parquet(tmp_path / "o" / "timeseries.parquet")
    for name, run in m["runs"].items():
        assert run["status"] == "diverged" and "limits.max_speed" in run["cause"]
        t = ts[ts["controller"] == name]
        n = round(run["time_s"] / 0.01)
        assert n > 10 and t.groupby("robot")["t"].count().eq(n).all()
        assert t["t"].max() == pytest.approx((n - 1) * 0.01) and t["v"].abs().max() <= 1.0
        assert m["controllers"][name]["robots"][0]["rms_x"] > 0
    html = (tmp_path / "o" / "report.html").read_text()
    assert html.index("DIVERGED") < html.index("Table")


def test_scenario_list_and_show() -> None:
    p = cli("scenario", "list")
    assert p.returncode == 0
    lines = p.stdout.strip().splitlines()
    assert lines[0].startswith("paper ") and len(lines) >= 4
    p = cli("scenario", "show", "paper")
    assert p.returncode == 0
    from platoonlab.scenario.ensemble import EnsembleConfig
    from platoonlab.scenario.sensing import Actuation
    from platoonlab.scenario.uncertainty import UncertaintySet

    # the built-in with its effective [uncertainty], [ensemble] and [actuation] tables written out
    tables = {"uncertainty": UncertaintySet(), "ensemble": EnsembleConfig(), "actuation": Actuation()}
    effective = builtin("paper").model_copy(update=tables)
    assert validate(tomllib.loads(p.stdout)) == effective
    p = cli("scenario", "show", "nothing")
    assert p.returncode == 2 and "unknown built-in scenario" in p.stderr


def test_missing_optional_package_names_the_extra(capsys) -> None:
    import typer

    from platoonlab.cli.common import run_app

    app = typer.Typer()

    @app.command()
    def needs_dask() -> None:
        raise ModuleNotFoundError("No module named 'dask'", name="dask")

    @app.command()
    def other() -> None:
        pass

    import sys as _sys

    argv = _sys.argv
    try:
        _sys.argv = ["platoonlab", "needs-dask"]
        assert run_app(app) == 2
    finally:
        _sys.argv = argv
    err = capsys.readouterr().err
    assert "needs the package 'dask'" in err and "platoonlab[sweep]" in err
