//! Acting on a batch of observations in one forward pass, and building whole episodes from
//! (observation, action) pairs and the rewards that followed.
use tch::{Device, Kind, Tensor};

use super::episode::{Actions, Episode};
use super::policy::{Actor, ActorKind, OBS_DIM};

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

/// One forward pass for a batch of observations: sampled or greedy actions. The pass is
/// libtorch's; the few numbers a lander needs after it are computed here, because
/// libtorch's cost per operation made them two thirds of acting (docs/benchmarks.md). The
/// random draws still come from libtorch's generator, one call a batch, so a run keeps its
/// one seed.
pub fn act(actor: &Actor, observations: &[[f32; 8]], sample: bool) -> Vec<Decision> {
    // An evaluation's pilot often has no state of one kind in a round: no forward pass.
    if observations.is_empty() {
        return Vec::new();
    }
    let n = observations.len() as i64;
    let obs = Tensor::from_slice(observations.concat().as_slice()).view([n, OBS_DIM]);
    let floats = |t: Tensor| Vec::<f32>::try_from(t.flatten(0, -1)).expect("floats");
    let draws = |shape: &[i64], normal: bool| {
        let options = (Kind::Float, Device::Cpu);
        floats(if normal {
            Tensor::randn(shape, options)
        } else {
            Tensor::rand(shape, options)
        })
    };
    match actor.kind {
        ActorKind::Categorical => {
            let logits = floats(tch::no_grad(|| actor.head(&obs)));
            let uniforms = sample.then(|| draws(&[n], false));
            logits
                .chunks_exact(4)
                .enumerate()
                .map(|(i, logits)| categorical(logits, uniforms.as_ref().map(|u| u[i])))
                .collect()
        }
        ActorKind::Gaussian => {
            let (mean, log_std) = tch::no_grad(|| actor.mean_and_log_std(&obs));
            let (mean, log_std) = (floats(mean), floats(log_std));
            let noise = sample.then(|| draws(&[n, 2], true));
            (0..n as usize)
                .map(|i| {
                    let z = noise
                        .as_ref()
                        .map_or([0.0; 2], |z| [z[2 * i], z[2 * i + 1]]);
                    gaussian(
                        [mean[2 * i], mean[2 * i + 1]],
                        [log_std[2 * i], log_std[2 * i + 1]],
                        z,
                    )
                })
                .collect()
        }
    }
}

/// The action `uniform` picks by the logits' softmax (inverse CDF; None: the argmax, the
/// first of equals), with its log-probability.
fn categorical(logits: &[f32], uniform: Option<f32>) -> Decision {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let log_norm = max + logits.iter().map(|l| (l - max).exp()).sum::<f32>().ln();
    let pick = match uniform {
        None => logits.iter().position(|&l| l == max).unwrap_or(0),
        Some(u) => {
            let mut below = 0.0;
            logits
                .iter()
                .position(|l| {
                    below += (l - log_norm).exp();
                    u < below
                })
                // Rounding can leave the probabilities' sum just under u: the last likely one.
                .unwrap_or_else(|| {
                    logits
                        .iter()
                        .rposition(|l| (l - log_norm).exp() > 0.0)
                        .unwrap_or(0)
                })
        }
    };
    Decision {
        action: ActorAction::Discrete(pick as i64),
        log_prob: logits[pick] - log_norm,
    }
}

/// mean + σ·z per throttle (z = 0: the mean, greedy), with its log-density.
fn gaussian(mean: [f32; 2], log_std: [f32; 2], z: [f32; 2]) -> Decision {
    let mut action = [0.0; 2];
    let mut log_prob = 0.0;
    for d in 0..2 {
        let sigma = log_std[d].exp();
        action[d] = mean[d] + sigma * z[d];
        let scaled = (action[d] - mean[d]) / sigma;
        log_prob += -0.5 * scaled * scaled - log_std[d] - 0.5 * (2.0 * std::f32::consts::PI).ln();
    }
    Decision {
        action: ActorAction::Continuous(action),
        log_prob,
    }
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

    /// The finished episode; None unless every action has its reward. `cut_at`: the
    /// observation the time limit cut it off at ([`Episode::cut_at`]).
    pub fn finish(self, cut_at: Option<[f32; 8]>) -> Option<Episode> {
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
            cut_at,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::policy::GaussianHead;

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
            b.clone().finish(None),
            None,
            "the last action has no reward yet"
        );
        b.reward(-100.0);
        let ep = b.finish(None).unwrap();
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

    fn as_tensors(observations: &[[f32; 8]], decisions: &[Decision]) -> (Tensor, Tensor) {
        let n = observations.len() as i64;
        let obs = Tensor::from_slice(&observations.concat()).view([n, 8]);
        let actions = match decisions[0].action {
            ActorAction::Discrete(_) => Tensor::from_slice(
                &decisions
                    .iter()
                    .map(|d| match d.action {
                        ActorAction::Discrete(a) => a,
                        ActorAction::Continuous(_) => unreachable!(),
                    })
                    .collect::<Vec<_>>(),
            ),
            ActorAction::Continuous(_) => Tensor::from_slice(
                &decisions
                    .iter()
                    .flat_map(|d| match d.action {
                        ActorAction::Continuous(a) => a,
                        ActorAction::Discrete(_) => unreachable!(),
                    })
                    .collect::<Vec<_>>(),
            )
            .view([n, 2]),
        };
        (obs, actions)
    }

    /// The log-probabilities computed after the forward pass are libtorch's, which the
    /// update recomputes: on-policy importance weights stay 1.
    #[test]
    fn decisions_come_with_the_log_probs_the_update_computes() {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let observations: Vec<[f32; 8]> = (0..5).map(|i| [0.3 - 0.2 * i as f32; 8]).collect();
        let per_state = GaussianHead {
            state_std: true,
            ..GaussianHead::default()
        };
        for (kind, head) in [
            (ActorKind::Categorical, GaussianHead::default()),
            (ActorKind::Gaussian, GaussianHead::default()),
            (ActorKind::Gaussian, per_state),
        ] {
            let actor = Actor::with_head(
                &(vs.root() / format!("{kind:?}{}", head.state_std)),
                kind,
                head,
            );
            if head.state_std {
                // Spreads that differ from state to state.
                tch::no_grad(|| {
                    let _ = vs.variables()["Gaussiantrue.l2.weight"]
                        .narrow(0, 2, 2)
                        .fill_(0.3);
                });
            }
            for sample in [true, false] {
                let decisions = act(&actor, &observations, sample);
                let (obs, actions) = as_tensors(&observations, &decisions);
                let expected: Vec<f32> = Vec::try_from(actor.log_prob(&obs, &actions)).unwrap();
                for (d, e) in decisions.iter().zip(expected) {
                    assert!(
                        (d.log_prob - e).abs() < 1e-5,
                        "{kind:?} {sample}: {d:?} vs {e}"
                    );
                }
            }
            // Greedy: the argmax of the logits, or the mean.
            let greedy = act(&actor, &observations, false);
            let head = actor.head(&as_tensors(&observations, &greedy).0);
            for (i, d) in greedy.iter().enumerate() {
                match d.action {
                    ActorAction::Discrete(a) => {
                        assert_eq!(a, head.get(i as i64).argmax(-1, false).int64_value(&[]))
                    }
                    ActorAction::Continuous(a) => {
                        let mean: Vec<f32> = Vec::try_from(head.get(i as i64)).unwrap();
                        assert_eq!(a.to_vec(), mean);
                    }
                }
            }
        }
    }

    #[test]
    fn sampled_actions_follow_the_policy_s_probabilities() {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let actor = Actor::new(&(vs.root() / "c"), ActorKind::Categorical);
        let observation = [[0.7f32, -0.4, 0.2, 0.9, -1.0, 0.5, 1.0, 0.0]];
        let logits: Vec<f32> = Vec::try_from(
            actor
                .head(&Tensor::from_slice(&observation.concat()).view([1, 8]))
                .softmax(-1, Kind::Float)
                .get(0),
        )
        .unwrap();
        let n = 20_000;
        let mut counts = [0usize; 4];
        for d in act(&actor, &vec![observation[0]; n], true) {
            let ActorAction::Discrete(a) = d.action else {
                unreachable!()
            };
            counts[a as usize] += 1;
        }
        // Within 4 standard errors of each probability.
        for (count, p) in counts.iter().zip(&logits) {
            let freq = *count as f32 / n as f32;
            let se = (p * (1.0 - p) / n as f32).sqrt();
            assert!(
                (freq - p).abs() < 4.0 * se + 1e-4,
                "{counts:?} vs {logits:?}"
            );
        }
        // The Gaussian's spread: σ = e^−0.5 around the mean.
        let g = Actor::new(&(vs.root() / "g"), ActorKind::Gaussian);
        let decisions = act(&g, &vec![observation[0]; n], true);
        let mean: Vec<f32> = Vec::try_from(
            g.head(&Tensor::from_slice(&observation.concat()).view([1, 8]))
                .get(0),
        )
        .unwrap();
        let mut sq = 0.0f64;
        for d in &decisions {
            let ActorAction::Continuous(a) = d.action else {
                unreachable!()
            };
            sq += ((a[0] - mean[0]) as f64).powi(2);
        }
        let sigma = (sq / n as f64).sqrt();
        assert!((sigma - (-0.5f64).exp()).abs() < 0.02, "{sigma}");
    }
}
