#!/usr/bin/env bash
# The simulator core against Gymnasium's own env, in the same run (issue 12's ratio):
# `lander bench sim` (one thread, uniform random actions, auto reset, both physics profiles)
# and Gymnasium's Box2D LunarLander-v3 single env (gymnasium==1.4.0, box2d==2.3.10 from a
# throwaway venv; uniform random actions, reset on each end), then the ratios. Last line
# JSON. Usage: launch_scripts/bench-sim.sh [STEPS (default 300000; Gymnasium gets a tenth)]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=${1:-300000}
cargo build --release --quiet
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
python=$(gymnasium_venv "$root")/bin/python
ours=$(target/release/lander bench sim --steps "$steps" | tail -n 1)
gymnasium=$("$python" launch_scripts/bench_gym.py gymnasium "$((steps / 10))" 1)
echo "$ours"
echo "$gymnasium"
python3 - "$ours" "$gymnasium" <<'PY'
import json, sys
ours, gym = json.loads(sys.argv[1]), json.loads(sys.argv[2])
g = gym["single_steps_per_s"]
print(json.dumps({
    "box2d_steps_per_s": ours["steps_per_s"],
    "rapier_steps_per_s": ours["steps_per_s_rapier"],
    "gymnasium_steps_per_s": g,
    "box2d_over_gymnasium": round(ours["steps_per_s"] / g, 2),
    "rapier_over_gymnasium": round(ours["steps_per_s_rapier"] / g, 2),
}))
PY
