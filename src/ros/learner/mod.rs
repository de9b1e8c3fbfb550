//! The learner's side of the topics (`lander learn`, `control`, `eval`): a lock-step client,
//! the collector that flies a fleet of landers with batched forward passes (the pilots
//! that choose the actions, the turns its landers' groups take), the episode stream it
//! builds from states, the learner node and its statistics topic. Uses
//! [`crate::ros::graph`] and the learning core; never the sim node's code.

pub mod client;
pub mod collect_error;
pub mod collector;
pub mod discovery;
pub mod episode_stream;
pub mod fleet;
pub mod node;
pub mod pilot;
pub mod training_log;
pub mod turns;
