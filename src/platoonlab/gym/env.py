"""Gymnasium environments over the step API: one world, or a batch of worlds.

**Task.** A platoon of a scenario (default ``paper-short``: three robots, 10 s, the
paper's friction quadrants and bumps) follows the path; the agent drives one robot
(``robot=i``) or all of them (``robot=None``) by its wheel torques, every control period
T_c; the other robots run a built-in ASMC. Friction is never observed: with
``friction_spread = s`` each reset draws every zone's μ from U((1 − s)μ, (1 + s)μ).

**Observation** (float32), per controlled robot: the 8 law inputs
``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` then the entries of
:data:`platoonlab.engine.batch.OBSERVATION` (posture errors e1–e3, measured state,
reference, arc lengths, gap errors, reference curvature): :data:`N_FEATURES` floats,
shape (N_FEATURES,) for one robot, (n, N_FEATURES) for n robots
(``docs/model.md`` §4–§8 define them).

**Action** (float32 in [−1, 1]), per controlled robot: right and left wheel torques as
fractions of the torque limit; shape (2,) or (n, 2).

**Reward** per period, after the plant step: the paper's tracking and gap metrics as
costs, ``−mean_i(e_x,i² + e_y,i² + g_i²) − w·mean_i(a_i²)`` over the controlled robots
(e: true position error to the reference, m; g: gap error along the path of a
follower, m; a: the action; w = ``effort_weight``). The episode return is minus the
sum of squared errors whose root mean is the paper's RMS (Tables I and II).
A divergence (``limits``) terminates the episode with reward −``divergence_penalty``
(m², default 1) times the periods left, so that diverging early costs more than any
completed run of bounded error; the end of the scenario's duration truncates it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from platoonlab.engine.batch import NIN, NOBS, OB_GAP, OB_XR, OB_YR
from platoonlab.engine.stepping import StepBatch, apply_law
from platoonlab.scenario.compile import CompiledScenario

#: Observation width per robot: the law inputs, then the control step's observation.
N_FEATURES = NIN + NOBS


def wheel_torques(sb: StepBatch, out: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Saturated wheel torques (W, R) of the laws' (F, τ) and the torque limits.

    Parameters
    ----------
    sb : StepBatch
        The batch (its robots' wheel radius, half track and torque limit).
    out : ndarray, shape (W, R, 6)
        Law outputs; (F, τ) in the first two entries.
    n : int
        Worlds W.
    """
    rob = sb.batch.robots
    rw, L, lim = (a[:, :n].T for a in (rob.wheel_radius, rob.half_track, rob.torque_limit))
    f, tau = out[..., 0], out[..., 1]
    return (np.clip(0.5 * rw * (f + tau / L), -lim, lim), np.clip(0.5 * rw * (f - tau / L), -lim, lim),
            lim)  # fmt: skip


class _Core:
    """W worlds of one scenario advanced together; the agent's robots by actions."""

    def __init__(self, scenario: Any, n_worlds: int, robot: int | None, baseline: str,
                 friction_spread: float, effort_weight: float,
                 divergence_penalty: float) -> None:  # fmt: skip
        from platoonlab.api import load_scenario

        self.base = load_scenario(scenario)
        R = self.base.n_robots
        self.robots = list(range(R)) if robot is None else [int(robot)]
        if not all(0 <= r < R for r in self.robots):
            raise ValueError(f"robot: {robot} is not a robot index of the scenario (0…{R - 1})")
        self.n_worlds = n_worlds
        self.spread, self.w_effort, self.penalty = friction_spread, effort_weight, divergence_penalty
        self.ctrl = self.base.controller(baseline)
        self.sb: StepBatch | None = None
        self.rng = np.random.default_rng()

    def worlds(self, rng: np.random.Generator) -> list[CompiledScenario]:
        if self.spread <= 0.0:
            return [self.base] * self.n_worlds
        out = []
        for _ in range(self.n_worlds):
            zones = self.base.zones.copy()
            zones[:, 4] *= rng.uniform(1 - self.spread, 1 + self.spread, zones.shape[0])
            out.append(dataclasses.replace(self.base, zones=zones))
        return out

    def reset(self, seed: int | None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        ws = self.worlds(self.rng)
        if self.sb is None or self.spread > 0.0:
            self.sb = StepBatch(ws, name="agent")
        else:
            self.sb.reset()
        W, R = self.n_worlds, self.base.n_robots
        self.params = np.ascontiguousarray(np.broadcast_to(self.ctrl.params, (W, R, self.ctrl.params.size)))
        self.z = np.zeros((W, R, 8))
        self.z[:, :, : self.ctrl.state0.size] = self.ctrl.state0
        self.out = np.zeros((W, R, 6))
        self.ended = np.zeros(W, dtype=bool)
        return self.observe()

    def observe(self) -> np.ndarray:
        sb = self.sb
        return np.concatenate([sb.inp[:, self.robots], sb.obs[:, self.robots]], axis=-1).astype(np.float32)

    def baseline_wheels(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wheel torques (W, R) of the baseline law for every robot (updates its state)."""
        sb = self.sb
        apply_law(self.ctrl.law, self.params, self.z, sb.inp, sb.period, self.out, sb.alive[: self.n_worlds])
        return wheel_torques(sb, self.out, self.n_worlds)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        sb = self.sb
        W = self.n_worlds
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(W, len(self.robots), 2), -1.0, 1.0)
        tq_r, tq_l, lim = self.baseline_wheels()
        tq_r[:, self.robots] = a[..., 0] * lim[:, self.robots]
        tq_l[:, self.robots] = a[..., 1] * lim[:, self.robots]
        was = sb.alive[:W].copy()
        sb.step(tq_r, tq_l, wheels=True)
        alive = sb.alive[:W]
        st = sb.batch.state
        ob = sb.obs[:, self.robots]
        ex = ob[..., OB_XR] - st.x[self.robots, :W].T
        ey = ob[..., OB_YR] - st.y[self.robots, :W].T
        gap = np.where(np.array(self.robots) > 0, ob[..., OB_GAP], 0.0)
        reward = -(ex * ex + ey * ey + gap * gap).mean(axis=1) - self.w_effort * (a * a).sum(-1).mean(axis=1)
        diverged = was & ~alive
        remaining = sb.n_ctrl - sb.k + 2  # the periods the world will not run, this one included
        reward = np.where(diverged, -self.penalty * remaining, np.where(was, reward, 0.0))
        truncated = np.full(W, sb.done) & alive
        self.ended |= diverged | truncated
        return self.observe(), reward, diverged, truncated


def _spaces(n_robots: int, single: bool) -> tuple[spaces.Box, spaces.Box]:
    shape = (N_FEATURES,) if single else (n_robots, N_FEATURES)
    ashape = (2,) if single else (n_robots, 2)
    return (spaces.Box(-np.inf, np.inf, shape, np.float32), spaces.Box(-1.0, 1.0, ashape, np.float32))


class PlatoonEnv(gym.Env):
    """``platoonlab/Platoon-v0``: one world (see the module for spaces and reward).

    Parameters
    ----------
    scenario : str, path or mapping
        Anything :func:`platoonlab.load_scenario` takes (default ``"paper-short"``).
    robot : int or None
        The robot the agent drives (0: the leader), or None for all of them.
    baseline : str
        The scenario's controller that drives the other robots (``"standard"``).
    friction_spread : float
        Relative spread of each zone's μ drawn at reset (0: the scenario's μ).
    effort_weight : float
        Weight w of the action cost.
    divergence_penalty : float
        Cost per period left when the world diverges (the reward of that step is
        minus this times the periods left).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: Any = "paper-short", robot: int | None = None, baseline: str = "standard",
                 friction_spread: float = 0.0, effort_weight: float = 1e-3,
                 divergence_penalty: float = 1.0) -> None:  # fmt: skip
        self.core = _Core(scenario, 1, robot, baseline, friction_spread, effort_weight, divergence_penalty)
        self.single = robot is not None
        self.observation_space, self.action_space = _spaces(len(self.core.robots), self.single)

    def _shape(self, obs: np.ndarray) -> np.ndarray:
        return obs[0, 0] if self.single else obs[0]

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        """Restart at t = 0; ``seed`` draws the zone friction (with a spread).

        Parameters
        ----------
        seed : int, optional
            Seed of the episode's draws.
        options : dict, optional
            Unused.
        """
        super().reset(seed=seed)
        obs = self.core.reset(seed if seed is not None else int(self.np_random.integers(2**31)))
        return self._shape(obs), {"k": 0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control period with ``action`` (wheel torques as fractions of the limit).

        Parameters
        ----------
        action : ndarray, shape (2,) or (n, 2)
            (τ_r, τ_l) / limit per controlled robot.
        """
        if self.core.ended[0]:
            raise RuntimeError("the episode has ended; call reset()")
        obs, rew, term, trunc = self.core.step(action)
        return self._shape(obs), float(rew[0]), bool(term[0]), bool(trunc[0]), {"k": self.core.sb.k}


class PlatoonVecEnv(VectorEnv):
    """``num_envs`` worlds in one batch, advanced by one compiled call per period.

    The worlds' episodes are synchronised: every world truncates at the end of the
    scenario's duration and the next :meth:`step` resets them all (gymnasium's
    next-step autoreset). A world that diverges reports ``terminated`` once; until the
    batch resets it is frozen, with reward 0 and ``infos["alive"]`` False.

    Parameters
    ----------
    num_envs : int
        Worlds in the batch.
    scenario, robot, baseline, friction_spread, effort_weight, divergence_penalty
        As for :class:`PlatoonEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, scenario: Any = "paper-short", robot: int | None = None,
                 baseline: str = "standard", friction_spread: float = 0.0, effort_weight: float = 1e-3,
                 divergence_penalty: float = 1.0) -> None:  # fmt: skip
        self.core = _Core(scenario, num_envs, robot, baseline, friction_spread, effort_weight,
                          divergence_penalty)  # fmt: skip
        self.num_envs = num_envs
        self.single = robot is not None
        self.single_observation_space, self.single_action_space = _spaces(len(self.core.robots), self.single)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def _shape(self, obs: np.ndarray) -> np.ndarray:
        return obs[:, 0] if self.single else obs

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        """Restart every world at t = 0.

        Parameters
        ----------
        seed : int, optional
            Seed of the draws (zone friction with a spread).
        options : dict, optional
            Unused.
        """
        return self._shape(self.core.reset(seed)), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control period of every world.

        Parameters
        ----------
        actions : ndarray, shape (num_envs, 2) or (num_envs, n, 2)
            Wheel torques as fractions of the limit.
        """
        core = self.core
        if core.ended.all():
            W = self.num_envs
            obs = self.reset()[0]
            return obs, np.zeros(W), np.zeros(W, bool), np.zeros(W, bool), {"alive": np.ones(W, bool)}
        obs, rew, term, trunc = core.step(actions)
        return self._shape(obs), rew, term, trunc, {"alive": core.sb.alive[: self.num_envs].copy()}


class BaselinePolicy:
    """A scenario's built-in controller (e.g. the standard or proposed ASMC) as a policy.

    ``policy(obs) -> action`` for a :class:`PlatoonEnv` or :class:`PlatoonVecEnv`: the
    compiled law on the env's own law inputs (full precision), its (F, τ) turned into
    saturated wheel torques as fractions of the limit. Its state restarts at each reset.

    Parameters
    ----------
    env : PlatoonEnv or PlatoonVecEnv
        The environment (or a wrapper of it).
    controller : str
        The scenario's controller (``"standard"``, ``"proposed"``, …).
    """

    def __init__(self, env: Any, controller: str = "proposed") -> None:
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        core = self.env.core
        self.core_ctrl = core.base.controller(controller)
        self._k = -1

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        core = self.env.core
        sb = core.sb
        W, R = core.n_worlds, core.base.n_robots
        c = self.core_ctrl
        if sb.k <= self._k or self._k < 0:
            self.params = np.ascontiguousarray(np.broadcast_to(c.params, (W, R, c.params.size)))
            self.z = np.zeros((W, R, 8))
            self.z[:, :, : c.state0.size] = c.state0
            self.out = np.zeros((W, R, 6))
        self._k = sb.k
        apply_law(c.law, self.params, self.z, sb.inp, sb.period, self.out, sb.alive[:W])
        tq_r, tq_l, lim = wheel_torques(sb, self.out, W)
        act = np.stack([tq_r / lim, tq_l / lim], -1)[:, core.robots].astype(np.float32)
        if isinstance(self.env, PlatoonEnv):
            return act[0, 0] if self.env.single else act[0]
        return act[:, 0] if self.env.single else act
