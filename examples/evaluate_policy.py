"""Evaluate policies on the Gymnasium env ``platoonlab/Platoon-v0`` for a few thousand steps.

    PYTHONPATH=src python examples/evaluate_policy.py

The agent drives the last follower (robot 2) of ``paper-short`` with zone friction drawn
±20 % at each reset; the leader and the first follower run the standard ASMC. Three
policies are compared over the same seeded episodes: uniform random wheel torques, a
hand-written proportional policy on the observation (a stand-in for a trained network:
any callable obs -> action works) and the built-in standard ASMC as the baseline.
Actions are wheel torques in units of the env's ``torque_scale`` (8 traction-limited
torques by default, which the standard ASMC's torques fit in; the proposed ASMC's
peaks need ``action_scale=40``). ``examples/train_residual_policy.py`` trains a policy.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import platoonlab.gym as pg

EV, EW = pg.OBSERVATION_NAMES.index("e_v"), pg.OBSERVATION_NAMES.index("e_omega")


def evaluate(env: gym.Env, policy, episodes: int = 3) -> tuple[float, int]:  # noqa: ANN001
    """Mean episode return and the total number of steps over seeded episodes."""
    returns, steps = [], 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=ep)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(policy(obs))
            total += r
            steps += 1
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns)), steps


def proportional(obs: np.ndarray) -> np.ndarray:
    """Wheel torques from the velocity errors: a P law on (e_v, e_ω) (normalised), mixed to the wheels."""
    f = -16.0 * obs[EV]
    tau = -2.0 * obs[EW]
    return np.clip(np.array([f + tau, f - tau], dtype=np.float32), -1.0, 1.0)


def main() -> None:
    env = gym.make(pg.ENV_ID, robot=2, friction_spread=0.2)
    rng = np.random.default_rng(0)
    policies = {
        "random": lambda o: rng.uniform(-1.0, 1.0, 2).astype(np.float32),
        "proportional": proportional,
        "standard ASMC": pg.BaselinePolicy(env, "standard"),
    }
    for name, pol in policies.items():
        mean, steps = evaluate(env, pol)
        print(f"{name:>14}: mean return {mean:10.2f} over {steps:,} steps")


if __name__ == "__main__":
    main()
