#!/usr/bin/env bash
# Records the reference episodes in tests/fixtures/reference/ from Gymnasium's own
# LunarLander-v3 (gymnasium==1.4.0, box2d==2.3.10 in a throwaway venv; by hand, not by CI):
# the heuristic on seeds 100..119 (discrete) and 100..109 (continuous), random actions on
# 100..109, the heuristic with wind on 200..209 (both action spaces), and the heuristic on
# ten seeds from 2^32 on (NumPy seeds those with two 32-bit words). Regenerating the first
# three reproduces them byte for byte. Usage: launch_scripts/record-gymnasium.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
out=${1:-tests/fixtures/reference}
mkdir -p "$out"
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
python=$(gymnasium_venv "$root")/bin/python
record() {
    local name=$1
    shift
    echo "recording $name" >&2
    "$python" launch_scripts/record_gymnasium.py "$out/$name.jsonl" "$@" > /dev/null
}
record heuristic-discrete --seeds 100 120
record heuristic-continuous --seeds 100 110 --continuous
record random-discrete --seeds 100 110 --policy random
record heuristic-discrete-wind --seeds 200 210 --wind
record heuristic-continuous-wind --seeds 200 210 --continuous --wind
record heuristic-discrete-large-seeds --seeds 4294967296 4294967306
