"""Control-loop jitter: torques of t_k take effect at t_k + D·T_c + j_{k,r}·dt (docs/model.md §5.6)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import cli_exit, scenario_dict, straight_world, world_from

from platoonlab.engine import embedded
from platoonlab.engine.jitter import jitter_steps, period_jitter
from platoonlab.engine.packing import pack
from platoonlab.engine.stepping import StepBatch

#: 9 of the 10 physics steps of a 10 ms period at dt = 1 ms.
JITTER = 0.009


def _paper(duration: float = 1.0, **tables) -> dict:
    return scenario_dict("paper-short", timing__duration=duration, timing__steady_after=0.5) | tables


def _drawn(world, periods: int) -> np.ndarray:
    """j of every robot in periods 0 … periods − 1 on the embedded engine, (periods, R)."""
    eb = embedded.EmbeddedBatch([world], [world.controller(next(iter(world.scenario.controllers)))])
    rows = []
    for _ in range(periods):
        eb.advance(1)
        rows.append(eb.batch.loop.drawn[0].copy())
    return np.array(rows)


def test_jitter_zero_or_absent_changes_no_bit() -> None:
    plain = embedded.run(world_from(_paper()), "proposed")
    # 0.4 ms rounds to J = 0 whole steps: off, no loop bundle at all
    for table in ({"jitter": 0.0}, {"jitter": 0.0004, "seed": 7}):
        world = world_from(_paper(actuation=table))
        assert np.array_equal(embedded.run(world, "proposed").log, plain.log)
        assert pack([world], [world.controller("proposed")], log=False)[0].loop is None
    # with the loop bundle built for another feature, jitter 0 takes the same path as no table
    # (the delay's own checks are tests/test_loop_timing.py's)
    delayed = embedded.run(world_from(_paper(actuation={"delay": 1})), "proposed")
    assert np.array_equal(
        embedded.run(world_from(_paper(actuation={"delay": 1, "jitter": 0.0})), "proposed").log, delayed.log
    )


@pytest.mark.parametrize("plant", [{}, {"arena__friction_model": "stribeck"}], ids=["block", "point"])
def test_torques_switch_at_t_k_plus_j_dt_exactly(plant: dict) -> None:
    """Jittered periods of 10 steps are, bit for bit, 1 ms periods fed the hand-switched torques
    (on the block plant, and on the point-wise plant that a plant extension selects)."""
    n_sub, periods = 10, 30
    coarse = straight_world(duration=periods * 0.01, actuation={"jitter": JITTER, "seed": 3}, **plant)
    fine = straight_world(duration=periods * 0.01, timing__control_period=0.001, **plant)
    assert (StepBatch([coarse])._eb.features.plant is not None) == bool(plant)
    rng = np.random.default_rng(1)
    cmd = rng.uniform(-0.5, 0.5, size=(periods, 2))  # (τ_r, τ_l) per period, N·m, below the limit
    lp = pack([coarse], [coarse.controller("open")], log=False)[0].loop
    js = [jitter_steps(lp.jitter_seed[0], 9, 0, k) for k in range(periods)]
    assert 0 < len(set(js)) and max(js) > 0 and min(js) < 9
    a, b = StepBatch([coarse], scalar_math=True), StepBatch([fine], scalar_math=True)
    before = np.zeros(2)
    for k in range(periods):
        a.step(np.array([[cmd[k, 0]]]), np.array([[cmd[k, 1]]]), wheels=True)
        assert a.batch.loop.drawn[0, 0] == js[k]
        for i in range(n_sub):
            tq = before if i < js[k] else cmd[k]
            b.step(np.array([[tq[0]]]), np.array([[tq[1]]]), wheels=True)
        before = cmd[k]
        for name in ("x", "y", "theta", "v", "omega"):
            assert getattr(a.batch.state, name)[0, 0] == getattr(b.batch.state, name)[0, 0], (k, name)
    assert a.batch.state.theta[0, 0] != 0.0 and a.batch.state.x[0, 0] != 0.0


def test_constant_command_from_rest_is_a_start_late_by_j0_steps() -> None:
    """A robot at rest under a constant command travels, at t_k, what it travels in t_k − j_0·dt."""
    late = embedded.run(straight_world(duration=0.3, actuation={"jitter": JITTER, "seed": 11}), "open")
    lp = pack(
        [late_world := straight_world(duration=0.3, actuation={"jitter": JITTER, "seed": 11})],
        [late_world.controller("open")],
        log=False,
    )[0].loop
    j0 = jitter_steps(lp.jitter_seed[0], 9, 0, 0)
    assert j0 > 0
    fine = embedded.run(straight_world(duration=0.3, timing__control_period=0.001), "open")
    x_late, x_fine = late.channel("x")[0], fine.channel("x")[0]
    k = np.arange(1, x_late.shape[0])
    np.testing.assert_allclose(x_late[k] - x_late[0], x_fine[10 * k - j0] - x_fine[0], rtol=1e-12, atol=1e-15)
    assert np.all(x_late[k] < x_fine[10 * k])  # it lags the undelayed start


def test_draws_are_uniform_on_0_to_j() -> None:
    """Counts of j over 20 000 draws: chi-square with J = 9 degrees of freedom below its 0.1 % tail."""
    J, n = 9, 20_000
    seed = np.uint64(0xA0761D6478BD642F)
    counts = np.zeros(J + 1)
    for k in range(n // 4):
        for r in range(4):
            counts[jitter_steps(seed, J, r, k)] += 1
    expected = n / (J + 1)
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < 27.88, (chi2, counts)
    assert jitter_steps(seed, 0, 1, 5) == 0


def test_draws_do_not_depend_on_the_batch() -> None:
    """A world alone and in a batch of 3 (others with other seeds and jitters): the same run, bit for bit."""
    base = scenario_dict("paper-short", timing__duration=0.5, timing__steady_after=0.2)
    one = world_from(base | {"actuation": {"jitter": 0.005, "seed": 4}})
    others = [world_from(base | {"actuation": {"jitter": 0.002, "seed": 9}}), world_from(base)]
    alone = embedded.run_batch([one], [one.controller("standard")], log=True)[0]
    trio = [others[0], one, others[1]]
    batch = embedded.run_batch(trio, [w.controller("standard") for w in trio], log=True)
    assert alone.log is not None and np.array_equal(batch[1].log, alone.log)
    assert not np.array_equal(batch[0].log, alone.log)
    # and the j the plant used are those of the formula, per robot and period, after the delay
    delayed = world_from(base | {"actuation": {"jitter": 0.005, "seed": 4, "delay": 1}})
    got = _drawn(delayed, 12)
    lp = pack([delayed], [delayed.controller("standard")], log=False)[0].loop
    seed, n_r = lp.jitter_seed[0], got.shape[1]
    want = np.array(
        [[0 if p < 1 else jitter_steps(seed, 5, r, p - 1) for r in range(n_r)] for p in range(12)]
    )
    assert np.array_equal(got, want) and got.max() > 0
    assert period_jitter(lp, 0, 1, 5) == want[5, 1]


@pytest.mark.parametrize(("engine", "needs"), [("mujoco_engine", "mujoco"), ("dart_engine", "dartpy")])
def test_contact_engine_start_lags_with_the_same_draws(engine: str, needs: str, monkeypatch) -> None:
    """On MuJoCo and DART the same j per robot and period as the embedded engine; a start lags."""
    pytest.importorskip(needs)
    eng = pytest.importorskip(f"platoonlab.engine.{engine}")
    from platoonlab.engine import contact

    table = {"jitter": JITTER, "seed": 5}
    world = straight_world(duration=0.1, platoon__n_robots=2, platoon__start_s=1.0, actuation=table)
    seen = []

    def spy(lp, k, n_sub, wheels, step, mem) -> None:  # noqa: ANN001
        contact.split_period(lp, k, n_sub, wheels, step, mem)
        seen.append(lp.drawn[0].copy())

    from platoonlab.engine import contact_loop

    monkeypatch.setattr(contact_loop, "split_period", spy)
    late = eng.run(world, "open")
    monkeypatch.undo()
    plain = eng.run(straight_world(duration=0.1, platoon__n_robots=2, platoon__start_s=1.0), "open")
    ref = _drawn(world, len(seen))
    assert np.array_equal(np.array(seen), ref)
    assert np.all(ref[0] > 0) and len(set(ref[:, 0]) | set(ref[:, 1])) > 2  # splits at several distinct j
    x_late, x_plain = late.channel("x"), plain.channel("x")
    assert np.all(x_late[:, 1] < x_plain[:, 1])  # both robots start late
    assert not np.array_equal(late.log, plain.log)


@pytest.mark.parametrize("value", [-1, 0.01, "'fast'"])
def test_bad_jitter_names_the_field_and_exits_2(value, tmp_path, capsys) -> None:  # noqa: ANN001
    from platoonlab.scenario import to_toml, validate

    path = tmp_path / "bad.toml"
    path.write_text(to_toml(validate(_paper())) + f"\n[actuation]\njitter = {value}\n", encoding="utf-8")
    out = tmp_path / "out"
    assert cli_exit("run", str(path), "--out", str(out), "--no-figures") == 2
    err = capsys.readouterr().err.strip()
    assert "actuation.jitter" in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_jitter_bound_is_whole_steps_below_the_period() -> None:
    """9 ms (J = 9 of 10 steps) is accepted, 9.6 ms (rounds to 10 steps, a whole period) is not."""
    from platoonlab.errors import ScenarioError
    from platoonlab.scenario import validate

    assert validate(_paper(actuation={"jitter": 0.009})).actuation.jitter_steps(0.001) == 9
    with pytest.raises(ScenarioError, match=r"actuation\.jitter: .*at most 0\.009 s.*got 0\.0096 s"):
        validate(_paper(actuation={"jitter": 0.0096}))
