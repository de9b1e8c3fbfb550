//! What can go wrong flying the landers over the topics.
use crate::learn::policy::ActorKind;
use crate::ros::graph::setup::SetupError;
use crate::ros::learner::client::ClientError;

#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// DAgger's labeller failed in a way waiting does not mend.
    #[error("{0}")]
    Expert(String),
    #[error(
        "{status_topic} says the lander is {}, but the policy is {actor:?}: {}",
        if *continuous { "continuous" } else { "discrete" },
        if *continuous {
            "learn with --continuous, or serve a policy trained on continuous landers"
        } else {
            "learn without --continuous, or serve a policy trained on discrete landers"
        }
    )]
    ActionSpace {
        status_topic: String,
        continuous: bool,
        actor: ActorKind,
    },
}
