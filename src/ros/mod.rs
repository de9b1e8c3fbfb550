//! Thin ROS 2 adapters over the simulation and learning cores (ros2-client on RustDDS).

pub mod msgs;
