"""Gymnasium environments over the step API: one world, or a batch of worlds.

**Task.** A platoon of a scenario (default ``paper-short``: three robots, 10 s, the
paper's friction quadrants and bumps) follows the path; the agent drives one robot
(``robot=i``) or all of them (``robot=None``) by its wheel torques, every control period
T_c; the other robots run the ``baseline`` law (the standard ASMC, docs/model.md §7.6).
Friction is never observed: with ``friction_spread = s`` each reset draws every zone's
μ from U((1 − s)μ, (1 + s)μ).

**Observation** (float32 in [−1, 1]), per controlled robot: the 8 law inputs
``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)`` then the control step's observation (posture
errors e1–e3, measured state, reference, arc lengths, gap errors, reference curvature),
each shifted and scaled by the scenario's typical magnitude and clipped
(:mod:`platoonlab.gym.spaces` has the table). Shape (N_FEATURES,) for one robot,
(n, N_FEATURES) for n. The envs expose ``observation_names``, ``observation_units``
(of the physical value), ``observation_offsets`` and ``observation_scales``: the
physical value is ``offset + scale · obs`` wherever |obs| < 1.

**Action** (float32 in [−1, 1]), per controlled robot: right and left wheel torques in
units of ``torque_scale = action_scale · τ_μ`` (N·m), τ_μ = μ_max (m g/2) R the
traction-limited torque of a wheel (0.0345 N·m for the paper robot on μ = 0.13). By
default (``action_scale`` 8, 0.276 N·m) the range covers the standard ASMC's largest
torque on ``paper`` (0.20 N·m; its median is 0.047 N·m), so uniform exploration no
longer saturates the 10.5 N·m motors; the proposed ASMC peaks at 1.37 N·m (about 40
τ_μ). With ``residual="standard"`` (any controller of the scenario) the action is added
to that law's wheel torques for the same robot, in units of τ_μ (``action_scale`` 1):
the zero action reproduces the law exactly. The sum is clipped at the torque limit
(docs/model.md §2.4).

**Reward** per period, after the plant step: the paper's tracking and gap metrics as
costs, ``−mean_i(e_x,i² + e_y,i² + g_i²) − w·mean_i(|a_i|²)`` over the controlled robots
(e: true position error to the reference, m, docs/model.md §9.3; g: gap error along the
path of a follower, m, §9.4; a: the action; w = ``effort_weight``). The episode return
is minus the sum of squared errors whose root mean is the paper's RMS (Tables I and II).
A divergence (docs/model.md §9.10) terminates the episode with reward
−``divergence_penalty`` (m², default 1) times the periods left, so that diverging early
costs more than any completed run of bounded error.

**Episodes** are the scenario's N = duration / T_c control periods (``duration``
overrides it): step j advances t_{j−1} → t_j, and step N ends with ``truncated``;
a divergence ends it earlier with ``terminated``.

**info** (per controlled robot, a float or an (n,) array): ``t`` (s), ``k``,
``tracking_error`` = |p_r − p| (m) and its components ``e_x``, ``e_y``, ``gap_error``
(m, 0 for the leader), ``e_v``, ``e_omega`` (v − v_c, ω − ω_c, docs/model.md §6.3),
``torque`` (applied wheel torques, N·m, (…, 2)); on termination ``divergence``:
the engine's record (``status``, ``robot``, ``time_s``, ``cause``, ``message``).

**Rendering.** ``render_mode="rgb_array"``: :meth:`PlatoonEnv.render` returns an
(H, W, 3) uint8 top-down frame; ``"human"`` shows it in a window at every step and is
accepted only where a display exists.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from platoonlab.engine.batch import OB_XR, OB_YR
from platoonlab.gym.core import Worlds, wheel_torques
from platoonlab.gym.frames import PlatoonFrames, has_display
from platoonlab.gym.spaces import N_FEATURES, OBSERVATION_NAMES, OBSERVATION_UNITS

__all__ = ["N_FEATURES", "PlatoonEnv", "PlatoonVecEnv", "wheel_torques"]

_MODES = ["rgb_array", "human"] if has_display() else ["rgb_array"]


def _spaces(n_robots: int, single: bool) -> tuple[spaces.Box, spaces.Box]:
    shape = (N_FEATURES,) if single else (n_robots, N_FEATURES)
    ashape = (2,) if single else (n_robots, 2)
    return (spaces.Box(-1.0, 1.0, shape, np.float32), spaces.Box(-1.0, 1.0, ashape, np.float32))


class _Described:
    """Names, units and normalisation of the observation; the torque per unit action."""

    core: Worlds
    observation_names: tuple[str, ...] = OBSERVATION_NAMES
    observation_units: tuple[str, ...] = OBSERVATION_UNITS

    @property
    def observation_offsets(self) -> np.ndarray:
        """Offset of each feature (its unit), shape (N_FEATURES,)."""
        return self.core.offset.copy()

    @property
    def observation_scales(self) -> np.ndarray:
        """Scale of each feature (its unit), shape (N_FEATURES,)."""
        return self.core.scale.copy()

    @property
    def traction_torque(self) -> np.ndarray:
        """τ_μ of each controlled robot (N·m), shape (n,)."""
        return self.core.traction.copy()

    @property
    def torque_scale(self) -> np.ndarray:
        """Wheel torque per unit of action of each controlled robot (N·m), shape (n,)."""
        return self.core.torque_scale.copy()


class PlatoonEnv(_Described, gym.Env):
    """``platoonlab/Platoon-v0``: one world (see the module for spaces, reward and info).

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
    residual : str or None
        A controller of the scenario whose wheel torques the action adds to
        (``"standard"``); None: the action is the wheel torques.
    action_scale : float or None
        Wheel torque per unit of action in multiples of τ_μ; None: 8 for direct
        actions, 1 for residual ones.
    duration : float or None
        Episode length (s), a whole multiple of T_c; None: the scenario's.
    render_mode : str or None
        ``"rgb_array"``, ``"human"`` (needs a display) or None.

    Attributes
    ----------
    observation_names, observation_units : tuple of str
        Each feature's name and physical unit.
    observation_offsets, observation_scales : ndarray
        The normalisation: physical value = offset + scale · obs.
    traction_torque, torque_scale : ndarray
        τ_μ and the torque per unit action of each controlled robot (N·m).
    """

    metadata: dict[str, Any] = {"render_modes": _MODES, "render_fps": 100}

    def __init__(
        self,
        scenario: Any = "paper-short",
        robot: int | None = None,
        baseline: str = "standard",
        friction_spread: float = 0.0,
        effort_weight: float = 1e-3,
        divergence_penalty: float = 1.0,
        residual: str | None = None,
        action_scale: float | None = None,
        duration: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        modes = ["rgb_array", "human"] if has_display() else ["rgb_array"]
        if render_mode == "human" and "human" not in modes:
            raise ValueError(
                "render_mode='human' needs a display (neither DISPLAY nor WAYLAND_DISPLAY"
                " is set); use render_mode='rgb_array' and show or save the frames"
            )
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode: {render_mode!r} is not one of {modes}")
        self.core = Worlds(
            scenario,
            1,
            robot,
            baseline,
            friction_spread,
            effort_weight,
            divergence_penalty,
            residual,
            action_scale,
            duration,
        )
        self.single = robot is not None
        self.observation_space, self.action_space = _spaces(len(self.core.robots), self.single)
        self.render_mode = render_mode
        fps = round(1.0 / self.core.base.scenario.timing.control_period)
        self.metadata = {"render_modes": modes, "render_fps": fps}
        self._frames: PlatoonFrames | None = None

    def _shape(self, obs: np.ndarray) -> np.ndarray:
        return obs[0, 0] if self.single else obs[0]

    def _info(self, err: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
        core = self.core
        err = core.errors() if err is None else err
        pick = (lambda v: float(v[0, 0])) if self.single else (lambda v: v[0].copy())
        info: dict[str, Any] = {"k": core.sb.k, "t": core.sb.k * core.sb.period}
        info.update({name: pick(v) for name, v in err.items()})
        info["torque"] = core.applied[0, 0].copy() if self.single else core.applied[0].copy()
        if core.divergence[0] is not None:
            info["divergence"] = dict(core.divergence[0])
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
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
        if self._frames is not None:
            self._frames.reset()
        if self.render_mode == "human":
            self.render()
        return self._shape(obs), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control period with ``action`` (wheel torques in units of ``torque_scale``).

        Parameters
        ----------
        action : ndarray, shape (2,) or (n, 2)
            (τ_r, τ_l) / ``torque_scale`` per controlled robot (added to the residual
            law's torques with ``residual``).
        """
        if self.core.ended[0]:
            raise RuntimeError("the episode has ended; call reset()")
        obs, rew, term, trunc, err = self.core.step(action)
        if self.render_mode == "human":
            self.render()
        return self._shape(obs), float(rew[0]), bool(term[0]), bool(trunc[0]), self._info(err)

    def render(self) -> np.ndarray | None:
        """The current instant as an (H, W, 3) uint8 frame (``"rgb_array"``); None otherwise."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        core = self.core
        if self._frames is None:
            self._frames = PlatoonFrames(core.base, human=self.render_mode == "human")  # the nominal μ
        st, ob = core.sb.batch.state, core.sb.obs[0]
        pose = np.stack([st.x[:, 0], st.y[:, 0], st.theta[:, 0]], axis=1)
        return self._frames.draw(pose, ob[:, [OB_XR, OB_YR]], core.sb.k * core.sb.period)

    def close(self) -> None:
        """Close the render window or figure (idempotent)."""
        if self._frames is not None:
            self._frames.close()
            self._frames = None


class PlatoonVecEnv(_Described, VectorEnv):
    """``num_envs`` worlds in one batch, advanced by one compiled call per period.

    The worlds' episodes are synchronised: every world truncates after the N periods
    and the next :meth:`step` resets them all (gymnasium's next-step autoreset). A
    world that diverges reports ``terminated`` once; until the batch resets it is
    frozen, with reward 0 and ``infos["alive"]`` False. ``infos`` holds the errors of
    :class:`PlatoonEnv`'s info as (num_envs, …) arrays, and ``divergence`` (an object
    array, masked by ``_divergence``) for the worlds that diverged at that step.

    Parameters
    ----------
    num_envs : int
        Worlds in the batch.
    scenario, robot, baseline, friction_spread, effort_weight, divergence_penalty
        As for :class:`PlatoonEnv`.
    residual, action_scale, duration
        As for :class:`PlatoonEnv`.

    Attributes
    ----------
    observation_names, observation_units, observation_offsets, observation_scales
        As for :class:`PlatoonEnv`.
    traction_torque, torque_scale : ndarray
        As for :class:`PlatoonEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 16,
        scenario: Any = "paper-short",
        robot: int | None = None,
        baseline: str = "standard",
        friction_spread: float = 0.0,
        effort_weight: float = 1e-3,
        divergence_penalty: float = 1.0,
        residual: str | None = None,
        action_scale: float | None = None,
        duration: float | None = None,
    ) -> None:
        self.core = Worlds(
            scenario,
            num_envs,
            robot,
            baseline,
            friction_spread,
            effort_weight,
            divergence_penalty,
            residual,
            action_scale,
            duration,
        )
        self.num_envs = num_envs
        self.single = robot is not None
        self.single_observation_space, self.single_action_space = _spaces(len(self.core.robots), self.single)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def _shape(self, obs: np.ndarray) -> np.ndarray:
        return obs[:, 0] if self.single else obs

    def _infos(self, err: dict[str, np.ndarray], new: np.ndarray) -> dict[str, Any]:
        core, W = self.core, self.num_envs
        infos: dict[str, Any] = {name: (v[:, 0] if self.single else v) for name, v in err.items()}
        infos["torque"] = core.applied[:, 0] if self.single else core.applied
        infos["alive"] = core.sb.alive[:W].copy()
        if new.any():  # the worlds that diverged at this step
            div = np.empty(W, dtype=object)
            for w in np.flatnonzero(new):
                div[w] = dict(core.divergence[w])
            infos["divergence"], infos["_divergence"] = div, new.copy()
        return infos

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """Restart every world at t = 0.

        Parameters
        ----------
        seed : int, optional
            Seed of the draws (zone friction with a spread).
        options : dict, optional
            Unused.
        """
        obs = self.core.reset(seed)
        return self._shape(obs), self._infos(self.core.errors(), np.zeros(self.num_envs, bool))

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control period of every world.

        Parameters
        ----------
        actions : ndarray, shape (num_envs, 2) or (num_envs, n, 2)
            Wheel torques in units of ``torque_scale``.
        """
        core = self.core
        if core.ended.all():
            W = self.num_envs
            obs, infos = self.reset()
            return obs, np.zeros(W), np.zeros(W, bool), np.zeros(W, bool), infos
        obs, rew, term, trunc, err = core.step(actions)
        return self._shape(obs), rew, term, trunc, self._infos(err, term)


def __getattr__(name: str) -> Any:
    """``platoonlab.gym.env.BaselinePolicy``, defined in :mod:`platoonlab.gym.baseline_policy`.

    Imported on first use: that module imports :class:`PlatoonEnv` from this one.
    """
    if name == "BaselinePolicy":
        from platoonlab.gym.baseline_policy import BaselinePolicy

        return BaselinePolicy
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
