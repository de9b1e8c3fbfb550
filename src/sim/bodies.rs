//! The lander's and the legs' shapes, and the bodies Gymnasium creates from them before
//! each reset: what both solvers (Box2D's by hand, rapier's world) build an episode from.
use glam::{DVec2, Vec2};

use super::box2d::body::BodyState;
use super::box2d::collide::Polygon;
use super::box2d::world::Fixture;
use super::{
    H, LANDER_DENSITY, LANDER_FRICTION, LANDER_POLY, LEG_AWAY, LEG_DENSITY, LEG_DOWN, LEG_FRICTION,
    LEG_H, LEG_LIMITS, LEG_REFERENCE_ANGLE, LEG_W, SCALE, W,
};

/// Leg `k` (0: Gymnasium's `legs[0]`, i = −1) has sign i; its motor speed is +0.3·i and its
/// resting limit is the one that motor drives it into.
pub const LEG_SIGNS: [f64; 2] = [-1.0, 1.0];

/// The joint limits `[lower, upper]` of the leg with `sign`.
pub fn leg_limits(sign: f64) -> [f64; 2] {
    if sign < 0.0 {
        [-LEG_LIMITS[1], -LEG_LIMITS[0]]
    } else {
        LEG_LIMITS
    }
}

pub fn lander_vertices() -> Vec<DVec2> {
    LANDER_POLY
        .iter()
        .map(|&(x, y)| DVec2::new(x / SCALE, y / SCALE))
        .collect()
}

pub fn leg_half_extents() -> DVec2 {
    DVec2::new(LEG_W / SCALE, LEG_H / SCALE)
}

/// Local anchor of the leg joint on the leg (Box2D's localAnchorB).
pub fn leg_anchor(sign: f64) -> DVec2 {
    DVec2::new(sign * LEG_AWAY / SCALE, LEG_DOWN / SCALE)
}

/// The lander's and the legs' fixtures, `[lander, legs[0], legs[1]]`, and their densities.
fn fixtures() -> [(Fixture, f64); 3] {
    let leg = Fixture {
        polygon: Polygon::boxed(leg_half_extents().as_vec2()),
        friction: LEG_FRICTION as f32,
    };
    let lander_vertices: Vec<Vec2> = lander_vertices().into_iter().map(|v| v.as_vec2()).collect();
    [
        (
            Fixture {
                polygon: Polygon::new(&lander_vertices),
                friction: LANDER_FRICTION as f32,
            },
            LANDER_DENSITY,
        ),
        (leg.clone(), LEG_DENSITY),
        (leg, LEG_DENSITY),
    ]
}

/// The fixtures and the three bodies as Gymnasium creates them before the reset step,
/// `[lander, legs[0], legs[1]]`, each body at its origin with its fixture's mass. The same
/// every episode, so made once.
pub(super) fn gymnasium_bodies() -> &'static ([Fixture; 3], [BodyState; 3]) {
    static BODIES: std::sync::OnceLock<([Fixture; 3], [BodyState; 3])> = std::sync::OnceLock::new();
    BODIES.get_or_init(|| {
        let fixtures = fixtures();
        let bodies = bodies_of(&fixtures);
        (fixtures.map(|(f, _)| f), bodies)
    })
}

fn bodies_of(fixtures: &[(Fixture, f64); 3]) -> [BodyState; 3] {
    let origins = [
        (DVec2::new(W / 2.0, H), 0.0),
        (
            DVec2::new(W / 2.0 - LEG_SIGNS[0] * LEG_AWAY / SCALE, H),
            LEG_SIGNS[0] * LEG_REFERENCE_ANGLE,
        ),
        (
            DVec2::new(W / 2.0 - LEG_SIGNS[1] * LEG_AWAY / SCALE, H),
            LEG_SIGNS[1] * LEG_REFERENCE_ANGLE,
        ),
    ];
    std::array::from_fn(|i| {
        let (fixture, density) = &fixtures[i];
        let (origin, angle) = origins[i];
        BodyState::new(
            origin.as_vec2(),
            angle as f32,
            &fixture.polygon.mass(*density as f32),
        )
    })
}
