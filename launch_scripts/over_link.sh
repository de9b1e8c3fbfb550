#!/usr/bin/env bash
# Training across a link between two hosts: `lander sim --landers 4` in this network namespace
# (host A, 10.77.0.1) and `lander learn` in a second one (host B, 10.77.0.2), discovery over
# the subnet. With DELAY_MS and LOSS both 0 the link is a veth pair (unless LINK=emulated is
# in the environment); otherwise lossy_link.py forwards the frames between two TAP devices
# after DELAY_MS, dropping each with probability LOSS (netem's `delay` and `loss`, which this
# kernel lacks). Trains STEPS env steps with
# 1000-step batches; the last line is `RESULT {json}`: steps, learning seconds and steps/s
# from the learner's CSV, the link's frame counts, and the sim's counters.
# Run inside a private network namespace (tests: run_isolated; by hand: bench-link.sh) with
# $LANDER (the binary) and $PY (the venv's python) set.
# Usage: over_link.sh STEPS DELAY_MS LOSS OUT_DIR
set -euo pipefail
steps=$1 delay=$2 loss=$3 out=$4
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
interop="$here/../tests/interop"
if [ "$(ip -o link | wc -l)" != 1 ]; then
    echo "over_link.sh needs a private network namespace with only loopback" >&2
    exit 2
fi
unshare --net sleep 3600 & host_b=$!
sim='' link=''
trap 'kill $host_b $sim $link 2>/dev/null || true' EXIT
if [ "$delay" = 0 ] && [ "$loss" = 0 ] && [ "${LINK:-}" != emulated ]; then
    ip link add lander_a type veth peer name lander_b
else
    "$PY" "$here/lossy_link.py" lander_a lander_b --delay-ms "$delay" --loss "$loss" \
        > "$out/link.txt" & link=$!
    for _ in $(seq 200); do grep -q ready "$out/link.txt" 2>/dev/null && break; sleep 0.05; done
    grep -q ready "$out/link.txt" || { echo "lossy_link.py did not start" >&2; exit 1; }
fi
ip link set lander_b netns $host_b
ip addr add 10.77.0.1/24 dev lander_a
ip link set lander_a up
nsenter -t $host_b -n sh -c \
    'ip link set lo up; ip addr add 10.77.0.2/24 dev lander_b; ip link set lander_b up'
export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
"$LANDER" sim --landers 4 --no-markers > "$out/sim.txt" 2>&1 & sim=$!
learn_status=0
nsenter -t $host_b -n "$LANDER" learn --landers 4 --total-steps "$steps" --steps-per-batch 1000 \
    --eval-every 0 --quiet --serve-episodes 1 --policy "$out/p" --csv "$out/p.csv" \
    > "$out/learn.txt" 2>&1 || learn_status=$?
sleep 0.6 # a sim_status after the last command
(cd "$interop" && timeout 60 "$PY" sim_counters.py /lander 4 > "$out/counters.txt")
counters=$(sed -n 's/^RESULT //p' "$out/counters.txt")
kill -TERM $sim
wait $sim
link_counts=null
if [ -n "$link" ]; then
    kill -TERM $link
    wait $link
    link_counts=$(tail -n 1 "$out/link.txt")
fi
# Steps and seconds between the first and last CSV rows: the learning, not the start-up.
read -r first_steps first_secs last_steps last_secs < <(awk -F, \
    'NR == 2 {s0 = $1; t0 = $2} NR > 1 {s = $1; t = $2} END {print s0, t0, s, t}' "$out/p.csv")
rate=$(awk -v a="$first_steps" -v b="$last_steps" -v s="$first_secs" -v t="$last_secs" \
    'BEGIN {printf "%.0f", (b - a) / (t - s)}')
echo "RESULT {\"learner\": $learn_status, \"steps\": $last_steps, \"seconds\": $last_secs," \
    "\"steps_per_s\": $rate, \"delay_ms\": $delay, \"loss\": $loss, \"link\": $link_counts," \
    "\"sim\": $counters}"
