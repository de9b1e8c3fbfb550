//! Gymnasium's heuristic and a random policy on seeds 0..99 score like they do on Gymnasium:
//! each figure within a band around Gymnasium's own (`GymFigures`, from the spec), on both
//! sides, so that a change making the lander easier *or* harder shows. The box2d profile is
//! held to issue 14's goal bands: mean return within ±1 standard error of Gymnasium's mean,
//! std within ±25%, landed within ±3 points, mean length within ±10 steps. It measures
//! Gymnasium's figures to their last printed digit: its episodes are Gymnasium's to the bit
//! (`tests/replay_reference.rs`). `lander fidelity` prints the table.
use lander::sim::fidelity::{run_variant, VariantStats, VARIANTS};
use lander::sim::PhysicsProfile;

fn stats(name: &str, profile: PhysicsProfile) -> VariantStats {
    let v = VARIANTS.iter().find(|v| v.name == name).unwrap();
    run_variant(v, 100, profile)
}

/// Mean return, std (as a fraction of Gymnasium's), landed fraction and mean length each
/// within `band` of Gymnasium's.
fn assert_near_gymnasium(s: &VariantStats, band: (f64, f64, f64, f64)) {
    let g = &s.gym;
    let checks = [
        ("mean return", s.mean_return, g.mean_return, band.0),
        ("std", s.std_return / g.std_return, 1.0, band.1),
        ("landed", s.landed, g.landed, band.2),
        ("mean length", s.mean_length, g.mean_length, band.3),
    ];
    for (what, ours, gym, band) in checks {
        assert!(
            (ours - gym).abs() <= band,
            "{}: {what} {ours:.3} against Gymnasium's {gym:.3} (band ±{band}): {s:?}",
            s.name
        );
    }
}

// Measured: 252.8, std 78.5, 95%, 253 steps against 252.8, 78.5, 95%, 253.
#[test]
fn heuristic_discrete_scores_like_gymnasium() {
    let s = stats("heuristic_discrete", PhysicsProfile::Box2d);
    assert_near_gymnasium(&s, (8.0, 0.25, 0.03, 10.0));
}

// Measured: 280.3, 48.4, 99%, 207 steps against 280.3, 48.4, 99%, 207.
#[test]
fn heuristic_continuous_scores_like_gymnasium() {
    let s = stats("heuristic_continuous", PhysicsProfile::Box2d);
    assert_near_gymnasium(&s, (5.0, 0.25, 0.03, 10.0));
}

// Measured: 94.3, 167.5, 47%, 213 steps against 94.3, 167.5, 47%, 213.
#[test]
fn heuristic_discrete_with_wind_scores_like_gymnasium() {
    let s = stats("heuristic_discrete_wind", PhysicsProfile::Box2d);
    assert_near_gymnasium(&s, (17.0, 0.25, 0.03, 10.0));
}

// Measured: 205.0, 142.9, 86%, 344 steps against 205.0, 142.9, 86%, 344.
#[test]
fn heuristic_continuous_with_wind_scores_like_gymnasium() {
    let s = stats("heuristic_continuous_wind", PhysicsProfile::Box2d);
    assert_near_gymnasium(&s, (14.0, 0.25, 0.03, 10.0));
}

// Measured: −191.0, 106.9, 0%, 90 steps against −191.0, 106.9, 0%, 90.
#[test]
fn random_discrete_scores_like_gymnasium() {
    let s = stats("random_discrete", PhysicsProfile::Box2d);
    assert_near_gymnasium(&s, (10.0, 0.25, 0.0, 10.0));
}

/// The rapier profile is easier than Gymnasium and rests late; these bands hold it where it
/// measures (discrete 277.0, 99%, 302 steps; continuous 284.5, 100%, 303; discrete wind
/// 140.6, 57%, 234; continuous wind 251.6, 96%, 344; random −187.0, 0%, 93).
#[test]
fn rapier_profile_scores_where_it_did() {
    for (name, band) in [
        ("heuristic_discrete", (30.0, 0.8, 0.05, 60.0)),
        ("heuristic_continuous", (10.0, 0.8, 0.03, 110.0)),
        ("heuristic_discrete_wind", (60.0, 0.25, 0.15, 40.0)),
        ("heuristic_continuous_wind", (60.0, 0.6, 0.15, 40.0)),
        ("random_discrete", (30.0, 0.25, 0.0, 15.0)),
    ] {
        assert_near_gymnasium(&stats(name, PhysicsProfile::Rapier), band);
    }
}

/// `lander fidelity --per-episode` prints each episode before the table, as
/// `launch_scripts/compare-gymnasium.sh` matches them against Gymnasium's own: seed 0 of the
/// discrete heuristic is Gymnasium's episode (gymnasium 1.4.0, box2d 2.3.10: return
/// 297.353059, 152 steps, landed).
#[test]
fn per_episode_lines_are_gymnasiums_episodes() {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["fidelity", "--episodes", "2", "--per-episode"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let records: Vec<serde_json::Value> = String::from_utf8_lossy(&run.stdout)
        .lines()
        .filter(|l| l.starts_with("{\"variant\""))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 2 * VARIANTS.len());
    let first = &records[0];
    assert_eq!(first["variant"], "heuristic_discrete");
    assert_eq!(first["seed"], 0);
    assert_eq!(first["length"], 152);
    assert_eq!(first["outcome"], "landed");
    let ret = first["return"].as_f64().unwrap();
    assert!((ret - 297.353059).abs() < 1e-6, "{ret}");
}
