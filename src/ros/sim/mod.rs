//! The sim node (`lander sim`): the simulator core behind topics, its batch endpoint, the
//! session that decides what a command does, the RViz markers, the camera and the typed
//! parameters. Uses [`crate::ros::graph`], the simulation core and its pictures
//! ([`crate::render`]).

pub mod batch;
pub mod camera;
pub mod claims;
pub mod link;
pub mod markers;
pub mod node;
pub mod options;
pub mod parameters;
pub mod session;
pub mod throttled;
