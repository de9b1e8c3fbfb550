#!/usr/bin/env bash
# The main job: set up, start the sim node (16 landers) and the learner on loopback only,
# learn to land with REINFORCE over the topics (past 800k steps while the best validation is
# below the landing bar, up to 1.5M), then serve the greedy policy for 50 episodes and print
# the result. Flags go to `lander learn` (e.g. --total-steps); LANDERS=N sets the landers.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh
cargo build --release
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
landers=${LANDERS:-16}
isolated bash -c '
    set -euo pipefail
    lander=target/release/lander
    n=$1; shift
    "$lander" sim --landers "$n" & sim=$!
    trap "kill $sim 2>/dev/null || true" EXIT
    "$lander" learn --landers "$n" --serve-episodes 50 "$@"
' run "$landers" "$@"
echo "policy: runs/policy.safetensors, log: runs/progress.csv" >&2
