"""A scenario's built-in controller as a policy of the platoonlab environments.

:class:`BaselinePolicy` runs the compiled law (e.g. the standard or proposed ASMC) on an
env's own law inputs and returns its wheel torques as actions, so a learned policy can be
compared with the law it replaces, or with none on top of a ``residual`` env. The
environments are :mod:`platoonlab.gym.env`'s; ``platoonlab.gym.BaselinePolicy`` and
``platoonlab.gym.env.BaselinePolicy`` are this class.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.gym.core import LawRunner
from platoonlab.gym.env import PlatoonEnv


class BaselinePolicy:
    """A scenario's built-in controller (e.g. the standard or proposed ASMC) as a policy.

    ``policy(obs) -> action`` for a :class:`PlatoonEnv` or :class:`PlatoonVecEnv`: the
    compiled law on the env's own law inputs (full precision), its (F, τ) turned into
    saturated wheel torques, less the residual law's with ``residual``, in units of the
    env's ``torque_scale``, clipped to the action space (the env reproduces the law
    exactly while its torques stay within the scale). Its state restarts at each reset.
    ``clipped`` counts the wheel torques it had to clip so far: nonzero means the policy
    is not the law (the proposed ASMC's leader start on the paper scenario peaks at 1.37 N·m,
    about 40 τ_μ, beyond the default ``action_scale`` 8: give it ``action_scale = 40``).

    Parameters
    ----------
    env : PlatoonEnv or PlatoonVecEnv
        The environment (or a wrapper of it).
    controller : str
        The scenario's controller (``"standard"``, the default, ``"proposed"``, …).
    """

    def __init__(self, env: Any, controller: str = "standard") -> None:
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        core = self.env.core
        self.ctrl = core.base.controller(controller)
        self.same = controller == core.residual
        self._k = -1
        self.clipped = 0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        core = self.env.core
        sb, idx = core.sb, core.robots
        W, R = core.n_worlds, core.base.n_robots
        if sb.k <= self._k or self._k < 0:
            self.law = LawRunner(self.ctrl, W, R)
            self.res = None if core.res_ctrl is None or self.same else LawRunner(core.res_ctrl, W, R)
        self._k = sb.k
        if self.same:
            act = np.zeros((W, len(idx), 2))
        else:
            tq_r, tq_l, _ = self.law.wheels(sb)
            act = np.stack([tq_r[:, idx], tq_l[:, idx]], -1)
            if self.res is not None:
                res_r, res_l, _ = self.res.wheels(sb)
                act -= np.stack([res_r[:, idx], res_l[:, idx]], -1)
        act = act / core.torque_scale[:, None]
        self.clipped += int(np.count_nonzero(np.abs(act) > 1.0))
        act = np.clip(act, -1.0, 1.0).astype(np.float32)
        if isinstance(self.env, PlatoonEnv):
            return act[0, 0] if self.env.single else act[0]
        return act[:, 0] if self.env.single else act
