#!/usr/bin/env bash
# Episode by episode against Gymnasium's own LunarLander-v3 (gymnasium==1.4.0, box2d==2.3.10
# in a throwaway venv; by hand, not by CI): the fidelity table's policies on seeds 0..N-1,
# each episode's return, length and outcome from `lander fidelity --per-episode` matched
# against Gymnasium's. Last line JSON: per variant, episodes and how many are the same.
# Usage: launch_scripts/compare-gymnasium.sh [N (default 100)] [--profile rapier]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
episodes=${1:-100}
shift || true
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
python=$(gymnasium_venv "$root")/bin/python
cargo build --release --quiet
ours=$(mktemp)
trap 'rm -f "$ours"' EXIT
target/release/lander fidelity --episodes "$episodes" --per-episode "$@" | grep '^{"variant"' > "$ours"
"$python" launch_scripts/compare_gymnasium.py "$ours"
