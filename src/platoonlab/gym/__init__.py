"""Gymnasium environments of platoonlab (optional extra ``platoonlab[gym]``).

``import platoonlab.gym`` registers ``platoonlab/Platoon-v0``::

    import gymnasium as gym
    import platoonlab.gym  # noqa: F401

    env = gym.make("platoonlab/Platoon-v0", robot=2)          # one follower
    res = gym.make("platoonlab/Platoon-v0", robot=2, residual="standard",
                   render_mode="rgb_array")                     # on top of the ASMC
    vec = gym.make_vec("platoonlab/Platoon-v0", num_envs=1024,
                       vectorization_mode="vector_entry_point")  # one batch

Spaces, reward, episodes and info: :mod:`platoonlab.gym.env`; the observation's
names, units and normalisation and the actions' torque unit: :mod:`platoonlab.gym.spaces`;
a scenario's built-in law as a policy: :mod:`platoonlab.gym.baseline_policy`.
"""

from __future__ import annotations

import gymnasium

from platoonlab.gym.baseline_policy import BaselinePolicy
from platoonlab.gym.env import PlatoonEnv, PlatoonVecEnv
from platoonlab.gym.spaces import N_FEATURES, OBSERVATION_NAMES, OBSERVATION_UNITS

ENV_ID = "platoonlab/Platoon-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="platoonlab.gym.env:PlatoonEnv",
        vector_entry_point="platoonlab.gym.env:PlatoonVecEnv",
    )

__all__ = [
    "ENV_ID",
    "N_FEATURES",
    "OBSERVATION_NAMES",
    "OBSERVATION_UNITS",
    "BaselinePolicy",
    "PlatoonEnv",
    "PlatoonVecEnv",
]
