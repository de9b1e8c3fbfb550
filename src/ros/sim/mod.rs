//! The sim node (`lander sim`): the simulator core behind topics, its batch endpoint, the
//! session that decides what a command does, the RViz markers and the typed parameters.
//! Uses [`crate::ros::graph`] and the simulation core only.

pub mod batch;
pub mod link;
pub mod markers;
pub mod node;
pub mod options;
pub mod parameters;
pub mod session;
