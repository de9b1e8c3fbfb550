//! Thin ROS 2 adapters over the simulation and learning cores (ros2-client on RustDDS).

pub mod bag;
pub mod bench;
pub mod client;
pub mod collector;
pub mod context;
pub mod episode_stream;
pub mod expert_node;
pub mod imitation;
pub mod learner_node;
pub mod markers;
pub mod msgs;
pub mod parameters;
pub mod qos;
pub mod recorder;
pub mod ros_args;
pub mod setup;
pub mod sim_batch;
pub mod sim_node;
pub mod sim_session;
pub mod training_log;
