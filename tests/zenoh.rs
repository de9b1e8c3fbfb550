//! The graph over Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`), each test in a private network
//! namespace with a `lander router` at rmw_zenoh's tcp/localhost:7447: the learner trains
//! through the batch endpoint, a peer written with eclipse-zenoh and rclpy's CDR alone reads
//! the state, steps the lander, calls reset and reads, describes and sets a parameter under the
//! type hashes rosidl generated, and bad settings are clear errors.
mod common;

use lander::ros::graph::rmw::zenoh::type_hash::TYPE_HASHES;
use lander::sim::{LanderConfig, LunarLander};

/// The hashes the nodes name in their key expressions and tokens are rosidl's, as the
/// interface packages install them in the venv (`lander_msgs` built from msgs/, the others
/// from ROS 2's wheels): a `.msg` changed without its row fails here.
#[test]
fn every_type_hash_is_the_one_rosidl_generated() {
    let python = common::venv_python();
    let share = python.parent().unwrap().parent().unwrap().join("share");
    for (ros_type, hash) in TYPE_HASHES {
        let path = share.join(format!("{ros_type}.json"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let description: serde_json::Value = serde_json::from_str(&text).unwrap();
        let generated = description["type_hashes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|h| h["type_name"] == *ros_type)
            .map(|h| h["hash_string"].as_str().unwrap().to_owned());
        assert_eq!(
            generated.as_deref(),
            Some(*hash),
            "{ros_type} in {}",
            path.display()
        );
    }
}

/// Starts a router and `lander sim SIM_ARGS` over Zenoh, then runs `then`.
fn with_zenoh_sim(sim_args: &str, then: &str, domain: u16) -> String {
    common::run_isolated(
        &format!(
            "export RMW_IMPLEMENTATION=rmw_zenoh_cpp\n\
             logs=$(mktemp -d)\n\
             \"$LANDER\" router 2>\"$logs/router.err\" & router=$!\n\
             \"$LANDER\" sim {sim_args} 2>\"$logs/sim.err\" & sim=$!\n\
             trap 'kill $sim $router 2>/dev/null || true; rm -rf \"$logs\"' EXIT\n\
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
fn an_eclipse_zenoh_peer_on_rosidls_hashes_reads_steps_and_resets_the_sim_and_sets_a_parameter() {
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
    // Taken on the key an rmw_zenoh node builds from rosidl's hash, which the token names too.
    assert_eq!(
        r["state_hash"]["announced"], r["state_hash"]["rosidl"],
        "{r}"
    );
    assert_eq!(
        r["reset_hash"]["announced"], r["reset_hash"]["rosidl"],
        "{r}"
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
    // The node's own parameter services, as over DDS: the spec's range and text.
    assert_eq!(r["gravity_range"], serde_json::json!([[-12.0, 0.0]]));
    assert!(
        r["gravity_description"]
            .as_str()
            .unwrap()
            .contains("ravity"),
        "{r}"
    );
    assert_eq!(r["set_out_of_range"]["successful"], false);
    assert!(
        r["set_out_of_range"]["reason"]
            .as_str()
            .unwrap()
            .contains("gravity"),
        "{r}"
    );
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

/// Three hosts (network namespaces joined by veth pairs inside the test's private one): the
/// sim on one, the learner on another, each a Zenoh client of the router on the third, the
/// test's own. Training goes through the router; the learner's link is cut for 10 s (as
/// long as Zenoh's lease) and restored: the learner says the landers went silent, then
/// that they are back once the session has reconnected, training goes on, and neither
/// process dies.
#[test]
fn training_through_a_router_on_a_third_host_survives_a_10_s_cut() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let client = |router: &str| {
        format!("ZENOH_CONFIG_OVERRIDE='mode=\"client\";connect/endpoints=[\"tcp/{router}:7447\"]'")
    };
    let out = common::run_isolated(
        &format!(
            "if [ \"$(ip -o link | wc -l)\" != 1 ]; then echo 'RESULT \"skipped: not in a private network namespace\"'; exit 0; fi\n\
             unshare --net sleep 600 & host_a=$!\n\
             unshare --net sleep 600 & host_b=$!\n\
             router='' sim='' learner=''\n\
             trap 'kill $host_a $host_b $router $sim $learner 2>/dev/null || true' EXIT\n\
             sleep 0.2\n\
             ip link add r_a type veth peer name a_r; ip link set a_r netns $host_a\n\
             ip link add r_b type veth peer name b_r; ip link set b_r netns $host_b\n\
             ip addr add 10.78.1.1/24 dev r_a; ip link set r_a up\n\
             ip addr add 10.78.2.1/24 dev r_b; ip link set r_b up\n\
             nsenter -t $host_a -n sh -c 'ip link set lo up; ip addr add 10.78.1.2/24 dev a_r; ip link set a_r up'\n\
             nsenter -t $host_b -n sh -c 'ip link set lo up; ip addr add 10.78.2.2/24 dev b_r; ip link set b_r up'\n\
             export RMW_IMPLEMENTATION=rmw_zenoh_cpp\n\
             \"$LANDER\" router --listen tcp/0.0.0.0:7447 2> {d}/router.txt & router=$!\n\
             for _ in $(seq 100); do grep -q listening {d}/router.txt && break; sleep 0.05; done\n\
             {a} nsenter -t $host_a -n \"$LANDER\" sim --landers 4 --no-markers > {d}/sim.txt 2>&1 & sim=$!\n\
             stamp() {{ while IFS= read -r line; do echo \"$(date +%s.%N) $line\"; done; }}\n\
             mkfifo {d}/learn.fifo; stamp < {d}/learn.fifo > {d}/learn.txt &\n\
             {b} nsenter -t $host_b -n \"$LANDER\" learn --landers 4 --total-steps 100000000 --steps-per-batch 1000 \
                 --eval-every 0 --quiet --policy {d}/p --csv {d}/p.csv > {d}/learn.fifo 2>&1 & learner=$!\n\
             rows() {{ cat {d}/p.csv 2>/dev/null | wc -l; }}\n\
             for _ in $(seq 3000); do [ $(rows) -gt 3 ] && break; sleep 0.01; done\n\
             before_cut=$(rows)\n\
             cut=$(date +%s.%N); ip link set r_b down\n\
             sleep 10\n\
             during_cut=$(rows)\n\
             restored=$(date +%s.%N); ip link set r_b up\n\
             for _ in $(seq 3000); do [ $(rows) -gt $((during_cut + 3)) ] && break; sleep 0.01; done\n\
             after=$(rows)\n\
             kill -TERM $learner; learner_status=0; wait $learner || learner_status=$?\n\
             alive=0; kill -0 $sim && alive=1\n\
             echo RESULT \"{{\\\"cut\\\": $cut, \\\"restored\\\": $restored, \\\"before_cut\\\": $before_cut, \
                 \\\"during_cut\\\": $during_cut, \\\"after\\\": $after, \\\"sim_alive\\\": $alive, \\\"learner\\\": $learner_status}}\"",
            a = client("10.78.1.1"),
            b = client("10.78.2.1"),
        ),
        143,
    );
    let r = common::result_json(&out);
    if r.is_string() {
        eprintln!("{r}");
        return;
    }
    let learn = std::fs::read_to_string(tmp.path().join("learn.txt")).unwrap();
    // A session whose lease ran out reconnects within Zenoh's retry period (at most 4 s).
    common::assert_survived_cut(&learn, &r, 6.0);
}
