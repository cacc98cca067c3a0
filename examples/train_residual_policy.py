"""Train a linear residual policy on top of the standard ASMC with the cross-entropy method.

    PYTHONPATH=src python examples/train_residual_policy.py               # paper-short, 10 s
    PYTHONPATH=src python examples/train_residual_policy.py --duration 2  # a quick run

The agent drives the last follower (robot 2) of ``paper-short`` in the residual mode of
``platoonlab/Platoon-v0`` (``residual="standard"``): its action, in units of the wheel's
traction-limited torque τ_μ, is added to the standard ASMC's wheel torques, so the zero
action *is* the standard ASMC. The policy is linear in a few normalised features
picked by name from ``env.observation_names``,

    a = clip(W · o + b, −1, 1),   o = (e_v, e_omega, e1, e2, e3, gap_error),

and the cross-entropy method (numpy only, seeded) searches its 14 numbers: each
generation draws ``population`` candidates from a diagonal Gaussian, runs them all in
one batch (:class:`platoonlab.gym.PlatoonVecEnv`, one world per candidate and a world
with the zero residual beside them), and refits the Gaussian to the best ``elite``.
The return is the env's: minus the sum over the periods of the squared tracking and
gap errors (m²) and a small effort term. The script prints the trained policy's return
against the standard ASMC's, measured in the same batch.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from platoonlab.gym import PlatoonVecEnv

FEATURES = ("e_v", "e_omega", "e1", "e2", "e3", "gap_error")


@dataclass
class Trained:
    """Outcome of :func:`train`: the policy, its return and the standard ASMC's, the cost."""

    theta: np.ndarray  # (2, len(FEATURES) + 1): W then b
    trained_return: float
    baseline_return: float
    history: list[float]  # best return of each generation
    episodes: int
    wall_s: float


def rollout(env: PlatoonVecEnv, thetas: np.ndarray, columns: list[int]) -> np.ndarray:
    """Return of one episode per world, world i driven by the linear policy ``thetas[i]``.

    Parameters
    ----------
    env : PlatoonVecEnv
        The batch, one world per policy.
    thetas : ndarray, shape (num_envs, 2, len(columns) + 1)
        Each world's W and b.
    columns : list of int
        The observation's features the policy reads.
    """
    obs, _ = env.reset(seed=0)
    total = np.zeros(env.num_envs)
    while True:
        o = np.concatenate([obs[:, columns], np.ones((env.num_envs, 1), np.float32)], axis=1)
        act = np.clip(np.einsum("wij,wj->wi", thetas, o), -1.0, 1.0)
        obs, reward, term, trunc, _ = env.step(act.astype(np.float32))
        total += reward
        if env.core.ended.all():
            return total


def train(duration: float | None = None, generations: int = 12, population: int = 24, elite: int = 6,
          sigma: float = 0.5, seed: int = 0, robot: int = 2) -> Trained:  # fmt: skip
    """Cross-entropy search of the residual policy on the scenario ``paper-short``.

    The candidates of a generation and the zero residual (the standard ASMC) run in one
    batch of ``population + 1`` worlds; the episodes are deterministic (no friction
    spread), so a candidate's return is its return.

    Parameters
    ----------
    duration : float or None
        Episode length (s); None: the scenario's 10 s.
    generations : int
        Refits of the search distribution.
    population : int
        Candidates per generation.
    elite : int
        Best candidates the distribution is refitted to.
    sigma : float
        Initial standard deviation of every parameter.
    seed : int
        Seed of the candidates' draws.
    robot : int
        The robot the agent drives (2: the last follower).
    """
    t0 = time.perf_counter()
    env = PlatoonVecEnv(population + 1, scenario="paper-short", robot=robot, residual="standard",
                        duration=duration)  # fmt: skip
    columns = [env.observation_names.index(n) for n in FEATURES]
    shape = (2, len(FEATURES) + 1)
    rng = np.random.default_rng(seed)
    mean, std = np.zeros(shape), np.full(shape, sigma)
    best, best_return, baseline, history = np.zeros(shape), -np.inf, np.nan, []
    for _ in range(generations):
        cand = np.concatenate([np.zeros((1, *shape)), mean + std * rng.standard_normal((population, *shape))])
        returns = rollout(env, cand, columns)
        baseline = float(returns[0])  # world 0: the zero residual, the same episode every generation
        order = np.argsort(returns[1:])[::-1] + 1
        if returns[order[0]] > best_return:
            best, best_return = cand[order[0]], float(returns[order[0]])
        top = cand[order[:elite]]
        mean, std = top.mean(axis=0), top.std(axis=0) + 0.02
        history.append(float(returns[order[0]]))
    return Trained(best, best_return, baseline, history, generations * population, time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> Trained:
    """Parse the options, train, print the returns."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="episode length in s (default: 10)")
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--population", type=int, default=24)
    ap.add_argument("--elite", type=int, default=6)
    ap.add_argument("--sigma", type=float, default=0.5, help="initial spread of the search")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    out = train(args.duration, args.generations, args.population, args.elite, args.sigma, args.seed)
    for g, r in enumerate(out.history):
        print(f"generation {g:2d}: best return {r:10.3f}")
    print(f"standard ASMC (zero residual): {out.baseline_return:10.3f}")
    print(f"trained residual policy:       {out.trained_return:10.3f}"
          f"   ({out.episodes} episodes, {out.wall_s:.1f} s)")  # fmt: skip
    print("W · o + b, columns", ", ".join(FEATURES), "and b:\n", np.array2string(out.theta, precision=3))
    return out


if __name__ == "__main__":
    main()
