//! The learning core: policies, REINFORCE on whole episodes, checkpoints (no ROS).

pub mod adam;
pub mod checkpoint;
pub mod policy;
pub mod reinforce;
pub mod rollout;
