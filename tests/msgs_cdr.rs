//! The Rust message types serialise byte for byte like an independent encoder (PyPI
//! `rosbags`, reading msgs/*.msg) does: every field, in order, with its type.
mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use byteorder::LittleEndian;
use lander::ros::graph::msgs::{
    LabelRequest, LabelResponse, LanderState, LanderStates, LearnerStats, RenderRequest,
    ResetRequest, ResetResponse, SimStatus, ThrustCommand, ThrustCommands, Time, OUTCOME_CRASHED,
};
use lander::ros::sim::camera::render_response;
use lander::ros::sim::markers::markers;
use lander::ros::sim::session::SimSession;
use serde::Serialize;

fn rust_cdr<T: Serialize>(value: &T) -> String {
    // RustDDS: CDR little endian, encapsulation header 0x0001, options 0.
    let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
    bytes.extend(cdr_encoding::to_vec::<T, LittleEndian>(value).unwrap());
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn sample_state() -> LanderState {
    // Distinct values everywhere, so a swapped or mistyped field shows.
    LanderState {
        stamp: Time {
            sec: 12,
            nanosec: 340_000_000,
        },
        episode: 1 << 40 | 7,
        step: 123_456,
        x: 0.25,
        y: 1.5,
        vx: -0.125,
        vy: -2.75,
        angle: 0.0625,
        angular_velocity: -0.03125,
        leg0_contact: 1.0,
        leg1_contact: 0.0,
        reward: -1.234_567_890_123,
        terminated: true,
        truncated: false,
        outcome: OUTCOME_CRASHED,
        position: [10.5, 3.25],
        velocity: [-0.625, -20.5],
        angle_rad: 0.062_500_000_1,
        angular_velocity_rad: -0.078_125,
        legs_contact: [true, false],
        main_engine: 0.75,
        side_engine: -0.5,
    }
}

#[test]
fn messages_match_an_independent_cdr_encoder() {
    let cases: Vec<(&str, serde_json::Value, String)> = vec![
        (
            "lander_msgs/msg/LanderState",
            serde_json::to_value(sample_state()).unwrap(),
            rust_cdr(&sample_state()),
        ),
        {
            let c = ThrustCommand {
                episode: 99,
                step: 7,
                action: -3,
                throttle: [0.5, -0.875],
            };
            (
                "lander_msgs/msg/ThrustCommand",
                serde_json::to_value(&c).unwrap(),
                rust_cdr(&c),
            )
        },
        {
            let mut other = sample_state();
            other.episode = 3;
            other.step = 0;
            other.legs_contact = [false, true];
            let s = LanderStates {
                landers: vec![15, 0],
                states: vec![sample_state(), other],
            };
            (
                "lander_msgs/msg/LanderStates",
                serde_json::to_value(&s).unwrap(),
                rust_cdr(&s),
            )
        },
        {
            let c = ThrustCommands {
                landers: vec![2, 7, 9],
                commands: vec![
                    ThrustCommand {
                        episode: 1 << 33,
                        step: 999,
                        action: 3,
                        throttle: [0.0, 0.0],
                    },
                    ThrustCommand {
                        episode: 5,
                        step: 1,
                        action: 0,
                        throttle: [-1.0, 0.625],
                    },
                ],
            };
            (
                "lander_msgs/msg/ThrustCommands",
                serde_json::to_value(&c).unwrap(),
                rust_cdr(&c),
            )
        },
        {
            let s = SimStatus {
                stamp: Time { sec: 3, nanosec: 5 },
                episode: 11,
                step: 13,
                mode: "lock_step".into(),
                continuous: true,
                steps_total: 17,
                commands_applied: 19,
                commands_repeated: 41,
                rejected_stale: 23,
                rejected_future: 29,
                rejected_other_episode: 31,
                rejected_invalid_action: 37,
                rejected_malformed: 43,
                rejected_not_owner: 47,
                rejected_batch_element: 53,
                command_publishers: 2,
            };
            (
                "lander_msgs/msg/SimStatus",
                serde_json::to_value(&s).unwrap(),
                rust_cdr(&s),
            )
        },
        {
            let l = LearnerStats {
                stamp: Time {
                    sec: 41,
                    nanosec: 43,
                },
                phase: "training".into(),
                env_steps: 47,
                updates: 53,
                episodes: 59,
                episodes_dropped: 61,
                mean_return: -67.5,
                loss: 0.125,
                steps_per_s: 7100.25,
                landed_fraction: 0.75,
                learning_rate: 0.0025,
                max_weight: 1.5,
                kl: 0.015625,
                epochs: 67,
                entropy: 1.25,
                entropy_coef: 0.02,
                eval_episodes: 71,
                eval_mean_return: 210.5,
                eval_landed_fraction: 0.875,
                eval_landed_low: 0.75,
                eval_landed_high: 0.9375,
                best_eval_mean_return: 230.25,
                best_eval_landed_fraction: 0.9375,
                landed_at_steps: 73,
            };
            (
                "lander_msgs/msg/LearnerStats",
                serde_json::to_value(&l).unwrap(),
                rust_cdr(&l),
            )
        },
        {
            let r = ResetRequest {
                use_seed: true,
                seed: u64::MAX - 5,
            };
            (
                "lander_msgs/srv/Reset_Request",
                serde_json::to_value(&r).unwrap(),
                rust_cdr(&r),
            )
        },
        {
            let r = ResetResponse {
                state: sample_state(),
            };
            (
                "lander_msgs/srv/Reset_Response",
                serde_json::to_value(&r).unwrap(),
                rust_cdr(&r),
            )
        },
        {
            let r = RenderRequest {
                episode: 1 << 35 | 9,
                step: 77,
            };
            (
                "lander_msgs/srv/Render_Request",
                serde_json::to_value(r).unwrap(),
                rust_cdr(&r),
            )
        },
        {
            // A real picture: the sim's PNG of a scene.
            let session = SimSession::new(Default::default(), 6).unwrap();
            let r = render_response(&session.picture((0, 0)), Time { sec: 5, nanosec: 7 });
            (
                "lander_msgs/srv/Render_Response",
                serde_json::to_value(&r).unwrap(),
                rust_cdr(&r),
            )
        },
        {
            // A real scene's markers: every field of Marker, nested and sequences included.
            let mut env = lander::sim::LunarLander::new(Default::default(), 2).unwrap();
            let step = env.step(lander::sim::Action::Discrete(3)).unwrap();
            let state = LanderState::new(
                Time::default(),
                1,
                1,
                env.observation(),
                &env.pose(),
                Some(&step),
            );
            let mut m = markers(
                &env.scene(),
                &state,
                Time {
                    sec: 3,
                    nanosec: 40,
                },
                "/lander_1",
                1,
            );
            m.markers[0].text = "moon".into();
            m.markers[0].mesh_file.data = vec![1, 2, 3];
            m.markers[0].texture.format = "png".into();
            (
                "visualization_msgs/msg/MarkerArray",
                serde_json::to_value(&m).unwrap(),
                rust_cdr(&m),
            )
        },
        {
            let r = LabelRequest {
                lander: vec![3, 15],
                episode: vec![1 << 40 | 9, 2],
                step: vec![999, 0],
                observations: (0..16).map(|i| i as f32 * 0.125 - 1.0).collect(),
            };
            (
                "lander_msgs/srv/Label_Request",
                serde_json::to_value(&r).unwrap(),
                rust_cdr(&r),
            )
        },
        {
            let r = LabelResponse {
                lander: vec![3, 15],
                episode: vec![1 << 40 | 9, 2],
                step: vec![999, 0],
                action: vec![2, -1],
                throttle: vec![0.5, -0.25, 1.0, -1.0],
            };
            (
                "lander_msgs/srv/Label_Response",
                serde_json::to_value(&r).unwrap(),
                rust_cdr(&r),
            )
        },
    ];
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/cdr_oracle.py");
    let mut child = Command::new(common::venv_python())
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let stdin = child.stdin.as_mut().unwrap();
        for (ty, value, _) in &cases {
            writeln!(stdin, "{}", serde_json::json!({"type": ty, "value": value})).unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "cdr_oracle.py failed");
    let oracle: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(oracle.len(), cases.len());
    for ((ty, _, ours), theirs) in cases.iter().zip(&oracle) {
        assert_eq!(ours, theirs, "{ty}");
    }
}
