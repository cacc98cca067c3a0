"""Ensembles, intervals, claims and the sensitivity probe (docs/model.md §12)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import stats as sps

from platoonlab.ensemble import claims as cl
from platoonlab.ensemble.replicas import replica, replicas, twins
from platoonlab.ensemble.run import Outcome
from platoonlab.ensemble.sensitivity import probe
from platoonlab.ensemble.stats import FAILS, HOLDS, INCONCLUSIVE, NO_DATA, SINGLE_HOLDS, mean_ci, verdict
from platoonlab.ensemble.study import grippy_zone
from platoonlab.errors import ScenarioError
from platoonlab.model.terrain import zone_index
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.ensemble import EnsembleConfig


def _short(name: str = "paper-short", duration: float = 3.0, **ensemble: object):  # noqa: ANN202
    data = builtin(name).model_dump(mode="json")
    data["timing"].update(duration=duration, steady_after=min(1.0, duration / 2))
    if ensemble:
        data["ensemble"] = ensemble
    return compile_scenario(validate(data))


# --- intervals ------------------------------------------------------------------------


def test_t_interval_of_four_values_matches_the_textbook() -> None:
    # mean 2.5, s = 1.290994, t_{0.975, 3} = 3.182446 (tables): half-width 2.054260
    iv = mean_ci([1.0, 2.0, 3.0, 4.0], 0.95)
    assert iv.mean == pytest.approx(2.5, abs=1e-15)
    assert iv.sd == pytest.approx(1.2909944487358056, rel=1e-12)
    assert iv.half_width == pytest.approx(3.182446305284263 * 1.2909944487358056 / 2, rel=1e-9)
    assert (iv.low, iv.high, iv.n) == (pytest.approx(0.44574, abs=1e-5), pytest.approx(4.55426, abs=1e-5), 4)


def test_t_interval_covers_a_known_mean_as_often_as_it_says() -> None:
    rng = np.random.default_rng(7)
    draws = rng.normal(3.0, 2.0, size=(4000, 10))
    covered = [(lambda iv: iv.low <= 3.0 <= iv.high)(mean_ci(row, 0.95)) for row in draws]
    # 4000 trials: the coverage's standard error is 0.0034; a z-interval (1.96 s/√n)
    # would cover about 0.92 with n = 10, so this also checks that t is used.
    assert abs(np.mean(covered) - 0.95) < 0.012
    iv = mean_ci(rng.normal(3.0, 2.0, 400))
    assert iv.low < 3.0 < iv.high and iv.half_width < 0.25


def test_interval_leaves_out_nan_and_has_none_for_one_value() -> None:
    iv = mean_ci([1.0, math.nan, 3.0])
    assert iv.n == 2 and iv.mean == 2.0
    one = mean_ci([5.0])
    assert one.n == 1 and one.mean == 5.0 and math.isnan(one.low)
    assert verdict(one) == SINGLE_HOLDS.replace("holds", "does not hold")
    assert verdict(mean_ci([-5.0])) == SINGLE_HOLDS
    assert verdict(mean_ci([])) == NO_DATA


# --- claims -----------------------------------------------------------------------------


def _summary(rms: float, gap: float, chat: float = 1.0) -> dict:
    robots = [
        {
            "name": f"robot{i}",
            "rms_x": rms * (1 + 0.1 * i),
            "rms_y": rms,
            "rms_x_steady": rms / 2,
            "rms_y_steady": rms / 2,
            "chattering": chat,
        }
        for i in range(3)
    ]
    pairs = [
        {
            "name": f"p{i}",
            "rms_gap": gap * (1 + i),
            "rms_gap_steady": gap,
            "rms_gap_euclid": gap,
            "rms_gap_euclid_steady": gap,
        }
        for i in range(2)
    ]
    zone = {"robots": [{"n": 10, "rms_x": rms, "rms_y": rms} for _ in range(3)], "pairs": []}
    return {"robots": robots, "pairs": pairs, "zones": {"Q3": zone}, "bumps": {}}


def _outcomes(advantage: float, n: int = 12, seed: int = 0, diverged: tuple[int, ...] = ()) -> tuple:
    rng = np.random.default_rng(seed)
    base = 0.05 + 0.01 * rng.random(n)
    noise = 0.002 * rng.standard_normal(n)
    ok, bad = {"status": "completed"}, {"status": "diverged"}
    std = [Outcome(_summary(b, b), ok) for b in base]
    prop = [
        Outcome(_summary(b + e - advantage, b + e - advantage), bad if i in diverged else ok)
        for i, (b, e) in enumerate(zip(base, noise, strict=True))
    ]
    return prop, std


@pytest.mark.parametrize(("advantage", "expected"), [(0.01, HOLDS), (-0.01, FAILS), (0.0, INCONCLUSIVE)])
def test_verdict_follows_an_injected_advantage(advantage: float, expected: str) -> None:
    prop, std = _outcomes(advantage)
    claim = cl.paper_claims(std[0].summary, "Q3")[0]
    assert (claim.key, claim.window) == ("tracking", "whole")
    got = cl.evaluate(claim, prop, std)
    assert got["verdict"] == expected
    assert got["n"] == 12


def test_claim_metric_and_difference_recomputed_by_hand() -> None:
    prop, std = _outcomes(0.01)
    claim = next(c for c in cl.paper_claims(std[0].summary, "Q3") if (c.key, c.window) == ("gap", "whole"))
    got = cl.evaluate(claim, prop, std)

    def platoon_gap(s: dict) -> float:  # √(mean over pairs of rms_gap²)
        return math.sqrt(sum(p["rms_gap"] ** 2 for p in s["pairs"]) / len(s["pairs"]))

    d = np.array([platoon_gap(p.summary) - platoon_gap(s.summary) for p, s in zip(prop, std, strict=True)])
    half = sps.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / math.sqrt(d.size)
    assert got["difference"]["mean"] == pytest.approx(d.mean(), rel=1e-12)
    assert got["difference"]["half_width"] == pytest.approx(half, rel=1e-9)
    ratio = np.mean([platoon_gap(p.summary) for p in prop]) / np.mean([platoon_gap(s.summary) for s in std])
    assert got["ratio"] == pytest.approx(ratio, rel=1e-12)


def test_a_replica_only_the_proposed_law_lost_makes_the_claim_fail() -> None:
    prop, std = _outcomes(0.01, diverged=(3,))
    got = cl.evaluate(cl.paper_claims(std[0].summary, "Q3")[0], prop, std)
    assert got["verdict"] == FAILS and got["proposed_diverged"] == 1 and got["n"] == 11
    assert "diverged in 1 of 12" in got["note"]


def test_claims_cover_the_zone_and_leave_out_bumps_without_any() -> None:
    keys = [(c.key, c.window) for c in cl.paper_claims(_summary(0.1, 0.1), "Q3")]
    assert ("Q3", "whole") in keys and ("growth", "steady") in keys
    assert not any(k == "bumps" for k, _ in keys)
    assert grippy_zone(_short()) == "Q3"


# --- replicas and twins ----------------------------------------------------------------


def test_replicas_move_every_start_by_the_declared_size_and_nothing_else() -> None:
    w = _short()
    cfg = EnsembleConfig(size=5, seed=3, start_offset=0.004, friction_jitter=0.2)
    reps = replicas(w, cfg)
    assert reps[0] is w
    for i, r in enumerate(reps[1:], 1):
        moved = np.hypot(*(r.state0[:, :2] - w.state0[:, :2]).T)
        np.testing.assert_allclose(moved, 0.004, rtol=1e-9)
        assert np.all(np.abs(r.zones[:, 4] / w.zones[:, 4] - 1) <= 0.2)
        assert r.scenario.seed == w.scenario.seed + i
        np.testing.assert_array_equal(r.robot_p, w.robot_p)
    # replica 3 is the same in an ensemble of another size
    np.testing.assert_array_equal(replica(w, cfg.model_copy(update={"size": 40}), 3).state0, reps[3].state0)
    assert len({tuple(r.zones[:, 4]) for r in reps}) == 5


def test_twins_keep_the_paper_leader_on_its_surface() -> None:
    w = _short()
    for twin in twins(w, 1e-9, 2):
        moved = np.hypot(*(twin.state0[:, :2] - w.state0[:, :2]).T)
        np.testing.assert_allclose(moved, 1e-9, rtol=1e-6)
        for (x, y), (x0, y0) in zip(twin.state0[:, :2], w.state0[:, :2], strict=True):
            assert zone_index(x, y, w.zones) == zone_index(x0, y0, w.zones)


# --- the probe and the experiment --------------------------------------------------------


def test_probe_finds_the_embedded_paper_loop_well_conditioned() -> None:
    from platoonlab.engine.outcome import run_keeping_divergence

    w = _short()
    ctrl = w.controller("proposed")
    res, err = run_keeping_divergence(w, ctrl)
    p = probe(w, ctrl, res, None, EnsembleConfig())
    assert err is None and not p.sensitive
    assert p.max_relative_change < 1e-6
    assert all(d[0] == pytest.approx(1.0, rel=1e-6) for d in p.separation)
    # the same probe with a threshold below what δ moves flags it: the flag can fail
    assert probe(w, ctrl, res, None, EnsembleConfig(sensitivity_threshold=0.0)).sensitive


def test_experiment_with_an_ensemble_writes_intervals_and_opens_with_the_verdict(tmp_path) -> None:  # noqa: ANN001
    from platoonlab.pipeline import run_experiment, write_outputs

    exp = run_experiment(_short(duration=2.0), ensemble=4)
    out = write_outputs(exp, tmp_path / "run")
    m = json.loads((out / "metrics.json").read_text())
    assert m["ensemble"]["size"] == 4 and m["ensemble"]["runs"]["proposed"]["replicas"] == 4
    assert {c["n"] for c in m["claims"]} <= {0, 4}
    assert set(m["sensitivity"]) == {"standard", "proposed"}
    values = exp.tables["ensemble_values"]
    row = values[
        (values["row"] == "robot1")
        & (values["quantity"] == "x")
        & (values["window"] == "whole")
        & (values["controller"] == "standard")
    ].iloc[0]
    # recomputed from the four replicas' own summaries
    own = [o.summary["robots"][0]["rms_x"] for o in exp.answer.outcomes["standard"]]
    assert row["mean"] == pytest.approx(np.mean(own), rel=1e-12) and row["n"] == 4
    assert row["low"] < row["mean"] < row["high"]
    html = (out / "report.html").read_text()
    assert html.index("<h2>Verdict</h2>") < html.index("<h2>Tables</h2>")
    assert (out / "claims.csv").exists() and (out / "ensemble_values.csv").exists()
    assert (out / "figures" / "sensitivity.png").exists()
    import pandas as pd

    spread = pd.read_csv(out / "sensitivity.csv")
    worst = spread.loc[spread["controller"] == "proposed", "relative_change"].max()
    assert worst == pytest.approx(m["sensitivity"]["proposed"]["max_relative_change"], rel=1e-12)
    assert len(spread) == 2 * 2 * (6 + 2 * 2)  # 2 laws × 2 windows × (3 robots × x, y + 2 pairs × 2 gaps)


def test_bad_ensemble_fields_name_the_field() -> None:
    data = builtin("paper-short").model_dump(mode="json")
    for field, value in (("size", 0), ("start_offset", -1.0), ("confidence", 1.0), ("friction_jitter", 2.0)):
        with pytest.raises(ScenarioError, match=f"ensemble.{field}"):
            validate({**data, "ensemble": {field: value}})


def test_cli_ensemble_option_rejects_zero(tmp_path) -> None:  # noqa: ANN001
    from typer.testing import CliRunner

    from platoonlab.cli import app

    res = CliRunner().invoke(app, ["run", "paper-short", "--ensemble", "0", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "--ensemble" in res.output
    assert not (tmp_path / "x").exists()


def test_replica_runs_are_the_worlds_own_runs() -> None:
    from platoonlab.engine import embedded
    from platoonlab.ensemble.run import run_replicas

    w = _short(duration=1.0)
    reps = replicas(w, EnsembleConfig(size=3))[1:]
    got = run_replicas(reps, w.controller("standard"))
    alone = embedded.run_batch([dataclasses.replace(reps[1])], [w.controller("standard")])[0]
    from platoonlab.metrics import summarize

    assert got[1].summary["robots"][2]["rms_y"] == pytest.approx(
        summarize(alone)["robots"][2]["rms_y"], rel=1e-9
    )


def test_verdict_summary_groups_the_claims_by_verdict() -> None:
    from platoonlab.report.verdict import claims_frame, verdict_summary

    prop, std = _outcomes(0.01)
    claims = [cl.evaluate(c, prop, std) for c in cl.paper_claims(std[0].summary, "Q3")]
    text = verdict_summary(claims)
    assert text.startswith("Verdict over 12 replicas: holds — tracking (whole run), gap (whole run)")
    # both laws' pairs grow 2× by construction, and they chatter alike: nothing to tell apart
    assert text.endswith("inconclusive — growth (whole run), growth (steady state), chattering (whole run).")
    frame = claims_frame(claims)
    assert list(frame["verdict"]) == [c["verdict"] for c in claims]
    assert frame.loc[0, "difference mean"] == pytest.approx(claims[0]["difference"]["mean"])


def test_a_nominal_run_that_completes_where_replicas_diverge_is_called_fragile() -> None:
    from platoonlab.report.verdict import answer_lines

    ens = {
        "size": 16,
        "seed": 0,
        "start_offset": 0.005,
        "confidence": 0.95,
        "method": "t",
        "runs": {
            "proposed": {"replicas": 16, "diverged": 13, "nominal_diverged": False},
            "standard": {"replicas": 16, "diverged": 2, "nominal_diverged": True},
        },
    }
    lines = answer_lines({"ensemble": ens})
    # a single run of laws that are not the paper's pair has no claims, so no word on their CI
    assert answer_lines({"ensemble": {"size": 1}, "claims": []}) == []
    fragile = [ln for ln in lines if ln.startswith("FRAGILE")]
    assert fragile == [
        "FRAGILE: proposed's nominal run completed, but 13 of 16 replicas diverged: "
        "the single "
        "run's completion is not what the scenario does."
    ]
