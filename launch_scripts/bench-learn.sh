#!/usr/bin/env bash
# Benchmark of the learner over topics: for each seed, train TOTAL_STEPS env steps with the
# defaults (16 landers, one sim process, a private network namespace; past TOTAL_STEPS on
# while the best validation is below the landing bar, up to --max-steps), then evaluate the
# served policy (the best greedy one, POLICY-best) on seeds 10000..10099, greedy and
# sampled, and the policy the run served at exactly TOTAL_STEPS (POLICY-best-at-budget, when
# it went past). Prints per seed the batch mean return around 100k, 200k, 400k, 600k and 800k
# steps, the batch landed fraction at the end, the steps to the landing bar (on validation)
# and trained, the training wall time (greedy evaluations during training included) and the
# evaluations; last line JSON with the medians and the pass counts. The
# learning curves (batch mean return against env steps, one line per seed) go to
# curve.svg beside the runs' CSVs, whose folder the script names.
# Usage: launch_scripts/bench-learn.sh [SEEDS (default "0 1 2")] [TOTAL_STEPS (800000)] [LEARN FLAGS...]
# e.g. launch_scripts/bench-learn.sh "0" 800000 --continuous (the flag reaches the sim too).
# LANDERS=N sets the landers in the sim process and the learner (default 16).
# The middleware is ROS 2's choice: RMW_IMPLEMENTATION=rmw_zenoh_cpp runs every process over
# Zenoh, with a `lander router` beside them in the namespace (unset: DDS).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
seeds=${1:-"0 1 2"}
total=${2:-800000}
shift $(( $# < 2 ? $# : 2 ))
landers=${LANDERS:-16}
sim_flags=()
for flag in "$@"; do
    [ "$flag" = "--continuous" ] && sim_flags+=(--continuous)
done
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
out=$(mktemp -d)
for seed in $seeds; do
    echo "seed $seed: training $total steps with $landers landers $*" >&2
    isolated bash -c '
        set -euo pipefail
        lander=target/release/lander; out=$1; seed=$2; total=$3; n=$4; sim_flags=$5; shift 5
        router=""
        if [ "${RMW_IMPLEMENTATION:-}" = rmw_zenoh_cpp ]; then
            "$lander" router 2>/dev/null & router=$!
        fi
        # shellcheck disable=SC2086
        "$lander" sim --landers "$n" $sim_flags & sim=$!
        trap "kill $sim $router 2>/dev/null || true" EXIT
        start=$(date +%s%N)
        "$lander" learn --landers "$n" --seed "$seed" --total-steps "$total" \
            --policy "$out/policy-$seed" --csv "$out/progress-$seed.csv" --serve-episodes 1 --quiet "$@" >/dev/null
        echo $(( ($(date +%s%N) - start) / 1000000 )) > "$out/wall-$seed"
        served="$out/policy-$seed-best"; [ -e "$served.safetensors" ] || served="$out/policy-$seed"
        for mode in greedy sampled; do
            flag=""; [ "$mode" = sampled ] && flag="--sample"
            # shellcheck disable=SC2086
            "$lander" eval --policy "$served" --landers "$n" --episodes 100 --seed 10000 $flag \
                | tail -n 1 > "$out/$mode-$seed.json"
        done
        at_budget="$out/policy-$seed-best-at-budget"
        if [ -e "$at_budget.safetensors" ]; then
            "$lander" eval --policy "$at_budget" --landers "$n" --episodes 100 --seed 10000 \
                | tail -n 1 > "$out/at-budget-$seed.json"
        else
            cp "$out/greedy-$seed.json" "$out/at-budget-$seed.json"
        fi
    ' bench "$out" "$seed" "$total" "$landers" "${sim_flags[*]:-}" "$@"
done
curves=()
for seed in $seeds; do
    cp "$out/progress-$seed.csv" "$out/seed-$seed.csv"
    curves+=("$out/seed-$seed.csv")
done
target/release/lander plot "${curves[@]}" --smooth 3 --out "$out/curve.svg" \
    --title "batch mean return, $landers landers over topics" >&2
echo "runs, curves and figure in $out" >&2
python3 - "$out" "$total" $seeds <<'PY'
import csv, json, statistics, sys
out, total, seeds = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
marks = [m for m in (100_000, 200_000, 400_000, 600_000, 800_000) if m <= total] or [total]
runs = []
for seed in seeds:
    rows = list(csv.DictReader(open(f"{out}/progress-{seed}.csv")))
    steps = [int(r["env_steps"]) for r in rows]
    def around(m, column):
        # Mean of the three batches up to the one nearest the mark.
        i = min(range(len(steps)), key=lambda k: abs(steps[k] - m))
        near = [float(r[column]) for r in rows[max(0, i - 2): i + 1]]
        return sum(near) / len(near)
    curve = {str(m): round(around(m, "mean_return"), 1) for m in marks}
    wall = int(open(f"{out}/wall-{seed}").read()) / 1000
    greedy = json.load(open(f"{out}/greedy-{seed}.json"))
    sampled = json.load(open(f"{out}/sampled-{seed}.json"))
    at_budget = json.load(open(f"{out}/at-budget-{seed}.json"))
    landed_at = next((int(r["landed_at_steps"]) for r in rows if r.get("landed_at_steps")), None)
    runs.append({"seed": int(seed), "mean_return": curve, "batch_landed_at_end": around(total, "landed"),
                 "train_wall_s": round(wall, 1), "trained_steps": steps[-1], "landed_at_steps": landed_at,
                 "greedy_at_total": at_budget, "greedy": greedy, "sampled": sampled})
    ev = lambda e: (f"mean {e['mean_return']:.1f} (std {e['std_return']:.1f}), landed {100*e['landed']:.0f}%, "
                    f"crashed {100*e['crashed']:.0f}%, truncated {100*e['truncated']:.0f}%")
    print(f"seed {seed}: " + "  ".join(f"{int(m)//1000}k {v:7.1f}" for m, v in curve.items())
          + f" | batch landed {100*runs[-1]['batch_landed_at_end']:.0f}% | wall {wall:5.1f} s"
          + f" | landed at {landed_at if landed_at is not None else 'never'} of {steps[-1]} steps"
          + f" | greedy at the budget {ev(at_budget)} | greedy {ev(greedy)} | sampled {ev(sampled)}")
last = str(marks[-1])
passes = lambda e: e["mean_return"] >= 200 and e["landed"] >= 0.9
landed = [r["landed_at_steps"] for r in runs if r["landed_at_steps"] is not None]
summary = {
    "runs": runs,
    "median_mean_return_at_end": statistics.median(r["mean_return"][last] for r in runs),
    "median_greedy_mean_return": statistics.median(r["greedy"]["mean_return"] for r in runs),
    "min_greedy_landed": min(r["greedy"]["landed"] for r in runs),
    "median_train_wall_s": statistics.median(r["train_wall_s"] for r in runs),
    "total_steps": total,
    # The README's bar: greedy mean >= 200 and >= 90% landed on seeds 10000..10099.
    "passed": sum(passes(r["greedy"]) for r in runs),
    "passed_at_total": sum(passes(r["greedy_at_total"]) for r in runs),
    "median_landed_at_steps": statistics.median(landed) if landed else None,
    "max_landed_at_steps": max(landed) if landed else None,
}
print(f"median batch mean return at {int(last)//1000}k: {summary['median_mean_return_at_end']:.1f}; "
      f"median greedy mean return {summary['median_greedy_mean_return']:.1f}, "
      f"lowest greedy landed {100*summary['min_greedy_landed']:.0f}%; median wall {summary['median_train_wall_s']:.1f} s; "
      f"passed {summary['passed']} of {len(runs)} ({summary['passed_at_total']} at {total // 1000}k); "
      f"median steps to the bar {summary['median_landed_at_steps']}")
print(json.dumps(summary))
PY
