//! The graph over Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`), each test in a private network
//! namespace with a `lander router` at rmw_zenoh's tcp/localhost:7447: the learner trains
//! through the batch endpoint, a peer written with eclipse-zenoh and rclpy's CDR alone reads
//! the state, calls reset and reads a parameter, and bad settings are clear errors.
mod common;

use lander::sim::{LanderConfig, LunarLander};

/// Starts a router and `lander sim SIM_ARGS` over Zenoh, then runs `then`.
fn with_zenoh_sim(sim_args: &str, then: &str, domain: u16) -> String {
    common::run_isolated(
        &format!(
            "export RMW_IMPLEMENTATION=rmw_zenoh_cpp\n\
             \"$LANDER\" router 2>router.err & router=$!\n\
             \"$LANDER\" sim {sim_args} 2>sim.err & sim=$!\n\
             trap 'kill $sim $router 2>/dev/null || true' EXIT\n\
             {then}"
        ),
        domain,
    )
}

#[test]
fn the_learner_trains_over_zenoh_through_a_router_and_the_batch_endpoint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().display();
    let out = with_zenoh_sim(
        "--landers 2",
        &format!(
            "timeout 120 \"$LANDER\" learn --landers 2 --total-steps 3000 --max-steps 3000 \
             --steps-per-batch 1000 --eval-every 0 --serve-episodes 2 --quiet \
             --policy {d}/policy --csv {d}/progress.csv 2>&1"
        ),
        140,
    );
    assert!(
        out.contains("landers: 2 landers in 1 sim, through the batch endpoint"),
        "{out}"
    );
    assert!(
        out.contains("served policy (best, greedy): 2 episodes"),
        "{out}"
    );
    let csv = std::fs::read_to_string(dir.path().join("progress.csv")).unwrap();
    assert!(csv.lines().count() >= 4, "three updates logged:\n{csv}");
}

/// rmw_zenoh's wire format, checked from outside the project's code: key expressions from
/// the liveliness tokens, CDR payloads, the attachment, service queries.
#[test]
fn an_eclipse_zenoh_peer_decodes_the_state_calls_reset_and_reads_a_parameter() {
    let out = with_zenoh_sim(
        "",
        "cd \"$INTEROP\" && timeout 60 env -u RMW_IMPLEMENTATION \"$PY\" zenoh_peer.py",
        141,
    );
    let r = common::result_json(&out);
    assert_eq!(r["state_type"], "lander_msgs::msg::dds_::LanderState_");
    let key = r["state_key"].as_str().unwrap();
    assert!(
        key.starts_with("141/lander/state/lander_msgs::msg::dds_::LanderState_/RIHS01_"),
        "{key}"
    );
    assert_eq!(r["state"]["step"], 0);
    // Sequence number, timestamp, length-prefixed 16-byte gid.
    assert_eq!(r["attachment_len"], 33);
    let expected = LunarLander::new(LanderConfig::default(), 7)
        .unwrap()
        .observation();
    assert_eq!(
        common::obs(&r["reset_state"]["observation"]),
        expected.to_vec()
    );
    assert_eq!(r["reset_state"]["step"], 0);
    assert_eq!(r["gravity"], -10.0);
}

/// Each a clear error before anything runs, naming what is wrong; none panics or hangs.
#[test]
fn bad_zenoh_settings_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.json5"), "{ mode: ").unwrap();
    let cases = [
        ("RMW_IMPLEMENTATION=rmw_bogus_cpp", "rmw_bogus_cpp"),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_ROUTER_CHECK_ATTEMPTS=1",
            "no Zenoh router after 1 attempt",
        ),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_ROUTER_CHECK_ATTEMPTS=soon",
            "ZENOH_ROUTER_CHECK_ATTEMPTS must be an integer",
        ),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_SESSION_CONFIG_URI=bad.json5",
            "ZENOH_SESSION_CONFIG_URI=\"bad.json5\"",
        ),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_SESSION_CONFIG_URI=missing.json5",
            "missing.json5",
        ),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_CONFIG_OVERRIDE=mode",
            "ZENOH_CONFIG_OVERRIDE: \"mode\" is not key=value",
        ),
        (
            "RMW_IMPLEMENTATION=rmw_zenoh_cpp ROS_SECURITY_ENABLE=true",
            "the Zenoh transport has none",
        ),
    ];
    let script: String = cases
        .iter()
        .enumerate()
        .map(|(i, (env, _))| {
            format!(
                "env {env} timeout 10 \"$LANDER\" sim >/dev/null 2>err{i}.txt && s=0 || s=$?; \
                 echo \"CASE {i} $s $(grep -c panicked err{i}.txt || true) $(tr '\\n' ' ' < err{i}.txt)\"\n"
            )
        })
        .collect();
    let out = common::run_isolated(&format!("cd {}\n{script}", dir.path().display()), 142);
    for (i, (env, said)) in cases.iter().enumerate() {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("CASE {i} ")))
            .unwrap_or_else(|| panic!("{env}: no result in\n{out}"));
        let mut words = line.splitn(5, ' ').skip(2);
        let (status, panics, err) = (words.next(), words.next(), words.next().unwrap_or(""));
        assert_ne!(status, Some("0"), "{env} should fail: {line}");
        assert_ne!(status, Some("124"), "{env} hung: {line}");
        assert_eq!(panics, Some("0"), "{env} panicked: {line}");
        assert!(err.contains(said), "{env}: {err:?} should say {said:?}");
    }
}
