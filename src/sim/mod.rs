//! The LunarLander-v3 simulator core on rapier2d: no ROS, no torch.
//!
//! [`LunarLander`] reproduces Gymnasium's `LunarLander-v3` (see `spec/lunar-lander-v3.md`
//! in the docs): terrain, lander and legs, engines with dispersion, wind and turbulence, the
//! 8-value observation, shaping reward, termination and truncation.

pub mod action;
mod backend;
mod bodies;
mod box2d;
pub mod config;
mod engines;
pub mod env;
pub mod fidelity;
pub mod heuristic;
mod physics;
pub mod rng;
pub mod scenario;
pub mod scene;
pub mod terrain;
mod wind;

pub use action::{Action, ActionSpace};
pub use config::{LanderConfig, PhysicsProfile};
pub use env::{LunarLander, Observation, Outcome, Step};
pub use scenario::Scenario;

/// Frames per second: one step is 1/FPS s.
pub const FPS: f64 = 50.0;
/// Gymnasium's pixels per metre.
pub const SCALE: f64 = 30.0;
pub const MAIN_ENGINE_POWER: f64 = 13.0;
pub const SIDE_ENGINE_POWER: f64 = 0.6;
pub const INITIAL_RANDOM: f64 = 1000.0;
pub const VIEWPORT_W: f64 = 600.0;
pub const VIEWPORT_H: f64 = 400.0;
/// World width and height in metres.
pub const W: f64 = VIEWPORT_W / SCALE;
pub const H: f64 = VIEWPORT_H / SCALE;
pub const LEG_AWAY: f64 = 20.0;
pub const LEG_DOWN: f64 = 18.0;
pub const LEG_W: f64 = 2.0;
pub const LEG_H: f64 = 8.0;
pub const LEG_SPRING_TORQUE: f64 = 40.0;
/// Leg joint motors turn at ±this (rad/s) until a limit stops them: Gymnasium's springs.
pub const LEG_MOTOR_SPEED: f64 = 0.3;
/// Legs are created turned by ±this (rad), which is also their joints' reference angle.
pub const LEG_REFERENCE_ANGLE: f64 = 0.05;
/// A leg's joint limits, for the leg on the right (i = +1); the left one's are mirrored.
pub const LEG_LIMITS: [f64; 2] = [-0.9, -0.4];
/// Fixture materials, as Gymnasium creates them (Box2D's default friction is 0.2).
pub const LANDER_DENSITY: f64 = 5.0;
pub const LANDER_FRICTION: f64 = 0.1;
pub const LEG_DENSITY: f64 = 1.0;
pub const LEG_FRICTION: f64 = 0.2;
pub const TERRAIN_FRICTION: f64 = 0.1;
pub const BOTTOM_EDGE_FRICTION: f64 = 0.2;
pub const SIDE_ENGINE_HEIGHT: f64 = 14.0;
pub const SIDE_ENGINE_AWAY: f64 = 12.0;
pub const MAIN_ENGINE_Y_LOCATION: f64 = 4.0;
/// The lander polygon in pixels (divide by [`SCALE`] for metres).
pub const LANDER_POLY: [(f64, f64); 6] = [
    (-14.0, 17.0),
    (-17.0, 0.0),
    (-17.0, -10.0),
    (17.0, -10.0),
    (17.0, 0.0),
    (14.0, 17.0),
];
/// Gymnasium's TimeLimit: agent steps per episode.
pub const MAX_EPISODE_STEPS: u32 = 1000;

/// Errors of the simulator core: every bad input is one of these, never a panic.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    #[error(transparent)]
    GravityOutOfRange(crate::spec::OutOfRange),
    #[error(transparent)]
    InvalidPower(crate::spec::OutOfRange),
    #[error("discrete action must be 0 (noop), 1 (left), 2 (main) or 3 (right), got {0}")]
    DiscreteActionOutOfRange(i64),
    #[error("throttle {index} must be a finite number, got {value}")]
    NonFiniteThrottle { index: usize, value: f64 },
    #[error("a {got} action was given to a {expected} lander")]
    ActionSpaceMismatch {
        expected: &'static str,
        got: &'static str,
    },
    #[error("the episode has ended: call reset before stepping again")]
    EpisodeOver,
    #[error("invalid scenario: {0}")]
    InvalidScenario(String),
}
