//! Replays of real Gymnasium episodes (terrain, force, dispersion and actions recorded).
mod common;

use lander::sim::fidelity::replay;
use lander::sim::{LanderConfig, LunarLander, PhysicsProfile};

/// The box2d profile is Box2D 2.3's float32 step operation for operation, so every one of
/// the 70 recordings replays to the bit: every observation equal to Gymnasium's, the same
/// terminal step and outcome, every reward within 1e-9 (rewards are float64 sums of the same
/// float32 state). Before the float32 port 68 of 70 ended like Gymnasium and free flight
/// was within 4.7e-4; a change in the order of one Box2D operation shows here first.
#[test]
fn box2d_profile_replays_every_recording_bit_for_bit() {
    for ep in common::reference_episodes() {
        let config = LanderConfig {
            continuous: ep.continuous,
            enable_wind: ep.wind.is_some(),
            ..Default::default()
        };
        let mut env = LunarLander::from_scenario(config, &ep.scenario()).unwrap();
        let name = format!("seed {} continuous {}", ep.seed, ep.continuous);
        for (i, recorded) in ep.steps.iter().enumerate() {
            let step = env.step(recorded.action).unwrap();
            let ours = step.observation.map(f64::from);
            assert_eq!(ours, recorded.obs, "{name}, step {i}");
            assert!(
                (step.reward - recorded.reward).abs() <= 1e-9,
                "{name}, step {i}: reward {} against {}",
                step.reward,
                recorded.reward
            );
            assert_eq!(step.terminated, recorded.terminated, "{name}, step {i}");
            assert_eq!(step.truncated, recorded.truncated, "{name}, step {i}");
        }
        assert!(env.is_done(), "{name}: ours goes on past Gymnasium's end");
    }
}

/// The rapier profile ends like Gymnasium in 62 of the 70 (issue 14 wants ≥ 69, which only
/// the box2d profile reaches).
#[test]
fn rapier_profile_mostly_ends_like_gymnasium() {
    let same = common::reference_episodes()
        .iter()
        .map(|ep| replay(ep, PhysicsProfile::Rapier).unwrap())
        .filter(|r| r.outcome == r.gym_outcome)
        .count();
    assert!(same >= 60, "same outcome in {same} of 70");
}

/// The rapier profile hands over to rapier's multibody after the settling steps; measured:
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
fn rapier_profile_free_flight_stays_close() {
    let (mut calm, mut windy): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for ep in common::reference_episodes() {
        let err = replay(&ep, PhysicsProfile::Rapier)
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

/// Among the heuristic's episodes that end like Gymnasium's, the rapier profile's mean
/// |return − Gymnasium's|: measured 8.9 without wind and 21.0 with it (its lander rests late
/// and the wind, applied until touchdown, pushes it longer). The box2d profile's is 0.
#[test]
fn rapier_profile_returns_are_close_to_gymnasium() {
    let (mut calm, mut windy) = (Vec::new(), Vec::new());
    for ep in common::reference_episodes() {
        let r = replay(&ep, PhysicsProfile::Rapier).unwrap();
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
