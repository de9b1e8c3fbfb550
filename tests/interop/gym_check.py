"""Gymnasium's own API checker on lander_gym's env, discrete (/d) and continuous (/c)."""
import warnings

import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import lander_gym  # noqa: F401  (registers lander/LunarLander-v3)
from util import report

out = {}
for namespace, continuous in (("/d", False), ("/c", True)):
    env = gym.make("lander/LunarLander-v3", namespace=namespace, continuous=continuous)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    out[namespace] = {
        "warnings": [str(w.message) for w in caught],
        "action_space": str(env.action_space),
        "observation_space": str(env.observation_space),
    }
    env.close()
report(out)
