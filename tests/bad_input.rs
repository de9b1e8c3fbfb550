//! Bad input is a typed error, never a panic, and leaves the lander usable.
mod common;

use lander::sim::scenario::{RecordedEpisode, Scenario};
use lander::sim::{Action, LanderConfig, LunarLander, SimError};

#[test]
fn out_of_range_discrete_action() {
    let mut env = LunarLander::new(LanderConfig::default(), 0).unwrap();
    for a in [-1, 4, i64::MAX] {
        assert_eq!(
            env.step(Action::Discrete(a)),
            Err(SimError::DiscreteActionOutOfRange(a))
        );
    }
    assert!(env.step(Action::Discrete(2)).is_ok());
}

#[test]
fn nan_and_infinite_throttles() {
    let config = LanderConfig {
        continuous: true,
        ..Default::default()
    };
    let mut env = LunarLander::new(config, 0).unwrap();
    for a in [
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
        [f64::NEG_INFINITY, 0.5],
    ] {
        assert!(matches!(
            env.step(Action::Continuous(a)),
            Err(SimError::NonFiniteThrottle { .. })
        ));
    }
    assert_eq!(env.steps(), 0);
    assert!(env.step(Action::Continuous([1.0, 0.0])).is_ok());
}

#[test]
fn gravity_out_of_range() {
    for gravity in [-12.0, 0.0, 3.0, f64::NAN] {
        let config = LanderConfig {
            gravity,
            ..Default::default()
        };
        assert!(matches!(
            LunarLander::new(config, 0),
            Err(SimError::GravityOutOfRange(_))
        ));
    }
}

#[test]
fn malformed_scenario_files() {
    for text in [
        "{not json}",
        r#"{"seed": 1}"#,
        r#"{"seed": 1, "continuous": false, "policy": "x", "wind": null, "terrain_heights_raw": [1], "terrain_smooth_y": [], "initial_force": [0, 0], "dispersion": [], "steps": []}"#,
    ] {
        assert!(matches!(
            RecordedEpisode::parse_jsonl(text),
            Err(SimError::InvalidScenario(_))
        ));
    }
}

#[test]
fn scenario_with_non_finite_values() {
    let good = Scenario {
        seed: None,
        terrain_smooth_y: [3.0; 11],
        initial_force: [0.0, 0.0],
        wind: None,
        dispersion: None,
    };
    assert!(LunarLander::from_scenario(LanderConfig::default(), &good).is_ok());
    let bad_force = Scenario {
        initial_force: [f64::NAN, 0.0],
        ..good.clone()
    };
    let bad_terrain = Scenario {
        terrain_smooth_y: [f64::INFINITY; 11],
        ..good.clone()
    };
    let bad_dispersion = Scenario {
        dispersion: Some(vec![[0.0, f64::NAN]]),
        ..good.clone()
    };
    for s in [bad_force, bad_terrain, bad_dispersion] {
        assert!(matches!(
            LunarLander::from_scenario(LanderConfig::default(), &s),
            Err(SimError::InvalidScenario(_))
        ));
    }
}

/// Regression: `lander sim --gravity 3` started DDS and then waited for Ctrl-C forever,
/// because a node that failed at start was only awaited after Ctrl-C. Run isolated with a
/// timeout, so a regression can neither hang the suite nor reach the network.
#[test]
fn unknown_options_and_bad_flag_values_are_refused_before_anything_starts() {
    let cases = [
        "sim --bogus",
        "sim --gravity 3",
        "sim --rate 0",
        "sim --wind-power nan",
        "learn --lr -1",
        "learn --gamma 2",
        "learn --checkpoint-every 0",
        "learn --epochs 0",
        "learn --reuse-batches 0",
        "learn --target-kl -1",
        "learn --max-grad-norm 0",
        "learn --tensorboard /dev/null/tb",
        "learn --max-weight 0.5",
        "learn --clip-ratio 0",
        "learn --clip-ratio 1.5",
        "learn --gae-lambda 2",
        "learn --max-weight 2",
        "learn --baseline mean --gae-lambda 0.95",
        "learn --baseline mean --bootstrap-truncated true",
        "learn --bootstrap-truncated maybe",
        "learn --continuous --log-std-init 2",
        "learn --continuous --log-std-init nan",
        "learn --continuous --state-dependent-std maybe",
        "learn --baseline critic",
        "learn --clip-around sideways",
        "learn --overlap-updates maybe",
        "learn --init-temperature 2",
        "learn --init-from p --init-temperature 0",
        "learn --total-steps 2000 --max-steps 1000",
        "learn --eval-episodes 0",
        "learn --confirm-episodes 100000",
        "learn --confirm-episodes -1",
        "learn --restart-schedules maybe",
        "learn --restart-rate 1.5",
        "learn --restart-rate nan",
        "learn --go-on-from sideways",
        "bench learn --total-steps 2000 --max-steps 1000 --seeds 1",
        "bench learn --eval-episodes 0",
        "sim --command-timeout 0",
        "bench topics --steps 0",
        "bench topics --landers 0",
        "bench topics --sims 2",
        "bench topics --landers 4 --sims 0",
        "bench topics --landers 3 --sims 2",
        "eval --episodes 0 --policy x",
        "expert --episodes-csv e.csv",
        "expert --pilot --episodes-csv e.csv",
        "clone --demos d --policy p --lr-schedule sideways",
        "replay",
    ];
    let script: String = cases
        .iter()
        .map(|c| {
            format!(
                "timeout 10 \"$LANDER\" {c} >/dev/null 2>err.txt && s=0 || s=$?; \
                 printf '%s\\t%s\\t%s\\n' \"{c}\" $s \"$(grep -c panicked err.txt || true)\"\n"
            )
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_isolated(&format!("cd {}\n{script}", dir.path().display()), 54);
    for line in out.lines() {
        let [case, status, panics]: [&str; 3] =
            line.split('\t').collect::<Vec<_>>().try_into().unwrap();
        assert_ne!(status, "0", "{case} should fail");
        assert_ne!(status, "124", "{case} hung");
        assert_eq!(panics, "0", "{case} panicked");
    }
    assert_eq!(out.lines().count(), cases.len(), "{out}");
}

/// A cap below the budget names both numbers, and a validation of no episodes its flag,
/// before DDS starts or a step is trained.
#[test]
fn a_cap_below_the_budget_and_a_validation_of_no_episodes_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_isolated(
        &format!(
            "cd {}\nfor c in learn 'bench learn'; do timeout 10 \"$LANDER\" $c --total-steps 2000 --max-steps 1000 2>&1 || true; done",
            dir.path().display()
        ),
        64,
    );
    let said = "max_steps (1000) must be at least total_steps (2000)";
    assert_eq!(out.matches(said).count(), 2, "{out}");
    // A validation of no episodes is refused by name, with the range.
    let out = common::run_isolated(
        &format!(
            "cd {}\ntimeout 10 \"$LANDER\" learn --eval-episodes 0 2>&1 || true",
            dir.path().display()
        ),
        64,
    );
    assert!(
        out.contains("--eval-episodes") && out.contains("0 is not in 1.."),
        "{out}"
    );
}

/// `learn --init-from` a checkpoint whose Gaussian log-std is of the other kind (one per
/// throttle against the continuous default's per-state one) names the file and both kinds,
/// instead of panicking on the tensors that do not line up.
#[test]
fn a_warm_start_from_the_other_gaussian_head_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::run_isolated(
        &format!(
            "cd {}\n\"$LANDER\" bench learn --continuous --state-dependent-std false --seeds 0 \
               --total-steps 2000 --max-steps 2000 --eval-every 0 --report-episodes 1 --out runs >/dev/null\n\
             timeout 10 \"$LANDER\" learn --continuous --init-from runs/0/policy 2>&1 && echo started || echo \"exit $?\"",
            dir.path().display()
        ),
        65,
    );
    assert!(
        out.contains("runs/0/policy")
            && out.contains("one per throttle")
            && out.contains("--state-dependent-std is true")
            && out.contains("exit 1")
            && !out.contains("panicked"),
        "{out}"
    );
}
