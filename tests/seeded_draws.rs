//! `reset(seed)` draws what Gymnasium draws for that seed (NumPy's PCG64 reproduced),
//! including the wind's bounded integers and seeds of two 32-bit words (≥ 2^32).
mod common;

use lander::sim::rng::NumpyRng;
use lander::sim::terrain::Terrain;
use lander::sim::{LanderConfig, LunarLander};

#[test]
fn seed_gives_gymnasium_terrain_force_and_dispersion() {
    for ep in common::reference_episodes() {
        let mut rng = NumpyRng::from_seed(ep.seed);
        let terrain = Terrain::draw(&mut rng);
        assert_eq!(
            terrain.heights_raw, ep.terrain_heights_raw,
            "seed {}",
            ep.seed
        );
        for (ours, gym) in terrain.smooth_y.iter().zip(&ep.terrain_smooth_y) {
            assert!((ours - gym).abs() < 1e-12, "seed {}", ep.seed);
        }
        let force = [rng.uniform(-1000.0, 1000.0), rng.uniform(-1000.0, 1000.0)];
        assert_eq!(force, ep.initial_force, "seed {}", ep.seed);
        // With wind, Gymnasium draws its two indices next: NumPy's bounded integers.
        if let Some(wind) = ep.wind {
            let drawn = [rng.integers(-9999, 9999), rng.integers(-9999, 9999)];
            assert_eq!(drawn, [wind.wind_idx, wind.torque_idx], "seed {}", ep.seed);
        }
        for (k, d) in ep.dispersion.iter().enumerate() {
            let ours = [rng.uniform(-1.0, 1.0) / 30.0, rng.uniform(-1.0, 1.0) / 30.0];
            assert_eq!(&ours, d, "seed {} draw {k}", ep.seed);
        }
    }
}

#[test]
fn seeded_env_starts_where_the_recording_starts() {
    for ep in common::reference_episodes()
        .iter()
        .filter(|e| !e.continuous)
    {
        let env = LunarLander::new(LanderConfig::default(), ep.seed).unwrap();
        assert_eq!(env.terrain().heights_raw, ep.terrain_heights_raw);
    }
}
