//! What chooses the actions for the states waiting on the landers: a policy, greedy or
//! sampled, an evaluation's mix of the two, or (in `imitation/`) the expert and DAgger.
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::rollout::{act, Decision};
use crate::ros::graph::msgs::LanderState;

use super::collect_error::CollectError;

/// What chooses the actions for the states waiting on the landers: a policy, the expert's
/// heuristic (`lander expert`), or DAgger's mix of the two.
#[allow(async_fn_in_trait)] // used by generics in this crate, never as `dyn` or across threads
pub trait Pilot {
    /// The action space it flies, checked against each sim's status.
    fn kind(&self) -> ActorKind;

    /// One decision per state, in order; `landers[i]` is the lander `states[i]` waits on.
    async fn decide(
        &mut self,
        landers: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError>;
}

/// An actor's actions, greedy or sampled, in one forward pass.
pub struct Policy<'a> {
    pub actor: &'a Actor,
    pub sample: bool,
}

impl Pilot for Policy<'_> {
    fn kind(&self) -> ActorKind {
        self.actor.kind
    }

    async fn decide(
        &mut self,
        _: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let obs: Vec<[f32; 8]> = states.iter().map(|s| s.observation()).collect();
        Ok(act(self.actor, &obs, self.sample))
    }
}

/// An evaluation's pilot: greedy on the landers flying validation episodes, sampling on
/// the others (they go on training).
pub struct Evaluating<'a> {
    pub actor: &'a Actor,
    /// By lander index.
    pub validating: &'a [bool],
}

impl Pilot for Evaluating<'_> {
    fn kind(&self) -> ActorKind {
        self.actor.kind
    }

    async fn decide(
        &mut self,
        landers: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let observations = |validating: bool| -> Vec<[f32; 8]> {
            landers
                .iter()
                .zip(states)
                .filter(|(&l, _)| self.validating[l] == validating)
                .map(|(_, s)| s.observation())
                .collect()
        };
        let (greedy, sampled) = (observations(true), observations(false));
        let mut greedy = act(self.actor, &greedy, false).into_iter();
        let mut sampled = act(self.actor, &sampled, true).into_iter();
        Ok(landers
            .iter()
            .map(|&l| {
                let next = if self.validating[l] {
                    greedy.next()
                } else {
                    sampled.next()
                };
                next.expect("one decision per state")
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_evaluation_flies_its_validation_landers_greedy_and_the_others_sampled() {
        tch::manual_seed(0);
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let actor = Actor::new(&(vs.root() / "actor"), ActorKind::Categorical);
        let states: Vec<LanderState> = (0..4)
            .map(|i| LanderState {
                x: i as f32 * 0.3 - 0.5,
                vy: -(i as f32) * 0.4,
                ..Default::default()
            })
            .collect();
        let refs: Vec<&LanderState> = states.iter().collect();
        // Lander indices of the four states; landers 0 and 5 fly validation episodes.
        let landers = [5, 1, 0, 3];
        let validating = [true, false, false, false, false, true];
        let mut pilot = Evaluating {
            actor: &actor,
            validating: &validating,
        };
        let mut sampled_differ = [false; 4];
        for _ in 0..50 {
            let decisions = futures::executor::block_on(pilot.decide(&landers, &refs)).unwrap();
            assert_eq!(decisions.len(), 4);
            for (k, decision) in decisions.iter().enumerate() {
                let greedy = act(&actor, &[states[k].observation()], false)[0];
                if validating[landers[k]] {
                    // A forward pass of two states need not sum as one of one does.
                    assert_eq!(decision.action, greedy.action, "state {k}");
                    assert!((decision.log_prob - greedy.log_prob).abs() < 1e-5);
                } else {
                    sampled_differ[k] |= decision.action != greedy.action;
                }
            }
        }
        assert_eq!(
            sampled_differ,
            [false, true, false, true],
            "only the others sample"
        );
    }
}
