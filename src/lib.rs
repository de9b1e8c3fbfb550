//! lander: a LunarLander-v3 simulator on rapier2d and a policy-gradient learner on tch,
//! wired together over ROS 2 topics.
//!
//! - [`sim`]: the simulation core (no ROS, no torch).
//! - [`learn`]: the learning core (works on episodes, no ROS).
//! - [`local`]: in-process landers for the learning core (benchmarks and tuning, no ROS).
//! - [`plot`]: learning curves from run CSVs (SVG, PNG).
//! - [`render`]: episodes drawn as Gymnasium draws them, into an animated GIF.
//! - [`ros`]: the ROS 2 nodes, thin adapters over both cores.
//! - [`spec`]: options' names, defaults and ranges, shared by the cores, the CLI and the nodes.

pub mod learn;
pub mod local;
pub mod plot;
pub mod render;
pub mod ros;
pub mod sim;
pub mod spec;
