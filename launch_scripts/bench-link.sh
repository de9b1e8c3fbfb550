#!/usr/bin/env bash
# Training across a link between two hosts (two private network namespaces, sim on one,
# learner on the other; launch_scripts/over_link.sh), STEPS env steps (default 20000) with 4
# landers over: a veth pair; the userspace link (lossy_link.py) with no delay or loss, which
# is its own cost; 5 ms each way; 5 ms and 2% loss each way (netem's `delay 5ms loss 2%`).
# Prints the learner's steps/s for each and the frames dropped; last line JSON.
# A benchmark, not a test. Usage: launch_scripts/bench-link.sh [STEPS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=${1:-20000}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
export LANDER="$root/target/release/lander" PY="$root/.venv/bin/python"
results=()
for link in "veth 0 0" "emulated 0 0" "emulated 5 0" "emulated 5 0.02"; do
    read -r kind delay loss <<< "$link"
    out=$(mktemp -d)
    result=$(LINK=$kind isolated bash launch_scripts/over_link.sh "$steps" "$delay" "$loss" "$out" |
        sed -n 's/^RESULT //p')
    "$PY" - "$result" "$kind" <<'PY'
import json, sys
r, kind = json.loads(sys.argv[1]), sys.argv[2]
dropped = sum(d["dropped"] for d in r["link"].values()) if r["link"] else 0
print(f"{kind:8} delay {r['delay_ms']} ms, loss {r['loss']}: {r['steps_per_s']} steps/s "
      f"({r['steps']} steps in {r['seconds']:.1f} s), frames dropped {dropped}, "
      f"commands repeated {r['sim']['commands_repeated']}")
PY
    results+=("{\"link\": \"$kind\", \"result\": $result}")
    rm -rf "$out"
done
(IFS=,; echo "[${results[*]}]")
