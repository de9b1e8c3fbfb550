//! Gymnasium's engines: where each burn's impulse acts (with the dispersion draws), and the
//! step's loads on the lander that the impulses and the wind add up to.
use glam::DVec2;

use super::action::Thrust;
use super::box2d::island::Loads;
use super::{
    FPS, MAIN_ENGINE_POWER, MAIN_ENGINE_Y_LOCATION, SCALE, SIDE_ENGINE_AWAY, SIDE_ENGINE_HEIGHT,
    SIDE_ENGINE_POWER,
};

/// Where the lander is as the engines see it.
pub struct Attitude {
    /// Body origin.
    pub origin: DVec2,
    pub center_of_mass: DVec2,
    /// Unwrapped angle.
    pub angle: f64,
}

/// The impulses `(point, impulse)` the burns of `thrust` apply, with this step's two
/// dispersion draws `d`, as Gymnasium's `step` computes them.
fn impulses(thrust: &Thrust, at: &Attitude, d: [f64; 2]) -> Vec<(DVec2, DVec2)> {
    let tip = DVec2::new(at.angle.sin(), at.angle.cos());
    let side = DVec2::new(-tip.y, tip.x);
    let mut out = Vec::with_capacity(2);
    if thrust.main > 0.0 {
        let along = MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * d[0];
        let offset = DVec2::new(
            tip.x * along + side.x * d[1],
            -tip.y * along - side.y * d[1],
        );
        out.push((
            at.origin + offset,
            -offset * (MAIN_ENGINE_POWER * thrust.main),
        ));
    }
    if thrust.side > 0.0 {
        let lateral = 3.0 * d[1] + thrust.direction * SIDE_ENGINE_AWAY / SCALE;
        let offset = DVec2::new(
            tip.x * d[0] + side.x * lateral,
            -tip.y * d[0] - side.y * lateral,
        );
        // 17 where SIDE_ENGINE_HEIGHT is 14: Gymnasium's own quirk, kept.
        let point = DVec2::new(
            at.origin.x + offset.x - tip.x * 17.0 / SCALE,
            at.origin.y + offset.y + tip.y * SIDE_ENGINE_HEIGHT / SCALE,
        );
        out.push((point, -offset * (SIDE_ENGINE_POWER * thrust.side)));
    }
    out
}

/// The step's loads: an impulse J at point p over one step is the force J/dt with torque
/// (p − c) × J/dt; the wind pushes sideways and turbulence turns.
pub fn loads(
    thrust: &Thrust,
    at: &Attitude,
    dispersion: [f64; 2],
    (wind_force, wind_torque): (f64, f64),
    gravity: f64,
) -> Loads {
    let mut force = DVec2::new(wind_force, 0.0);
    let mut torque = wind_torque;
    for (p, j) in impulses(thrust, at, dispersion) {
        force += j * FPS;
        torque += (p - at.center_of_mass).perp_dot(j) * FPS;
    }
    Loads {
        gravity,
        force,
        torque,
    }
}
