//! Gymnasium's heuristic and a random policy on seeds 0..99 score like they do on Gymnasium:
//! each figure within a band around Gymnasium's own (`GymFigures`, from the spec), on both
//! sides. The bands are where the default profile stands today, so that a change making the
//! lander easier *or* harder shows; issue 14's goal bands are narrower (±1 standard error of
//! the mean, ±3 points landed, ±10 steps), and `lander fidelity` prints how far off we are.
use lander::sim::fidelity::{run_variant, VariantStats, VARIANTS};
use lander::sim::PhysicsProfile;

fn stats(name: &str) -> VariantStats {
    let v = VARIANTS.iter().find(|v| v.name == name).unwrap();
    run_variant(v, 100, PhysicsProfile::Default)
}

/// Mean return, landed fraction and mean length each within `band` of Gymnasium's.
fn assert_near_gymnasium(s: &VariantStats, band: (f64, f64, f64)) {
    let g = &s.gym;
    let checks = [
        ("mean return", s.mean_return, g.mean_return, band.0),
        ("landed", s.landed, g.landed, band.1),
        ("mean length", s.mean_length, g.mean_length, band.2),
    ];
    for (what, ours, gym, band) in checks {
        assert!(
            (ours - gym).abs() <= band,
            "{}: {what} {ours:.3} against Gymnasium's {gym:.3} (band ±{band}): {s:?}",
            s.name
        );
    }
}

// Today: 277.0, 99%, 302 steps against 252.8, 95%, 253.
#[test]
fn heuristic_discrete_scores_like_gymnasium() {
    assert_near_gymnasium(&stats("heuristic_discrete"), (30.0, 0.05, 60.0));
}

// Today: 284.5, 100%, 303 steps against 280.3, 99%, 207: rest comes ~100 steps late.
#[test]
fn heuristic_continuous_scores_like_gymnasium() {
    assert_near_gymnasium(&stats("heuristic_continuous"), (10.0, 0.03, 110.0));
}

// Today: 140.6, 57%, 234 steps against 94.3, 47%, 213.
#[test]
fn heuristic_discrete_with_wind_scores_like_gymnasium() {
    assert_near_gymnasium(&stats("heuristic_discrete_wind"), (60.0, 0.15, 40.0));
}

// Today: 251.6, 96%, 344 steps against 205.0, 86%, 344.
#[test]
fn heuristic_continuous_with_wind_scores_like_gymnasium() {
    assert_near_gymnasium(&stats("heuristic_continuous_wind"), (60.0, 0.15, 40.0));
}

// Today: −187.0, 0%, 93 steps against −191.0, 0%, 90.
#[test]
fn random_discrete_scores_like_gymnasium() {
    assert_near_gymnasium(&stats("random_discrete"), (30.0, 0.0, 15.0));
}
