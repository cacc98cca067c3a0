"""Gymnasium environments of platoonlab (optional extra ``platoonlab[gym]``).

``import platoonlab.gym`` registers ``platoonlab/Platoon-v0``::

    import gymnasium as gym
    import platoonlab.gym  # noqa: F401

    env = gym.make("platoonlab/Platoon-v0", robot=2)          # one follower
    vec = gym.make_vec("platoonlab/Platoon-v0", num_envs=1024,
                       vectorization_mode="vector_entry_point")  # one batch

Spaces, reward and episodes: :mod:`platoonlab.gym.env`.
"""

from __future__ import annotations

import gymnasium

from platoonlab.gym.env import BaselinePolicy, PlatoonEnv, PlatoonVecEnv

ENV_ID = "platoonlab/Platoon-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="platoonlab.gym.env:PlatoonEnv",
        vector_entry_point="platoonlab.gym.env:PlatoonVecEnv",
    )

__all__ = ["ENV_ID", "BaselinePolicy", "PlatoonEnv", "PlatoonVecEnv"]
