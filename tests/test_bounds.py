"""The bound check with a-priori constants: derivation, independence from the run, verdicts."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_exit

from platoonlab.analysis import apriori, bounds, bounds_report, lyapunov
from platoonlab.cli.common import EXIT_BOUNDS_VIOLATED
from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.pipeline import run_experiment, write_outputs
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.uncertainty import UncertaintySet


def _world(duration: float | None = None, **changes: object):
    """``paper`` (in whatever reference mode it has now) with dotted changes."""
    d = builtin("paper").model_dump(mode="json")
    if duration is not None:
        d["timing"]["duration"] = duration
        d["timing"]["steady_after"] = min(5.0, duration / 2)
    for dotted, value in changes.items():
        node = d
        *parents, leaf = dotted.split("__")
        for p in parents:
            node = node[int(p)] if p.isdigit() else node.setdefault(p, {})
        node[leaf] = value
    return compile_scenario(validate(d))


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run") / "paper"
    write_outputs(run_experiment(compile_scenario(builtin("paper"))), out, figures=False)
    return out


@pytest.fixture(scope="module")
def mu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # μ = 0.3 in Q3 while the declared set says μ ≤ 0.13; 12 s: the leader enters Q3 at ~9.3 s.
    out = tmp_path_factory.mktemp("run") / "mu03"
    write_outputs(run_experiment(_world(12.0, arena__zones__2__mu=0.3)), out, figures=False)
    return out


# ---------------------------------------------------------------- the derivation


def _random_states(
    n: int, u: UncertaintySet, ps: apriori.PathStats, sigma: tuple[float, float], rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """States that satisfy every hypothesis of the declared set, drawn uniformly (and at corners)."""

    def draw(lo: float, hi: float) -> np.ndarray:
        x = rng.uniform(lo, hi, n)
        corner = rng.random(n) < 0.3
        return np.where(corner, rng.choice([lo, hi], n), x)

    return {
        "e1": draw(-u.e1, u.e1),
        "e2": draw(-u.e2, u.e2),
        "e3": draw(-u.e3, u.e3),
        "e_v": draw(-5.0, 5.0),
        "e_w": draw(-5.0, 5.0),
        "kap": draw(-ps.kappa_max, ps.kappa_max),
        "dkap": draw(-ps.dkappa_max, ps.dkappa_max),
        "sigma": draw(*sigma),
        "mu_r": draw(*u.mu),
        "mu_l": draw(*u.mu),
        "c_r": draw(*u.c),
        "c_l": draw(*u.c),
        "m": draw(u.mass[0] + u.payload[0], u.mass[1] + u.payload[1]),
        "J": draw(*u.inertia),
        "L": draw(*u.half_track),
        "grad_r": draw(0, math.tan(math.radians(u.slope_deg))),
        "grad_l": draw(0, math.tan(math.radians(u.slope_deg))),
        "sgn_r": draw(-1, 1),
        "sgn_l": draw(-1, 1),
        "d_v": draw(-u.force_disturbance, u.force_disturbance),
        "d_w": draw(-u.torque_disturbance, u.torque_disturbance),
    }


@pytest.mark.parametrize("position", [False, True])
def test_a_priori_bound_dominates_every_state_of_the_set(position: bool) -> None:
    """|ε| from the plant's equations at any state in the set is below the a-priori bound.

    v̇_c and ω̇_c are the chain rule of the kinematic law along the error dynamics with
    the reference moving at σ along the path; ξ = |e| (the integral 0) is the tight case.
    """
    u = UncertaintySet(force_disturbance=0.2, torque_disturbance=0.05, c=(0.2, 0.45))
    ps = apriori.PathStats(speed=2.0, kappa_max=0.2121, dkappa_max=0.015, accel_max=0.0)
    k1, k2, k3, g, pv, pw = 5.0, 3.0, 2.0, 9.81, 0.5, 0.1
    pre = apriori.constants(
        u, ps, k1=k1, k2=k2, k3=k3, phi_v=pv, phi_w=pw, gravity=g, follows_position=position
    )
    sig = pre.commands.sigma
    s = _random_states(200_000, u, ps, (-sig, sig) if position else (2.0, 2.0), np.random.default_rng(3))
    vd = ps.speed
    e1, e2, e3, kap, sigma = s["e1"], s["e2"], s["e3"], s["kap"], s["sigma"]
    vc = vd * np.cos(e3) + k1 * e1
    wc = vd * kap + k2 * vd * e2 + k3 * vd * np.sin(e3)
    v, w = vc + s["e_v"], wc + s["e_w"]
    de1 = -v + w * e2 + sigma * np.cos(e3)
    de2 = -w * e1 + sigma * np.sin(e3)
    de3 = sigma * kap - w
    dvc = -vd * np.sin(e3) * de3 + k1 * de1
    dwc = vd * s["dkap"] * sigma + k2 * vd * de2 + k3 * vd * np.cos(e3) * de3
    L, m, J = s["L"], s["m"], s["J"]
    vr, vl = v + w * L, v - w * L
    inv_r, inv_l = 1 / np.sqrt(1 + s["grad_r"] ** 2), 1 / np.sqrt(1 + s["grad_l"] ** 2)
    fr = s["mu_r"] * 0.5 * m * g * inv_r * s["sgn_r"] + s["c_r"] * vr
    fl = s["mu_l"] * 0.5 * m * g * inv_l * s["sgn_l"] + s["c_l"] * vl
    gr = 0.5 * m * g * s["grad_r"] * inv_r * np.sign(s["sgn_r"])
    gl = -0.5 * m * g * s["grad_l"] * inv_l
    eps_v, eps_w = apriori.uncertainty(
        mass=m,
        inertia=J,
        phi_v=pv,
        phi_w=pw,
        dvc=dvc,
        dwc=dwc,
        e_v=s["e_v"],
        e_w=s["e_w"],
        f_v=fr + fl,
        f_w=(fr - fl) * L,
        g_v=gr + gl,
        g_w=(gr - gl) * L,
        d_v=s["d_v"],
        d_w=s["d_w"],
    )
    bv, bw = apriori.bound_structure(pre.K, np.abs(s["e_v"]), np.abs(s["e_w"]))
    rv, rw = np.abs(eps_v) / bv, np.abs(eps_w) / bw
    assert rv.max() <= 1.0 and rw.max() <= 1.0
    # Not vacuous: corners of the set reach 0.77–0.86 of each bound.
    assert rv.max() > 0.7 and rw.max() > 0.7


def test_constants_by_hand_on_a_straight_path() -> None:
    """κ = 0, dκ/ds = 0, leader: each K* from docs/bounds.md §4 written out by hand."""
    u = UncertaintySet(
        mu=(0.1, 0.2),
        c=(0.3, 0.5),
        mass=(1.0, 2.0),
        payload=(0.0, 0.5),
        inertia=(0.01, 0.03),
        half_track=(0.1, 0.15),
        slope_deg=5.0,
        e1=0.4,
        e2=0.2,
        e3=0.3,
        force_disturbance=0.7,
        torque_disturbance=0.1,
    )
    ps = apriori.PathStats(speed=1.5, kappa_max=0.0, dkappa_max=0.0, accel_max=0.0)
    k1, k2, k3, g = 4.0, 3.0, 2.0, 9.81
    pre = apriori.constants(
        u, ps, k1=k1, k2=k2, k3=k3, phi_v=0.5, phi_w=0.1, gravity=g, follows_position=False
    )
    m, J, L, vd, s3 = 2.5, 0.03, 0.15, 1.5, math.sin(0.3)
    vc, wc = vd + k1 * 0.4, k2 * vd * 0.2 + k3 * vd * s3
    e3dot = k2 * vd * 0.2 + k3 * vd * s3
    a_v = vd * s3 * e3dot + k1 * (k1 * 0.4 + wc * 0.2)
    a_w = k2 * vd * (wc * 0.4 + vd * s3) + k3 * vd * e3dot
    sl = math.sin(math.radians(5.0))
    K = pre.K
    assert K["K_v0"] == pytest.approx(0.7 + m * a_v + 0.2 * m * g + m * g * sl + 2 * 0.5 * vc + L * 0.2 * wc)
    assert K["K_v1"] == pytest.approx(m * (0.5 + k1) + 2 * 0.5)
    assert K["K_w2"] == pytest.approx(m * (vd * s3 + k1 * 0.2) + L * 0.2)
    assert K["K_w0"] == pytest.approx(
        0.1 + J * a_w + L * m * g * (0.2 + sl) + L * 0.2 * vc + 2 * L * L * 0.5 * wc
    )
    assert K["K_w1"] == pytest.approx(J * (0.1 + k2 * vd * 0.4 + k3 * vd) + 2 * L * L * 0.5)
    assert K["K_v2"] == pytest.approx(L * 0.2)
    for name, parts in pre.terms.items():
        assert sum(parts.values()) == pytest.approx(K[name])


def test_constants_do_not_depend_on_the_run() -> None:
    world = _world(3.0)
    before = [p.K for p in bounds.apriori_constants(world, "proposed")]
    res = embedded.run(world, "proposed")
    t, series = bounds.series_from_result(res)
    check = bounds.analyse(world, "proposed", t, series)
    # A different run: every logged signal scaled and shifted.
    other = {k: 1.7 * v + 0.01 for k, v in series.items()}
    check2 = bounds.analyse(world, "proposed", t, other)
    for r in range(world.n_robots):
        assert check.robots[r].apriori.K == before[r] == check2.robots[r].apriori.K
        assert check.robots[r].beta == check2.robots[r].beta
    assert check.robots[0].channels["force"].ratio != check2.robots[0].channels["force"].ratio
    # The declared set does move them: +0.1 on μ_max adds 0.1·m̄·g to K*_v0, L·0.1·m̄·g to K*_w0.
    hi = _world(3.0, uncertainty={"mu": [0.10, 0.23]})
    after = bounds.apriori_constants(hi, "proposed")[0].K
    assert after["K_v0"] - before[0]["K_v0"] == pytest.approx(0.1 * 1.64 * 9.81)
    assert after["K_w0"] - before[0]["K_w0"] == pytest.approx(0.1435 * 0.1 * 1.64 * 9.81)


def test_follower_reference_speed_bound_only_in_position_mode() -> None:
    u, ps = UncertaintySet(), apriori.PathStats(2.0, 0.2121, 0.015, 0.0)
    lead = apriori.command_bounds(u, ps, 5.0, 3.0, 2.0, follows_position=False)
    foll = apriori.command_bounds(u, ps, 5.0, 3.0, 2.0, follows_position=True)
    assert (lead.sigma, lead.dsigma) == (2.0, 0.0)
    d = math.hypot(u.e1, u.e2)
    assert foll.sigma == pytest.approx((2.0 + 5.0 * u.e1 + u.e_v) / (1 - 0.2121 * d))
    with pytest.raises(ScenarioError, match=r"uncertainty\.e1"):
        apriori.command_bounds(UncertaintySet(e1=6.0), ps, 5.0, 3.0, 2.0, follows_position=True)


def test_ultimate_bound_valid_and_as_printed() -> None:
    cfg = builtin("paper").controllers["proposed"]
    K = dict.fromkeys(apriori.K_NAMES, 1.0)
    beta, rho, kappa = lyapunov.ultimate_bound(K, cfg, 1.64, 0.024)
    # Valid ϱ: min(2Λ_v/m, α_v·) = 2.5 and min(2Λ_ω/J, α_ω·) = 1.5.
    assert rho == pytest.approx(1.5) and kappa == pytest.approx(0.75)
    alphas = sum(getattr(cfg, lyapunov.ALPHA_OF[k]) for k in apriori.K_NAMES)
    assert beta == pytest.approx(alphas / 1.5)
    _, rho_p, _ = lyapunov.ultimate_bound(K, cfg, 1.64, 0.024, as_printed=True)
    assert rho_p == pytest.approx(min(1.5 / 0.5, 2.5 / 0.82))


# ---------------------------------------------------------------- verdicts on runs


def test_bounds_hold_on_paper(paper_dir: Path) -> None:
    world, res = bounds.check_run(paper_dir)
    assert {c.controller for c in res} == {"standard", "proposed"}
    for cc in res:
        assert cc.holds, [f.line() for r in cc.robots for f in r.findings] + [f.line() for f in cc.findings]
        for rc in cc.robots:
            assert all(h.holds for h in rc.hypotheses)
            slope = next(h for h in rc.hypotheses if h.name == "slope_deg")
            assert slope.observed[1] > 9.0  # the bumps' flanks were met
            mu = next(h for h in rc.hypotheses if h.name == "mu")
            assert mu.observed == (0.10, 0.13)  # both surfaces were met
            for ch in rc.channels.values():
                assert 0.05 < ch.ratio < 1.0  # inside, and not vacuous
    prop = next(c for c in res if c.controller == "proposed")
    for rc in prop.robots:
        assert rc.V is not None and np.all(rc.V <= max(rc.V[0], rc.beta))
        assert rc.dissipation_slack > 0
        # With the paper's printed ϱ the dissipation step fails at every sample.
        assert rc.printed["dissipation_fails"] == 1.0
    out = bounds_report.write_bounds(paper_dir, world, res, plots=True)
    doc = json.loads((out / "bounds.json").read_text())
    assert doc["holds"] and not doc["uncertainty_declared"]
    assert doc["controllers"]["proposed"]["verdict"] == "hold"
    assert (out / "proposed_gains.png").is_file() and (out / "proposed_lyapunov.png").is_file()
    assert cli_exit("check-bounds", str(paper_dir), "--no-plots") == 0


def test_bounds_fail_outside_the_declared_friction(mu_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, res = bounds.check_run(mu_dir)
    for cc in res:
        assert not cc.holds
        f = cc.first_violation()
        assert f is not None and f.hypothesis == "uncertainty.mu" and f.robot == "robot1"
        assert f.channels == ("force", "torque") and 9.0 < f.t < 10.0
        assert f"t = {f.t:.2f} s" in f.line() and "0.3" in f.line()
        mu = next(h for h in cc.robots[0].hypotheses if h.name == "mu")
        assert mu.observed[1] == pytest.approx(0.3) and mu.t_first == f.t
    capsys.readouterr()
    rc = cli_exit("check-bounds", str(mu_dir), "--no-plots")
    err = capsys.readouterr().err
    assert rc == EXIT_BOUNDS_VIOLATED and rc not in (0, 1, 2, 3)
    assert "robot1" in err and "force and torque channels" in err and "uncertainty.mu" in err


def test_bounds_fail_with_an_undeclared_payload(tmp_path: Path) -> None:
    world = _world(3.0, platoon__robot__payload=0.5, platoon__reference="predecessor_target")
    res = embedded.run(world, "standard")
    t, series = bounds.series_from_result(res)
    cc = bounds.analyse(world, "standard", t, series)
    f = cc.first_violation()
    assert f is not None and f.hypothesis == "uncertainty.payload" and f.t == 0.0
    # Declaring the payload makes the same run pass. (In predecessor_position mode the loaded
    # robot 3 also leaves the assumed posture-error set, |e_v| 4.02 m/s at 2.37 s and |e2|
    # 0.30 m at 2.76 s, so this run is predecessor_target: one hypothesis at a time.)
    ok = _world(
        3.0,
        platoon__robot__payload=0.5,
        uncertainty={"payload": [0.0, 0.5]},
        platoon__reference="predecessor_target",
    )
    assert bounds.analyse(ok, "standard", t, series).holds


def test_bound_itself_can_fail() -> None:
    """With the hypotheses met, a too-small constant makes |ε| > bound: the finding names it."""
    world = _world(2.0)
    res = embedded.run(world, "proposed")
    t, series = bounds.series_from_result(res)
    cc = bounds.analyse(world, "proposed", t, series)
    rc = cc.robots[0]
    small = {k: 0.1 * v for k, v in rc.apriori.K.items()}
    bv, _ = apriori.bound_structure(small, np.abs(series["e_v"][0]), np.abs(series["e_omega"][0]))
    assert np.max(np.abs(rc.channels["force"].eps) / bv) > 1.0
    orig = bounds.apriori_constants
    try:
        bounds.apriori_constants = lambda w, c: [replace(p, K=small) for p in orig(w, c)]  # type: ignore[assignment]
        bad = bounds.analyse(world, "proposed", t, series)
    finally:
        bounds.apriori_constants = orig  # type: ignore[assignment]
    f = bad.first_violation()
    assert f is not None and f.hypothesis.startswith("bound") and f.channels in (("force",), ("torque",))


def test_scenario_features_outside_the_class() -> None:
    world = _world(2.0, sensing={"position": 0.01}, arena__friction_model="stribeck")
    names = {f.hypothesis for f in bounds.class_findings(world)}
    assert {"sensing", "arena.friction_model"} <= names
    assert bounds.class_findings(_world(2.0)) == []


def test_bad_inputs_name_the_field(tmp_path: Path, paper_dir: Path) -> None:
    with pytest.raises(ScenarioError, match="RUN_DIR"):
        bounds.check_run(tmp_path / "nothing")
    with pytest.raises(ScenarioError, match="^controller: 'nope'") as exc:
        bounds.check_run(paper_dir, ["nope"])
    assert "--" not in str(exc.value)  # library errors name no CLI flag
    assert cli_exit("check-bounds", str(paper_dir), "-c", "nope") == 2
    d = builtin("paper").model_dump(mode="json")
    for bad, field in (
        ({"mu": [0.2, 0.1]}, "uncertainty.mu"),
        ({"e1": -1}, "uncertainty.e1"),
        ({"mass": 1.6}, "uncertainty.mass"),
        ({"nope": 1}, "uncertainty.nope"),
    ):
        d["uncertainty"] = bad
        with pytest.raises(ScenarioError, match=field.replace(".", r"\.")) as exc:
            validate(d)
        assert "\n" not in str(exc.value)


def test_lyapunov_from_logged_states_by_hand() -> None:
    world = _world(3.0)
    res = embedded.run(world, "proposed")
    t, series = bounds.series_from_result(res)
    rc = bounds.analyse(world, "proposed", t, series).robots[1]
    rp, K = world.robots[1], rc.apriori.K
    for k in (0, 137):
        g = {n: res.channel(n)[1, k] for n in apriori.K_NAMES}
        sv, sw = res.channel("s_v")[1, k], res.channel("s_w")[1, k]
        hand = 0.5 * (rp.mass * sv**2 + rp.inertia * sw**2 + sum((g[n] - K[n]) ** 2 for n in apriori.K_NAMES))
        assert rc.V[k] == pytest.approx(hand, rel=1e-12)
    # Alignment: the logged ρ_v is K̂(t_k)·(1, |ξ_v|, |ξ_ω|) with the logged states.
    xi_v = np.hypot(res.channel("e_v")[1], res.channel("int_ev")[1])
    xi_w = np.hypot(res.channel("e_omega")[1], res.channel("int_ew")[1])
    rho_v = rc.gains["K_v0"] + rc.gains["K_v1"] * xi_v + rc.gains["K_w2"] * xi_w
    np.testing.assert_allclose(rho_v, res.channel("rho_v")[1], rtol=1e-12, atol=1e-14)
