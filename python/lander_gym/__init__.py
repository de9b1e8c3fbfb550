"""Gymnasium environments over the `lander sim` ROS 2 node.

    import gymnasium as gym
    import lander_gym  # registers lander/LunarLander-v3

    env = gym.make("lander/LunarLander-v3", namespace="/lander")          # lander sim (any free lander)
    envs = gym.make_vec("lander/LunarLander-v3", num_envs=16)             # lander sim --landers 16
"""
import gymnasium

from .env import LanderEnv
from .link import ActionSpaceMismatch, LanderGymError, LanderTaken, NotLockStep, SimNotFound, SimTimeout
from .vector import LanderVectorEnv

__all__ = [
    "LanderEnv",
    "LanderVectorEnv",
    "LanderGymError",
    "LanderTaken",
    "SimNotFound",
    "ActionSpaceMismatch",
    "NotLockStep",
    "SimTimeout",
]

ENV_ID = "lander/LunarLander-v3"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="lander_gym.env:LanderEnv",
        vector_entry_point="lander_gym.vector:LanderVectorEnv",
        # The sim node truncates at 1000 steps itself (LanderState.truncated).
        max_episode_steps=None,
        reward_threshold=200,
        nondeterministic=False,
    )
