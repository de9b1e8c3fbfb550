"""Steps/s of a LunarLander-v3 env under uniform random actions, single and vector.
`bench_gym.py lander STEPS N` times lander_gym over running sim nodes (`/lander`, and
`/vec_0..` for N landers); `bench_gym.py gymnasium STEPS N` Gymnasium's own Box2D env and its
SyncVectorEnv of N (run where Box2D is installed); `bench_gym.py envpool STEPS N` envpool's C++
LunarLander-v3, one env and N, on one thread (run where envpool is installed). One JSON line."""
import json
import sys
import time

import gymnasium as gym
import numpy as np

which, steps, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
if which == "envpool":
    import envpool

    def make(num_envs):
        return envpool.make_gymnasium(
            "LunarLander-v3", num_envs=num_envs, batch_size=num_envs, num_threads=1, seed=0
        )

    make_single, make_vector = lambda: make(1), lambda: make(n)
else:
    if which == "lander":
        import lander_gym  # noqa: F401

        env_id, vector_kwargs = "lander/LunarLander-v3", {"namespace": "/vec"}
    else:
        env_id, vector_kwargs = "LunarLander-v3", {"vectorization_mode": "sync"}
    make_single = lambda: gym.make(env_id)  # noqa: E731
    make_vector = lambda: gym.make_vec(env_id, num_envs=n, **vector_kwargs)  # noqa: E731


def rate(env, batch):
    """Vector envs (and envpool's, always) reset their ended episodes themselves."""
    rng = np.random.default_rng(0)
    # envpool's seed is fixed at creation.
    env.reset() if which == "envpool" else env.reset(seed=0)
    # envpool's envs take an array of actions even when there is one.
    shape = None if which != "envpool" and batch == 1 else (batch,)
    start, done = time.perf_counter(), 0
    while done < steps:
        _, _, terminated, truncated, _ = env.step(rng.integers(0, 4, size=shape))
        done += batch
        if shape is None and (terminated or truncated):
            env.reset()
    return done / (time.perf_counter() - start)


single = make_single()
single_rate = rate(single, 1)
single.close()
vector = make_vector()
vector_rate = rate(vector, n)
vector.close()
print(json.dumps({"env": which, "single_steps_per_s": round(single_rate), f"vector_{n}_steps_per_s": round(vector_rate)}))
