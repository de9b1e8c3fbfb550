#!/usr/bin/env python3
"""Record Gymnasium LunarLander-v3 episodes as replayable scenarios (the fixtures in
tests/fixtures/reference/; launch_scripts/record-gymnasium.sh runs this in a throwaway venv
with gymnasium==1.4.0 and box2d==2.3.10).

Each episode is one JSON object: the terrain (12 raw chunk heights and the 11
smoothed ones), the initial force, every dispersion pair drawn (the reset step's
first), the wind/torque indices when wind is on, the action taken at each agent
step (the Gymnasium heuristic controller's, or random), and what the env returned
after it: observation, reward, terminated, truncated.

usage: record_gymnasium.py OUT.jsonl --seeds A B [--policy heuristic|random] [--continuous] [--wind]
"""
import argparse, json
import numpy as np
import gymnasium as gym
from gymnasium.envs.box2d import lunar_lander as ll


class Recorder:
    """Wraps np.random.Generator and logs every uniform/integers draw in order."""
    def __init__(self, rng):
        self.rng, self.log = rng, []

    def uniform(self, low=0.0, high=1.0, size=None):
        v = self.rng.uniform(low, high, size)
        self.log.append(("uniform", np.asarray(v).tolist()))
        return v

    def integers(self, low, high=None, size=None):
        v = self.rng.integers(low, high, size)
        self.log.append(("integers", np.asarray(v).tolist()))
        return v

    def __getattr__(self, name):
        return getattr(self.rng, name)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--seeds", nargs=2, type=int, required=True)
    p.add_argument("--policy", default="heuristic", choices=["heuristic", "random"])
    p.add_argument("--continuous", action="store_true")
    p.add_argument("--wind", action="store_true")
    a = p.parse_args()
    env = gym.make("LunarLander-v3", continuous=a.continuous, enable_wind=a.wind)
    u = env.unwrapped
    with open(a.out, "w") as f:
        for seed in range(a.seeds[0], a.seeds[1]):
            # seed the generator ourselves, then replace it by a recorder before reset draws
            u._np_random, _ = gym.utils.seeding.np_random(seed)
            rec = Recorder(u._np_random)
            u._np_random = rec
            obs, _ = env.reset()  # no seed: keeps our recorder
            act_rng = np.random.default_rng(seed + 7919)
            steps, done = [], False
            while not done:
                if a.policy == "heuristic":
                    act = ll.heuristic(u, obs)
                elif a.continuous:
                    act = act_rng.uniform(-1, 1, 2).astype(np.float32)
                else:
                    act = int(act_rng.integers(0, 4))
                obs, r, term, trunc, _ = env.step(act)
                steps.append({"action": np.asarray(act).tolist(), "obs": np.asarray(obs, dtype=np.float64).tolist(),
                              "reward": float(r), "terminated": bool(term), "truncated": bool(trunc)})
                done = term or trunc
            log = rec.log
            heights = log[0][1]
            force = [log[1][1], log[2][1]]
            k = 3
            wind = None
            if a.wind:
                wind = {"wind_idx": log[3][1], "torque_idx": log[4][1]}
                k = 5
            disp = [[log[i][1] / ll.SCALE, log[i + 1][1] / ll.SCALE] for i in range(k, len(log), 2)]
            # the terrain as the env built it: left ends of the 10 edges plus the last right end
            smooth = [poly[0][1] for poly in u.sky_polys] + [u.sky_polys[-1][1][1]]
            f.write(json.dumps({"seed": seed, "continuous": a.continuous, "wind": wind, "policy": a.policy,
                                "terrain_heights_raw": heights, "terrain_smooth_y": smooth,
                                "initial_force": force, "dispersion": disp, "steps": steps}) + "\n")
            print(seed, len(steps), sum(s["reward"] for s in steps), steps[-1]["terminated"])


if __name__ == "__main__":
    main()
