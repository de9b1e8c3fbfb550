#!/usr/bin/env bash
# Sim hosts feeding one learner through a Zenoh router, each host a network namespace joined
# to the router's by a veth pair (inside a private namespace: nothing reaches a real
# network): the learner's steps/s with one sim host of 16 landers, then with three, each
# STEPS training steps without evaluations (the same seed). Every process is a Zenoh client
# of the router (docs/zenoh.md, "Across hosts"). Each run also says how busy the machine's
# cores were meanwhile (from /proc/stat) and the CPU time each process took: the bound when
# more hosts bring no more steps.
# Usage: launch_scripts/bench-hosts.sh [STEPS (default 200000)]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=${1:-200000}
bash launch_scripts/setup.sh rust >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
out=$(mktemp -d)
cpu() { awk '/^cpu / { print $2 + $3 + $4 + $6 + $7 + $8, $5 }' /proc/stat; }  # busy idle
for hosts in 1 3; do
    read -r busy0 idle0 < <(cpu)
    isolated bash -c '
        set -euo pipefail
        lander=$PWD/target/release/lander hosts=$1 steps=$2 out=$3
        [ "$(ip -o link | wc -l)" = 1 ] || { echo "bench-hosts: needs a private network namespace" >&2; exit 1; }
        export RMW_IMPLEMENTATION=rmw_zenoh_cpp
        pids=()
        trap "kill \${pids[*]} 2>/dev/null || true" EXIT
        client() { echo "mode=\"client\";connect/endpoints=[\"tcp/$1:7447\"]"; }
        host() {  # host N: a namespace joined to this one by 10.79.N.0/24; its pid in $host_pid
            local n=$1
            unshare --net sleep 3600 & host_pid=$!; pids+=($host_pid)
            sleep 0.1
            ip link add "r$n" type veth peer name "h$n"; ip link set "h$n" netns $host_pid
            ip addr add "10.79.$n.1/24" dev "r$n"; ip link set "r$n" up
            nsenter -t $host_pid -n sh -c "ip link set lo up; ip addr add 10.79.$n.2/24 dev h$n; ip link set h$n up"
        }
        "$lander" router --listen tcp/0.0.0.0:7447 2>"$out/router.txt" & pids+=($!); router=$!
        for _ in $(seq 100); do grep -q listening "$out/router.txt" && break; sleep 0.05; done
        namespaces=() sims=()
        for k in $(seq "$hosts"); do
            host "$k"
            ZENOH_CONFIG_OVERRIDE=$(client "10.79.$k.1") nsenter -t "$host_pid" -n \
                "$lander" sim --landers 16 --namespace "/lander$k" --seed $((16 * k)) --no-markers 2>/dev/null & pids+=($!); sims+=($!)
            namespaces+=(--namespace "/lander$k")
        done
        host 9
        cpu_seconds() { awk -v hz="$(getconf CLK_TCK)" '\''{ printf "%.1f", ($14 + $15) / hz }'\'' "/proc/$1/stat"; }
        TIMEFORMAT="learner: %R s, %U s user and %S s system"
        time ZENOH_CONFIG_OVERRIDE=$(client 10.79.9.1) nsenter -t "$host_pid" -n "$lander" learn --landers 16 "${namespaces[@]}" \
            --total-steps "$steps" --max-steps "$steps" --eval-every 0 --quiet \
            --policy "$out/policy-$hosts" --csv "$out/progress-$hosts.csv" --serve-episodes 1 >/dev/null 2>&1 || true
        echo "CPU seconds: router $(cpu_seconds $router); sims$(for p in "${sims[@]}"; do printf " %s" "$(cpu_seconds "$p")"; done)"
    ' bench "$hosts" "$steps" "$out"
    read -r busy1 idle1 < <(cpu)
    busy=$(awk -v b=$((busy1 - busy0)) -v i=$((idle1 - idle0)) 'BEGIN { printf "%.0f", 100 * b / (b + i) }')
    tail -n 1 "$out/progress-$hosts.csv" | awk -F, -v h="$hosts" -v busy="$busy" -v cores="$(nproc)" \
        '{ printf "%s sim host(s) of 16 landers: %d steps in %.1f s, %.0f steps/s; the %d cores %s%% busy meanwhile\n", h, $1, $2, $1 / $2, cores, busy }'
done
