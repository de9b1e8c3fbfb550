"""Steps/s of a Gymnasium LunarLander-v3 env under uniform random actions, single and vector.
`bench_gym.py lander STEPS N` times lander_gym over running sim nodes (`/lander`, and
`/vec_0..` for N landers); `bench_gym.py gymnasium STEPS N` Gymnasium's own Box2D env and its
SyncVectorEnv of N (run where Box2D is installed). One JSON line."""
import json
import sys
import time

import gymnasium as gym

which, steps, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
if which == "lander":
    import lander_gym  # noqa: F401

    env_id, single_kwargs, vector_kwargs = "lander/LunarLander-v3", {}, {"namespace": "/vec"}
else:
    env_id, single_kwargs, vector_kwargs = "LunarLander-v3", {}, {"vectorization_mode": "sync"}


def rate(env, batch):
    env.action_space.seed(0)
    env.reset(seed=0)
    start, done = time.perf_counter(), 0
    while done < steps:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done += batch
        if batch == 1 and (terminated or truncated):
            env.reset()
    return done / (time.perf_counter() - start)


single = gym.make(env_id, **single_kwargs)
single_rate = rate(single, 1)
single.close()
vector = gym.make_vec(env_id, num_envs=n, **vector_kwargs)
vector_rate = rate(vector, n)
vector.close()
print(json.dumps({"env": which, "single_steps_per_s": round(single_rate), f"vector_{n}_steps_per_s": round(vector_rate)}))
