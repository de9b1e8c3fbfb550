//! Gymnasium's heuristic and a random policy on seeds 0..99 score like they do on Gymnasium.
use lander::sim::fidelity::{run_variant, VARIANTS};
use lander::sim::PhysicsProfile;

fn stats(name: &str) -> lander::sim::fidelity::VariantStats {
    let v = VARIANTS.iter().find(|v| v.name == name).unwrap();
    run_variant(v, 100, PhysicsProfile::Default)
}

#[test]
fn heuristic_discrete_lands() {
    let s = stats("heuristic_discrete");
    assert!(s.mean_return >= 228.0, "{s:?}");
    assert!(s.landed >= 0.90, "{s:?}");
}

#[test]
fn heuristic_continuous_lands() {
    let s = stats("heuristic_continuous");
    assert!(s.mean_return >= 252.0, "{s:?}");
    assert!(s.landed >= 0.95, "{s:?}");
}

#[test]
fn random_discrete_scores_like_gymnasium() {
    let s = stats("random_discrete");
    assert!((s.mean_return - -191.0).abs() <= 30.0, "{s:?}");
}
