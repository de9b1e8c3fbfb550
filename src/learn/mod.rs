//! The learning core: policies, REINFORCE on whole episodes, the training loop, checkpoints
//! (no ROS, no simulator).

pub mod actor_copy;
pub mod adam;
pub mod budget;
pub mod checkpoint;
pub mod config;
pub mod episode;
pub mod estimators;
pub mod imitation;
pub mod landers;
pub mod policy;
pub mod reinforce;
pub mod report;
pub mod rollout;
pub mod run_log;
pub mod samples;
pub mod serve;
pub mod tensorboard;
pub mod trainer;
pub mod update_record;
pub mod validation;
pub mod warm_start;
