#!/usr/bin/env bash
# Benchmark of the learner (issue goals): for each seed, train 800k env steps over topics
# with the defaults (16 landers, one sim process), then evaluate the greedy policy through
# the sim node on seeds 10000..10099. Prints, per seed, the batch mean return around 100k,
# 200k, 400k, 600k and 800k steps, the training wall time and the evaluation; last line JSON.
# Usage: launch_scripts/bench-learn.sh [SEEDS (default "0 1 2")] [TOTAL_STEPS (800000)]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
seeds=${1:-"0 1 2"}
total=${2:-800000}
landers=${LANDERS:-16}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
out=$(mktemp -d)
for seed in $seeds; do
    echo "seed $seed: training $total steps with $landers landers" >&2
    isolated bash -c '
        set -euo pipefail
        lander=target/release/lander; out=$1; seed=$2; total=$3; n=$4
        "$lander" sim --landers "$n" & sim=$!
        trap "kill $sim 2>/dev/null || true" EXIT
        start=$(date +%s%N)
        "$lander" learn --landers "$n" --seed "$seed" --total-steps "$total" \
            --policy "$out/policy-$seed" --csv "$out/progress-$seed.csv" --serve-episodes 1 --quiet >/dev/null
        echo $(( ($(date +%s%N) - start) / 1000000 )) > "$out/wall-$seed"
        "$lander" eval --policy "$out/policy-$seed" --namespace /lander_0 --episodes 100 --seed 10000 \
            | tail -n 1 > "$out/eval-$seed.json"
    ' bench "$out" "$seed" "$total" "$landers"
done
python3 - "$out" "$total" $seeds <<'PY'
import csv, json, statistics, sys
out, total, seeds = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
marks = [m for m in (100_000, 200_000, 400_000, 600_000, 800_000) if m <= total] or [total]
runs = []
for seed in seeds:
    rows = list(csv.DictReader(open(f"{out}/progress-{seed}.csv")))
    steps = [int(r["env_steps"]) for r in rows]
    def around(m):
        # Mean of the batches within ±3 batches of the mark (batches are ~8000 steps).
        i = min(range(len(steps)), key=lambda k: abs(steps[k] - m))
        near = [float(r["mean_return"]) for r in rows[max(0, i - 2): i + 1]]
        return sum(near) / len(near)
    curve = {str(m): round(around(m), 1) for m in marks}
    wall = int(open(f"{out}/wall-{seed}").read()) / 1000
    ev = json.load(open(f"{out}/eval-{seed}.json"))
    runs.append({"seed": int(seed), "mean_return": curve, "train_wall_s": round(wall, 1), "greedy_eval": ev})
    print(f"seed {seed}: " + "  ".join(f"{int(m)//1000}k {v:7.1f}" for m, v in curve.items())
          + f"  | wall {wall:5.1f} s | greedy on 10000..10099: mean {ev['mean_return']:.1f}, "
          f"landed {100*ev['landed']:.0f}%, crashed {100*ev['crashed']:.0f}%, truncated {100*ev['truncated']:.0f}%")
last = str(marks[-1])
summary = {
    "runs": runs,
    "median_mean_return_at_end": statistics.median(r["mean_return"][last] for r in runs),
    "median_train_wall_s": statistics.median(r["train_wall_s"] for r in runs),
    "total_steps": total,
}
print(f"median batch mean return at {int(last)//1000}k: {summary['median_mean_return_at_end']:.1f}; "
      f"median wall {summary['median_train_wall_s']:.1f} s")
print(json.dumps(summary))
PY
