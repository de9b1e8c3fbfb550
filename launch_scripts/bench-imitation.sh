#!/usr/bin/env bash
# Benchmark of imitation learning over topics (16 landers, one sim process, a private
# network namespace). Phases, each timed:
#   expert    the expert (`lander expert --pilot`) on seeds 10000..10099;
#   record    `lander record` of the expert flying seeds 30000.. (the demonstrations);
#   bc        behaviour cloning from the first N recorded steps, for each budget N;
#   dagger    one DAgger run whose iterations end at the budgets (labels from `lander expert`);
#   eval      every BC and DAgger policy, greedy, on seeds 10000..10099 (`lander eval`);
#   finetune  REINFORCE from the 20k-label DAgger policy (`lander learn --init-from`, 200k
#             steps, no entropy bonus; by default --lr 0.001 --eval-every 5: a policy that
#             already lands is fine-tuned gently; --init-temperature 5: the clone's logits
#             divided by 5, so that it explores), its served policy evaluated the same way;
#   wide      the expert, BC-20000, DAgger-20000 and the fine-tuned policy on WIDE_EPISODES
#             seeds from 10000 (default 1000; 0 skips it), each episode in a CSV
#             (`--episodes-csv`), compared seed by seed with the expert's: 100 seeds tell
#             landing rates of 92% and 96% apart poorly, and the expert's own are not typical.
# Prints a table and, last, one JSON line; the figure (greedy mean return against labels,
# behaviour cloning, DAgger and the expert) goes to imitation.svg in the folder it names.
# Usage: launch_scripts/bench-imitation.sh
# [BUDGETS (default "1000 2000 5000 10000 20000 50000")] [FINETUNE LEARN FLAGS...]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
budgets=${1:-"1000 2000 5000 10000 20000 50000"}
shift $(( $# < 1 ? $# : 1 ))
[ $# -gt 0 ] || set -- --lr 0.001 --eval-every 5 --init-temperature 5
landers=${LANDERS:-16}
wide=${WIDE_EPISODES:-1000}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
out=$(mktemp -d)
isolated bash -c '
    set -euo pipefail
    lander=target/release/lander; out=$1; n=$2; budgets=$3; wide=$4; shift 4
    now() { date +%s%N; }
    phase() { echo $(( ($(now) - $2) / 1000000 )) > "$out/wall-$1"; }
    eval_greedy() { "$lander" eval --policy "$1" --landers "$n" --episodes 100 --seed 10000 | tail -n 1 > "$2"; }
    "$lander" sim --landers "$n" & sim=$!
    trap "kill $sim 2>/dev/null || true" EXIT

    echo "expert on the report seeds" >&2
    t=$(now)
    "$lander" expert --pilot --landers "$n" --seed 10000 --episodes 100 | tail -n 1 > "$out/expert.json"
    phase expert "$t"

    max=0; for b in $budgets; do [ "$b" -gt "$max" ] && max=$b; done
    # Heuristic episodes last about 300 steps; 20% more episodes than the largest budget needs.
    episodes=$(( max * 12 / 10 / 300 + n ))
    echo "recording $episodes expert episodes" >&2
    t=$(now)
    "$lander" record --landers "$n" --out "$out/demos" > "$out/record.txt" 2> "$out/record.err" & rec=$!
    for _ in $(seq 600); do grep -q recording "$out/record.err" 2>/dev/null && break; sleep 0.05; done
    "$lander" expert --pilot --landers "$n" --seed 30000 --episodes "$episodes" > /dev/null
    kill -INT $rec; wait $rec
    phase record "$t"

    echo "behaviour cloning" >&2
    t=$(now)
    for b in $budgets; do
        "$lander" clone --demos "$out/demos" --max-pairs "$b" --policy "$out/bc-$b" --csv "$out/bc-$b.csv" --quiet > /dev/null
    done
    phase bc "$t"

    echo "DAgger" >&2
    "$lander" expert & expert=$!
    trap "kill $sim $expert 2>/dev/null || true" EXIT
    t=$(now)
    "$lander" dagger --landers "$n" --labels "$(echo $budgets | tr " " ,)" --policy "$out/dagger" \
        --bag "$out/dagger-bag" --csv "$out/dagger.csv" --quiet > /dev/null
    phase dagger "$t"

    echo "evaluating" >&2
    t=$(now)
    for b in $budgets; do
        eval_greedy "$out/bc-$b" "$out/eval-bc-$b.json"
        eval_greedy "$out/dagger-$b" "$out/eval-dagger-$b.json"
    done
    phase eval "$t"

    echo "fine-tuning the 20000-label DAgger policy with REINFORCE" >&2
    t=$(now)
    # No entropy bonus: it is for exploring from scratch, and would blur the DAgger policy.
    "$lander" learn --landers "$n" --init-from "$out/dagger-20000" --total-steps 200000 --max-steps 200000 \
        --entropy-coef 0 --policy "$out/finetune" --csv "$out/finetune.csv" --serve-episodes 1 \
        --quiet "$@" > /dev/null
    served="$out/finetune-best"; [ -e "$served.safetensors" ] || served="$out/finetune"
    eval_greedy "$served" "$out/eval-finetune.json"
    phase finetune "$t"

    [ "$wide" -gt 0 ] || exit 0
    echo "the expert, BC-20000, DAgger-20000 and the fine-tuned policy on $wide seeds" >&2
    t=$(now)
    "$lander" expert --pilot --landers "$n" --seed 10000 --episodes "$wide" \
        --episodes-csv "$out/episodes-expert.csv" > /dev/null
    for p in bc-20000 dagger-20000; do
        [ -e "$out/$p.safetensors" ] || continue
        "$lander" eval --policy "$out/$p" --landers "$n" --episodes "$wide" --seed 10000 \
            --episodes-csv "$out/episodes-$p.csv" > /dev/null
    done
    "$lander" eval --policy "$served" --landers "$n" --episodes "$wide" --seed 10000 \
        --episodes-csv "$out/episodes-finetune.csv" > /dev/null
    phase wide "$t"
' bench "$out" "$landers" "$budgets" "$wide" "$@"
python3 - "$out" $budgets <<'PY'
import csv, json, os, sys
out, budgets = sys.argv[1], [int(b) for b in sys.argv[2:]]
load = lambda name: json.load(open(f"{out}/{name}"))
expert = load("expert.json")
phases = ("expert", "record", "bc", "dagger", "eval", "finetune", "wide")
wall = {p: int(open(f"{out}/wall-{p}").read()) / 1000 for p in phases if os.path.exists(f"{out}/wall-{p}")}
ev = lambda e: f"{e['mean_return']:7.1f} (std {e['std_return']:5.1f}), landed {100*e['landed']:3.0f}%"
print(f"expert (heuristic) on 10000..10099: {ev(expert)}")
print(f"{'labels':>7} | {'behaviour cloning':<34} | {'DAgger':<34}")
rows = []
for b in budgets:
    bc, dg = load(f"eval-bc-{b}.json"), load(f"eval-dagger-{b}.json")
    rows.append({"labels": b, "bc": bc, "dagger": dg})
    print(f"{b:>7} | {ev(bc):<34} | {ev(dg):<34}")
finetune = load("eval-finetune.json")
print(f"REINFORCE from DAgger-20000, 200k steps: {ev(finetune)}")
# Seed by seed on the wide set: a policy's landed share, and against the expert's episode of
# the same seed, the expert's landings it lost and the expert's failures it landed.
episodes = lambda name: {int(r["seed"]): r for r in csv.DictReader(open(f"{out}/episodes-{name}.csv"))}
wide = {}
if os.path.exists(f"{out}/episodes-expert.csv"):
    ex = episodes("expert")
    print(f"on seeds 10000..{10000 + len(ex) - 1}, against the expert's episode of each seed:")
    for name in ("expert", "bc-20000", "dagger-20000", "finetune"):
        if not os.path.exists(f"{out}/episodes-{name}.csv"):
            continue
        eps = episodes(name)
        landed = lambda e, s: e[s]["ending"] == "landed"
        w = {
            "episodes": len(eps),
            "mean_return": sum(float(e["return"]) for e in eps.values()) / len(eps),
            "landed": sum(landed(eps, s) for s in eps) / len(eps),
            "expert_landings_lost": sum(landed(ex, s) and not landed(eps, s) for s in eps),
            "expert_failures_landed": sum(not landed(ex, s) and landed(eps, s) for s in eps),
        }
        wide[name] = w
        print(f"  {name:>13}: mean return {w['mean_return']:6.1f}, landed {100*w['landed']:5.1f}%"
              + ("" if name == "expert" else
                 f", lost {w['expert_landings_lost']} of the expert's landings, landed"
                 f" {w['expert_failures_landed']} of its failures"))
print(f"(results in {out})")
print("wall time: " + ", ".join(f"{p} {s:.1f} s" for p, s in wall.items()) + f"; total {sum(wall.values()):.1f} s")
reach = [r["labels"] for r in rows
         if r["dagger"]["mean_return"] >= 0.95 * expert["mean_return"] and r["dagger"]["landed"] >= 0.95]
for name, key in (("behaviour cloning", "bc"), ("DAgger", "dagger")):
    with open(f"{out}/{name}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["labels", "mean_return", "landed"])
        for r in rows:
            w.writerow([r["labels"], r[key]["mean_return"], r[key]["landed"]])
with open(f"{out}/expert.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["labels", "mean_return"])
    for b in (budgets[0], budgets[-1]):
        w.writerow([b, expert["mean_return"]])
print(json.dumps({
    "expert": expert, "rows": rows, "finetune": finetune, "wide": wide, "wall_s": wall,
    "total_wall_s": round(sum(wall.values()), 1),
    "dagger_labels_to_95pct_of_expert": min(reach) if reach else None,
    "finetune_beats_expert": finetune["mean_return"] >= expert["mean_return"],
}))
PY
target/release/lander plot "$out/behaviour cloning.csv" "$out/DAgger.csv" "$out/expert.csv" --x labels --log-x \
    --out "$out/imitation.svg" --title "greedy mean return on seeds 10000..10099" >&2
echo "figure: $out/imitation.svg" >&2
