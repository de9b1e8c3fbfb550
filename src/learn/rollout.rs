//! Acting on a batch of observations in one forward pass, and building whole episodes from
//! (observation, action) pairs and the rewards that followed.
use tch::Tensor;

use super::policy::{Actor, ActorKind, OBS_DIM};
use super::reinforce::{Actions, Episode};

/// An action as the actor produced it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ActorAction {
    Discrete(i64),
    Continuous([f32; 2]),
}

/// An action as the actor chose it, with the log-probability the acting policy gave it: an
/// update after the policy has moved on weighs the action by how much likelier it has
/// become since.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub action: ActorAction,
    pub log_prob: f32,
}

/// One forward pass for a batch of observations: sampled or greedy actions.
pub fn act(actor: &Actor, observations: &[[f32; 8]], sample: bool) -> Vec<Decision> {
    // An evaluation's pilot often has no state of one kind in a round: no forward pass.
    if observations.is_empty() {
        return Vec::new();
    }
    let n = observations.len() as i64;
    let obs = Tensor::from_slice(observations.concat().as_slice()).view([n, OBS_DIM]);
    let (out, log_probs) = if sample {
        actor.sample(&obs)
    } else {
        actor.greedy(&obs)
    };
    let actions: Vec<ActorAction> = match actor.kind {
        ActorKind::Categorical => Vec::<i64>::try_from(out)
            .expect("int64 actions")
            .into_iter()
            .map(ActorAction::Discrete)
            .collect(),
        ActorKind::Gaussian => Vec::<f32>::try_from(out.flatten(0, -1))
            .expect("float actions")
            .chunks_exact(2)
            .map(|c| ActorAction::Continuous([c[0], c[1]]))
            .collect(),
    };
    let log_probs = Vec::<f32>::try_from(log_probs).expect("float log-probs");
    actions
        .into_iter()
        .zip(log_probs)
        .map(|(action, log_prob)| Decision { action, log_prob })
        .collect()
}

/// Builds one episode from (observation, decision) pairs and the rewards that followed.
#[derive(Clone, Debug, Default)]
pub struct EpisodeBuilder {
    observations: Vec<[f32; 8]>,
    discrete: Vec<i64>,
    continuous: Vec<[f32; 2]>,
    log_probs: Vec<f32>,
    rewards: Vec<f32>,
}

impl EpisodeBuilder {
    /// The decision taken in `observation`; its reward comes with `reward`.
    pub fn act(&mut self, observation: [f32; 8], decision: Decision) {
        self.observations.push(observation);
        self.log_probs.push(decision.log_prob);
        match decision.action {
            ActorAction::Discrete(a) => self.discrete.push(a),
            ActorAction::Continuous(a) => self.continuous.push(a),
        }
    }

    /// The reward of the last action.
    pub fn reward(&mut self, reward: f64) {
        self.rewards.push(reward as f32);
    }

    pub fn steps(&self) -> usize {
        self.rewards.len()
    }

    /// The finished episode; None unless every action has its reward.
    pub fn finish(self) -> Option<Episode> {
        let n = self.observations.len();
        if n == 0
            || self.rewards.len() != n
            || (self.discrete.len() != n && self.continuous.len() != n)
        {
            return None;
        }
        let actions = if self.continuous.is_empty() {
            Actions::Discrete(self.discrete)
        } else {
            Actions::Continuous(self.continuous)
        };
        Some(Episode {
            observations: self.observations,
            actions,
            log_probs: self.log_probs,
            rewards: self.rewards,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builder_pairs_each_action_with_the_reward_after_it() {
        let mut b = EpisodeBuilder::default();
        let decision = |a, log_prob| Decision {
            action: ActorAction::Discrete(a),
            log_prob,
        };
        b.act([0.0; 8], decision(2, -1.0));
        b.reward(1.5);
        b.act([1.0; 8], decision(0, -0.5));
        assert_eq!(
            b.clone().finish(),
            None,
            "the last action has no reward yet"
        );
        b.reward(-100.0);
        let ep = b.finish().unwrap();
        assert_eq!(ep.rewards, vec![1.5, -100.0]);
        assert_eq!(ep.actions, Actions::Discrete(vec![2, 0]));
        assert_eq!(ep.log_probs, vec![-1.0, -0.5]);
        assert_eq!(ep.observations[1], [1.0; 8]);
    }

    #[test]
    fn no_observations_get_no_decisions_in_either_mode() {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let actor = Actor::new(&(vs.root() / format!("{kind:?}")), kind);
            assert!(act(&actor, &[], true).is_empty());
            assert!(act(&actor, &[], false).is_empty());
            assert_eq!(act(&actor, &[[0.0; 8]; 3], true).len(), 3);
        }
    }
}
