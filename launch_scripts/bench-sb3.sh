#!/usr/bin/env bash
# Stable-Baselines3 over the topics: PPO by name, make_vec_env of N claimed envs and
# lander_gym.sb3.LanderVecEnv(N) on the batch endpoint against `lander sim --landers N`,
# beside the same PPO on Gymnasium's own LunarLander-v3 (make_vec_env, DummyVecEnv of N) in
# the same run: env-making time, rollout steps/s and whether the trained weights are equal.
# SB3 and torch (PyPI's, ~5 GB with its CUDA libraries) go into a throwaway folder
# (.build/sb3) on top of the venvs, never into CI. Prints two JSON lines and the ratios.
# Usage: launch_scripts/bench-sb3.sh [N]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
n=${1:-16}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
# With the venv's own numpy pinned, so the copy in the folder is the same one.
numpy=$(.venv/bin/python -c 'import numpy; print(numpy.__version__)')
sb3=$(throwaway_target "$root" sb3 "numpy==$numpy" torch==2.13.0 stable-baselines3)
box2d_venv=$(gymnasium_venv "$root")
gymnasium=$(PYTHONPATH="$sb3" "$box2d_venv/bin/python" launch_scripts/bench_sb3.py gymnasium "$n")
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
lander=$(PYTHONPATH="$sb3" isolated bash -c '
    set -euo pipefail
    target/release/lander sim --no-markers --landers "$1" & sim=$!
    trap "kill $sim 2>/dev/null || true" EXIT
    .venv/bin/python launch_scripts/bench_sb3.py lander "$1"
' bench "$n")
echo "$gymnasium"
echo "$lander"
python3 - "$gymnasium" "$lander" "$n" <<'PY'
import json, sys
g, l, n = json.loads(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
base = g[f"make_vec_env_{n}"]
print(json.dumps({
    f"make_vec_env_{n}_over_gymnasium": round(l[f"make_vec_env_{n}"]["rollout_steps_per_s"] / base["rollout_steps_per_s"], 3),
    f"vec_env_{n}_over_gymnasium": round(l[f"vec_env_{n}"]["rollout_steps_per_s"] / base["rollout_steps_per_s"], 3),
    "same_weights_make_vec_env": l[f"make_vec_env_{n}"]["weights"] == base["weights"],
    "same_weights_vec_env": l[f"vec_env_{n}"]["weights"] == base["weights"],
}))
PY
