//! Replays of real Gymnasium episodes (terrain, force, dispersion and actions recorded).
mod common;

use lander::sim::fidelity::replay;
use lander::sim::PhysicsProfile;

/// Regression floors, not the goal (issue 14 wants ≥ 98%): measured on the 70 recordings,
/// the default profile ends 62 like Gymnasium and the exact one 59. The first 40 (no wind,
/// seeds below 2^32) gave 39 and 36; the wind and large-seed ones, recorded later and tuned
/// to by no one, gave the rest (docs/simulator.md).
#[test]
fn replayed_episodes_end_like_gymnasium() {
    let episodes = common::reference_episodes();
    for (profile, floor) in [(PhysicsProfile::Default, 60), (PhysicsProfile::Exact, 57)] {
        let same = episodes
            .iter()
            .map(|ep| replay(ep, profile).unwrap())
            .filter(|r| r.outcome == r.gym_outcome)
            .count();
        assert!(
            same >= floor,
            "{profile:?}: same outcome in {same} of {}",
            episodes.len()
        );
    }
}

/// The exact profile (Box2D's island solve while no contact can begin) follows Gymnasium
/// within 1e-3 on every observation component of every free-flight step, but for one
/// recording: continuous wind seed 203 flies low for long, inside the margin where rapier
/// takes over before the first contact, and drifts to 2.5e-3 there.
#[test]
fn exact_profile_free_flight_within_1e3() {
    let mut errs: Vec<(f64, u64)> = common::reference_episodes()
        .iter()
        .map(|ep| {
            let r = replay(ep, PhysicsProfile::Exact).unwrap();
            assert_eq!(r.profile, "exact");
            (r.free_flight_max_err, r.seed)
        })
        .collect();
    errs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let [.., second, worst] = errs[..] else {
        unreachable!("70 recordings")
    };
    assert!(second.0 <= 1e-3, "{second:?} (error, seed)");
    assert!(worst.0 <= 3e-3, "{worst:?} (error, seed)");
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
///
/// Wind episodes fly longer (the heuristic fights the gusts), so the same drift grows
/// further: up to 4.2e-2 over the 20 wind recordings, bounded separately.
#[test]
fn default_profile_free_flight_stays_close() {
    let (mut calm, mut windy): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for ep in common::reference_episodes() {
        let err = replay(&ep, PhysicsProfile::Default)
            .unwrap()
            .free_flight_max_err;
        match ep.wind {
            None => calm.push(err),
            Some(_) => windy.push(err),
        }
    }
    calm.sort_by(f64::total_cmp);
    let median = calm[calm.len() / 2];
    let worst = calm[calm.len() - 1];
    assert!(median <= 1.5e-3, "median free-flight error {median}");
    assert!(worst <= 1e-2, "worst free-flight error {worst}");
    let worst_windy = windy.iter().copied().fold(0.0, f64::max);
    assert!(worst_windy <= 5e-2, "worst with wind {worst_windy}");
}

/// Among the heuristic's episodes that end like Gymnasium's, the returns agree to ~9 on
/// average without wind; with wind (longer flights, the gusts applied until touchdown) the
/// measured mean is ~18.
#[test]
fn replayed_returns_are_close_to_gymnasium() {
    let (mut calm, mut windy) = (Vec::new(), Vec::new());
    for ep in common::reference_episodes() {
        let r = replay(&ep, PhysicsProfile::Default).unwrap();
        if r.outcome == r.gym_outcome && r.policy == "heuristic" {
            let diff = (r.ret - r.gym_return).abs();
            match ep.wind {
                None => calm.push(diff),
                Some(_) => windy.push(diff),
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&calm) < 10.0,
        "mean |return - gym return| = {}",
        mean(&calm)
    );
    assert!(mean(&windy) < 25.0, "with wind: {}", mean(&windy));
}
