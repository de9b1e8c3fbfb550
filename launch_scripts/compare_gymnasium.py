#!/usr/bin/env python3
"""Runs the fidelity table's policies on Gymnasium's own LunarLander-v3 (gymnasium==1.4.0,
box2d==2.3.10) and matches each episode against lander's (`lander fidelity --per-episode`
lines in OURS): the same return (within 1e-6), length and outcome. Prints the episodes that
differ, a line per variant, and a last JSON line. compare-gymnasium.sh runs it in the
throwaway venv.

usage: compare_gymnasium.py OURS.jsonl
"""
import json, sys
import gymnasium as gym
from gymnasium.envs.box2d import lunar_lander as ll

VARIANTS = {  # name: (policy, continuous, wind), as src/sim/fidelity.rs names them
    "heuristic_discrete": ("heuristic", False, False),
    "heuristic_continuous": ("heuristic", True, False),
    "heuristic_discrete_wind": ("heuristic", False, True),
    "heuristic_continuous_wind": ("heuristic", True, True),
    "random_discrete": ("random", False, False),
}


def episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    ret, length = 0.0, 0
    while True:
        act = ll.heuristic(env.unwrapped, obs) if policy == "heuristic" else env.action_space.sample()
        obs, reward, terminated, truncated, _ = env.step(act)
        ret += reward
        length += 1
        if terminated or truncated:
            outcome = "truncated" if not terminated else ("landed" if reward > 0 else "crashed")
            return ret, length, outcome


def main():
    ours = [json.loads(line) for line in open(sys.argv[1])]
    summary = {}
    for name, (policy, continuous, wind) in VARIANTS.items():
        rows = [r for r in ours if r["variant"] == name]
        env = gym.make("LunarLander-v3", continuous=continuous, enable_wind=wind)
        same = 0
        for r in rows:
            ret, length, outcome = episode(env, policy, r["seed"])
            if abs(ret - r["return"]) <= 1e-6 and length == r["length"] and outcome == r["outcome"]:
                same += 1
            else:
                print(f"{name} seed {r['seed']}: ours {r['return']:.6f} {r['length']} {r['outcome']}, "
                      f"gymnasium {ret:.6f} {length} {outcome}")
        print(f"{name}: {same} of {len(rows)} episodes the same")
        summary[name] = {"episodes": len(rows), "same": same}
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
