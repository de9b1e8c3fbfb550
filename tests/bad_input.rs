//! Bad input is a typed error, never a panic, and leaves the lander usable.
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
