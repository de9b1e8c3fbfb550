"""lander_gym's env flown by Gymnasium's heuristic: the first states of seeded resets, one
seeded episode to its end and the unseeded episode after it, and an env made with other
physics. With --drop, every 5th command and every 7th state is lost on the way (the env
must resend and still fly the same episode)."""
import sys

import gymnasium as gym
import numpy as np

import lander_gym  # noqa: F401
from lander_gym import link
from util import heuristic, report

continuous = "--continuous" in sys.argv
dropped = {"commands": 0, "states": 0}
if "--drop" in sys.argv:
    publish, on_state = link.Lander.send, link.Lander._on_state
    counts = {"sent": 0, "seen": 0}

    class Lossy:
        """A publisher that loses every 5th command."""

        def __init__(self, inner):
            self.inner = inner

        def publish(self, msg):
            counts["sent"] += 1
            if counts["sent"] % 5 == 0:
                dropped["commands"] += 1
                return
            self.inner.publish(msg)

    def lossy_state(self, m):
        counts["seen"] += 1
        if counts["seen"] % 7 == 0:
            dropped["states"] += 1
            return
        on_state(self, m)

    def send(self, action):
        if not isinstance(self._commands, Lossy):
            self._commands = Lossy(self._commands)
        publish(self, action)

    link.Lander.send, link.Lander._on_state = send, lossy_state

env = gym.make("lander/LunarLander-v3", continuous=continuous)
first = [{"seed": s, "obs": env.reset(seed=s)[0].tolist()} for s in (0, 7, 123)]
obs, info = env.reset(seed=42)
episode = {"seed": 42, "obs": [obs.tolist()], "actions": [], "rewards": [], "infos": []}
while True:
    a = heuristic(obs, continuous)
    obs, reward, terminated, truncated, info = env.step(a)
    # What the sim received: float32 throttles.
    episode["actions"].append(np.float32(a).tolist() if continuous else a)
    episode["obs"].append(obs.tolist())
    episode["rewards"].append(reward)
    episode["infos"].append({"outcome": info["outcome"], "position": info["position"].tolist()})
    if terminated or truncated:
        episode["end"] = {"terminated": terminated, "truncated": truncated}
        break
try:
    env.step(0 if not continuous else [0.0, 0.0])
    after_end = "no error"
except gym.error.ResetNeeded as e:
    after_end = str(e)
next_obs, _ = env.reset()
env.close()
other = gym.make("lander/LunarLander-v3", continuous=continuous, gravity=-5.0, enable_wind=True, wind_power=10.0)
other_obs = [other.reset(seed=3)[0].tolist()]
for _ in range(20):
    other_obs.append(other.step(0 if not continuous else [0.0, 0.0])[0].tolist())
other.close()
report({"first": first, "episode": episode, "after_end": after_end, "next_obs": next_obs.tolist(),
        "other_physics": other_obs, "dropped": dropped})
