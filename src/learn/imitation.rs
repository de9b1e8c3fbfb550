//! Imitation learning, the tutorial's first part: behaviour cloning (minimise
//! −E[log π_θ(a|s)] over an expert's (state, action) pairs, offline) and the pieces of
//! DAgger that need no ROS (the mixing schedule, pairing the expert's labels with the states
//! they were asked for). The same actors and optimizer as REINFORCE, so a cloned policy is
//! an ordinary checkpoint.
use std::collections::HashMap;

use serde::Serialize;
use tch::{Device, Kind, Tensor};

use super::config::LrSchedule;
use super::policy::{ActorKind, OBS_DIM};
use super::reinforce::Reinforce;
use crate::spec::{FloatSpec, OutOfRange, Range};

/// What the expert would do in a state, in both action spaces (the heuristic gives both).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Label {
    pub action: i64,
    pub throttle: [f32; 2],
}

/// A state the expert was asked about: the lander it was seen on and its (episode, step).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Key {
    pub lander: u32,
    pub episode: u64,
    pub step: u32,
}

/// (observation, expert action) pairs for an actor of one kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Demos {
    pub kind: ActorKind,
    pub observations: Vec<[f32; 8]>,
    pub discrete: Vec<i64>,
    pub continuous: Vec<[f32; 2]>,
}

impl Demos {
    pub fn new(kind: ActorKind) -> Self {
        Demos {
            kind,
            observations: Vec::new(),
            discrete: Vec::new(),
            continuous: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.observations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.observations.is_empty()
    }

    /// Adds a pair; the label's action in this actor's space is the one kept.
    pub fn push(&mut self, observation: [f32; 8], label: &Label) {
        self.observations.push(observation);
        match self.kind {
            ActorKind::Categorical => self.discrete.push(label.action),
            ActorKind::Gaussian => self.continuous.push(label.throttle),
        }
    }

    /// DAgger's aggregation: every pair of `other` joins these.
    pub fn extend(&mut self, other: Demos) {
        assert_eq!(self.kind, other.kind, "demonstrations of one action space");
        self.observations.extend(other.observations);
        self.discrete.extend(other.discrete);
        self.continuous.extend(other.continuous);
    }

    /// The first `n` pairs (all when there are fewer).
    pub fn truncate(&mut self, n: usize) {
        self.observations.truncate(n);
        self.discrete.truncate(n);
        self.continuous.truncate(n);
    }

    fn tensors(&self) -> (Tensor, Tensor) {
        let n = self.len() as i64;
        let obs = Tensor::from_slice(self.observations.concat().as_slice()).view([n, OBS_DIM]);
        let actions = match self.kind {
            ActorKind::Categorical => Tensor::from_slice(&self.discrete),
            ActorKind::Gaussian => {
                Tensor::from_slice(self.continuous.concat().as_slice()).view([n, 2])
            }
        };
        (obs, actions)
    }
}

pub const CLONE_LEARNING_RATE: FloatSpec = FloatSpec {
    name: "lr",
    description: "Adam's learning rate for behaviour cloning",
    default: 1e-2,
    range: Range::Above(0.0),
};
pub const VALIDATION_FRACTION: FloatSpec = FloatSpec {
    name: "validation_fraction",
    description: "Share of the pairs held out to measure the validation NLL",
    default: 0.1,
    range: Range::Within(0.0, 0.5),
};

/// How behaviour cloning trains.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CloneConfig {
    pub epochs: usize,
    pub minibatch: usize,
    pub learning_rate: f64,
    /// Over the run's Adam steps (linear: down to 5% of the rate at the last).
    pub lr_schedule: LrSchedule,
    pub validation_fraction: f64,
}

impl Default for CloneConfig {
    fn default() -> Self {
        CloneConfig {
            epochs: 100,
            minibatch: 256,
            learning_rate: CLONE_LEARNING_RATE.default,
            lr_schedule: LrSchedule::Linear,
            validation_fraction: VALIDATION_FRACTION.default,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ImitationError {
    #[error(transparent)]
    Option(#[from] OutOfRange),
    #[error("{0} must be at least 1")]
    Zero(&'static str),
    #[error("no demonstrations to learn from")]
    Empty,
    #[error("the demonstrations are {demos:?} actions, the actor is {actor:?}")]
    Kind { demos: ActorKind, actor: ActorKind },
    #[error("the NLL is not finite ({0}); training stopped")]
    NonFinite(f64),
}

impl CloneConfig {
    pub fn validate(&self) -> Result<(), ImitationError> {
        CLONE_LEARNING_RATE.check(self.learning_rate)?;
        VALIDATION_FRACTION.check(self.validation_fraction)?;
        for (name, value) in [("epochs", self.epochs), ("minibatch", self.minibatch)] {
            if value == 0 {
                return Err(ImitationError::Zero(name));
            }
        }
        Ok(())
    }
}

/// One epoch of behaviour cloning.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CloneEpoch {
    pub epoch: usize,
    pub pairs: usize,
    /// Mean −log π(a|s) over the training pairs during the epoch.
    pub train_nll: f64,
    /// Mean −log π(a|s) over the held-out pairs after the epoch (NaN without any).
    pub validation_nll: f64,
    /// Share of held-out pairs whose greedy action is the expert's (discrete; NaN for the
    /// Gaussian).
    pub validation_agreement: f64,
}

/// The mean behaviour-cloning loss, −mean log π(a|s), of `learner`'s actor on `demos`.
pub fn nll(learner: &Reinforce, obs: &Tensor, actions: &Tensor) -> Tensor {
    learner.actor.imitation_nll(obs, actions).mean(Kind::Float)
}

/// Trains `learner`'s actor on `demos` by minibatch Adam on the NLL, holding out the
/// last `validation_fraction` of a seeded shuffle; calls `on_epoch` after each epoch.
/// Deterministic given torch's seed (`Reinforce::new` sets it).
pub fn behaviour_cloning(
    learner: &mut Reinforce,
    demos: &Demos,
    config: &CloneConfig,
    on_epoch: &mut dyn FnMut(&CloneEpoch),
) -> Result<Vec<CloneEpoch>, ImitationError> {
    config.validate()?;
    if demos.is_empty() {
        return Err(ImitationError::Empty);
    }
    if demos.kind != learner.actor.kind {
        return Err(ImitationError::Kind {
            demos: demos.kind,
            actor: learner.actor.kind,
        });
    }
    let (obs, actions) = demos.tensors();
    let n = demos.len() as i64;
    let held_out = ((n as f64 * config.validation_fraction) as i64).min(n - 1);
    let order = Tensor::randperm(n, (Kind::Int64, Device::Cpu));
    let (train_idx, val_idx) = (
        order.narrow(0, 0, n - held_out),
        order.narrow(0, n - held_out, held_out),
    );
    let (val_obs, val_actions) = (
        obs.index_select(0, &val_idx),
        actions.index_select(0, &val_idx),
    );
    let train_n = n - held_out;
    let mb = config.minibatch as i64;
    let steps_per_epoch = (train_n + mb - 1) / mb;
    let total_steps = steps_per_epoch as u64 * config.epochs as u64;
    let mut step = 0u64;
    let mut epochs = Vec::with_capacity(config.epochs);
    for epoch in 1..=config.epochs {
        let shuffled =
            train_idx.index_select(0, &Tensor::randperm(train_n, (Kind::Int64, Device::Cpu)));
        let mut total = 0.0;
        let mut start = 0;
        while start < train_n {
            let len = mb.min(train_n - start);
            let idx = shuffled.narrow(0, start, len);
            learner.set_learning_rate(config.lr_schedule.rate_at(
                config.learning_rate,
                step,
                total_steps,
            ));
            step += 1;
            let loss = nll(
                learner,
                &obs.index_select(0, &idx),
                &actions.index_select(0, &idx),
            );
            let value = loss.double_value(&[]);
            if !value.is_finite() {
                return Err(ImitationError::NonFinite(value));
            }
            learner.optimizer.backward_step(&loss);
            total += value * len as f64;
            start += len;
        }
        let (validation_nll, validation_agreement) = if held_out == 0 {
            (f64::NAN, f64::NAN)
        } else {
            tch::no_grad(|| {
                let val = nll(learner, &val_obs, &val_actions).double_value(&[]);
                let agreement = match learner.actor.kind {
                    ActorKind::Categorical => {
                        let (greedy, _) = learner.actor.greedy(&val_obs);
                        greedy
                            .eq_tensor(&val_actions)
                            .to_kind(Kind::Float)
                            .mean(Kind::Float)
                            .double_value(&[])
                    }
                    ActorKind::Gaussian => f64::NAN,
                };
                (val, agreement)
            })
        };
        let row = CloneEpoch {
            epoch,
            pairs: demos.len(),
            train_nll: total / train_n as f64,
            validation_nll,
            validation_agreement,
        };
        on_epoch(&row);
        epochs.push(row);
    }
    Ok(epochs)
}

/// DAgger's mixing: the probability that the expert's action is the one flown in
/// `iteration` (0, 1, ...), β₀ · decay^iteration (β₀ = 1: iteration 0 is behaviour cloning).
pub fn beta(beta0: f64, decay: f64, iteration: usize) -> f64 {
    beta0 * decay.powi(iteration as i32)
}

pub const BETA0: FloatSpec = FloatSpec {
    name: "beta0",
    description: "Probability that the expert's action is flown in DAgger's first iteration",
    default: 1.0,
    range: Range::Within(0.0, 1.0),
};
pub const BETA_DECAY: FloatSpec = FloatSpec {
    name: "beta_decay",
    description: "Factor on β from one DAgger iteration to the next",
    default: 0.5,
    range: Range::Within(0.0, 1.0),
};

/// The expert's answers to a labelling request, in the order the states were asked.
#[derive(Debug, PartialEq)]
pub struct Matched {
    /// One per asked state (None: the expert did not label it).
    pub labels: Vec<Option<Label>>,
    /// Labels that answer no state that was asked (or a malformed answer's entries).
    pub dropped: usize,
}

/// Pairs the expert's labels with the states they were asked for, by key: a label whose key
/// was not asked is dropped and counted, never paired with another state.
pub fn match_labels(asked: &[Key], keys: &[Key], actions: &[i32], throttles: &[f32]) -> Matched {
    if actions.len() != keys.len() || throttles.len() != 2 * keys.len() {
        return Matched {
            labels: vec![None; asked.len()],
            dropped: keys.len().max(actions.len()),
        };
    }
    let mut by_key: HashMap<Key, Label> = HashMap::with_capacity(keys.len());
    for (i, key) in keys.iter().enumerate() {
        by_key.insert(
            *key,
            Label {
                action: actions[i] as i64,
                throttle: [throttles[2 * i], throttles[2 * i + 1]],
            },
        );
    }
    let labels: Vec<Option<Label>> = asked.iter().map(|k| by_key.remove(k)).collect();
    Matched {
        labels,
        dropped: by_key.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::config::{Baseline, ReinforceConfig};

    fn learner(kind: ActorKind) -> Reinforce {
        let config = ReinforceConfig {
            baseline: Baseline::Mean,
            ..ReinforceConfig::default()
        };
        Reinforce::new(kind, config, 7)
    }

    /// Enough epochs at a high rate for the toy problems.
    fn quick() -> CloneConfig {
        CloneConfig {
            epochs: 40,
            minibatch: 32,
            learning_rate: 1e-2,
            ..CloneConfig::default()
        }
    }

    /// Observations whose right action is obvious: action = the index of the largest of
    /// the first four values.
    fn toy(kind: ActorKind, n: usize) -> Demos {
        let mut demos = Demos::new(kind);
        for i in 0..n {
            let hot = i % 4;
            let mut obs = [0.0f32; 8];
            obs[hot] = 1.0;
            obs[7] = (i % 7) as f32 * 0.1;
            let label = Label {
                action: hot as i64,
                throttle: [hot as f32 * 0.5 - 0.75, 0.25],
            };
            demos.push(obs, &label);
        }
        demos
    }

    #[test]
    fn the_loss_is_the_negative_mean_log_probability_of_the_expert_action() {
        let l = learner(ActorKind::Categorical);
        let demos = toy(ActorKind::Categorical, 8);
        let (obs, actions) = demos.tensors();
        let by_hand = -l
            .actor
            .head(&obs)
            .log_softmax(-1, Kind::Float)
            .gather(1, &actions.unsqueeze(1), false)
            .mean(Kind::Float);
        let ours = nll(&l, &obs, &actions);
        assert!((ours.double_value(&[]) - by_hand.double_value(&[])).abs() < 1e-6);
    }

    #[test]
    fn cloning_fits_a_clear_expert() {
        // (Determinism for a seed is checked across processes, in tests/imitation.rs: torch's
        // generator is shared by the tests running in parallel here.)
        let a = {
            let mut l = learner(ActorKind::Categorical);
            behaviour_cloning(
                &mut l,
                &toy(ActorKind::Categorical, 400),
                &quick(),
                &mut |_| {},
            )
            .unwrap()
        };
        let last = a.last().unwrap();
        assert!(
            last.validation_nll < 0.1 * a[0].validation_nll.max(1.0),
            "{a:?}"
        );
        assert_eq!(last.validation_agreement, 1.0);
    }

    /// (state, action) pairs of Gymnasium's heuristic flying seeded episodes in-process.
    fn heuristic_demos(pairs: usize) -> Demos {
        use crate::sim::{heuristic::heuristic, Action, LanderConfig, LunarLander};
        let mut demos = Demos::new(ActorKind::Categorical);
        let mut env = LunarLander::new(LanderConfig::default(), 0).unwrap();
        for seed in 0.. {
            env.reset(Some(seed));
            while !env.is_done() {
                let obs = env.observation();
                let action = heuristic(&obs, false);
                let Action::Discrete(a) = action else {
                    unreachable!("the discrete heuristic")
                };
                demos.push(
                    obs,
                    &Label {
                        action: a,
                        throttle: [0.0; 2],
                    },
                );
                if demos.len() == pairs {
                    return demos;
                }
                env.step(action).unwrap();
            }
        }
        unreachable!("the seeds never run out")
    }

    #[test]
    fn regression_the_default_cloning_fits_the_heuristic() {
        // 30 epochs at a constant 0.001 agreed with the expert on 90% of held-out states at
        // 20k pairs (85% here, against 96-97%) and cloned 1k-2k steps into policies that
        // crashed nearly always.
        let mut l = learner(ActorKind::Categorical);
        let epochs = behaviour_cloning(
            &mut l,
            &heuristic_demos(5000),
            &CloneConfig::default(),
            &mut |_| {},
        )
        .unwrap();
        let last = epochs.last().unwrap();
        assert!(last.validation_agreement > 0.93, "{last:?}");
    }

    #[test]
    fn the_gaussian_clone_fits_the_mean_and_keeps_its_spread() {
        let mut l = learner(ActorKind::Gaussian);
        let demos = toy(ActorKind::Gaussian, 400);
        behaviour_cloning(&mut l, &demos, &quick(), &mut |_| {}).unwrap();
        let (obs, actions) = demos.tensors();
        let (greedy, _) = l.actor.greedy(&obs);
        let error = (greedy - actions).abs().max().double_value(&[]);
        // The four expert throttles are 0.5 apart.
        assert!(error < 0.15, "largest error of the mean {error}");
        // The log-std is held, so a fine-tuned clone still explores.
        let entropy = l.actor.entropy(&obs.narrow(0, 0, 1)).double_value(&[0]);
        let initial = 2.0
            * (crate::learn::policy::LOG_STD_INIT.default
                + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln());
        assert!((entropy - initial).abs() < 1e-5);
    }

    #[test]
    fn bad_clone_options_and_inputs_are_refused() {
        let mut l = learner(ActorKind::Categorical);
        let demos = toy(ActorKind::Categorical, 10);
        for bad in [
            CloneConfig {
                epochs: 0,
                ..CloneConfig::default()
            },
            CloneConfig {
                minibatch: 0,
                ..CloneConfig::default()
            },
            CloneConfig {
                learning_rate: -1.0,
                ..CloneConfig::default()
            },
            CloneConfig {
                validation_fraction: 0.9,
                ..CloneConfig::default()
            },
        ] {
            assert!(behaviour_cloning(&mut l, &demos, &bad, &mut |_| {}).is_err());
        }
        let empty = Demos::new(ActorKind::Categorical);
        let ok = CloneConfig::default();
        assert!(matches!(
            behaviour_cloning(&mut l, &empty, &ok, &mut |_| {}),
            Err(ImitationError::Empty)
        ));
        assert!(matches!(
            behaviour_cloning(&mut l, &toy(ActorKind::Gaussian, 10), &ok, &mut |_| {}),
            Err(ImitationError::Kind { .. })
        ));
    }

    #[test]
    fn aggregation_keeps_every_pair_in_order() {
        let mut all = toy(ActorKind::Categorical, 3);
        let more = toy(ActorKind::Categorical, 5);
        all.extend(more.clone());
        assert_eq!(all.len(), 8);
        assert_eq!(all.observations[3..], more.observations[..]);
        assert_eq!(all.discrete[3..], more.discrete[..]);
        all.truncate(4);
        assert_eq!(all.len(), 4);
        assert_eq!(all.discrete.len(), 4);
    }

    #[test]
    fn beta_decays_from_beta0() {
        assert_eq!(beta(1.0, 0.5, 0), 1.0);
        assert_eq!(beta(1.0, 0.5, 2), 0.25);
        assert_eq!(beta(0.8, 0.0, 1), 0.0);
    }

    #[test]
    fn labels_pair_by_key_and_strays_are_counted() {
        let key = |lander, episode, step| Key {
            lander,
            episode,
            step,
        };
        let asked = [key(0, 1, 5), key(1, 3, 0), key(2, 1, 9)];
        // The answers come back out of order, one is missing, one answers a state not asked.
        let keys = [key(1, 3, 0), key(0, 1, 5), key(2, 1, 8)];
        let m = match_labels(&asked, &keys, &[2, 1, 3], &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
        assert_eq!(
            m.labels,
            vec![
                Some(Label {
                    action: 1,
                    throttle: [0.3, 0.4]
                }),
                Some(Label {
                    action: 2,
                    throttle: [0.1, 0.2]
                }),
                None
            ]
        );
        assert_eq!(m.dropped, 1);
        // A malformed answer (too few throttles) labels nothing.
        let m = match_labels(&asked, &keys, &[2, 1, 3], &[0.1]);
        assert_eq!(m.labels, vec![None; 3]);
        assert_eq!(m.dropped, 3);
    }
}
