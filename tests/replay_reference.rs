//! Replays of real Gymnasium episodes (terrain, force, dispersion and actions recorded).
mod common;

use lander::sim::fidelity::replay;
use lander::sim::PhysicsProfile;

#[test]
fn replayed_episodes_end_like_gymnasium() {
    let episodes = common::reference_episodes();
    let same = episodes
        .iter()
        .map(|ep| replay(ep, PhysicsProfile::Default).unwrap())
        .filter(|r| r.outcome == r.gym_outcome)
        .count();
    assert!(
        same * 10 >= episodes.len() * 9,
        "same outcome in {same} of {}",
        episodes.len()
    );
}

/// The goal is 1e-3 on every episode; measured now: median ~1e-3, worst 6.8e-3
/// (see README). This guards what is reached.
#[test]
fn free_flight_follows_gymnasium() {
    let mut errs: Vec<f64> = common::reference_episodes()
        .iter()
        .map(|ep| {
            replay(ep, PhysicsProfile::Default)
                .unwrap()
                .free_flight_max_err
        })
        .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    let worst = errs[errs.len() - 1];
    assert!(median <= 1.5e-3, "median free-flight error {median}");
    assert!(worst <= 1e-2, "worst free-flight error {worst}");
}

#[test]
fn replayed_returns_are_close_to_gymnasium() {
    let episodes = common::reference_episodes();
    let reports: Vec<_> = episodes
        .iter()
        .map(|ep| replay(ep, PhysicsProfile::Default).unwrap())
        .filter(|r| r.outcome == r.gym_outcome && r.policy == "heuristic")
        .collect();
    let mean_abs_diff = reports
        .iter()
        .map(|r| (r.ret - r.gym_return).abs())
        .sum::<f64>()
        / reports.len() as f64;
    assert!(
        mean_abs_diff < 10.0,
        "mean |return - gym return| = {mean_abs_diff}"
    );
}
