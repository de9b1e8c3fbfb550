"""lander_gym against Gymnasium's own recorded episodes: for each (seed, action space,
actions) in the JSON file given, reset(seed=...) and fly those actions; each step's
observation, reward, terminated and truncated. Discrete episodes fly on /d, continuous ones
on /c."""
import json
import sys

import gymnasium as gym

import lander_gym  # noqa: F401
from util import report

cases = json.load(open(sys.argv[1]))
envs = {c: gym.make("lander/LunarLander-v3", namespace=ns, continuous=c) for ns, c in (("/d", False), ("/c", True))}
out = []
for case in cases:
    env = envs[case["continuous"]]
    env.reset(seed=case["seed"])
    steps = []
    for a in case["actions"]:
        obs, reward, terminated, truncated, _ = env.step(a)
        steps.append({"obs": obs.tolist(), "reward": float(reward), "terminated": terminated, "truncated": truncated})
    out.append(steps)
for env in envs.values():
    env.close()
report(out)
