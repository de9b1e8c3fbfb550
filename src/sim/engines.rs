//! Gymnasium's engines: where each burn's impulse acts (with the dispersion draws), and the
//! step's loads on the lander: the impulses and the wind.
use glam::DVec2;

use super::action::Thrust;
use super::{
    FPS, MAIN_ENGINE_POWER, MAIN_ENGINE_Y_LOCATION, SCALE, SIDE_ENGINE_AWAY, SIDE_ENGINE_HEIGHT,
    SIDE_ENGINE_POWER,
};

/// Where the lander is as the engines see it.
pub struct Attitude {
    /// Body origin.
    pub origin: DVec2,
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

/// What acts on the lander during one step, in float64 as Gymnasium computes it, each in
/// the order Gymnasium applies it (Box2D rounds every value to float32 as it takes it).
pub struct Loads {
    pub gravity: f64,
    /// Forces at the centre of mass: the reset's push, the wind.
    pub forces: Vec<DVec2>,
    /// The wind's turbulence.
    pub torque: f64,
    /// The burns' impulses `(point, impulse)`, main engine first.
    pub impulses: Vec<(DVec2, DVec2)>,
}

impl Loads {
    /// The loads as one force and torque over the step: an impulse J at point p is the
    /// force J/dt with torque (p − c) × J/dt about the centre of mass `c`.
    pub fn resultant(&self, center_of_mass: DVec2) -> (DVec2, f64) {
        let mut force = self.forces.iter().fold(DVec2::ZERO, |sum, &f| sum + f);
        let mut torque = self.torque;
        for &(p, j) in &self.impulses {
            force += j * FPS;
            torque += (p - center_of_mass).perp_dot(j) * FPS;
        }
        (force, torque)
    }
}

/// The step's loads: the burns of `thrust` with this step's dispersion draws, and the wind,
/// which pushes sideways and turns.
pub fn loads(
    thrust: &Thrust,
    at: &Attitude,
    dispersion: [f64; 2],
    (wind_force, wind_torque): (f64, f64),
    gravity: f64,
) -> Loads {
    Loads {
        gravity,
        forces: vec![DVec2::new(wind_force, 0.0)],
        torque: wind_torque,
        impulses: impulses(thrust, at, dispersion),
    }
}
