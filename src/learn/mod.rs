//! The learning core: policies and REINFORCE on whole episodes (no ROS).

pub mod policy;
