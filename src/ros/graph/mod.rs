//! The plumbing every node shares: the ROS 2 environment and its context (DDS with SROS2
//! security, or Zenoh: rmw/), QoS profiles,
//! `--ros-args`, the message types, and creating nodes and endpoints. Uses no other room of
//! `ros`, and of the cores only their plain types.

pub mod cdr;
pub mod context;
pub mod msgs;
pub mod qos;
pub mod rmw;
pub mod ros_args;
pub mod security;
pub mod setup;
