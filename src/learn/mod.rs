//! The learning core: policies, REINFORCE on whole episodes, the training loop, checkpoints
//! (no ROS, no simulator).

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod imitation;
pub mod policy;
pub mod reinforce;
pub mod report;
pub mod rollout;
pub mod run_log;
pub mod trainer;
