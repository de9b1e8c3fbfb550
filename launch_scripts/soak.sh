#!/usr/bin/env bash
# Soak: STEPS (default 1M) lock-step training steps over topics (16 landers, one sim process,
# a private network namespace), the resident memory and open file descriptors of the sim
# and the learner sampled every 10 s. Prints a line per sample, then per process the values
# after warm-up (the first sample at 20 s or later) and at the end, and the RSS slope, and
# the sims' counters (refused commands by reason) with the learner's dropped episodes;
# last line JSON. A benchmark, not a test. Usage: launch_scripts/soak.sh [STEPS] [LEARN FLAGS...]
# e.g. launch_scripts/soak.sh 3000000 --interface per-lander
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
steps=${1:-1000000}
shift $(( $# < 1 ? $# : 1 ))
landers=${LANDERS:-16}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
out=$(mktemp -d)
isolated bash -c '
    set -euo pipefail
    out=$1; steps=$2; n=$3; shift 3
    target/release/lander sim --landers "$n" & sim=$!
    .venv/bin/python launch_scripts/soak_probe.py --watch "$out/stats.json" & watch=$!
    trap "kill $sim $watch 2>/dev/null || true" EXIT
    sleep 2  # the watcher subscribed (a cold rclpy import takes a second or two)
    target/release/lander learn --landers "$n" --total-steps "$steps" --eval-every 0 \
        --policy "$out/p" --csv "$out/p.csv" --serve-episodes 1 --quiet "$@" > /dev/null & learner=$!
    start=$(date +%s)
    sample() {
        local t=$(( $(date +%s) - start ))
        for p in sim:$sim learner:$learner; do
            local name=${p%%:*} pid=${p#*:}
            [ -e /proc/$pid/status ] || continue
            local rss fds
            rss=$(awk "/^VmRSS/ {print \$2}" /proc/$pid/status)
            fds=$(ls /proc/$pid/fd | wc -l)
            echo "$t,$name,$rss,$fds" | tee -a "$out/samples.csv" >&2
        done
    }
    echo "seconds,process,rss_kb,fds" > "$out/samples.csv"
    while kill -0 $learner 2>/dev/null; do sample; sleep 10; done
    wait $learner
    sleep 1  # the last sim_status
    .venv/bin/python launch_scripts/soak_probe.py "$n" "$out/stats.json" > "$out/counters.json"
' soak "$out" "$steps" "$landers" "$@"
python3 - "$out" <<'PY'
import csv, json, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/samples.csv")))
counters = json.load(open(f"{out}/counters.json"))
summary = {"counters": counters}
for name in ("sim", "learner"):
    s = [r for r in rows if r["process"] == name]
    warm = [r for r in s if int(r["seconds"]) >= 20] or s
    t = [int(r["seconds"]) for r in warm]
    rss = [int(r["rss_kb"]) for r in warm]
    n = len(t)
    mt, mr = sum(t) / n, sum(rss) / n
    var = sum((x - mt) ** 2 for x in t)
    slope = sum((x - mt) * (y - mr) for x, y in zip(t, rss)) / var * 60 if var else 0.0
    summary[name] = {
        "rss_kb_after_warmup": rss[0], "rss_kb_end": rss[-1],
        "rss_change": round(rss[-1] / rss[0] - 1, 4), "rss_slope_kb_per_min": round(slope, 1),
        "fds_after_warmup": int(warm[0]["fds"]), "fds_end": int(warm[-1]["fds"]),
        "samples": len(s),
    }
    print(f"{name}: RSS {rss[0]} kB at {t[0]} s -> {rss[-1]} kB at {t[-1]} s "
          f"({100 * summary[name]['rss_change']:+.1f}%, slope {slope:+.0f} kB/min), "
          f"fds {warm[0]['fds']} -> {warm[-1]['fds']}")
print(f"refused commands: {counters['refused']}; repeated {counters['commands_repeated']}; "
      f"episodes dropped by the learner: {counters['learner']['episodes_dropped']}")
print(json.dumps(summary))
PY
