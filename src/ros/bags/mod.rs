//! rosbag2 bags (MCAP): writing and reading them, and the recorder node (`lander record`).
//! Uses [`crate::ros::graph`], the learner's fleet ([`crate::ros::learner`]) to find the
//! landers' topics, and the learning core's demonstration types.

pub mod format;
pub mod reader;
pub mod recorder;
pub mod writer;
