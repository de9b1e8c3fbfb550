//! The sim node against real ROS 2: rclpy (Kilted, Fast DDS) from the project's venv, each
//! test in its own network namespace and DDS domain.
mod common;

use common::{obs, with_sim};
use lander::sim::{Action, LanderConfig, LunarLander};

#[test]
fn a_echo_shows_the_seeded_episode() {
    // Real-time with no commands: the lander falls with its engines off.
    let states = with_sim("--mode real-time --seed 3", "echo_states.py", "40", 41);
    let mut env = LunarLander::new(LanderConfig::default(), 3).unwrap();
    let mut core = vec![(env.observation(), env.pose().position)];
    while core.len() < 1001 && !env.is_done() {
        env.step(Action::Discrete(0)).unwrap();
        core.push((env.observation(), env.pose().position));
    }
    let states = states.as_array().unwrap();
    assert_eq!(states.len(), 40);
    for s in states {
        let step = s["step"].as_u64().unwrap() as usize;
        assert_eq!(s["episode"], 1);
        assert_eq!(obs(&s["obs"]), core[step].0.to_vec(), "step {step}");
        let p = &s["position"];
        assert_eq!(p[0].as_f64().unwrap(), core[step].1[0], "step {step}");
        // Sim time: 20 ms per step.
        assert_eq!(s["stamp_ns"].as_u64().unwrap(), step as u64 * 20_000_000);
    }
}

#[test]
fn b_python_heuristic_lands_in_lock_step() {
    let outcomes = with_sim("", "heuristic_driver.py", "0,1,2,3,4,5,6,7,8,9", 42);
    let landed = outcomes
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["outcome"] == 1)
        .count();
    assert!(landed >= 9, "landed {landed} of 10: {outcomes}");
}

#[test]
fn c_graph_parameters_and_types() {
    let g = with_sim("", "graph.py", "", 43);
    assert!(g["nodes"]
        .as_array()
        .unwrap()
        .contains(&serde_json::json!(["sim", "/lander"])));
    let topics = &g["topics"];
    assert_eq!(
        topics["/lander/state"],
        serde_json::json!(["lander_msgs/msg/LanderState"])
    );
    assert_eq!(
        topics["/lander/thrust"],
        serde_json::json!(["lander_msgs/msg/ThrustCommand"])
    );
    assert_eq!(
        topics["/lander/sim_status"],
        serde_json::json!(["lander_msgs/msg/SimStatus"])
    );
    // One type only: ros2-client's spinner would add builtin_interfaces/msg/Time.
    assert_eq!(
        topics["/clock"],
        serde_json::json!(["rosgraph_msgs/msg/Clock"])
    );
    assert_eq!(
        g["services"]["/lander/reset"],
        serde_json::json!(["lander_msgs/srv/Reset"])
    );
    for s in [
        "get_parameters",
        "set_parameters",
        "list_parameters",
        "describe_parameters",
    ] {
        assert!(
            g["services"].get(format!("/lander/sim/{s}")).is_some(),
            "{s}"
        );
    }
    let params: Vec<&str> = g["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    for p in [
        "continuous",
        "enable_wind",
        "gravity",
        "mode",
        "seed",
        "turbulence_power",
        "wind_power",
    ] {
        assert!(params.contains(&p), "{p} in {params:?}");
    }
    assert_eq!(g["gravity"], -10.0);
    assert_eq!(g["mode"], "lock_step");
    assert_eq!(g["continuous"], false);
    assert_eq!(g["set_ok"], true);
    assert_eq!(g["set_bad"], false);
    assert!(g["set_bad_reason"].as_str().unwrap().contains("gravity"));
    assert_eq!(g["set_bad_mode"], false);
    assert_eq!(g["gravity_after"], -5.0);

    // `ros2 param describe`: descriptions and ranges from the node's parameter table.
    let d = &g["described"];
    assert_eq!(
        d["gravity"]["floating_point_range"],
        serde_json::json!([[-12.0, 0.0]])
    );
    assert_eq!(
        d["gravity"]["additional_constraints"],
        "gravity must satisfy -12 < gravity < 0"
    );
    assert!(d["gravity"]["description"]
        .as_str()
        .unwrap()
        .contains("m/s²"));
    assert_eq!(
        d["seed"]["integer_range"],
        serde_json::json!([[0, i64::MAX, 1]])
    );
    assert_eq!(
        d["mode"]["additional_constraints"],
        "one of lock_step, real_time"
    );
    for p in ["gravity", "seed", "mode", "continuous"] {
        assert!(
            !d[p]["description"].as_str().unwrap().contains("missing"),
            "{p}: {d}"
        );
    }

    // The seed parameter seeds the next reset (it used to be accepted and ignored). The
    // gravity set above applies to that episode too.
    assert_eq!(g["set_seed"], true);
    let config = LanderConfig {
        gravity: -5.0,
        ..Default::default()
    };
    let seeded = LunarLander::new(config, 5).unwrap();
    assert_eq!(obs(&g["seeded_obs"]), seeded.observation().to_vec());
}

#[test]
fn d_reset_with_seed_matches_the_core() {
    let r = with_sim("", "reset_seed.py", "42,7,42", 44);
    // A seed sent without use_seed (the CLI's "{seed: 3}") is named in a warning.
    let warning = r["unseeded_warning"].as_str().unwrap();
    assert!(warning.contains("use_seed is false"), "{warning}");
    let states = &r["states"];
    for s in states.as_array().unwrap() {
        let seed = s["seed"].as_u64().unwrap();
        let env = LunarLander::new(LanderConfig::default(), seed).unwrap();
        assert_eq!(obs(&s["obs"]), env.observation().to_vec(), "seed {seed}");
        assert_eq!(s["step"], 0);
    }
    let eps: Vec<u64> = states
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["episode"].as_u64().unwrap())
        .collect();
    assert!(
        eps.windows(2).all(|w| w[1] > w[0]),
        "episode ids count up: {eps:?}"
    );
}

#[test]
fn e_bad_commands_are_refused_and_counted() {
    let r = with_sim("", "bad_inputs.py", "", 45);
    assert_eq!(r["future"], 1, "{r}");
    assert_eq!(r["other_episode"], 1, "{r}");
    assert_eq!(r["stale"], 1, "{r}");
    assert_eq!(r["invalid_action"], 5, "{r}");
    assert_eq!(r["applied"], 3, "{r}");
    assert_eq!(r["publishers"], 2, "{r}");
    assert_eq!(r["last_main_engine"], 1.0, "{r}");
    // Logged at warn on /rosout, by the sim node.
    assert!(
        r["rosout_warns"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("sim")),
        "{r}"
    );
}

/// `ros2 run`/`ros2 launch` pass ROS's own arguments: the namespace, node name, a topic
/// remap, a parameter and a parameters file all take effect.
#[test]
fn i_ros_args_remap_and_set_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("params.yaml");
    std::fs::write(
        &file,
        "/**:\n  ros__parameters:\n    enable_wind: true\n    seed: 12\n",
    )
    .unwrap();
    let args = format!(
        "--ros-args -r __ns:=/moon -r __node:=sim2 -r state:=obs -p gravity:=-9.0 --params-file {} --log-level debug",
        file.display()
    );
    let r = with_sim(&args, "remapped.py", "", 46);
    assert!(
        r["nodes"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!(["sim2", "/moon"])),
        "{r}"
    );
    assert_eq!(
        r["topics"]["/moon/obs"],
        serde_json::json!(["lander_msgs/msg/LanderState"])
    );
    assert!(r["topics"].get("/moon/thrust").is_some(), "{r}");
    assert!(r["topics"].get("/lander/state").is_none(), "{r}");
    assert_eq!(r["gravity"], -9.0);
    assert_eq!(r["enable_wind"], true);
    assert_eq!(r["seed"], 12);
}

/// RViz/Foxglove: the markers of a seeded episode, in frame "map", the body outline where
/// the state puts the lander (to 1e-4 m), the flame shown while the main engine fires.
#[test]
fn j_markers_follow_the_lander() {
    let r = with_sim("", "markers.py", "", 47);
    let matched = r["matched"].as_array().unwrap();
    assert!(!matched.is_empty(), "{r}");
    // Gymnasium's LANDER_POLY, in pixels (SCALE of them a metre).
    let (poly, scale) = (lander::sim::LANDER_POLY, lander::sim::SCALE);
    for m in matched {
        assert_eq!(m["frame"], "map");
        assert_eq!(m["ns"], "/lander");
        let (x, y) = (
            m["position"][0].as_f64().unwrap(),
            m["position"][1].as_f64().unwrap(),
        );
        let a = m["angle"].as_f64().unwrap();
        let outline = m["outline"].as_array().unwrap();
        assert_eq!(outline.len(), 7, "a closed line strip: {m}");
        for (i, (px, py)) in poly.iter().enumerate() {
            let (lx, ly) = (px / scale, py / scale);
            let ex = x + lx * a.cos() - ly * a.sin();
            let ey = y + lx * a.sin() + ly * a.cos();
            let (gx, gy) = (
                outline[i][0].as_f64().unwrap(),
                outline[i][1].as_f64().unwrap(),
            );
            assert!(
                (gx - ex).abs() < 1e-4 && (gy - ey).abs() < 1e-4,
                "vertex {i}: {m}"
            );
        }
        let fired = m["main_engine"].as_f64().unwrap() > 0.0;
        assert_eq!(m["flame_action"] == 0, fired, "{m}");
    }
}

/// Garbage on the thrust topic (issue 13): random bytes, truncated commands and another
/// message type under the same name, after every real command. The sim never stops
/// stepping for the real controller, and counts what does not decode.
#[test]
fn k_garbage_on_the_thrust_topic_is_counted_and_survived() {
    let r = with_sim("", "garbage.py", "", 48);
    let steps = r["steps"].as_u64().unwrap();
    assert!(r["outcome"] == 1 || r["outcome"] == 2, "{r}");
    assert!(steps > 50, "{r}");
    // Every real command but the resent ones applied once.
    assert!(r["applied"].as_u64().unwrap() >= steps, "{r}");
    assert!(r["malformed"].as_u64().unwrap() > 0, "{r}");
}

/// Real-time ownership (issue 13): a second publisher used to take over a lander
/// mid-episode. The episode's first commander owns it until silent for the command
/// timeout; the other's commands are refused and counted, then taken.
#[test]
fn l_real_time_lander_obeys_its_episodes_first_commander() {
    let r = with_sim("--mode real-time", "owner.py", "", 49);
    let engine = |phase: &str| -> Vec<f64> {
        r[phase]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (a, b) = (engine("phase_a"), engine("phase_b"));
    assert!(a.len() > 20 && b.len() > 20, "{r}");
    assert!(
        a.iter().all(|&m| m == 1.0),
        "A's main engine throughout: {a:?}"
    );
    assert!(
        b.iter().all(|&m| m == 0.0),
        "B's no-op after A fell silent: {b:?}"
    );
    assert!(r["not_owner"].as_u64().unwrap() > 20, "{r}");
    assert_eq!(r["publishers"], 2, "{r}");
}

#[test]
fn m_batch_endpoint_steps_every_lander_and_refuses_bad_elements_alone() {
    let r = with_sim("--landers 4", "batch.py", "30", 77);
    // Every round's commands were answered, most in one message of four states (a lost
    // datagram splits a round into a resend and its answer).
    assert!(r["answered_at_once"].as_u64().unwrap() >= 25, "{r}");
    // The mixed message stepped lander 0 only.
    assert_eq!(r["steps"]["0"], 31, "{r}");
    assert_eq!(r["others_unchanged"], true, "{r}");
    // Lander 9 does not exist, lander 2's index had no command: two elements refused for
    // no lander, shown by every lander; the stale one counted as lander 1's.
    assert_eq!(
        r["rejected_batch_element"],
        serde_json::json!([2, 2, 2, 2]),
        "{r}"
    );
    assert_eq!(r["rejected_stale"][1], 1, "{r}");
    assert_eq!(
        r["commands_applied"],
        serde_json::json!([31, 30, 30, 30]),
        "{r}"
    );
    // Someone echoing one lander's own topic sees its states, the same as the batch's.
    let echo = r["echo"].as_u64().unwrap();
    assert!(echo >= 25, "{r}");
    assert_eq!(r["echo_matches"].as_u64().unwrap(), echo, "{r}");
}
