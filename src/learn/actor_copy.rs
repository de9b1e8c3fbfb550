//! The actor the landers fly while the learner's own is updated on another thread.
use tch::{nn, Device};

use super::policy::Actor;
use super::reinforce::Reinforce;

/// An actor with variables of its own, set equal to a learner's on request: the landers
/// fly it while the learner's own actor is updated on another thread.
pub struct ActorCopy {
    vs: nn::VarStore,
    pub actor: Actor,
}

impl ActorCopy {
    /// A copy of `learner`'s actor.
    pub fn of(learner: &Reinforce) -> Self {
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::with_head(
            &(vs.root() / "actor"),
            learner.actor.kind,
            learner.actor.gaussian_head(),
        );
        let mut copy = ActorCopy { vs, actor };
        copy.sync(learner);
        copy
    }

    /// Copies `learner`'s actor weights in.
    pub fn sync(&mut self, learner: &Reinforce) {
        self.vs
            .copy(&learner.vs)
            .expect("a learner's store holds its actor's variables under the same names");
    }
}
