//! Where a training run's episodes come from: landers over ROS topics, or in-process ones.
use super::policy::Actor;
use super::report::Finished;

/// A source of episodes: the landers a learner flies.
#[allow(async_fn_in_trait)] // used by generics in this crate, never as `dyn` or across threads
pub trait Landers {
    type Error: std::error::Error + Send + Sync + 'static;

    /// Flies every lander with `actor` (sampling, or greedy) until `enough` says the
    /// episodes finished so far suffice; episodes still in flight go on at the next call.
    async fn fly(
        &mut self,
        actor: &Actor,
        sample: bool,
        enough: &mut dyn FnMut(&[Finished]) -> bool,
    ) -> Result<Vec<Finished>, Self::Error>;

    /// One greedy episode from each of `seeds` (Gymnasium's `reset(seed)`), on as many
    /// landers at once as there are. Training episodes interrupted by it are not learnt
    /// from, and the training data goes on from random streams of its own (not the
    /// validation seeds'). Landers it does not need may go on flying training episodes
    /// meanwhile; the next `fly` returns those first.
    async fn evaluate(
        &mut self,
        actor: &Actor,
        seeds: &[u64],
    ) -> Result<Vec<Finished>, Self::Error>;

    /// Episodes thrown away because their stream broke.
    fn dropped(&self) -> u64;
}
