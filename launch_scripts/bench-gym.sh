#!/usr/bin/env bash
# Benchmark of the Gymnasium package (python/lander_gym): steps/s of lander_gym's env over a
# sim node (single, and the vector env over `lander sim --landers N`) beside Gymnasium's own
# Box2D LunarLander-v3 (single, and SyncVectorEnv of N) in the same run, uniform random
# actions. Gymnasium's env comes from a throwaway venv (.build/venv-gymnasium-box2d, PyPI's
# gymnasium==1.4.0 and box2d==2.3.10); lander_gym's from the project's venv. Prints the two
# JSON lines, then one with the ratios. Usage: launch_scripts/bench-gym.sh [STEPS] [N]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=${1:-20000}
n=${2:-16}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
box2d_venv=$(gymnasium_venv "$root")
gymnasium=$("$box2d_venv/bin/python" launch_scripts/bench_gym.py gymnasium "$steps" "$n")
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
lander=$(isolated bash -c '
    set -euo pipefail
    target/release/lander sim --no-markers & a=$!
    target/release/lander sim --no-markers --namespace /vec --landers "$2" & b=$!
    trap "kill $a $b 2>/dev/null || true" EXIT
    .venv/bin/python launch_scripts/bench_gym.py lander "$1" "$2"
' bench "$steps" "$n")
echo "$gymnasium"
echo "$lander"
python3 - "$gymnasium" "$lander" "$n" <<'PY'
import json, sys
g, l, n = json.loads(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
v = f"vector_{n}_steps_per_s"
print(json.dumps({
    "lander_single_over_gymnasium_single": round(l["single_steps_per_s"] / g["single_steps_per_s"], 3),
    f"lander_vector_{n}_over_gymnasium_sync_vector_{n}": round(l[v] / g[v], 3),
    "lander_vector_over_lander_single": round(l[v] / l["single_steps_per_s"], 2),
}))
PY
