//! lander: a LunarLander-v3 simulator on rapier2d and a policy-gradient learner on tch,
//! wired together over ROS 2 topics.
//!
//! - [`sim`]: the simulation core (no ROS, no torch).
//! - [`learn`]: the learning core (works on episodes, no ROS).

pub mod learn;
pub mod sim;
