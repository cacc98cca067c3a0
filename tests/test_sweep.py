"""Sweeps: expansion, bad files, and a real Dask LocalCluster (serial equality, killed
worker, interrupted and resumed sweeps)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from platoonlab.errors import ScenarioError
from platoonlab.sweep import expand, load_results, parse_sweep, run_sweep, stored_hashes
from platoonlab.sweep import runner as runner_mod

distributed = pytest.importorskip("dask.distributed")

SHORT = {"timing.duration": 2.0, "timing.steady_after": 1.0}


def spec(factors: dict[str, Any], **kw: Any) -> Any:
    """A sweep over paper-short cut to 2 s."""
    data = {"name": "t", "base": "paper-short", "fixed": dict(SHORT), "factors": factors} | kw
    return parse_sweep(data)


def plan_of(factors: dict[str, Any], **kw: Any) -> Any:
    return expand(spec(factors, **kw))


GRID = {"arena.zones.Q3.mu": {"values": [0.1, 0.2, 0.3]}, "platoon.robot.payload": {"linspace": [0, 0.2, 3]}}


def assert_same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_exact=True)


@pytest.fixture(scope="module")
def client() -> Any:
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as cl,
    ):
        yield cl


@pytest.fixture(scope="module")
def grid_serial(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    out = tmp_path_factory.mktemp("serial")
    run_sweep(plan_of(GRID, batch_size=4), out, serial=True)
    return load_results(out)


# ---------------------------------------------------------------- (e) expansion


def test_grid_counts_and_columns(grid_serial: pd.DataFrame) -> None:
    plan = plan_of(GRID)
    assert len(plan.runs) == 3 * 3 * 2
    assert plan.factor_values["platoon.robot.payload"] == [0.0, 0.1, 0.2]
    assert len({r.run_hash for r in plan.runs}) == len(plan.runs)
    df = grid_serial
    assert len(df) == 18 and (df["status"] == "ok").all()
    for col in (
        "run_hash",
        "variant",
        "arena.zones.Q3.mu",
        "platoon.robot.payload",
        "controller",
        "engine",
        "status",
        "message",
        "robot1.rms_x",
        "robot2.rms_y_steady",
        "robot3.chattering",
        "robot1-robot2.rms_gap",
        "robot2-robot3.max_gap_euclid",
        "zone.Q3.robot1.rms_x",
        "zone.default.robot1-robot2.rms_gap",
        "bump.bump1.robot2.rms_y",
        "mean_rms_x",
        "mean_rms_y",
        "mean_rms_gap",
    ):
        assert col in df.columns, col
    assert set(df["controller"]) == {"standard", "proposed"}


def test_name_and_index_address_the_same_field() -> None:
    by_name = plan_of({"arena.zones.Q3.mu": {"values": [0.2]}})
    by_index = plan_of({"arena.zones.2.mu": {"values": [0.2]}})
    assert [r.run_hash for r in by_name.runs] == [r.run_hash for r in by_index.runs]
    assert by_name.runs[0].scenario["arena"]["zones"][2]["mu"] == 0.2


def test_distributions_are_seeded_and_reproducible() -> None:
    f = {
        "platoon.speed": {"dist": "uniform", "low": 1.0, "high": 2.0, "n": 5, "seed": 7},
        "disturbance.force_noise": {"dist": "loguniform", "low": 0.01, "high": 1.0, "n": 4},
        "platoon.gap": {"dist": "normal", "mean": 1.0, "sigma": 0.05, "n": 2},
    }
    a, b = plan_of(f, controllers=["proposed"]), plan_of(f, controllers=["proposed"])
    assert len(a.runs) == 5 * 4 * 2
    assert [r.run_hash for r in a.runs] == [r.run_hash for r in b.runs]
    speeds = a.factor_values["platoon.speed"]
    assert len(speeds) == 5 and all(1.0 <= v < 2.0 for v in speeds)
    assert all(0.01 <= v <= 1.0 for v in a.factor_values["disturbance.force_noise"])
    f["platoon.speed"]["seed"] = 8
    assert plan_of(f).factor_values["platoon.speed"] != speeds
    # a different sweep seed changes the factors that have no seed of their own
    c = plan_of(f, seed=1)
    assert c.factor_values["platoon.speed"] == plan_of(f).factor_values["platoon.speed"]
    assert c.factor_values["platoon.gap"] != a.factor_values["platoon.gap"]


def test_groups_zip_and_replicates_set_seeds() -> None:
    f = {
        "platoon.speed": {"values": [1.0, 1.5, 2.0], "group": "g"},
        "platoon.gap": {"values": [0.8, 1.0, 1.2], "group": "g"},
        "arena.zones.Q3.mu": {"values": [0.1, 0.2]},
    }
    plan = plan_of(f, controllers=["standard"], replicates=3)
    assert len(plan.runs) == 3 * 2 * 3
    pairs = {(r.factors["platoon.speed"], r.factors["platoon.gap"]) for r in plan.runs}
    assert pairs == {(1.0, 0.8), (1.5, 1.0), (2.0, 1.2)}
    assert plan.factor_values["seed"] == [0, 1, 2]


# ---------------------------------------------------------------- (d) bad files


@pytest.mark.parametrize(
    ("factors", "kw", "needle"),
    [
        ({"arena.zones.Q3.muu": {"values": [0.1]}}, {}, "arena.zones.Q3.muu: unknown key 'muu'"),
        ({"arena.zones.Q9.mu": {"values": [0.1]}}, {}, "Q1, Q2, Q3, Q4"),
        ({"platoon.robott.payload": {"values": [0.1]}}, {}, "valid keys: algorithm, feed_forward, gap"),
        ({"platoon.robot.payload": {"values": []}}, {}, "platoon.robot.payload: empty grid"),
        ({"platoon.robot.payload": {"linspace": [0, 1, 0]}}, {}, "platoon.robot.payload: empty grid"),
        (
            {"platoon.speed": {"dist": "loguniform", "low": 0.0, "high": 1.0, "n": 3}},
            {},
            "platoon.speed: invalid distribution: loguniform needs low > 0",
        ),
        (
            {"platoon.speed": {"dist": "normal", "mean": 1.0, "sigma": 0.0, "n": 3}},
            {},
            "platoon.speed: invalid distribution: normal needs sigma > 0",
        ),
        (
            {"platoon.speed": {"dist": "uniform", "low": 2.0, "high": 1.0, "n": 3}},
            {},
            "high must be above low",
        ),
        ({"arena.zones.Q3.mu": {"values": [0.1, 3.0]}}, {}, "arena.zones.Q3.mu = 3.0"),
        ({"platoon.gap": {"values": [1.0, 50.0]}}, {}, "platoon.gap"),
        ({"platoon.speed": {"values": [1.0]}}, {"controllers": ["nope"]}, "controllers: 'nope'"),
        ({"platoon.speed": {"values": [1.0], "n": 3}}, {}, "only for dist factors"),
        ({"platoon": {"values": [1.0]}}, {}, "factors.platoon: is a table"),
    ],
)
def test_bad_sweeps_fail_before_any_work(factors: dict, kw: dict, needle: str, tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as err:
        run_sweep(expand(spec(factors, **kw)), tmp_path / "out", serial=True)
    assert needle in str(err.value)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


def test_invalid_variant_names_its_values_and_field() -> None:
    with pytest.raises(ScenarioError, match=r"platoon\.robot\.payload = -1\.0.*platoon\.robot\.payload"):
        plan_of({"arena.zones.Q3.mu": {"values": [0.1]}, "platoon.robot.payload": {"values": [0.0, -1.0]}})


def test_unknown_top_level_key() -> None:
    with pytest.raises(ScenarioError, match="factor: unknown key"):
        parse_sweep({"base": "paper", "factor": {}})


def test_cli_bad_file_exits_2(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text('base = "paper-short"\n[factors."arena.zones.Q3.mu"]\nvalues = []\n')
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "from platoonlab.cli import main; main()",
            "sweep",
            str(f),
            "--serial",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert "arena.zones.Q3.mu: empty grid" in proc.stderr
    assert not (tmp_path / "o").exists()


def test_diverged_runs_are_rows_not_crashes(tmp_path: Path) -> None:
    plan = plan_of({"limits.max_tracking_error": {"values": [1e-4, 10.0]}}, controllers=["proposed"])
    run_sweep(plan, tmp_path, serial=True)
    df = load_results(tmp_path)
    assert list(df["status"]) == ["diverged", "ok"]
    assert "max_tracking_error" in df["message"].iloc[0] and df["message"].iloc[1] == ""


# ---------------------------------------------------------------- (a)(b)(c) Dask


def test_dask_equals_serial(client: Any, grid_serial: pd.DataFrame, tmp_path: Path) -> None:
    res = run_sweep(plan_of(GRID), tmp_path, client=client, batch_size=4)
    assert res.executed_runs == 18 and not res.failed_batches
    assert_same(load_results(tmp_path), grid_serial)
    # 9 points × the two built-in laws: one group (one kernel serves both laws) in batches of 4.
    assert len(list((tmp_path / "runs").glob("part-*.parquet"))) == res.executed_batches == 5


def test_killed_worker_loses_no_run(tmp_path: Path) -> None:
    factors = {
        "arena.zones.Q3.mu": {"values": [0.1, 0.2, 0.3]},
        "platoon.robot.payload": {"values": [0.0, 0.2]},
    }
    kw = {"fixed": {"timing.duration": 30.0}, "batch_size": 2}
    plan = expand(spec(factors, **kw))
    run_sweep(plan, tmp_path / "serial", serial=True)
    killed: list[int] = []
    pids: list[int] = []
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as cl,
    ):

        def kill_one(done: Any) -> None:
            pids.append(done.pid)
            if killed:
                return
            busy = [w for w, keys in cl.processing().items() if keys]
            if busy:  # SIGKILL the worker process while it holds batches
                pid = cl.run(os.getpid, workers=[busy[0]])[busy[0]]
                killed.append(pid)
                os.kill(pid, signal.SIGKILL)

        res = run_sweep(plan, tmp_path / "dask", client=cl, on_batch=kill_one)
    assert killed, "no worker was busy when the first batch finished"
    assert killed[0] not in pids[1:]  # its batches were retried elsewhere
    assert not res.failed_batches and res.executed_runs == len(plan.runs)
    assert_same(load_results(tmp_path / "dask"), load_results(tmp_path / "serial"))


def test_interrupted_sweep_resumes_without_recomputing(
    client: Any, grid_serial: pd.DataFrame, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plan = plan_of(GRID, batch_size=2)

    class Stop(Exception):
        pass

    def stop_after_two(done: Any) -> None:
        if done.done_runs >= 4:
            raise Stop

    with pytest.raises(Stop):
        run_sweep(plan, tmp_path, client=client, on_batch=stop_after_two)
    stored = stored_hashes(tmp_path)
    assert len(stored) == 4 and len(list((tmp_path / "runs").glob("*.parquet"))) == 2

    executed: list[str] = []
    real = runner_mod.execute_batch

    def counting(payload: dict[str, Any]) -> dict[str, Any]:
        executed.extend(r["run_hash"] for r in payload["runs"])
        return real(payload)

    monkeypatch.setattr(runner_mod, "execute_batch", counting)
    res = run_sweep(plan, tmp_path, serial=True)
    assert res.skipped == 4 and res.executed_runs == 14
    assert not set(executed) & stored and len(executed) == 14
    assert_same(load_results(tmp_path), grid_serial)
    # a third run finds everything stored and does nothing
    again = run_sweep(plan, tmp_path, client=client)
    assert again.executed_batches == 0 and again.skipped == 18


# ---------------------------------------------------------------- report


def test_report_writes_tables_figures_and_html(tmp_path: Path) -> None:
    from platoonlab.sweep.report import write_report

    plan = plan_of(GRID | {"limits.max_tracking_error": {"values": [1e-4, 10.0]}})
    run_sweep(plan, tmp_path, serial=True)
    rep = write_report(tmp_path)
    assert rep.axes == ("arena.zones.Q3.mu", "platoon.robot.payload")
    assert set(rep.summary["controller"]) == {"standard", "proposed"}
    worst = rep.summary.query("controller == 'proposed' and metric == 'mean_rms_gap'").iloc[0]
    assert worst["runs_ok"] == 9 and worst["runs_failed"] == 9
    assert "arena.zones.Q3.mu = " in worst["worst_case"]
    for name in ("sweep_summary.csv", "map_mean_rms_gap.png", "map_mean_rms_pos.png", "distributions.png"):
        assert (tmp_path / name).stat().st_size > 0
    page = (tmp_path / "sweep_report.html").read_text()
    assert page.count("data:image/png;base64,") == 3
    with pytest.raises(ScenarioError, match="--x: 'nope' is not a factor"):
        write_report(tmp_path, x="nope")


def test_timeseries_are_kept_when_asked_for(tmp_path: Path) -> None:
    import numpy as np

    from platoonlab.engine import embedded
    from platoonlab.scenario import validate
    from platoonlab.scenario.compile import compile_scenario

    spec = parse_sweep(
        {
            "base": "paper-short",
            "controllers": ["proposed"],
            "timeseries": True,
            "fixed": {"timing.duration": 1.0, "timing.steady_after": 0.5},
            "factors": {"platoon.gap": {"values": [1.0, 1.2]}},
        }
    )
    plan = expand(spec)
    run_sweep(plan, tmp_path, serial=True)
    df = load_results(tmp_path)
    assert len(df) == 2
    for run in plan.runs:
        ts = pd.read_parquet(tmp_path / "timeseries" / f"{run.run_hash}.parquet")
        direct = embedded.run(compile_scenario(validate(run.scenario)), run.controller)
        assert len(ts) == 3 * direct.t.size
        assert np.array_equal(ts["x"].to_numpy(), direct.to_frame()["x"].to_numpy())


# ---------------------------------------------------------------- survivorship in the report

MU, PAYLOAD = "arena.zones.Q3.mu", "platoon.robot.payload"


def survivorship_results(out: Path) -> pd.DataFrame:
    """A synthetic results folder: 3 μ × 3 payloads × 2 controllers; proposed diverges in 7
    of its 9 runs (every payload ≥ 0.1 kg, and μ = 0.3 at payload 0) and is better where
    it survives. Diverged rows keep large metrics of their samples before the divergence."""
    from platoonlab.sweep.store import write_part

    rows = []
    for c, scale in (("standard", 1.0), ("proposed", 0.5)):
        for mu in (0.1, 0.2, 0.3):
            for pl in (0.0, 0.1, 0.2):
                div = c == "proposed" and (pl >= 0.1 or mu == 0.3)
                err = 5.0 if div else scale * (0.1 + mu + pl)
                rows.append(
                    {
                        "run_hash": f"{c}-{mu}-{pl}",
                        "variant": len(rows) % 9,
                        MU: mu,
                        PAYLOAD: pl,
                        "controller": c,
                        "engine": "embedded",
                        "status": "diverged" if div else "ok",
                        "message": "simulation diverged: robot2" if div else "",
                        "mean_rms_pos": err,
                        "mean_rms_gap": 2 * err,
                        "max_max_gap": 3 * err,
                    }
                )
    write_part(out, "b0", rows)
    return load_results(out)


def test_report_first_lines_and_csvs_count_the_diverged_runs(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from platoonlab.cli import app
    from platoonlab.sweep.report import write_report

    survivorship_results(tmp_path)
    rep = write_report(tmp_path, dpi=40)
    expected = [
        "standard: all 9 runs completed",
        "proposed: 7 of 9 runs diverged, 2 completed — every run with payload ≥ 0.1 kg;"
        " every run with Q3 Coulomb μ = 0.3 at payload = 0 kg",
    ]
    assert rep.lines == expected
    status = pd.read_csv(tmp_path / "sweep_status.csv", index_col="controller")
    assert status.loc["proposed", ["runs", "ok", "diverged", "error"]].tolist() == [9, 2, 7, 0]
    assert status.loc["standard", ["runs", "ok", "diverged"]].tolist() == [9, 9, 0]
    summary = pd.read_csv(tmp_path / "sweep_summary.csv").set_index(["controller", "metric"])
    gap = summary.loc[("proposed", "mean_rms_gap")]
    assert (gap["n"], gap["runs"], gap["runs_diverged"]) == (2, 9, 7)
    assert gap["covers"] == "survivors only: 2 of 9" and gap["max"] == pytest.approx(2 * 0.5 * 0.3)
    assert summary.loc[("standard", "mean_rms_gap"), "covers"] == "all 9 runs"
    page = (tmp_path / "sweep_report.html").read_text()
    header = page[: page.index("<main>")]
    assert all(line in header for line in expected)
    res = CliRunner().invoke(app, ["sweep-report", str(tmp_path), "--force", "--dpi", "40"])
    assert res.exit_code == 0, res.output
    assert res.output.splitlines()[:2] == expected
    assert "proposed: statistics over survivors only: 2 of 9" in res.output


def test_histogram_legend_and_box_labels_state_n(tmp_path: Path) -> None:
    from platoonlab.sweep.report import distributions

    fig = distributions(survivorship_results(tmp_path))
    hist, box = fig.axes[0], fig.axes[1]
    assert [t.get_text() for t in hist.get_legend().get_texts()] == [
        "standard (n=9)",
        "proposed (n=2 of 9; 7 diverged)",
    ]
    assert [t.get_text() for t in box.get_xticklabels()] == [
        "standard\n(n=9)",
        "proposed\n(n=2 of 9; 7 diverged)",
    ]
    assert "proposed: 2 survivors of 9" in hist.get_title()


def test_map_marks_diverged_cells_and_shares_one_colour_scale(tmp_path: Path) -> None:
    from platoonlab.sweep.report import robustness_map

    df = survivorship_results(tmp_path)
    fig = robustness_map(df, MU, PAYLOAD, "mean_rms_gap")
    std, prop, ratio = fig.axes[:3]
    cells = {tuple(p.get_xy()) for p in prop.patches if p.get_gid() == "diverged"}
    # (μ index, payload index) - 0.5: every payload ≥ 0.1 kg, and μ = 0.3 at payload 0
    assert cells == {(j - 0.5, i - 0.5) for j in range(3) for i in (1, 2)} | {(1.5, -0.5)}
    assert not [p for p in std.patches if p.get_gid() == "diverged"]
    assert {tuple(p.get_xy()) for p in ratio.patches if p.get_gid() == "diverged"} == cells
    assert "diverged (every run of the cell)" in [t.get_text() for t in fig.legends[0].get_texts()]
    n_std, n_prop = std.images[0].norm, prop.images[0].norm
    assert (n_std.vmin, n_std.vmax) == (n_prop.vmin, n_prop.vmax)
    # the shared scale spans both controllers: proposed's best cell to standard's worst
    assert (n_std.vmin, n_std.vmax) == pytest.approx((2 * 0.5 * 0.2, 2 * (0.1 + 0.3 + 0.2)))
    assert len(fig.axes) == 3 + 2  # one colorbar for the controllers' panels, one for the ratio
    assert (std.get_xlabel(), std.get_ylabel()) == ("Q3 Coulomb μ (–)", "payload (kg)")
    assert std.get_title() == "standard (n=9)" and prop.get_title() == "proposed (n=2 of 9; 7 diverged)"


def test_factor_labels_and_where_few_runs_diverged() -> None:
    from platoonlab.sweep.labels import factor_label
    from platoonlab.sweep.survival import diverged_where

    assert factor_label(MU) == "Q3 Coulomb μ (–)" and factor_label(PAYLOAD) == "payload (kg)"
    assert factor_label("platoon.speed") == "reference speed v_d (m/s)"
    assert factor_label("sensing.speed") == "speed noise (m/s)"
    assert factor_label("controllers.proposed.eps_v") == "proposed boundary layer ε_v (m/s)"
    assert factor_label("arena.friction_smoothing") == "arena.friction_smoothing"
    runs = pd.DataFrame(
        {MU: [0.1, 0.2, 0.1, 0.2], PAYLOAD: [0.0, 0.0, 0.5, 0.5], "status": ["ok", "diverged", "ok", "ok"]}
    )
    assert diverged_where(runs, [MU, PAYLOAD]) == "Q3 Coulomb μ = 0.2, payload = 0 kg"
