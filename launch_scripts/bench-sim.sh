#!/usr/bin/env bash
# The simulator core against Gymnasium's own env, in the same run (issue 12's ratio):
# `lander bench sim` (one thread, uniform random actions, auto reset: each physics profile
# one lander at a time, then box2d's 16 landers stepped together) and Gymnasium's Box2D
# LunarLander-v3 (gymnasium==1.4.0, box2d==2.3.10 from a throwaway venv; uniform random
# actions, reset on each end), single env and SyncVectorEnv of 16; with --envpool also
# envpool's C++ env (one env, and 16 on one thread; its own throwaway venv). Then the ratios.
# Last line JSON. Usage: launch_scripts/bench-sim.sh [STEPS (default 300000; Gymnasium gets a
# tenth)] [--envpool]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=300000 envpool=
for arg in "$@"; do
    case $arg in
        --envpool) envpool=1 ;;
        *) steps=$arg ;;
    esac
done
cargo build --release --quiet
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
python=$(gymnasium_venv "$root")/bin/python
ours=$(target/release/lander bench sim --steps "$steps" | tail -n 1)
gymnasium=$("$python" launch_scripts/bench_gym.py gymnasium "$((steps / 10))" 16)
pool='{}'
if [ -n "$envpool" ]; then
    pool=$("$(envpool_venv "$root")/bin/python" launch_scripts/bench_gym.py envpool "$steps" 16 2>/dev/null)
fi
echo "$ours"
echo "$gymnasium"
if [ -n "$envpool" ]; then echo "$pool"; fi
python3 - "$ours" "$gymnasium" "$pool" <<'PY'
import json, sys
ours, gym, pool = (json.loads(a) for a in sys.argv[1:])
g, gv = gym["single_steps_per_s"], gym["vector_16_steps_per_s"]
out = {
    "box2d_steps_per_s": ours["steps_per_s"],
    "box2d_16_together_steps_per_s": ours["steps_per_s_batch"],
    "rapier_steps_per_s": ours["steps_per_s_rapier"],
    "gymnasium_steps_per_s": g,
    "gymnasium_vector_16_steps_per_s": gv,
    "box2d_over_gymnasium": round(ours["steps_per_s"] / g, 2),
    "box2d_16_together_over_gymnasium": round(ours["steps_per_s_batch"] / g, 2),
    "box2d_16_together_over_gymnasium_vector_16": round(ours["steps_per_s_batch"] / gv, 2),
    "rapier_over_gymnasium": round(ours["steps_per_s_rapier"] / g, 2),
}
if pool:
    out["envpool_steps_per_s"] = pool["single_steps_per_s"]
    out["envpool_16_steps_per_s"] = pool["vector_16_steps_per_s"]
    out["box2d_16_together_over_envpool_16"] = round(
        ours["steps_per_s_batch"] / pool["vector_16_steps_per_s"], 2
    )
print(json.dumps(out))
PY
