"""The worlds behind the Gymnasium envs: actions to wheel torques, reward, errors, divergence.

:class:`Worlds` advances W worlds of one scenario over the step API
(:class:`platoonlab.engine.stepping.StepBatch`): the agent's robots by its actions
(direct wheel torques, or residual torques added to a built-in law's), the others by
the baseline law. The spaces, reward and episodes it implements are described in
:mod:`platoonlab.gym.env`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine.batch import OB_GAP, OB_XR, OB_YR
from platoonlab.engine.embedded import diverged_error
from platoonlab.engine.outcome import divergence_record
from platoonlab.engine.step_laws import apply_law
from platoonlab.engine.stepping import StepBatch
from platoonlab.gym import spaces as sp
from platoonlab.model.robot import wheel_map_inverse
from platoonlab.scenario.compile import CompiledScenario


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
    tq_r, tq_l = wheel_map_inverse.py_func(out[..., 0], out[..., 1], rw, L)
    return np.clip(tq_r, -lim, lim), np.clip(tq_l, -lim, lim), lim


class LawRunner:
    """A built-in law run on every robot of W worlds, with its own state (sampled and held).

    Parameters
    ----------
    ctrl : DynamicController
        The compiled controller (law, parameters, initial state).
    n_worlds, n_robots : int
        The batch's worlds W and robots R.
    """

    def __init__(self, ctrl: DynamicController, n_worlds: int, n_robots: int) -> None:
        self.ctrl, self.shape = ctrl, (n_worlds, n_robots)
        self.reset()

    def reset(self) -> None:
        """Back to the law's initial state."""
        c, (W, R) = self.ctrl, self.shape
        self.params = np.ascontiguousarray(np.broadcast_to(c.params, (W, R, c.params.size)))
        self.z = np.zeros((W, R, 8))
        self.z[:, :, : c.state0.size] = c.state0
        self.out = np.zeros((W, R, 6))

    def wheels(self, sb: StepBatch) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The law at the batch's current instant (its state advances): wheel torques (W, R) and limits.

        Parameters
        ----------
        sb : StepBatch
            The batch, observed at its instant k.
        """
        W = self.shape[0]
        apply_law(self.ctrl.law, self.params, self.z, sb.inp, sb.period, self.out, sb.alive[:W])
        return wheel_torques(sb, self.out, W)


def with_duration(w: CompiledScenario, duration: float | None) -> CompiledScenario:
    """The scenario with another ``timing.duration`` (s); ``None``: unchanged.

    Parameters
    ----------
    w : CompiledScenario
        The scenario.
    duration : float or None
        The new duration, a whole multiple of the control period; a steady window
        start at or after it is moved to 0 (the envs do not use it).
    """
    if duration is None:
        return w
    import pydantic

    tm = w.scenario.timing
    steady = tm.steady_after if tm.steady_after < duration else 0.0
    try:
        new = type(tm).model_validate({**tm.model_dump(), "duration": duration, "steady_after": steady})
    except pydantic.ValidationError as err:
        raise ValueError(f"duration: {err.errors()[0]['msg']}") from None
    return dataclasses.replace(w, scenario=w.scenario.model_copy(update={"timing": new}))


class Worlds:
    """W worlds of one scenario advanced together; the agent's robots by actions.

    Parameters
    ----------
    scenario : str, path, mapping or CompiledScenario
        Anything :func:`platoonlab.load_scenario` takes.
    n_worlds : int
        Worlds W.
    robot : int or None
        The robot the agent drives, or None for all of them.
    baseline : str
        The controller of the other robots.
    friction_spread : float
        Relative spread of each zone's μ drawn at reset.
    effort_weight : float
        Weight of the action cost.
    divergence_penalty : float
        Cost per period left when a world diverges.
    residual : str or None
        The controller whose wheel torques the action adds to; None: direct torques.
    action_scale : float or None
        Wheel torque per unit of action in multiples of τ_μ; None: the default of the mode.
    duration : float or None
        Episode length (s) instead of the scenario's.
    """

    def __init__(
        self,
        scenario: Any,
        n_worlds: int,
        robot: int | None,
        baseline: str,
        friction_spread: float,
        effort_weight: float,
        divergence_penalty: float,
        residual: str | None = None,
        action_scale: float | None = None,
        duration: float | None = None,
    ) -> None:
        from platoonlab.api import load_scenario

        self.base = with_duration(load_scenario(scenario), duration)
        R = self.base.n_robots
        self.robots = list(range(R)) if robot is None else [int(robot)]
        if not all(0 <= r < R for r in self.robots):
            raise ValueError(f"robot: {robot} is not a robot index of the scenario (0…{R - 1})")
        if action_scale is not None and not action_scale > 0.0:
            raise ValueError(f"action_scale: must be > 0, got {action_scale}")
        self.n_worlds = n_worlds
        self.spread, self.w_effort, self.penalty = friction_spread, effort_weight, divergence_penalty
        self.ctrl = self.base.controller(baseline)
        self.residual, self.baseline = residual, baseline
        self.res_ctrl = None if residual is None else self.base.controller(residual)
        default = sp.DIRECT_SCALE if residual is None else sp.RESIDUAL_SCALE
        self.action_scale = float(default if action_scale is None else action_scale)
        self.traction = sp.traction_torque(self.base)[self.robots]
        self.torque_scale = self.action_scale * self.traction
        self.offset, self.scale = sp.observation_normalisation(self.base)
        self.sb: StepBatch | None = None
        self.rng = np.random.default_rng()

    def draw_worlds(self, rng: np.random.Generator) -> list[CompiledScenario]:
        """The episode's worlds: the scenario, each zone's μ drawn with the spread.

        Parameters
        ----------
        rng : numpy.random.Generator
            The draws' generator.
        """
        if self.spread <= 0.0:
            return [self.base] * self.n_worlds
        out = []
        for _ in range(self.n_worlds):
            zones = self.base.zones.copy()
            zones[:, 4] *= rng.uniform(1 - self.spread, 1 + self.spread, zones.shape[0])
            out.append(dataclasses.replace(self.base, zones=zones))
        return out

    def reset(self, seed: int | None) -> np.ndarray:
        """Back to t = 0 (friction drawn anew with a spread); the observation (W, n, N_FEATURES).

        Parameters
        ----------
        seed : int or None
            Seed of the draws; None: go on with the current generator.
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.ws = self.draw_worlds(self.rng)
        if self.sb is None or self.spread > 0.0:
            self.sb = StepBatch(self.ws, name="agent")
        else:
            self.sb.reset()
        W, R = self.n_worlds, self.base.n_robots
        self.law = LawRunner(self.ctrl, W, R)
        same = self.residual == self.baseline
        self.res = None if self.res_ctrl is None else self.law if same else LawRunner(self.res_ctrl, W, R)
        self.ended = np.zeros(W, dtype=bool)
        self.applied = np.zeros((W, len(self.robots), 2))
        self.divergence: list[dict[str, Any] | None] = [None] * W
        return self.observe()

    def raw(self) -> np.ndarray:
        """The agent's robots' features in physical units, (W, n, N_FEATURES) float64."""
        sb = self.sb
        idx = slice(None) if len(self.robots) == self.base.n_robots else self.robots
        return np.concatenate([sb.inp[:, idx], sb.obs[:, idx]], axis=-1)

    def observe(self) -> np.ndarray:
        """The normalised observation (W, n, N_FEATURES) float32 in [−1, 1]."""
        return sp.normalise(self.raw(), self.offset, self.scale)

    def errors(self) -> dict[str, np.ndarray]:
        """Per world and controlled robot: tracking, gap and speed errors at the instant (W, n)."""
        sb, idx = self.sb, self.robots
        st, ob, inp = sb.batch.state, sb.obs[:, idx], sb.inp[:, idx]
        W = self.n_worlds
        ex, ey = ob[..., OB_XR] - st.x[idx, :W].T, ob[..., OB_YR] - st.y[idx, :W].T
        gap = np.where(np.array(idx) > 0, ob[..., OB_GAP], 0.0)
        return {
            "e_x": ex,
            "e_y": ey,
            "tracking_error": np.hypot(ex, ey),
            "gap_error": gap,
            "e_v": inp[..., 0].copy(),
            "e_omega": inp[..., 1].copy(),
        }

    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One control period of every live world: observation, reward, terminated, truncated, errors.

        Parameters
        ----------
        action : ndarray, shape (W, n, 2) or what reshapes to it
            Wheel torques (τ_r, τ_l) in units of :attr:`torque_scale`, clipped to [−1, 1].
        """
        sb, idx, W = self.sb, self.robots, self.n_worlds
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(W, len(idx), 2), -1.0, 1.0)
        tq_r, tq_l, lim = self.law.wheels(sb)
        add_r, add_l = a[..., 0] * self.torque_scale, a[..., 1] * self.torque_scale
        if self.res is self.law:
            add_r, add_l = add_r + tq_r[:, idx], add_l + tq_l[:, idx]
        elif self.res is not None:
            res_r, res_l, _ = self.res.wheels(sb)
            add_r, add_l = add_r + res_r[:, idx], add_l + res_l[:, idx]
        tq_r[:, idx], tq_l[:, idx] = add_r, add_l
        was = sb.alive[:W].copy()
        self.applied = np.clip(np.stack([add_r, add_l], -1), -lim[:, idx, None], lim[:, idx, None])
        sb.step(tq_r, tq_l, wheels=True)
        alive = sb.alive[:W]
        err = self.errors()
        cost = (err["e_x"] ** 2 + err["e_y"] ** 2 + err["gap_error"] ** 2).mean(axis=1)
        reward = -cost - self.w_effort * (a * a).sum(-1).mean(axis=1)
        diverged = was & ~alive
        remaining = sb.n_ctrl - sb.k + 1  # the periods the world will not run, this one included
        reward = np.where(diverged, -self.penalty * remaining, np.where(was, reward, 0.0))
        truncated = np.full(W, sb.k >= sb.n_ctrl) & alive
        for w in np.flatnonzero(diverged):
            err_w = diverged_error(self.ws[w], sb.batch.rec.status[w], sb.period, int(w))
            self.divergence[w] = divergence_record(err_w)
        self.ended |= diverged | truncated
        return self.observe(), reward, diverged, truncated, err
