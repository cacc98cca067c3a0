"""Vectorised plant forces, ablations, tuning (the bound check: test_bounds.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import cli_exit

from platoonlab.analysis import plant
from platoonlab.engine.plant_point import deriv, wheel_force
from platoonlab.errors import ScenarioError
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import ENV, compile_scenario


def _short(duration: float = 6.0, start_s: float = 0.0, **timing: float):
    d = builtin("paper").model_dump(mode="json")
    d["timing"]["duration"] = duration
    d["timing"]["steady_after"] = min(5.0, duration / 2)
    d["platoon"]["start_s"] = start_s
    d["timing"].update(timing)
    return compile_scenario(validate(d))


def test_vectorised_friction_matches_kernel() -> None:
    world = _short()
    rng = np.random.default_rng(1)
    n = 400
    # Points across zone boundaries and over the bumps; speeds around the smoothing width.
    x = np.concatenate([rng.uniform(-4, 4, n), rng.uniform(-3, -1, n)])
    y = np.concatenate([rng.uniform(-4, 4, n), rng.uniform(1, 3, n)])
    x[:5], y[:5] = 0.0, [0.0, -1e-12, 1.0, -1.0, 0.0]
    vw = rng.normal(0, 0.05, x.size)
    th = rng.uniform(-np.pi, np.pi, x.size)
    half_mg = 0.5 * 1.64 * 9.81
    eps = float(world.env_p[ENV["friction_eps"]])
    f, g, _, _ = plant.wheel_force(
        x, y, vw, np.cos(th), np.sin(th), half_mg, world.zones, world.surface0, world.bumps, eps
    )
    ref = np.array(
        [
            wheel_force(
                x[i],
                y[i],
                vw[i],
                np.cos(th[i]),
                np.sin(th[i]),
                half_mg,
                world.zones,
                world.surface0,
                world.bumps,
                eps,
            )
            for i in range(x.size)
        ]
    )
    assert np.abs(g).max() > 0.1  # the bumps are sampled
    np.testing.assert_allclose(f, ref[:, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g, ref[:, 1], rtol=1e-12, atol=1e-12)


def test_body_forces_match_kernel_deriv() -> None:
    world = _short()
    rp = world.robots[0]
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-3, 0, 50), rng.uniform(0, 3, 50)
    th, v, w = rng.uniform(-3, 3, 50), rng.normal(1, 1, 50), rng.normal(0, 2, 50)
    bf = plant.body_forces(x, y, th, v, w, rp.mass, rp.half_track, world)
    for i in range(50):
        out = deriv(
            th[i],
            v[i],
            w[i],
            x[i],
            y[i],
            0.0,
            0.0,
            rp.mass,
            rp.inertia,
            rp.half_track,
            0.5 * rp.mass * 9.81,
            0.0,
            0.0,
            world.zones,
            world.surface0,
            world.bumps,
            float(world.env_p[ENV["friction_eps"]]),
        )
        assert out[3] == pytest.approx(-(bf.f_v[i] + bf.g_v[i]) / rp.mass, rel=1e-10, abs=1e-12)
        assert out[4] == pytest.approx(-(bf.f_w[i] + bf.g_w[i]) / rp.inertia, rel=1e-10, abs=1e-12)


def test_ablation_runs_every_variant(tmp_path: Path) -> None:
    from platoonlab.analysis import ablation

    world = _short(2.0)
    table = ablation.run_ablation(world)
    assert list(table["factor"].unique()) == [
        "baseline",
        "cross_adaptation",
        "switching",
        "boundary_layer",
        "control_period",
        "initial_gains",
        "reference",
    ]
    assert len(table) == 15 and table["rms_x"].notna().all()
    base = table.iloc[0]
    same = table[(table["factor"] == "cross_adaptation") & (table["value"] == "paper")].iloc[0]
    assert same["rms_x"] == base["rms_x"]  # the scenario's own setting reproduces the baseline
    out = ablation.write_ablation(table, tmp_path / "abl", {"scenario": "cut"})
    assert (out / "ablation.csv").is_file() and (out / "ablation.json").is_file()


# ---------------------------------------------------------------- tuning


def _poor_scenario() -> dict:
    d = builtin("paper").model_dump(mode="json")
    d["timing"].update(duration=3.0, steady_after=1.0)
    d["controllers"] = {
        "proposed": {
            "type": "proposed_asmc",
            "lambda_v": 0.05,
            "lambda_w": 0.02,
            "phi_v": 0.01,
            "phi_w": 0.005,
        }
    }
    return d


class _TwoWorkerSerial:
    """A serial executor that claims two workers, to exercise chunking and reassembly."""

    n_workers = 2

    def map(self, fn, items):  # noqa: ANN001, ANN201
        return [fn(x) for x in items]

    def close(self) -> None:
        pass


def test_tuning_beats_poor_start_and_resumes(tmp_path: Path) -> None:
    import tomllib

    from platoonlab.analysis import tune as tuning

    scen = _poor_scenario()
    weights = {"tracking": 1.0, "gap": 1.0, "effort": 0.01}
    start = validate(scen).controllers["proposed"].model_dump(mode="json")
    task = {"scenarios": [scen], "controller": "proposed", "weights": weights, "base_dir": None}
    start_value = tuning.evaluate_task({**task, "configs": [start]})[0]
    study = tmp_path / "study"
    res = tuning.tune(scen, "proposed", 6, folder=study, weights=weights, seed=3, executor=_TwoWorkerSerial())
    assert res.start_value == pytest.approx(start_value)
    assert res.best_value < start_value
    # The written snippet is a valid [controllers.proposed] table that scores the best value.
    snippet = tomllib.loads((study / "best.toml").read_text())
    cfg = snippet["controllers"]["proposed"]
    assert cfg["type"] == "proposed_asmc"
    assert tuning.evaluate_task({**task, "configs": [cfg]})[0] == pytest.approx(res.best_value)
    assert (study / "study.db").is_file() and (study / "objective.png").is_file()
    assert res.n_trials == 6
    again = tuning.tune(scen, "proposed", 3, folder=study, weights=weights, seed=3)
    assert again.n_trials == 9 and again.new_trials == 3
    assert again.best_value <= res.best_value


def test_evaluate_reassembles_chunks_in_order() -> None:
    from platoonlab.analysis import tune as tuning
    from platoonlab.analysis import tune_space

    scen = _poor_scenario()
    scen["timing"].update(duration=1.0, steady_after=0.5)
    base = validate(scen).controllers["proposed"].model_dump(mode="json")
    configs = [tune_space.with_params("proposed_asmc", base, {"lambda_v": lv}) for lv in (0.5, 1, 2, 4, 8)]
    task = {"scenarios": [scen], "controller": "proposed", "weights": {"tracking": 1, "gap": 1, "effort": 0}}
    serial = tuning.evaluate_task({**task, "configs": configs})
    assert tuning.evaluate(_TwoWorkerSerial(), task, configs) == pytest.approx(serial)
    assert len(set(serial)) == 5


def test_bad_param_strings_name_the_parameter() -> None:
    from platoonlab.analysis import tune_space

    msg = r"--param lambda_x: unknown parameter; accepted: phi_v,.*lambda_v"
    with pytest.raises(ScenarioError, match=msg):
        tune_space.build_space("proposed_asmc", {}, ["lambda_x=1:2"])
    with pytest.raises(ScenarioError, match=r"--param: expected NAME=LOW:HIGH\[:log\].*accepted"):
        tune_space.build_space("proposed_asmc", {}, ["lambda_v"])
    with pytest.raises(ScenarioError, match="--param lambda_v: needs finite LOW < HIGH"):
        tune_space.build_space("proposed_asmc", {}, ["lambda_v=3:1"])
    with pytest.raises(ScenarioError, match="--param lambda_v: a log range needs LOW > 0"):
        tune_space.build_space("proposed_asmc", {}, ["lambda_v=0:1:log"])
    with pytest.raises(ScenarioError, match="--param lambda_v: LOW and HIGH must be numbers"):
        tune_space.build_space("proposed_asmc", {}, ["lambda_v=a:b"])
    space = tune_space.build_space("standard_asmc", {}, ["alpha_v=1:2", "initial_gains.K_v=0.01:1:log"])
    assert space["alpha_v"] == (1.0, 2.0, False) and space["initial_gains.K_v"] == (0.01, 1.0, True)
    from platoonlab.analysis.variants import parse_weights

    with pytest.raises(ScenarioError, match="--weights: expected NAME=VALUE with NAME in tracking"):
        parse_weights("track=1")


def test_tune_cli_bad_param_exit_2(tmp_path: Path) -> None:
    args = ("tune", "paper-short", "-n", "1", "--param", "nope=1:2", "--study", str(tmp_path / "s"))
    assert cli_exit(*args) == 2


def test_variants_file_and_overrides(tmp_path: Path) -> None:
    from platoonlab.analysis.variants import apply_overrides, load_variants

    f = tmp_path / "v.toml"
    f.write_text(
        '[[variant]]\nname = "heavy"\n"platoon.robot.payload" = 0.5\n[[variant]]\narena.zones.2.mu = 0.2\n'
    )
    vs = load_variants(f)
    assert vs == [("heavy", {"platoon.robot.payload": 0.5}), ("variant2", {"arena.zones.2.mu": 0.2})]
    d = builtin("paper").model_dump(mode="json")
    out = apply_overrides(d, vs[1][1])
    assert out["arena"]["zones"][2]["mu"] == 0.2 and d["arena"]["zones"][2]["mu"] == 0.13
    with pytest.raises(ScenarioError, match="arena.zones.9.mu"):
        apply_overrides(d, {"arena.zones.9.mu": 1})


def test_tune_over_a_sweep_files_variants(tmp_path: Path) -> None:
    from platoonlab.analysis import tune as tuning
    from platoonlab.analysis.variants import sweep_variants

    sweep = tmp_path / "s.toml"
    sweep.write_text(
        'base = "paper-short"\ncontrollers = ["proposed"]\n[fixed]\n"timing.duration" = 2.0\n'
        '"timing.steady_after" = 1.0\n[factors."arena.zones.Q1.mu"]\nvalues = [0.1, 0.2]\n'
    )
    var = sweep_variants(sweep)
    assert [ov["arena.zones.Q1.mu"] for _, ov in var] == [0.1, 0.2]
    assert all(ov["timing.duration"] == 2.0 for _, ov in var)
    data = builtin("paper-short").model_dump(mode="json")
    res = tuning.tune(
        data,
        "proposed",
        2,
        folder=tmp_path / "study",
        variants=[ov for _, ov in var],
        params=["lambda_v=1:10"],
        batch=2,
    )
    assert res.n_trials >= 2 and res.best_value <= res.start_value
