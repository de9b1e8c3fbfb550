#!/usr/bin/env bash
# DDS against Zenoh, alternating, each run in a private network namespace of its own:
# `lander bench topics` with one lander (lock-step round trips) and with 16 landers through
# the batch endpoint (steps/s beside the in-process baseline of the same run), ROUNDS times.
# Zenoh runs with a `lander router` beside it, as rmw_zenoh runs with rmw_zenohd.
# Usage: launch_scripts/bench-middleware.sh [ROUNDS (default 2)] [STEPS for 16 landers (200000)]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
rounds=${1:-2}
steps=${2:-200000}
bash launch_scripts/setup.sh rust >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
for round in $(seq "$rounds"); do
    for middleware in dds zenoh; do
        isolated bash -c '
            set -euo pipefail
            lander=target/release/lander middleware=$1 round=$2 steps=$3
            if [ "$middleware" = zenoh ]; then
                export RMW_IMPLEMENTATION=rmw_zenoh_cpp
                "$lander" router 2>/dev/null & router=$!
                trap "kill $router 2>/dev/null || true" EXIT
            fi
            echo "== round $round, $middleware, one lander"
            "$lander" bench topics --steps 5000
            echo "== round $round, $middleware, 16 landers through the batch endpoint"
            "$lander" bench topics --landers 16 --steps "$steps"
        ' bench "$middleware" "$round" "$steps"
    done
done
