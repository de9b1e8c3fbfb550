#!/usr/bin/env bash
# Sets up a fresh machine and runs the simulator's checks against Gymnasium: the replay of
# the recorded episodes, the fidelity table and the speed benchmark. (Training and the
# greedy controller over ROS 2 topics arrive with the learner node.)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh
cargo build --release
lander=target/release/lander
"$lander" replay tests/fixtures/reference/*.jsonl | tail -n 1
"$lander" fidelity
"$lander" bench sim
