"""The Gymnasium environments: API conformance, seeded resets, reward ordering."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import platoonlab.gym as pg  # noqa: E402


def _episode(env, policy) -> tuple[float, int, bool]:  # noqa: ANN001
    obs, _ = env.reset(seed=1)
    total, n = 0.0, 0
    while True:
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
        n += 1
        if term or trunc:
            return total, n, term


def test_check_env_single_and_all_robots() -> None:
    for robot in (2, None):
        env = gym.make(pg.ENV_ID, robot=robot)
        check_env(env.unwrapped, skip_render_check=True)
        n = pg.env.N_FEATURES
        shape = (n,) if robot is not None else (3, n)
        assert env.observation_space.shape == shape and env.action_space.shape == shape[:-1] + (2,)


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
    asmc = _episode(env, pg.BaselinePolicy(env, "proposed"))
    assert asmc[1] == env.unwrapped.core.sb.n_ctrl + 1 and not asmc[2]  # runs the whole horizon
    assert rand[2]  # random torques drive robot 3 off the path
    assert rand[0] < asmc[0] < 0.0


def test_vector_env_matches_single_envs() -> None:
    vec = gym.make_vec(pg.ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", robot=None)
    single = pg.PlatoonEnv(robot=None)
    pol_v, pol_s = pg.BaselinePolicy(vec, "standard"), pg.BaselinePolicy(single, "standard")
    ov, _ = vec.reset(seed=0)
    os_, _ = single.reset(seed=0)
    for _ in range(20):
        ov, rv, *_ = vec.step(pol_v(ov))
        os_, rs, *_ = single.step(pol_s(os_))
    assert ov.shape == (4, 3, pg.env.N_FEATURES)
    np.testing.assert_array_equal(ov[2], os_)
    assert rv[3] == pytest.approx(rs, rel=1e-12)
