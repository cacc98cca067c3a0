"""The Gymnasium environments: API conformance, spaces, actions, episodes, info, seeded resets."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from conftest import scenario_dict  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import platoonlab.gym as pg  # noqa: E402


def _episode(env, policy) -> tuple[float, int, bool, dict]:  # noqa: ANN001
    obs, _ = env.reset(seed=1)
    total, n = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        assert env.observation_space.contains(obs)
        total += r
        n += 1
        if term or trunc:
            return total, n, term, info


def test_check_env_single_and_all_robots() -> None:
    for robot, kw in ((2, {"residual": "standard"}), (None, {})):
        env = gym.make(pg.ENV_ID, robot=robot, render_mode="rgb_array", **kw)
        check_env(env.unwrapped)  # the render check included
        n = pg.env.N_FEATURES
        shape = (n,) if robot is not None else (3, n)
        assert env.observation_space.shape == shape and env.action_space.shape == shape[:-1] + (2,)


def test_observations_are_bounded_named_and_invertible() -> None:
    env = pg.PlatoonEnv(robot=2, residual="standard")
    space = env.observation_space
    assert np.all(space.low == -1.0) and np.all(space.high == 1.0)
    names, units = env.observation_names, env.observation_units
    assert len(names) == len(units) == pg.env.N_FEATURES == space.shape[0]
    assert names[:2] == ("e_v", "e_omega") and units[names.index("e1")] == "m"
    assert units[names.index("kappa_ref")] == "1/m" and units[names.index("dv_c")] == "m/s²"
    obs, info = env.reset(seed=0)
    for _ in range(150):
        obs, _, _, _, info = env.step(np.zeros(2, np.float32))
    phys = env.observation_offsets + env.observation_scales * obs.astype(np.float64)
    for name in ("e_v", "e_omega", "gap_error"):
        assert phys[names.index(name)] == pytest.approx(info[name], rel=1e-5, abs=1e-6)
    raw = np.concatenate([env.core.sb.inp[0, 2], env.core.sb.obs[0, 2]])
    inside = np.abs(obs) < 1.0
    assert inside.sum() >= 20  # the scales are typical magnitudes: most features unclipped
    keep = inside & ~np.isin(names, ["theta_meas", "theta_ref"])  # those two are wrapped first
    np.testing.assert_allclose(phys[keep], raw[keep], rtol=1e-5, atol=1e-4)


def test_actions_are_in_units_of_the_traction_limited_torque() -> None:
    env = pg.PlatoonEnv(robot=1)
    tau_mu = 0.13 * (1.64 * 9.81 / 2) * 0.033  # μ_max of Q3, wheel load m g/2, radius R
    assert env.traction_torque[0] == pytest.approx(tau_mu, rel=1e-12)
    assert env.torque_scale[0] == pytest.approx(8 * tau_mu, rel=1e-12)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, -0.5], np.float32))
    np.testing.assert_allclose(info["torque"], [8 * tau_mu, -4 * tau_mu], rtol=1e-6)
    out = env.core.sb.batch.rec.out[0, 1]  # what the engine applied: F = (τ_r + τ_l)/R
    assert out[0] == pytest.approx(4 * tau_mu / 0.033, rel=1e-6)
    # Uniform exploration no longer saturates the motors at once (it used to end after 52 periods).
    rng = np.random.default_rng(0)
    _, n, _, _ = _episode(env, lambda o: rng.uniform(-1, 1, 2).astype(np.float32))
    assert n > 300


def test_residual_actions_add_to_the_standard_asmc() -> None:
    res = pg.PlatoonEnv(robot=2, residual="standard")
    assert res.torque_scale[0] == pytest.approx(res.traction_torque[0])  # action_scale 1 by default
    direct = pg.PlatoonEnv(robot=2, effort_weight=0.0)
    zero = _episode(res, lambda o: np.zeros(2, np.float32))
    asmc = _episode(direct, pg.BaselinePolicy(direct, "standard"))
    # The zero residual is the standard ASMC (up to the float32 rounding of the direct action).
    assert zero[0] == pytest.approx(asmc[0], rel=1e-4) and not zero[2] and zero[1] == asmc[1]
    np.testing.assert_allclose(res.core.sb.batch.state.x[:, 0], direct.core.sb.batch.state.x[:, 0], atol=1e-4)
    assert np.all(pg.BaselinePolicy(res, "standard")(None) == 0.0)
    rng = np.random.default_rng(0)
    rand = _episode(res, lambda o: rng.uniform(-1, 1, 2).astype(np.float32))
    assert not rand[2] and rand[0] < zero[0]  # exploration completes the episode, and costs


def test_an_episode_is_exactly_the_scenarios_control_periods() -> None:
    env = pg.PlatoonEnv(robot=2, residual="standard")
    total, n, term, info = _episode(env, lambda o: np.zeros(2, np.float32))
    assert n == env.core.sb.n_ctrl == 1000 and not term
    assert info["t"] == pytest.approx(10.0) and info["k"] == 1000
    short = pg.PlatoonEnv(robot=2, residual="standard", duration=0.5)
    assert _episode(short, lambda o: np.zeros(2, np.float32))[1] == 50
    with pytest.raises(ValueError, match="duration"):
        pg.PlatoonEnv(duration=0.123)


def test_info_has_the_errors_and_the_divergence_record() -> None:
    env = pg.PlatoonEnv(robot=2, residual="standard")
    _, info = env.reset(seed=0)
    for _ in range(50):
        _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert {"k", "t", "tracking_error", "e_x", "e_y", "gap_error", "e_v", "e_omega", "torque"} <= set(info)
    assert "divergence" not in info
    st, ob = env.core.sb.batch.state, env.core.sb.obs[0, 2]
    assert info["tracking_error"] == pytest.approx(np.hypot(ob[8] - st.x[2, 0], ob[9] - st.y[2, 0]))
    # A tight tracking limit and full reverse torque: robot3 diverges, the record says how.
    tight = scenario_dict(
        "paper-short", limits={"max_speed": 20.0, "max_yaw_rate": 100.0, "max_tracking_error": 1.0}
    )
    env = pg.PlatoonEnv(tight, robot=2)
    _, n, term, info = _episode(env, lambda o: np.array([-1.0, -1.0], np.float32))
    assert term and n < 1000
    d = info["divergence"]
    assert d["status"] == "diverged" and d["robot"] == "robot3" and d["time_s"] == pytest.approx(n * 0.01)
    assert "max_tracking_error" in d["cause"] and info["tracking_error"] > 1.0
    vec = pg.PlatoonVecEnv(2, scenario=tight, robot=2)
    vec.reset(seed=0)
    for _ in range(n):
        _, _, term_v, _, infos = vec.step(np.array([[-1.0, -1.0], [0.0, 0.0]], np.float32))
    assert term_v[0] and infos["_divergence"][0] and infos["divergence"][0]["time_s"] == d["time_s"]


def test_seeded_resets_reproduce() -> None:
    env = pg.PlatoonEnv(robot=1, friction_spread=0.2)
    acts = np.random.default_rng(0).uniform(-0.2, 0.2, (30, 2)).astype(np.float32)

    def roll(seed: int) -> np.ndarray:
        obs = [env.reset(seed=seed)[0]]
        obs += [env.step(a)[0] for a in acts]
        return np.array(obs)

    a, b, c = roll(5), roll(5), roll(6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)  # another seed draws other friction


def test_random_policy_scores_below_the_asmc() -> None:
    env = pg.PlatoonEnv(robot=2)
    rng = np.random.default_rng(0)
    rand = _episode(env, lambda o: rng.uniform(-1, 1, 2).astype(np.float32))
    asmc = _episode(env, pg.BaselinePolicy(env, "standard"))
    assert asmc[1] == env.unwrapped.core.sb.n_ctrl and not asmc[2]  # runs the whole horizon
    assert rand[0] < asmc[0] < 0.0


def test_vector_env_matches_single_envs() -> None:
    vec = gym.make_vec(pg.ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", robot=None)
    single = pg.PlatoonEnv(robot=None)
    pol_v, pol_s = pg.BaselinePolicy(vec, "standard"), pg.BaselinePolicy(single, "standard")
    ov, _ = vec.reset(seed=0)
    os_, _ = single.reset(seed=0)
    for _ in range(20):
        ov, rv, _, _, iv = vec.step(pol_v(ov))
        os_, rs, _, _, is_ = single.step(pol_s(os_))
    assert ov.shape == (4, 3, pg.env.N_FEATURES)
    np.testing.assert_array_equal(ov[2], os_)
    assert rv[3] == pytest.approx(rs, rel=1e-12)
    np.testing.assert_allclose(iv["tracking_error"][1], is_["tracking_error"], rtol=1e-12)


def test_the_baseline_policy_counts_what_it_clips_and_defaults_to_a_law_that_fits() -> None:
    env = pg.PlatoonEnv(robot=0, duration=0.5)  # the leader's start demands the most torque
    std = pg.BaselinePolicy(env)  # the standard ASMC: within the default action_scale 8
    _episode(env, std)
    assert std.clipped == 0
    prop = pg.BaselinePolicy(env, "proposed")  # its start peaks near 40 τ_μ
    _episode(env, prop)
    assert prop.clipped > 0
    wide = pg.PlatoonEnv(robot=0, duration=0.5, action_scale=40.0)
    fits = pg.BaselinePolicy(wide, "proposed")
    _episode(wide, fits)
    assert fits.clipped == 0
