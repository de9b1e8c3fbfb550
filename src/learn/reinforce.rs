//! REINFORCE as the tutorial gives it: batches of whole episodes, reward-to-go with discount
//! γ, advantage = (ret − mean) / (std + 1e-8), loss = −mean(log π(a|s) · adv), one Adam step
//! per batch.
use serde::{Deserialize, Serialize};
use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use super::policy::{Actor, ActorKind, OBS_DIM};

/// Hyperparameters; the defaults are what `lander learn` uses. Measured in-process with 16
/// landers on eight seeds, batch mean return at 800k steps: lr 5e-3 with 6000-step batches
/// −187..259, median ~161; with 8000-step batches median ~85, with 4000 ~58; lr 7e-3 and
/// 1e-2 collapsed on some seeds; γ 0.995 learnt slower.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReinforceConfig {
    pub gamma: f64,
    pub learning_rate: f64,
    /// Whole episodes are collected until the batch holds at least this many steps.
    pub steps_per_batch: usize,
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        ReinforceConfig {
            gamma: 0.99,
            learning_rate: 5e-3,
            steps_per_batch: 6000,
        }
    }
}

/// The actions of one episode, in the actor's terms.
#[derive(Clone, Debug, PartialEq)]
pub enum Actions {
    Discrete(Vec<i64>),
    Continuous(Vec<[f32; 2]>),
}

impl Actions {
    pub fn len(&self) -> usize {
        match self {
            Actions::Discrete(a) => a.len(),
            Actions::Continuous(a) => a.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One complete episode: the observation each action answered, the action, and the reward
/// that followed it.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    pub observations: Vec<[f32; 8]>,
    pub actions: Actions,
    pub rewards: Vec<f32>,
}

impl Episode {
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    pub fn total_reward(&self) -> f64 {
        self.rewards.iter().map(|&r| r as f64).sum()
    }
}

/// Discounted reward-to-go: out[t] = Σ_{t' ≥ t} γ^(t'−t) r[t'].
pub fn reward_to_go(rewards: &[f32], gamma: f32) -> Vec<f32> {
    let mut out = vec![0.0; rewards.len()];
    let mut running = 0.0f32;
    for t in (0..rewards.len()).rev() {
        running = rewards[t] + gamma * running;
        out[t] = running;
    }
    out
}

/// (ret − mean) / (std + 1e-8), with torch's (unbiased) std as the tutorial uses.
pub fn normalized_advantages(returns: &Tensor) -> Tensor {
    (returns - returns.mean(Kind::Float)) / (returns.std(true) + 1e-8)
}

/// What one update did.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct UpdateStats {
    pub loss: f64,
    pub episodes: usize,
    pub steps: usize,
    /// Mean undiscounted return of the batch's episodes.
    pub mean_return: f64,
}

pub struct Reinforce {
    pub vs: nn::VarStore,
    pub actor: Actor,
    pub config: ReinforceConfig,
    optimizer: nn::Optimizer,
}

#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("a batch needs at least one non-empty episode")]
    EmptyBatch,
    #[error("episode {index} has {obs} observations, {actions} actions and {rewards} rewards")]
    RaggedEpisode {
        index: usize,
        obs: usize,
        actions: usize,
        rewards: usize,
    },
    #[error("episode {0} has {1} actions, but the actor is {2:?}")]
    WrongActions(usize, &'static str, ActorKind),
    #[error("the loss is not finite ({0}); the update was not applied")]
    NonFiniteLoss(f64),
    #[error(transparent)]
    Torch(#[from] tch::TchError),
}

impl Reinforce {
    pub fn new(kind: ActorKind, config: ReinforceConfig, seed: i64) -> Result<Self, LearnError> {
        tch::manual_seed(seed);
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::new(&(vs.root() / "actor"), kind);
        let optimizer = nn::Adam::default().build(&vs, config.learning_rate)?;
        Ok(Reinforce {
            vs,
            actor,
            config,
            optimizer,
        })
    }

    /// One policy-gradient step on a batch of complete episodes.
    pub fn update(&mut self, episodes: &[Episode]) -> Result<UpdateStats, LearnError> {
        let mut obs = Vec::new();
        let mut returns = Vec::new();
        let mut discrete = Vec::new();
        let mut continuous = Vec::new();
        for (index, ep) in episodes.iter().enumerate() {
            if ep.observations.len() != ep.len() || ep.actions.len() != ep.len() {
                return Err(LearnError::RaggedEpisode {
                    index,
                    obs: ep.observations.len(),
                    actions: ep.actions.len(),
                    rewards: ep.len(),
                });
            }
            match (&ep.actions, self.actor.kind) {
                (Actions::Discrete(a), ActorKind::Categorical) => discrete.extend_from_slice(a),
                (Actions::Continuous(a), ActorKind::Gaussian) => {
                    continuous.extend(a.iter().flatten().copied())
                }
                (Actions::Discrete(_), kind) => {
                    return Err(LearnError::WrongActions(index, "discrete", kind))
                }
                (Actions::Continuous(_), kind) => {
                    return Err(LearnError::WrongActions(index, "continuous", kind))
                }
            }
            obs.extend(ep.observations.iter().flatten().copied());
            returns.extend(reward_to_go(&ep.rewards, self.config.gamma as f32));
        }
        let steps = returns.len();
        if steps == 0 {
            return Err(LearnError::EmptyBatch);
        }
        let obs = Tensor::from_slice(&obs).view([steps as i64, OBS_DIM]);
        let actions = match self.actor.kind {
            ActorKind::Categorical => Tensor::from_slice(&discrete),
            ActorKind::Gaussian => Tensor::from_slice(&continuous).view([steps as i64, 2]),
        };
        let adv = normalized_advantages(&Tensor::from_slice(&returns));
        let loss = -(self.actor.log_prob(&obs, &actions) * adv).mean(Kind::Float);
        let value = loss.double_value(&[]);
        if !value.is_finite() {
            return Err(LearnError::NonFiniteLoss(value));
        }
        self.optimizer.backward_step(&loss);
        Ok(UpdateStats {
            loss: value,
            episodes: episodes.len(),
            steps,
            mean_return: episodes.iter().map(Episode::total_reward).sum::<f64>()
                / episodes.len() as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_to_go_by_hand() {
        // γ = 0.5: [1, 2, 4] → [1 + 0.5·(2 + 0.5·4), 2 + 0.5·4, 4] = [3, 4, 4].
        assert_eq!(reward_to_go(&[1.0, 2.0, 4.0], 0.5), vec![3.0, 4.0, 4.0]);
        assert_eq!(reward_to_go(&[1.0, 1.0, 1.0], 1.0), vec![3.0, 2.0, 1.0]);
        assert!(reward_to_go(&[], 0.9).is_empty());
    }

    #[test]
    fn advantages_by_hand() {
        // [1, 2, 3]: mean 2, unbiased std 1 → [−1, 0, 1] (up to the 1e-8).
        let adv = normalized_advantages(&Tensor::from_slice(&[1.0f32, 2.0, 3.0]));
        let v: Vec<f32> = Vec::try_from(adv).unwrap();
        for (a, e) in v.iter().zip([-1.0f32, 0.0, 1.0]) {
            assert!((a - e).abs() < 1e-6, "{v:?}");
        }
    }

    fn episode(kind: ActorKind, rewards: Vec<f32>) -> Episode {
        let n = rewards.len();
        Episode {
            observations: (0..n).map(|i| [i as f32 * 0.1; 8]).collect(),
            actions: match kind {
                ActorKind::Categorical => Actions::Discrete((0..n as i64).map(|i| i % 4).collect()),
                ActorKind::Gaussian => Actions::Continuous(vec![[0.3, -0.7]; n]),
            },
            rewards,
        }
    }

    #[test]
    fn update_raises_the_probability_of_better_actions() {
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let mut learner = Reinforce::new(kind, ReinforceConfig::default(), 0).unwrap();
            // Reward only for the actions of the first half: their log-prob must go up.
            let ep = episode(kind, vec![5.0, 5.0, 0.0, 0.0]);
            let obs = Tensor::from_slice(&ep.observations.concat()).view([4, 8]);
            let acts = match &ep.actions {
                Actions::Discrete(a) => Tensor::from_slice(a),
                Actions::Continuous(a) => Tensor::from_slice(&a.concat()).view([4, 2]),
            };
            let before = learner.actor.log_prob(&obs, &acts).get(0).double_value(&[]);
            for _ in 0..20 {
                let stats = learner.update(std::slice::from_ref(&ep)).unwrap();
                assert!(stats.loss.is_finite());
            }
            let after = learner.actor.log_prob(&obs, &acts).get(0).double_value(&[]);
            assert!(after > before, "{kind:?}: {before} -> {after}");
        }
    }

    #[test]
    fn malformed_batches_are_errors() {
        let mut learner =
            Reinforce::new(ActorKind::Categorical, ReinforceConfig::default(), 0).unwrap();
        assert!(matches!(learner.update(&[]), Err(LearnError::EmptyBatch)));
        let mut ragged = episode(ActorKind::Categorical, vec![1.0, 2.0]);
        ragged.observations.pop();
        assert!(matches!(
            learner.update(&[ragged]),
            Err(LearnError::RaggedEpisode { .. })
        ));
        let wrong = episode(ActorKind::Gaussian, vec![1.0]);
        assert!(matches!(
            learner.update(&[wrong]),
            Err(LearnError::WrongActions(..))
        ));
    }
}
