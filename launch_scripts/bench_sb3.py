"""The Python half of bench-sb3.sh. `gymnasium N`: SB3's PPO on Gymnasium's own LunarLander-v3
(make_vec_env, a DummyVecEnv of N). `lander N`: the same PPO over the topics, three ways: the
env by name (PPO("MlpPolicy", "lander/LunarLander-v3"), one env), make_vec_env of N claimed
envs, and lander_gym.sb3.LanderVecEnv(N) on the batch endpoint. Each: the wall time to make
the envs, rollout steps/s (PPO's collect_rollouts, timed by a callback), and a hash of the
trained weights (equal hashes: the same training to the bit). Prints one JSON line."""
import hashlib
import json
import sys
import time

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

torch.set_num_threads(1)
# The RL Zoo's LunarLander-v3 PPO, shortened: two rollouts of N x 256 steps.
PPO_ARGS = dict(n_steps=256, batch_size=64, n_epochs=4, gae_lambda=0.98, gamma=0.999, ent_coef=0.01, seed=0, device="cpu")


class RolloutClock(BaseCallback):
    def __init__(self):
        super().__init__()
        self.seconds = 0.0
        self.steps = 0

    def _on_rollout_start(self):
        self.started = time.perf_counter()

    def _on_rollout_end(self):
        self.seconds += time.perf_counter() - self.started
        self.steps += self.model.n_steps * self.model.n_envs

    def _on_step(self):
        return True


def train(make_env):
    started = time.perf_counter()
    env = make_env()
    made = time.perf_counter() - started
    model = PPO("MlpPolicy", env, **PPO_ARGS)
    clock = RolloutClock()
    model.learn(total_timesteps=2 * model.n_steps * model.n_envs, callback=clock)
    weights = hashlib.sha256(b"".join(p.detach().numpy().tobytes() for p in model.policy.parameters())).hexdigest()[:16]
    model.get_env().close()
    return {"made_seconds": round(made, 3), "rollout_steps_per_s": round(clock.steps / clock.seconds, 1), "weights": weights}


which, n = sys.argv[1], int(sys.argv[2])
if which == "gymnasium":
    out = {f"make_vec_env_{n}": train(lambda: make_vec_env("LunarLander-v3", n_envs=n, seed=0))}
else:
    import lander_gym  # noqa: F401  (registers lander/LunarLander-v3)
    from lander_gym.sb3 import LanderVecEnv

    out = {}
    started = time.perf_counter()
    by_name = PPO("MlpPolicy", "lander/LunarLander-v3", **PPO_ARGS)
    by_name.learn(total_timesteps=2 * by_name.n_steps)
    out["by_name"] = {"trained_steps": by_name.num_timesteps, "seconds": round(time.perf_counter() - started, 1)}
    by_name.get_env().close()
    out[f"make_vec_env_{n}"] = train(lambda: make_vec_env("lander/LunarLander-v3", n_envs=n, seed=0))
    out[f"vec_env_{n}"] = train(lambda: LanderVecEnv(n))
print(json.dumps(out), flush=True)
