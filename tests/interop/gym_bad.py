"""The cases lander_gym must refuse with a clear error: no sim, a sim of the other action
space (/c is continuous), a sim in real-time mode (/rt), bad actions and options (/d)."""
import time

import gymnasium as gym
import numpy as np

import lander_gym
from util import report

out = {}


def attempt(name, make, error):
    t = time.monotonic()
    try:
        make()
        out[name] = {"error": None}
    except error as e:
        out[name] = {"error": type(e).__name__, "message": str(e), "seconds": time.monotonic() - t}


attempt("no_sim", lambda: gym.make("lander/LunarLander-v3", namespace="/nobody", timeout=2.0), lander_gym.SimNotFound)
attempt("other_action_space", lambda: gym.make("lander/LunarLander-v3", namespace="/c"), lander_gym.ActionSpaceMismatch)
attempt("real_time", lambda: gym.make("lander/LunarLander-v3", namespace="/rt"), lander_gym.NotLockStep)
attempt("gravity", lambda: gym.make("lander/LunarLander-v3", namespace="/d", gravity=3.0), ValueError)
attempt("render_mode", lambda: gym.make("lander/LunarLander-v3", namespace="/d", render_mode="ansi"), Exception)
attempt("vector_missing_lander", lambda: gym.make_vec("lander/LunarLander-v3", namespace="/d", num_envs=2, timeout=10.0), lander_gym.SimNotFound)

drawn = gym.make("lander/LunarLander-v3", namespace="/d", render_mode="rgb_array")
attempt("render_before_reset", drawn.render, gym.error.ResetNeeded)
drawn.close()
env = gym.make("lander/LunarLander-v3", namespace="/d")
attempt("step_before_reset", lambda: env.step(0), gym.error.ResetNeeded)
env.reset(seed=1)
attempt("action_7", lambda: env.step(7), ValueError)
attempt("action_float", lambda: env.step(1.5), ValueError)
attempt("action_vector", lambda: env.step(np.array([1, 2])), ValueError)
attempt("unknown_option", lambda: env.reset(options={"gravty": -5.0}), ValueError)
# After all that, the env still flies.
obs, reward, terminated, truncated, info = env.step(2)
out["still_flies"] = info["step"] == 1


def switched_to_real_time():
    env.unwrapped._session.set_parameters({"mode": "real_time"})
    for _ in range(50):
        env.step(0)


attempt("switched_to_real_time", switched_to_real_time, lander_gym.NotLockStep)
env.close()
cont = gym.make("lander/LunarLander-v3", namespace="/c", continuous=True)
cont.reset(seed=1)
attempt("throttle_nan", lambda: cont.step([float("nan"), 0.0]), ValueError)
attempt("throttle_shape", lambda: cont.step([0.0, 0.0, 1.0]), ValueError)
out["clipped"] = cont.step([5.0, -5.0])[4]["main_engine"]
cont.close()
report(out)
