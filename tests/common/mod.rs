//! Shared by the integration tests: the recorded Gymnasium episodes shipped as fixtures
//! (launch_scripts/record-gymnasium.sh records them).
use lander::sim::scenario::RecordedEpisode;

#[allow(dead_code)]
pub fn reference_episodes() -> Vec<RecordedEpisode> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/reference");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .expect("the fixtures folder exists")
        .map(|e| e.expect("a readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    names.sort();
    let mut episodes = Vec::new();
    for name in &names {
        let text = std::fs::read_to_string(name).expect("fixture exists");
        episodes.extend(RecordedEpisode::parse_jsonl(&text).expect("fixture parses"));
    }
    // launch_scripts/record-gymnasium.sh records 70: a missing file must not pass unseen.
    assert_eq!(episodes.len(), 70, "{names:?}");
    episodes
}

/// The project's Python venv with rclpy, rosbags and lander_msgs (launch_scripts/setup.sh).
#[allow(dead_code)]
pub fn venv_python() -> std::path::PathBuf {
    let python = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: the interop tests need the project's venv (rclpy, lander_msgs); \
         run launch_scripts/setup.sh, or `cargo test --lib` for the unit tests alone",
        python.display()
    );
    python
}

/// Runs a bash `script` with `$LANDER` (the binary) and `$PY` (the venv's python) set, in a
/// private network namespace with only loopback when the machine allows one (as root, or
/// with unprivileged user namespaces), else with LOCALHOST discovery. DDS traffic never
/// leaves the host either way. `domain` must be unique per test: Fast DDS's shared-memory
/// transport crosses network namespaces.
#[allow(dead_code)]
pub fn run_isolated(script: &str, domain: u16) -> String {
    use std::process::Command;
    let unshare = ["--net", "--map-root-user --net"]
        .into_iter()
        .find(|flags| {
            Command::new("unshare")
                .args(flags.split(' '))
                .args(["--", "true"])
                .status()
                .is_ok_and(|s| s.success())
        });
    let body = format!("set -e\n{script}");
    let mut cmd = match unshare {
        Some(flags) => {
            let mut c = Command::new("unshare");
            c.args(flags.split(' ')).args([
                "--",
                "bash",
                "-c",
                &format!("ip link set lo up\n{body}"),
            ]);
            c
        }
        None => {
            let mut c = Command::new("bash");
            c.args(["-c", &body]);
            c
        }
    };
    let out = cmd
        .env("LANDER", env!("CARGO_BIN_EXE_lander"))
        .env("PY", venv_python())
        .env(
            "INTEROP",
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop"),
        )
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("PYTHONUNBUFFERED", "1")
        .output()
        .expect("bash runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "isolated script failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status
    );
    stdout
}

/// The JSON a test script printed on its `RESULT ` line.
#[allow(dead_code)]
pub fn result_json(stdout: &str) -> serde_json::Value {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .unwrap_or_else(|| panic!("no RESULT line in:\n{stdout}"));
    serde_json::from_str(line).expect("RESULT is JSON")
}

/// The (step, value) points of one tag in the RESULT of tests/interop/read_tensorboard.py
/// (what TensorBoard would plot).
#[allow(dead_code)]
pub fn tensorboard_scalars(tensorboard: &serde_json::Value, tag: &str) -> Vec<(f64, f64)> {
    tensorboard[tag]
        .as_array()
        .unwrap_or_else(|| panic!("no {tag} in {tensorboard}"))
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

/// Starts `lander sim SIM_ARGS`, runs the python `tests/interop/SCRIPT SCRIPT_ARGS` (with the
/// venv's `lander_gym` importable), stops the sim; the script's RESULT JSON.
#[allow(dead_code)]
pub fn with_sim(sim_args: &str, script: &str, script_args: &str, domain: u16) -> serde_json::Value {
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim {sim_args} & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             cd \"$INTEROP\" && timeout 120 \"$PY\" {script} {script_args}"
        ),
        domain,
    );
    result_json(&out)
}

/// An observation a script reported (a JSON array), as the core's f32 values.
#[allow(dead_code)]
pub fn obs(v: &serde_json::Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

/// The checks of a link-cut test: the learner's time-stamped output (`stamp` in the
/// scripts) says the landers went silent within 1.6 s of the RESULT's `cut` and back within
/// `back_within` s of `restored`; training went on across it (`before_cut`, `during_cut`,
/// `after`: CSV rows), the sim lived and SIGTERM ended the learner with 0.
#[allow(dead_code)]
pub fn assert_survived_cut(learn: &str, r: &serde_json::Value, back_within: f64) {
    let at = |what: &str| -> f64 {
        learn
            .lines()
            .find(|l| l.contains(what))
            .and_then(|l| l.split(' ').next())
            .unwrap_or_else(|| panic!("no {what:?} in the learner's output:\n{learn}"))
            .parse()
            .unwrap()
    };
    let (cut, restored) = (r["cut"].as_f64().unwrap(), r["restored"].as_f64().unwrap());
    let silent = at("went silent") - cut;
    let back = at("are back") - restored;
    eprintln!("went silent {silent:.2} s after the cut, back {back:.2} s after the link returned");
    assert!((0.0..1.6).contains(&silent), "{silent} s\n{learn}");
    assert!((0.0..back_within).contains(&back), "{back} s\n{learn}");
    let rows = |k: &str| r[k].as_u64().unwrap();
    assert!(rows("before_cut") > 3, "training over the link: {r}");
    assert!(
        rows("after") > rows("during_cut") + 3,
        "training went on: {r}"
    );
    assert_eq!(r["sim_alive"], 1, "{r}");
    assert_eq!(r["learner"], 0, "{r}");
}
