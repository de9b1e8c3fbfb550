"""lander_gym's vector env over `lander sim --landers 3`: seeds S+i, next-step autoreset."""
import gymnasium as gym
import numpy as np

import lander_gym  # noqa: F401
from util import report

envs = gym.make_vec("lander/LunarLander-v3", num_envs=3)
obs, infos = envs.reset(seed=10)
steps = [{"obs": obs.tolist(), "episode_ids": envs.unwrapped.episode_ids}]
ended = np.zeros(3, dtype=int)
# No-ops: every lander falls and crashes within ~100 steps; fly until each has ended twice.
while ended.min() < 2:
    obs, rewards, terminations, truncations, infos = envs.step(np.zeros(3, dtype=np.int64))
    ended += terminations | truncations
    steps.append({
        "obs": obs.tolist(), "rewards": rewards.tolist(), "terminations": terminations.tolist(),
        "truncations": truncations.tolist(), "outcome": infos["outcome"].tolist(),
        "episode_ids": envs.unwrapped.episode_ids,
    })
envs.close()
report({"steps": steps, "autoreset_mode": str(envs.metadata["autoreset_mode"])})
