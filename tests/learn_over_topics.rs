//! A short REINFORCE run over real topics (sim node + learner, own network namespace), the
//! checkpoint it writes, resuming it, and serving and evaluating the saved policy.
mod common;

use common::{result_json, run_isolated};
use lander::learn::checkpoint;
use lander::learn::run_log::ProgressRow;

#[test]
fn short_training_run_checkpoints_resumes_and_serves() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    // Three landers and five validation episodes: an evaluation flies three seeds, then
    // two while the third lander trains.
    let learn = "\"$LANDER\" learn --landers 3 --steps-per-batch 1000 --quiet \
                 --epochs 2 --target-kl 0.5 --eval-every 2 --eval-episodes 5";
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 3 & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             (cd \"$INTEROP\" && timeout 120 \"$PY\" echo_stats.py 4 {d}/echo.ready > {d}/stats.txt) & echo_pid=$!\n\
             for _ in $(seq 600); do [ -e {d}/echo.ready ] && break; sleep 0.1; done\n\
             timeout 120 {learn} --total-steps 3000 --max-steps 5000 --policy {d}/p --csv {d}/p.csv --tensorboard {d}/tb --serve-episodes 2 > {d}/first.txt\n\
             cp {d}/p.safetensors {d}/first.safetensors\n\
             cp {d}/p-best.safetensors {d}/first-best.safetensors\n\
             timeout 120 \"$LANDER\" eval --policy {d}/first-best --landers 3 --episodes 5 --seed 20000 \
                 --episodes-csv {d}/best.csv > {d}/best.txt\n\
             timeout 120 {learn} --total-steps 6000 --max-steps 6000 --policy {d}/p --csv {d}/p.csv --tensorboard {d}/tb --resume --serve-episodes 1 > {d}/resumed.txt\n\
             (cd \"$INTEROP\" && \"$PY\" read_tensorboard.py {d}/tb > {d}/tb.txt)\n\
             wait $echo_pid\n\
             timeout 120 \"$LANDER\" control --policy {d}/p --namespace /lander_0 --episodes 2 > {d}/control.txt\n\
             timeout 120 \"$LANDER\" eval --policy {d}/p --namespace /lander_1 --episodes 3 --seed 10000 > {d}/eval.txt\n\
             \"$LANDER\" sim --mode real-time --namespace /rt & rt=$!\n\
             timeout 120 \"$LANDER\" control --policy {d}/p --namespace /rt --episodes 1 > {d}/realtime.txt\n\
             kill $rt\n\
             \"$PY\" -c 'import sys, json; from safetensors.numpy import load_file; \
                 print(json.dumps({{k: list(v.shape) for k, v in load_file(sys.argv[1]).items()}}))' \
                 {d}/p.safetensors > {d}/python.json\n\
             echo RESULT '{{}}'"
        ),
        51,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();

    // Training: finite losses logged, a checkpoint at the end.
    let csv = read("p.csv");
    let rows: Vec<Vec<Option<f64>>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().ok()).collect())
        .collect();
    assert_eq!(
        csv.lines().next().unwrap(),
        "env_steps,wall_seconds,mean_return,landed,episodes,loss,learning_rate,max_weight,kl,epochs,entropy,entropy_coef,eval_mean_return,eval_landed,eval_episodes,eval_landed_low,eval_landed_high,episodes_dropped,landed_at_steps"
    );
    assert!(rows.len() >= 6, "{csv}");
    let column = |name: &str| {
        csv.lines()
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == name)
            .unwrap()
    };
    let (loss, epochs, eval) = (column("loss"), column("epochs"), column("eval_mean_return"));
    let dropped = column("episodes_dropped");
    assert!(
        rows.iter()
            .all(|r| r[loss].unwrap().is_finite() && r[epochs] >= Some(1.0)),
        "{csv}"
    );
    // Nothing broke a stream here: no episode was thrown away.
    assert!(rows.iter().all(|r| r[dropped] == Some(0.0)), "{csv}");
    // A greedy evaluation every second update (and after the last), empty otherwise, with
    // its size and its landed fraction's interval beside it.
    assert!(rows[0][eval].is_none() && rows[1][eval].is_some(), "{csv}");
    let (size, landed) = (column("eval_episodes"), column("eval_landed"));
    let (low, high) = (column("eval_landed_low"), column("eval_landed_high"));
    for r in rows.iter().filter(|r| r[eval].is_some()) {
        assert_eq!(r[size], Some(5.0), "{csv}");
        assert!(
            r[low] <= r[landed] && r[landed] <= r[high] && r[high] <= Some(1.0),
            "{csv}"
        );
    }
    // TensorBoard, read by its own reader: every CSV number at the row's env steps, under
    // CleanRL's tags, the resumed run's events after the first run's (two event files).
    let tb = result_json(&read("tb.txt"));
    let scalars = |tag: &str| common::tensorboard_scalars(&tb, tag);
    for (tag, name) in [
        ("charts/episodic_return", "mean_return"),
        ("charts/landed_fraction", "landed"),
        ("charts/learning_rate", "learning_rate"),
        ("losses/policy_loss", "loss"),
        ("losses/approx_kl", "kl"),
        ("eval/episodic_return", "eval_mean_return"),
        ("eval/episodes", "eval_episodes"),
    ] {
        let c = column(name);
        let logged: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| Some((r[0].unwrap(), r[c]? as f32 as f64)))
            .collect();
        assert_eq!(scalars(tag), logged, "{tag}");
    }
    let sps = scalars("charts/SPS");
    assert_eq!(sps.len(), rows.len());
    assert!(sps.iter().all(|&(_, v)| v > 0.0), "{sps:?}");
    assert_eq!(std::fs::read_dir(dir.join("tb")).unwrap().count(), 2);
    // Train until it lands: an untrained policy is below the bar at 3000 steps, so the
    // first run went on to its cap (5000), said so, and landed_at_steps stayed empty.
    let landed_at = column("landed_at_steps");
    assert!(rows.iter().all(|r| r[landed_at].is_none()), "{csv}");
    let first_rows: Vec<_> = rows.iter().filter(|r| r[0] <= Some(5999.0)).collect();
    assert!(first_rows.last().unwrap()[0] >= Some(5000.0), "{csv}");
    assert!(
        read("first.txt").contains("was not met by"),
        "{}",
        read("first.txt")
    );
    assert!(read("first.txt").contains("best validation: mean return"));
    let best = checkpoint::sidecar_if_any(&dir.join("p-best"))
        .unwrap()
        .unwrap();
    let best_eval = best
        .eval
        .expect("the best checkpoint records its evaluation");
    assert_eq!(best_eval.episodes, 5);
    let evaluated: Vec<f64> = rows.iter().filter_map(|r| r[eval]).collect();
    assert!(evaluated.contains(&best_eval.mean_return), "{evaluated:?}");
    assert!(evaluated.iter().all(|&m| m <= best_eval.mean_return));
    let first = checkpoint::sidecar_if_any(&dir.join("first"))
        .unwrap()
        .unwrap();
    assert!(first.progress.env_steps >= 5000 && first.progress.env_steps < 6000);
    // The evaluation flew each validation seed once, from its reset: `lander eval` of the
    // best policy on the same seeds agrees (to float rounding: its batches of states differ).
    let again = result_line(&read("best.txt"));
    let during = checkpoint::sidecar_if_any(&dir.join("first-best"))
        .unwrap()
        .unwrap()
        .eval
        .unwrap();
    let mean = again["mean_return"].as_f64().unwrap();
    assert!(
        (mean - during.mean_return).abs() <= 1e-3 * mean.abs().max(1.0),
        "during training {during:?}, lander eval {again}"
    );
    assert_eq!(again["landed"].as_f64().unwrap(), during.landed);
    // Episode by episode, in seed order, each the policy's episode of that seed in-process.
    let (best, _) = checkpoint::load(&dir.join("first-best")).unwrap();
    let core = lander::local::LocalLanders::new(Default::default(), 1, 0).unwrap();
    let csv = read("best.csv");
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 5, "{csv}");
    for (row, seed) in rows.iter().zip(20000u64..) {
        let ours = &core.seeded(&best.actor, &[seed], false).unwrap()[0];
        assert_eq!(row[0], seed.to_string(), "{csv}");
        let theirs: f64 = row[1].parse().unwrap();
        let r = ours.episode.total_reward();
        assert!(
            (theirs - r).abs() <= 1e-3 * r.abs().max(1.0),
            "seed {seed}: {csv}"
        );
        assert_eq!(row[2], ours.episode.len().to_string(), "seed {seed}: {csv}");
    }

    // Resumed: the same run goes on (steps and updates continue, the CSV is appended).
    let (_, resumed) = checkpoint::load(&dir.join("p.safetensors")).unwrap();
    assert!(resumed.progress.env_steps >= 6000, "{:?}", resumed.progress);
    assert!(resumed.progress.updates > first.progress.updates);
    assert!(
        rows.windows(2).all(|w| w[1][0] > w[0][0]),
        "steps grow across the resume"
    );

    // Serving after training, the controller and eval complete episodes.
    for (file, episodes) in [
        ("first.txt", 2),
        ("resumed.txt", 1),
        ("control.txt", 2),
        ("eval.txt", 3),
    ] {
        let report = result_line(&read(file));
        assert_eq!(report["episodes"], episodes, "{file}: {report}");
        assert!(report["mean_return"].as_f64().unwrap().is_finite());
    }

    // Python's safetensors reads the checkpoint, with the documented names and shapes.
    let shapes: serde_json::Value = serde_json::from_str(&read("python.json")).unwrap();
    assert_eq!(shapes["actor.l0.weight"], serde_json::json!([64, 8]));
    assert_eq!(shapes["actor.l2.weight"], serde_json::json!([4, 64]));
    assert_eq!(shapes["adam.v.actor.l0.weight"], serde_json::json!([64, 8]));
    // The default value baseline's critic.
    assert_eq!(shapes["critic.l2.weight"], serde_json::json!([1, 64]));
    // Six actor and six critic tensors, each with Adam's two moments.
    assert_eq!(shapes.as_object().unwrap().len(), 36);

    // rclpy saw the statistics topic.
    let echoed = result_json(&read("stats.txt"));
    let stats = echoed["stats"].as_array().unwrap();
    assert!(stats.len() >= 4);
    assert!(stats
        .iter()
        .any(|s| s["phase"] == "training" && s["loss"].as_f64().unwrap().is_finite()));
    // The evaluation and the best one so far are on the topic too.
    assert!(
        stats
            .iter()
            .any(|s| s["eval_episodes"] == 5 && s["eval_mean_return"].is_f64()),
        "{stats:?}"
    );
    // So are the validation's interval and the steps to the bar (0: not met).
    assert!(
        stats.iter().any(
            |s| s["eval_landed_low"].as_f64() <= s["eval_landed_high"].as_f64()
                && s["eval_landed_high"].is_f64()
        ),
        "{stats:?}"
    );
    assert!(stats.iter().all(|s| s["landed_at_steps"] == 0), "{stats:?}");
    assert!(stats.iter().all(|s| s["landed_fraction"].is_f64()));
    // `ros2 node list`: one learner node for all the landers (it used to be one per lander,
    // plus one for the statistics).
    let learners: Vec<&str> = echoed["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str().filter(|n| n.contains("learner")))
        .collect();
    assert_eq!(learners, ["/lander/learner"], "{}", echoed["nodes"]);
}

/// The last JSON line a `lander` command printed.
fn result_line(out: &str) -> serde_json::Value {
    serde_json::from_str(out.lines().last().unwrap()).unwrap()
}

#[test]
fn corrupt_checkpoint_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("p.safetensors"), b"garbage").unwrap();
    // The checkpoint is read before DDS starts; isolated anyway, so a regression could not
    // reach the network.
    let out = run_isolated(
        &format!(
            "\"$LANDER\" eval --policy {}/p 2>&1 && echo 'RESULT \"ok\"' || echo 'RESULT \"failed\"'",
            dir.display()
        ),
        52,
    );
    assert_eq!(result_json(&out), "failed", "{out}");
    let err = out;
    assert!(err.contains("is not a readable safetensors file"), "{err}");
}

/// A discrete learner on continuous landers used to fly no-ops for the whole run, silently.
#[test]
fn learner_refuses_landers_of_the_other_action_space() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --continuous & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             if timeout 60 \"$LANDER\" learn --quiet --total-steps 100000 --policy {d}/p \
                 --csv {d}/p.csv 2>&1; then echo 'RESULT \"ok\"'; else echo 'RESULT \"failed\"'; fi"
        ),
        56,
    );
    assert_eq!(result_json(&out), "failed", "{out}");
    assert!(
        out.contains(
            "/lander/sim_status says the lander is continuous, but the policy is Categorical"
        ),
        "{out}"
    );
}

/// Over each lander's own topics (the other runs here take the batch endpoint).
#[test]
fn continuous_lander_learns_with_the_gaussian_actor() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --continuous --landers 2 & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             timeout 120 \"$LANDER\" learn --continuous --landers 2 --steps-per-batch 1000 --quiet \
                 --interface per-lander --total-steps 2000 --max-steps 2000 --eval-episodes 4 --policy {d}/g --csv {d}/g.csv --serve-episodes 1 | tail -n 1"
        ),
        53,
    );
    let report = result_line(&out);
    assert_eq!(report["episodes"], 1, "{report}");
    let (learner, sidecar) = checkpoint::load(&dir.join("g")).unwrap();
    assert_eq!(sidecar.actor, lander::learn::policy::ActorKind::Gaussian);
    // The continuous lander's own head: the mean bounded, the log-std an output per state.
    let head = learner.actor.gaussian_head();
    assert!(head.bounded_mean && head.state_std, "{head:?}");
    assert_eq!(
        learner.vs.variables()["actor.l2.weight"].size(),
        vec![4, 64]
    );
    assert!(!learner.vs.variables().contains_key("actor.log_std"));
}

/// A sim node that dies mid-training and comes back: the learner waits, drops the broken
/// episodes, and finishes the run.
#[test]
fn learner_survives_a_sim_restart() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim & sim=$!\n\
             timeout 120 \"$LANDER\" learn --steps-per-batch 1000 --total-steps 12000 --max-steps 12000 --eval-episodes 10 --quiet \
                 --policy {d}/r --csv {d}/r.csv --serve-episodes 1 > {d}/out.txt & learner=$!\n\
             for _ in $(seq 600); do [ -s {d}/r.csv ] && [ $(wc -l < {d}/r.csv) -ge 3 ] && break; sleep 0.05; done\n\
             kill -9 $sim; sleep 0.5\n\
             \"$LANDER\" sim & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             wait $learner\n\
             tail -n 1 {d}/out.txt"
        ),
        55,
    );
    let report = result_line(&out);
    assert_eq!(report["episodes"], 1, "{report}");
    let (_, sidecar) = checkpoint::load(&dir.join("r")).unwrap();
    assert!(
        sidecar.progress.env_steps >= 12000,
        "{:?}",
        sidecar.progress
    );
    // The episode the kill broke is counted in the CSV, as on the statistics topic.
    let csv = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let rows: Vec<ProgressRow> = csv::Reader::from_reader(csv.as_bytes())
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    let dropped: Vec<u64> = rows.iter().map(|r| r.episodes_dropped).collect();
    assert_eq!(dropped[0], 0, "{csv}");
    assert!(*dropped.last().unwrap() >= 1, "{csv}");
    assert!(dropped.windows(2).all(|w| w[0] <= w[1]), "{csv}");
}

/// Same seed, same run: a second run of one seed, against the sim the first one flew (its
/// landers mid-episode, their random streams moved on), logs the same CSV but for the wall
/// times: the learner starts lander i over from seed i, and the landers' groups take
/// turns, so neither the batches nor the policy that flew each step depend on timing.
#[test]
fn two_runs_of_one_seed_log_the_same_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    // Four landers in two pipeline groups; six validation episodes every second update
    // (four, then two while the others train).
    let learn = "\"$LANDER\" learn --landers 4 --steps-per-batch 1000 --total-steps 8000 \
                 --max-steps 8000 --eval-every 2 --eval-episodes 6 --seed 3 --quiet --serve-episodes 1";
    run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 4 & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             timeout 120 {learn} --policy {d}/a --csv {d}/a.csv > {d}/a.txt\n\
             timeout 120 {learn} --policy {d}/b --csv {d}/b.csv > {d}/b.txt"
        ),
        86,
    );
    let rows = |f: &str| -> Vec<ProgressRow> {
        let csv = std::fs::read_to_string(dir.join(f)).unwrap();
        csv::Reader::from_reader(csv.as_bytes())
            .deserialize::<ProgressRow>()
            .map(|r| ProgressRow {
                wall_seconds: 0.0,
                ..r.unwrap()
            })
            .collect()
    };
    let (a, b) = (rows("a.csv"), rows("b.csv"));
    assert_eq!(a.len(), 8);
    assert!(a.iter().filter(|r| r.eval_mean_return.is_some()).count() >= 4);
    assert_eq!(a, b, "two runs of seed 3");
    assert!(a.iter().all(|r| r.episodes_dropped == 0));
}

/// Several sim processes, one learner: `--namespace /a --namespace /b` drives both sims'
/// landers through their batch endpoints, one forward pass for all four.
#[test]
fn one_learner_trains_on_two_sim_processes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 2 --namespace /a & a=$!\n\
             \"$LANDER\" sim --landers 2 --namespace /b --seed 2 --no-clock & b=$!\n\
             trap 'kill $a $b 2>/dev/null || true' EXIT\n\
             timeout 120 \"$LANDER\" learn --landers 2 --namespace /a --namespace /b --quiet \
                 --steps-per-batch 1000 --total-steps 4000 --eval-every 0 --interface batched \
                 --policy {d}/p --csv {d}/p.csv --serve-episodes 1 > {d}/learn.txt\n\
             (cd \"$INTEROP\" && timeout 30 \"$PY\" sim_counters.py /a 2) > {d}/a.txt\n\
             (cd \"$INTEROP\" && timeout 30 \"$PY\" sim_counters.py /b 2) > {d}/b.txt\n\
             echo RESULT '{{}}'"
        ),
        57,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(tmp.path().join(f)).unwrap();
    let served = result_line(&read("learn.txt"));
    assert_eq!(served["episodes"], 1, "{served}");
    let (_, sidecar) = checkpoint::load(&tmp.path().join("p")).unwrap();
    assert!(sidecar.progress.env_steps >= 4000, "{:?}", sidecar.progress);
    // Both sims flew: each of the 4000 steps was one of their applied commands.
    let applied = |f: &str| result_json(&read(f))["commands_applied"].as_u64().unwrap();
    let (a, b) = (applied("a.txt"), applied("b.txt"));
    assert!(a >= 1000 && b >= 1000 && a + b >= 4000, "/a {a}, /b {b}");
}

/// `lander bench topics --landers N --sims 2` flies the landers through the batch
/// endpoint, then on their own topics, then split over two sims, then in-process, and
/// reports all four with the batch round trips (no timing asserted).
#[test]
fn bench_topics_with_landers_reports_the_batch_the_topics_two_sims_and_in_process() {
    let out = run_isolated(
        "\"$LANDER\" bench topics --landers 4 --sims 2 --steps 3000",
        58,
    );
    let f = result_line(&out);
    assert_eq!(f["landers"], 4, "{f}");
    assert_eq!(f["sims"], 2, "{f}");
    for k in [
        "steps_per_s",
        "round_trip_us_median",
        "round_trip_us_p99",
        "per_lander_steps_per_s",
        "split_steps_per_s",
        "split_round_trip_us_median",
        "split_round_trip_us_p99",
        "in_process_steps_per_s",
        "ratio",
    ] {
        let v = f[k].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{k}: {f}");
    }
    for split in ["", "split_"] {
        let (median, p99) = (
            f[format!("{split}round_trip_us_median")].as_f64().unwrap(),
            f[format!("{split}round_trip_us_p99")].as_f64().unwrap(),
        );
        assert!(median <= p99, "{f}");
    }
    assert!(out.contains("in 2 sim processes of 2"), "{out}");
}
