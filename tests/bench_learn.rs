//! `lander bench learn`: the training loop on in-process landers, end to end through the
//! CLI (no DDS), with a greedy evaluation during training and the best policy served.
use std::path::Path;
use std::process::{Command, Output};

/// `lander bench learn --quiet ARGS --out OUT`, which must succeed.
fn bench_learn(args: &[&str], out: &Path) -> Output {
    let run = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["bench", "learn", "--quiet"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    run
}

#[test]
fn a_short_in_process_run_reports_every_seed_and_serves_the_best_policy() {
    let out = tempfile::tempdir().unwrap();
    let run = bench_learn(
        &[
            "--seeds",
            "3,4",
            "--landers",
            "2",
            "--total-steps",
            "3000",
            "--steps-per-batch",
            "1000",
            "--baseline",
            "value",
            "--epochs",
            "2",
            "--target-kl",
            "0.05",
            "--eval-every",
            "1",
            "--eval-episodes",
            "2",
            "--report-episodes",
            "3",
        ],
        out.path(),
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    let summary: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for r in runs {
        assert_eq!(r["greedy"]["episodes"], 3, "{r}");
        assert_eq!(r["sampled"]["episodes"], 3, "{r}");
        assert_eq!(r["best_validation"]["episodes"], 2, "{r}");
        // Below the landing bar at 3000 steps, the run went on to the default cap (1.875x),
        // and reports the policy it served at 3000 beside the one it serves now.
        assert!(r["landed_at_steps"].is_null(), "{r}");
        assert!(r["trained_steps"].as_u64().unwrap() >= 5625, "{r}");
        assert_eq!(r["greedy_at_total"]["episodes"], 3, "{r}");
        let seed = r["seed"].to_string();
        assert!(out
            .path()
            .join(&seed)
            .join("policy-best.safetensors")
            .exists());
        assert!(out
            .path()
            .join(&seed)
            .join("policy-best-at-budget.safetensors")
            .exists());
        assert!(out.path().join(&seed).join("progress.csv").exists());
    }
    assert!(summary["median_greedy_mean_return"].is_f64());
    assert_eq!(summary["passed"], 0, "{summary}");
    assert!(summary["median_landed_at_steps"].is_null(), "{summary}");
}

/// The update runs on a thread of its own while the landers fly the next batch (the
/// default): its minibatches are shuffled by a generator of its own, because sharing
/// libtorch's with the landers' sampling made a run depend on the threads' timing.
#[test]
fn an_overlapped_run_in_process_is_the_same_run_every_time() {
    let run = || {
        let out = tempfile::tempdir().unwrap();
        bench_learn(
            &[
                "--seeds",
                "5",
                "--landers",
                "4",
                "--total-steps",
                "4000",
                "--steps-per-batch",
                "500",
                "--eval-every",
                "0",
                "--report-episodes",
                "2",
            ],
            out.path(),
        );
        let csv = std::fs::read_to_string(out.path().join("5").join("progress.csv")).unwrap();
        // Every column but the wall time.
        let rows: Vec<Vec<String>> = csv
            .lines()
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != 1)
                    .map(|(_, v)| v.to_string())
                    .collect()
            })
            .collect();
        assert_eq!(rows[0][1], "mean_return", "{}", csv.lines().next().unwrap());
        rows
    };
    let first = run();
    assert!(first.len() >= 8, "{first:?}");
    assert_eq!(first, run());
}

/// The Gaussian actor learnt at the categorical's rate (0.005), where on seeds 0, 1 and 3
/// its first update moved the policy by a KL of 6.6–11.2 (Adam carrying the unbounded mean
/// on after the clip had zeroed its gradient), and half the seeds ended crashing every
/// episode, the main throttle's mean far outside [−1, 1].
/// With the continuous lander's own defaults (0.002, GAE) the first update stays near the
/// policy that flew its batch; the old rate is run beside them, so the test can fail.
#[test]
fn regression_the_continuous_defaults_keep_the_first_update_near_its_policy() {
    let first_kl = |seed: &str, extra: &[&str]| {
        let out = tempfile::tempdir().unwrap();
        let mut args = vec![
            "--continuous",
            "--seeds",
            seed,
            "--total-steps",
            "6000",
            "--eval-every",
            "0",
            "--report-episodes",
            "1",
        ];
        args.extend_from_slice(extra);
        bench_learn(&args, out.path());
        let path = out.path().join(seed).join("progress.csv");
        let mut rows = csv::Reader::from_path(path).unwrap();
        let row: lander::learn::run_log::ProgressRow = rows.deserialize().next().unwrap().unwrap();
        row.kl
    };
    let old = first_kl(
        "1",
        &[
            "--lr",
            "0.005",
            "--gae-lambda",
            "none",
            "--bounded-mean",
            "false",
            "--state-dependent-std",
            "false",
            "--bootstrap-truncated",
            "false",
        ],
    );
    assert!(old > 1.0, "the old rate's first KL: {old}");
    for seed in ["0", "1", "3"] {
        let kl = first_kl(seed, &[]);
        assert!(kl < 0.1, "seed {seed}: the first update's KL {kl}");
    }
}

/// MKL inside libtorch runs its generic kernels on CPUs it does not take for Intel's
/// unless the binary answers its vendor check (src/main.rs): 800k in-process steps took
/// 25 s instead of 16 s on an AMD EPYC. Without the answer (or its export) libtorch's call binds
/// to MKL's own answer; glibc's loader says where it bound.
#[test]
fn regression_libtorch_s_mkl_asks_the_binary_whether_to_use_its_fast_kernels() {
    let log = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_lander"))
        .arg("--version")
        .env("LD_BIND_NOW", "1")
        .env("LD_DEBUG", "bindings")
        .env("LD_DEBUG_OUTPUT", log.path().join("ld"))
        .output()
        .unwrap();
    assert!(run.status.success());
    let bindings: String = std::fs::read_dir(log.path())
        .unwrap()
        .map(|f| std::fs::read_to_string(f.unwrap().path()).unwrap())
        .collect();
    let binding = bindings
        .lines()
        .find(|l| l.ends_with("`mkl_serv_intel_cpu_true'"))
        .expect("libtorch_cpu.so calls mkl_serv_intel_cpu_true");
    let to = binding.split(" to ").nth(1).unwrap();
    assert!(
        binding.contains("libtorch_cpu.so") && to.contains("lander ["),
        "{binding}"
    );
}
