//! Box2D 2.3's step, by hand, for the lander (the box2d physics profile): its constants
//! (b2Settings.h) and the iteration counts Gymnasium steps its world with (rapier's world
//! reads them too); the narrow phase of a polygon on a ground edge, the contact solver, the
//! island solve of lander, legs and contacts, continuous collision, and the world that
//! steps them in Box2D's order. In float32, each formula in Box2D's order of operations, so
//! that its results are Box2D's to the bit (docs/simulator.md).

pub mod body;
pub mod collide;
pub mod contact;
pub mod island;
pub mod lanes;
pub mod toi;
pub mod world;

/// b2_polygonRadius: the contact skin around every polygon.
pub const POLYGON_RADIUS: f32 = 2.0 * LINEAR_SLOP;
/// b2_linearSlop.
pub const LINEAR_SLOP: f32 = 0.005;
/// b2_angularSlop (2°): how far a joint limit may be passed before it pushes back.
pub const ANGULAR_SLOP: f32 = 2.0 / 180.0 * std::f32::consts::PI;
/// b2_maxAngularCorrection.
pub const MAX_ANGULAR_CORRECTION: f32 = 8.0 / 180.0 * std::f32::consts::PI;
/// b2_maxTranslation: most a body moves in one step.
pub const MAX_TRANSLATION: f32 = 2.0;
/// b2_maxRotation: most a body turns in one step.
pub const MAX_ROTATION: f32 = 0.5 * std::f32::consts::PI;
/// b2_linearSleepTolerance (m/s).
pub const LINEAR_SLEEP_TOLERANCE: f32 = 0.01;
/// b2_angularSleepTolerance (2°/s).
pub const ANGULAR_SLEEP_TOLERANCE: f32 = 2.0 / 180.0 * std::f32::consts::PI;
/// b2_timeToSleep (0.5 s) in steps: 25 float32 additions of 0.02 reach 0.50000006.
pub const STEPS_TO_SLEEP: u32 = 25;
/// Gymnasium's `world.Step(1/FPS, 6*30, 2*30)`.
pub const VELOCITY_ITERATIONS: usize = 180;
pub const POSITION_ITERATIONS: usize = 60;

/// Every velocity below both sleep tolerances (Box2D's island sleep test).
pub fn below_sleep_tolerance(linear_speed_squared: f32, angular_speed: f32) -> bool {
    linear_speed_squared <= LINEAR_SLEEP_TOLERANCE * LINEAR_SLEEP_TOLERANCE
        && angular_speed * angular_speed <= ANGULAR_SLEEP_TOLERANCE * ANGULAR_SLEEP_TOLERANCE
}
