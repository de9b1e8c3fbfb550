//! Replays of real Gymnasium episodes (terrain, force, dispersion and actions recorded).
mod common;

use lander::sim::fidelity::replay;
use lander::sim::PhysicsProfile;

#[test]
fn replayed_episodes_end_like_gymnasium() {
    let episodes = common::reference_episodes();
    for profile in [PhysicsProfile::Default, PhysicsProfile::Exact] {
        let same = episodes
            .iter()
            .map(|ep| replay(ep, profile).unwrap())
            .filter(|r| r.outcome == r.gym_outcome)
            .count();
        assert!(
            same * 10 >= episodes.len() * 9,
            "{profile:?}: same outcome in {same} of {}",
            episodes.len()
        );
    }
}

/// The exact profile (Box2D's island solve while no contact can begin) follows Gymnasium
/// within 1e-3 on every observation component of every free-flight step.
#[test]
fn exact_profile_free_flight_within_1e3() {
    for ep in common::reference_episodes() {
        let r = replay(&ep, PhysicsProfile::Exact).unwrap();
        assert!(
            r.free_flight_max_err <= 1e-3,
            "seed {} ({}): {}",
            r.seed,
            r.policy,
            r.free_flight_max_err
        );
        assert_eq!(r.profile, "exact");
    }
}

/// The default profile hands over to rapier's multibody after the settling steps; measured:
/// median ~1e-3, worst 6.8e-3. This guards what it reaches, and with it rapier quirk 1
/// (quirks 2 and 3 have unit tests in `src/sim/physics.rs`): a free multibody root
/// integrates the origin of its frame with the centre-of-mass velocity, so a root whose
/// frame is away from its centre of mass drifts while it spins. Upstream-style:
///
/// ```text
/// let root = bodies.insert(RigidBodyBuilder::dynamic().angvel(2.0));
/// colliders.insert_with_parent(ColliderBuilder::cuboid(1.0, 0.2)
///     .translation(vector![0.0, 0.5]), root, &mut bodies);   // COM 0.5 m off the frame
/// let link = bodies.insert(RigidBodyBuilder::dynamic());
/// multibody_joints.insert(root, link, RevoluteJointBuilder::new(), true);
/// // zero gravity, step: the root's centre of mass moves along with its spin
/// ```
///
/// `LanderWorld::new` therefore puts the lander's rapier frame at its centre of mass: after
/// a rapier upgrade, this bound is where a change in that behaviour would show first.
#[test]
fn default_profile_free_flight_stays_close() {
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
