//! REINFORCE as the tutorial gives it: batches of whole episodes, reward-to-go with discount
//! γ, advantage = (ret − b) normalised to mean 0 and std 1, loss = −mean(w · log π(a|s) ·
//! adv), one Adam step per batch.
//!
//! w is the tutorial's off-policy importance weight, per step: π_θ(a|s) / π_b(a|s), with π_b
//! the policy that acted. It is 1 for every action the current policy took, which makes the
//! loss the tutorial's on-policy one; it matters for several landers feeding one learner,
//! where an episode in flight when a batch closes finishes under the next policy and its
//! first steps were acted by an older one.
//!
//! Off-policy reuse, the tutorial's "take a lot more gradient steps using the same data":
//! `epochs` passes over the batch and the `reuse_batches − 1` batches before it, each pass
//! in `minibatches` gradient steps, each sample weighted by its w. Its caution, that the
//! weights grow as the policy moves away from the data, is met by PPO's clipped surrogate
//! (`clip_ratio`: a step gains nothing by moving the ratio past 1 ± ε; by default the ratio
//! to the policy the update started from, each sample weighted from the acting policy to
//! it, `clip_around`), or by truncating w at
//! `max_weight`, and optionally by stopping the epochs once the mean KL divergence from the
//! policy the update started from passes `target_kl`. The baseline b is the batch's mean
//! return (the tutorial's) or a learned state value V(s) (`Baseline::Value`), fitted to the
//! returns in the same steps, with generalised advantage estimates as an option.
use std::collections::VecDeque;

use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::Serialize;
use tch::nn;
use tch::{Device, Kind, Tensor};

use super::adam::Adam;
use super::budget::SchedulePoint;
use super::config::{Baseline, ClipAround, ConfigError, ReinforceConfig};
use super::episode::Episode;
use super::estimators::{approx_kl, clipped_surrogate, gae_advantages, normalized_advantages};
use super::policy::{Actor, ActorKind, Critic, VALUE_SCALE};
use super::samples::{stack, tails, BatchError, Samples};

/// What one update did.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct UpdateStats {
    pub loss: f64,
    pub episodes: usize,
    pub steps: usize,
    /// Mean undiscounted return of the batch's episodes.
    pub mean_return: f64,
    /// Largest importance weight (before truncation or clipping) in the update's gradient
    /// steps (1 when every action was on-policy and one step was taken).
    pub max_weight: f64,
    /// Mean KL divergence of the updated policy from the one the update started from.
    pub kl: f64,
    /// Gradient steps taken (fewer than `epochs` × `minibatches` when `target_kl` stopped
    /// them).
    pub epochs: usize,
    /// The policy's mean entropy over the batch's states before the update.
    pub entropy: f64,
    /// The entropy bonus's weight in this update.
    pub entropy_coef: f64,
}

pub struct Reinforce {
    pub vs: nn::VarStore,
    pub actor: Actor,
    /// With `Baseline::Value`.
    pub critic: Option<Critic>,
    pub config: ReinforceConfig,
    pub optimizer: Adam,
    /// The batches before this one that the next update learns from again.
    history: VecDeque<Vec<Episode>>,
    /// The entropy bonus's weight in the next update (the config's, as scheduled).
    entropy_coef: f64,
    /// Seeds the minibatches' shuffles (with the optimizer's step count, so a resumed run
    /// shuffles as the run it continues).
    seed: i64,
}

#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error(transparent)]
    Batch(#[from] BatchError),
    #[error("the loss is not finite ({0}); the update was not applied")]
    NonFiniteLoss(f64),
    #[error(transparent)]
    Config(#[from] ConfigError),
}

impl Reinforce {
    pub fn new(kind: ActorKind, config: ReinforceConfig, seed: i64) -> Self {
        tch::manual_seed(seed);
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::with_head(&(vs.root() / "actor"), kind, config.gaussian_head());
        let critic = (config.baseline == Baseline::Value)
            .then(|| Critic::new(&(vs.root() / "critic"), config.time_aware_critic));
        let mut optimizer = Adam::new(&vs, config.learning_rate);
        optimizer.max_grad_norm = config.max_grad_norm;
        Reinforce {
            vs,
            actor,
            critic,
            entropy_coef: config.entropy_coef,
            config,
            optimizer,
            history: VecDeque::new(),
            seed,
        }
    }

    /// A shuffle of `0..n` for the next update's minibatches. Drawn from a generator of its
    /// own, not libtorch's: the update may run on its own thread while the landers sample
    /// actions from libtorch's generator, and sharing it would make runs depend on timing.
    fn shuffled(&self, n: i64) -> Tensor {
        let mut key = [0; 32];
        key[..8].copy_from_slice(&self.seed.to_le_bytes());
        key[8..16].copy_from_slice(&self.optimizer.steps.to_le_bytes());
        let mut order: Vec<i64> = (0..n).collect();
        order.shuffle(&mut StdRng::from_seed(key));
        Tensor::from_slice(&order)
    }

    pub fn set_learning_rate(&mut self, lr: f64) {
        self.optimizer.learning_rate = lr;
    }

    /// Sets the learning rate and the entropy bonus of the update at `point`, as the
    /// config's schedules give them: the rate scaled by `point.rate_scale`, never below
    /// where the run's own schedule ends (a restart at a fraction of the rate must not
    /// leave the run slower than it was).
    pub fn schedule(&mut self, point: SchedulePoint) {
        let SchedulePoint {
            done,
            of,
            rate_scale,
        } = point;
        let end = self.config.learning_rate_at(of, of);
        self.set_learning_rate((self.config.learning_rate_at(done, of) * rate_scale).max(end));
        self.entropy_coef = self.config.entropy_coef_at(done, of);
    }

    /// The learning rate the next update uses.
    pub fn learning_rate(&self) -> f64 {
        self.optimizer.learning_rate
    }

    /// Checks the episodes and stacks them into tensors, each bootstrapped past its end
    /// as `bootstrap_truncated` says.
    fn samples<'a>(
        &self,
        episodes: impl Iterator<Item = &'a Episode>,
    ) -> Result<Samples, BatchError> {
        let episodes: Vec<&Episode> = episodes.collect();
        let critic = self
            .critic
            .as_ref()
            .filter(|_| self.config.bootstrap_truncated);
        let tails = tails(&episodes, critic);
        stack(&episodes, self.actor.kind, self.config.gamma as f32, tails)
    }

    /// One update on a batch of complete episodes (and the batches kept for reuse):
    /// `epochs` gradient steps, fewer if `target_kl` stops them.
    pub fn update(&mut self, episodes: &[Episode]) -> Result<UpdateStats, LearnError> {
        let steps: usize = episodes.iter().map(Episode::len).sum();
        if steps == 0 {
            return Err(BatchError::EmptyBatch.into());
        }
        let all = self.samples(self.history.iter().flatten().chain(episodes))?;
        let start = tch::no_grad(|| self.actor.log_prob(&all.obs, &all.actions));
        let entropy = tch::no_grad(|| {
            let steps = all
                .obs
                .narrow(0, all.obs.size()[0] - steps as i64, steps as i64);
            self.actor
                .entropy(&steps)
                .mean(Kind::Float)
                .double_value(&[])
        });
        let (adv, value_targets) = match &self.critic {
            None => (
                normalized_advantages(&all.returns),
                all.returns.shallow_clone(),
            ),
            Some(critic) => {
                let baseline =
                    tch::no_grad(|| critic.scaled_value(&all.obs, &all.elapsed) * VALUE_SCALE);
                match self.config.gae_lambda {
                    None => (
                        normalized_advantages(&(&all.returns - &baseline)),
                        all.returns.shallow_clone(),
                    ),
                    Some(lambda) => {
                        let values = Vec::<f32>::try_from(&baseline).expect("a float tensor");
                        let gae = gae_advantages(
                            &all.rewards,
                            &values,
                            &all.lengths,
                            &all.tails,
                            self.config.gamma as f32,
                            lambda as f32,
                        );
                        let gae = Tensor::from_slice(&gae);
                        (normalized_advantages(&gae), gae + baseline)
                    }
                }
            }
        };
        let (mut first_loss, mut max_weight, mut epochs) = (None, f64::NEG_INFINITY, 0);
        let n = all.returns.size()[0];
        let minibatches = self.config.minibatches.min(n as usize) as i64;
        'epochs: for _ in 0..self.config.epochs {
            // One minibatch keeps the samples in order: the whole-batch step is unchanged.
            let order = (minibatches > 1).then(|| self.shuffled(n));
            for m in 0..minibatches {
                let (lo, hi) = (n * m / minibatches, n * (m + 1) / minibatches);
                let pick = |t: &Tensor| match &order {
                    Some(order) => t.index_select(0, &order.narrow(0, lo, hi - lo)),
                    None => t.shallow_clone(),
                };
                let (obs, elapsed, actions, returns) = (
                    pick(&all.obs),
                    pick(&all.elapsed),
                    pick(&all.actions),
                    pick(&value_targets),
                );
                let (start, behaviour, adv) = (pick(&start), pick(&all.behaviour), pick(&adv));
                let (log_prob, entropy) = if self.entropy_coef > 0.0 {
                    let (log_prob, entropy) = self.actor.log_prob_and_entropy(&obs, &actions);
                    (log_prob, Some(entropy))
                } else {
                    (self.actor.log_prob(&obs, &actions), None)
                };
                if epochs > 0
                    && self
                        .config
                        .target_kl
                        .is_some_and(|t| approx_kl(&start, &log_prob.detach()) > t)
                {
                    break 'epochs;
                }
                // Without the weights the ratio is π_θ over itself held: 1, with log π's
                // gradient, so the clip never binds and the step is the plain loss's.
                let log_ratio = if self.config.importance_weights {
                    &log_prob - &behaviour
                } else {
                    &log_prob - log_prob.detach()
                };
                max_weight = max_weight.max(log_ratio.max().exp().double_value(&[]));
                let policy_loss = match self.config.clip_ratio {
                    Some(eps) => match self.config.clip_around {
                        // Without the weights every sample counts as the start's own.
                        ClipAround::UpdateStart if self.config.importance_weights => {
                            let weights = (&start - &behaviour).exp();
                            clipped_surrogate(&(&log_prob - &start), Some(&weights), &adv, eps)
                        }
                        _ => clipped_surrogate(&log_ratio, None, &adv, eps),
                    },
                    None => {
                        let weights = log_ratio.detach().exp();
                        let weights = match self.config.max_weight {
                            Some(c) => weights.clamp_max(c),
                            None => weights,
                        };
                        -(weights * log_prob * &adv).mean(Kind::Float)
                    }
                };
                let value = policy_loss.double_value(&[]);
                if !value.is_finite() {
                    return Err(LearnError::NonFiniteLoss(value));
                }
                let policy_loss = match entropy {
                    Some(entropy) => policy_loss - entropy.mean(Kind::Float) * self.entropy_coef,
                    None => policy_loss,
                };
                let loss = match &self.critic {
                    None => policy_loss,
                    Some(critic) => {
                        let target = &returns / VALUE_SCALE;
                        let value_loss = (critic.scaled_value(&obs, &elapsed) - target).square();
                        policy_loss + value_loss.mean(Kind::Float)
                    }
                };
                self.optimizer.backward_step(&loss);
                first_loss.get_or_insert(value);
                epochs += 1;
            }
        }
        let kl = tch::no_grad(|| approx_kl(&start, &self.actor.log_prob(&all.obs, &all.actions)));
        if self.config.reuse_batches > 1 {
            self.history.push_back(episodes.to_vec());
            while self.history.len() >= self.config.reuse_batches {
                self.history.pop_front();
            }
        }
        Ok(UpdateStats {
            loss: first_loss.unwrap_or(f64::NAN),
            episodes: episodes.len(),
            steps,
            mean_return: episodes.iter().map(Episode::total_reward).sum::<f64>()
                / episodes.len() as f64,
            max_weight,
            kl,
            epochs,
            entropy,
            entropy_coef: self.entropy_coef,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::episode::Actions;
    use crate::learn::estimators::reward_to_go;

    /// One gradient step against the batch's mean return, no entropy bonus (the defaults
    /// before reuse, the value baseline and the bonus): the loss these tests know by hand.
    fn one_step() -> ReinforceConfig {
        ReinforceConfig {
            epochs: 1,
            minibatches: 1,
            target_kl: None,
            clip_ratio: None,
            baseline: Baseline::Mean,
            entropy_coef: 0.0,
            ..ReinforceConfig::default()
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
            log_probs: vec![0.0; n],
            rewards,
            cut_at: None,
        }
    }

    /// `ep` as if `learner`'s current policy had acted it, scaled by `shift` in probability.
    fn acted_by(learner: &Reinforce, mut ep: Episode, shift: f32) -> Episode {
        let n = ep.len() as i64;
        let obs = Tensor::from_slice(&ep.observations.concat()).view([n, 8]);
        let acts = match &ep.actions {
            Actions::Discrete(a) => Tensor::from_slice(a),
            Actions::Continuous(a) => Tensor::from_slice(&a.concat()).view([n, 2]),
        };
        let lp: Vec<f32> = Vec::try_from(learner.actor.log_prob(&obs, &acts)).unwrap();
        ep.log_probs = lp.iter().map(|l| l + shift.ln()).collect();
        ep
    }

    /// What the time-aware critic is for: a lander sitting on the pad with an engine firing
    /// until the time limit is valued, from its state alone, as one about to come to rest
    /// and land (the state is the same; only the time left differs), and the failing seeds'
    /// policies sat and fired so (docs/benchmarks.md, "A critic that knows the time"). Two
    /// episodes through one state: early, 30 steps before a landing's +100; late, 30 steps
    /// before the time limit cuts the episode off with nothing. The time-aware critic,
    /// given the steps into each episode by the update, learns them apart.
    #[test]
    fn a_time_aware_critic_tells_a_landing_ahead_from_the_time_limit_ahead() {
        let (flying, sitting) = ([0.5f32; 8], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
        let through_the_pad = |before: usize, last_reward: f32, truncated: bool| {
            let mut ep = episode(ActorKind::Categorical, vec![0.0; before + 30]);
            ep.observations = [vec![flying; before], vec![sitting; 30]].concat();
            *ep.rewards.last_mut().unwrap() = last_reward;
            ep.cut_at = truncated.then_some(sitting);
            ep
        };
        let config = ReinforceConfig {
            baseline: Baseline::Value,
            time_aware_critic: true,
            bootstrap_truncated: false,
            minibatches: 1,
            ..ReinforceConfig::default()
        };
        config.validate().unwrap();
        let mut l = Reinforce::new(ActorKind::Categorical, config, 3);
        for _ in 0..40 {
            let batch = [
                acted_by(&l, through_the_pad(10, 100.0, false), 1.0),
                acted_by(&l, through_the_pad(970, 0.0, true), 1.0),
            ];
            l.update(&batch).unwrap();
        }
        let obs = Tensor::from_slice(&[sitting, sitting].concat()).view([2, 8]);
        let value = l
            .critic
            .as_ref()
            .unwrap()
            .scaled_value(&obs, &Tensor::from_slice(&[25.0f32, 985.0]))
            * VALUE_SCALE;
        let value = Vec::<f32>::try_from(value).unwrap();
        // Targets: 100 γ^(39 − t) ≈ 86 early, 0 late.
        assert!(value[0] - value[1] > 40.0, "{value:?}");
    }

    #[test]
    fn importance_weights_are_one_on_policy_and_the_probability_ratio_off_it() {
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let ep = episode(kind, vec![1.0, 0.0, 3.0]);
            // Copies of one set of weights: torch's global seed is shared with tests running
            // in parallel, so two learners seeded alike need not start alike.
            let base = Reinforce::new(kind, one_step(), 7);
            let fresh = || {
                let mut l = Reinforce::new(kind, one_step(), 7);
                l.vs.copy(&base.vs).unwrap();
                l
            };
            let plain = {
                let mut l = fresh();
                l.config.importance_weights = false;
                l.update(std::slice::from_ref(&ep)).unwrap()
            };
            assert_eq!(plain.max_weight, 1.0);
            // On-policy: the weights are 1 and the loss is the plain one.
            let mut l = fresh();
            let on = l.update(&[acted_by(&l, ep.clone(), 1.0)]).unwrap();
            assert!((on.max_weight - 1.0).abs() < 1e-5, "{on:?}");
            assert!((on.loss - plain.loss).abs() < 1e-6, "{on:?} vs {plain:?}");
            // The acting policy gave every action half today's probability: weights 2.
            let mut l = fresh();
            let off = l.update(&[acted_by(&l, ep.clone(), 0.5)]).unwrap();
            assert!((off.max_weight - 2.0).abs() < 1e-4, "{off:?}");
            assert!(
                (off.loss - 2.0 * plain.loss).abs() < 1e-5,
                "{off:?} vs {plain:?}"
            );
        }
    }

    /// A copy of `base`'s weights with `config`.
    fn copy_with(base: &Reinforce, config: ReinforceConfig) -> Reinforce {
        let mut l = Reinforce::new(base.actor.kind, config, 7);
        l.vs.copy(&base.vs).unwrap();
        l
    }

    #[test]
    fn one_step_on_fresh_data_is_the_tutorial_loss_and_more_epochs_start_from_it() {
        let kind = ActorKind::Categorical;
        let base = Reinforce::new(kind, one_step(), 7);
        let ep = acted_by(&base, episode(kind, vec![1.0, 0.0, 3.0, -2.0]), 1.0);
        // The tutorial's loss by hand: −mean(log π(a|s) · (ret − mean)/(std + 1e-8)).
        let n = ep.len() as i64;
        let obs = Tensor::from_slice(&ep.observations.concat()).view([n, 8]);
        let Actions::Discrete(a) = &ep.actions else {
            unreachable!()
        };
        let lp = base.actor.log_prob(&obs, &Tensor::from_slice(a));
        let ret = Tensor::from_slice(&reward_to_go(&ep.rewards, 0.99, 0.0));
        let by_hand = -(lp * normalized_advantages(&ret))
            .mean(Kind::Float)
            .double_value(&[]);
        let one = copy_with(&base, one_step())
            .update(std::slice::from_ref(&ep))
            .unwrap();
        assert!((one.loss - by_hand).abs() < 1e-6, "{one:?} vs {by_hand}");
        assert_eq!(one.epochs, 1);
        let four = copy_with(
            &base,
            ReinforceConfig {
                epochs: 4,
                ..one_step()
            },
        )
        .update(std::slice::from_ref(&ep))
        .unwrap();
        assert_eq!(four.epochs, 4);
        assert!((four.loss - one.loss).abs() < 1e-6);
        assert!(four.kl > one.kl, "more steps move the policy further");
    }

    #[test]
    fn weights_are_truncated_at_max_weight_and_reported_before_it() {
        let kind = ActorKind::Categorical;
        let base = Reinforce::new(kind, one_step(), 7);
        // The acting policy gave every action half today's probability: weights 2.
        let ep = acted_by(&base, episode(kind, vec![1.0, 0.0, 3.0]), 0.5);
        let plain = copy_with(&base, one_step())
            .update(std::slice::from_ref(&ep))
            .unwrap();
        let truncated = copy_with(
            &base,
            ReinforceConfig {
                max_weight: Some(1.5),
                ..one_step()
            },
        )
        .update(std::slice::from_ref(&ep))
        .unwrap();
        assert!((truncated.max_weight - 2.0).abs() < 1e-4, "{truncated:?}");
        assert!(
            (truncated.loss - 0.75 * plain.loss).abs() < 1e-5,
            "1.5 instead of 2: {truncated:?} vs {plain:?}"
        );
    }

    #[test]
    fn the_clipped_surrogate_steps_as_the_weighted_loss_inside_the_clip() {
        let kind = ActorKind::Categorical;
        let base = Reinforce::new(kind, one_step(), 7);
        let clipped = |eps| ReinforceConfig {
            clip_ratio: Some(eps),
            ..one_step()
        };
        let obs = Tensor::from_slice(&[0.1f32; 8]).view([1, 8]);
        for shift in [1.0, 0.8] {
            let ep = acted_by(&base, episode(kind, vec![1.0, 0.0, 3.0, -2.0]), shift);
            let stepped = |config| {
                let mut l = copy_with(&base, config);
                let stats = l.update(std::slice::from_ref(&ep)).unwrap();
                (stats, l.actor.head(&obs))
            };
            let (weighted, by_weights) = stepped(one_step());
            // Ratios 1 (on-policy) or 1.25, inside a clip of 1 ± 0.9: the gradient of
            // −mean(r·adv) is the weighted loss's, so the step is the same; its value is
            // −mean(r·adv) (the weighted loss's is −mean(w·log π·adv)).
            let (wide, by_ratio) = stepped(clipped(0.9));
            let moved = (&by_ratio - &by_weights).abs().max().double_value(&[]);
            assert!(moved < 1e-6, "shift {shift}: {moved}");
            assert!((wide.max_weight - 1.0 / shift as f64).abs() < 1e-4);
            assert!((wide.kl - weighted.kl).abs() < 1e-9);
        }
    }

    /// `--importance-weights false` under the default clip held the ratio at a constant 1:
    /// no policy gradient at all.
    #[test]
    fn regression_without_importance_weights_the_clip_steps_as_the_plain_loss() {
        let kind = ActorKind::Categorical;
        let base = Reinforce::new(kind, one_step(), 7);
        // An older policy acted (weights 2): without the weights that must not matter.
        let ep = acted_by(&base, episode(kind, vec![1.0, 0.0, 3.0, -2.0]), 0.5);
        let obs = Tensor::from_slice(&[0.1f32; 8]).view([1, 8]);
        let stepped = |clip_ratio| {
            let mut l = copy_with(
                &base,
                ReinforceConfig {
                    importance_weights: false,
                    clip_ratio,
                    ..one_step()
                },
            );
            let stats = l.update(std::slice::from_ref(&ep)).unwrap();
            (stats, l.actor.head(&obs))
        };
        let ((plain, by_plain), (clipped, by_clip)) = (stepped(None), stepped(Some(0.2)));
        assert!(clipped.kl > 0.0, "{clipped:?}");
        let moved = (&by_clip - &by_plain).abs().max().double_value(&[]);
        assert!(moved < 1e-6, "{moved}");
        assert_eq!((plain.max_weight, clipped.max_weight), (1.0, 1.0));
    }

    /// Overlapped updates learn from batches an update old: with the clip around the acting
    /// policy, the ratios started where the last update had moved them, many past the clip,
    /// and learning slowed (docs/benchmarks.md). Around the update's start, such a batch
    /// steps as the weighted loss does; on-policy data steps the same either way.
    #[test]
    fn the_clip_around_the_update_start_keeps_an_older_batch_s_gradient() {
        let kind = ActorKind::Categorical;
        let base = Reinforce::new(kind, one_step(), 7);
        let obs = Tensor::from_slice(&[0.1f32; 8]).view([1, 8]);
        let clipped = |clip_around| ReinforceConfig {
            clip_ratio: Some(0.2),
            clip_around,
            ..one_step()
        };
        let stepped = |config, shift| {
            let ep = acted_by(&base, episode(kind, vec![1.0, 0.0, 3.0, -2.0]), shift);
            let mut l = copy_with(&base, config);
            l.update(std::slice::from_ref(&ep)).unwrap();
            l.actor.head(&obs)
        };
        let apart = |a: &Tensor, b: &Tensor| (a - b).abs().max().double_value(&[]);
        // On-policy: the same step.
        let (start, acting) = (
            stepped(clipped(ClipAround::UpdateStart), 1.0),
            stepped(clipped(ClipAround::Acting), 1.0),
        );
        assert!(apart(&start, &acting) < 1e-6);
        // Acted by a policy that gave each action half today's probability (w = 2, past
        // the clip's 1.2): around the start the step is the weighted loss's.
        let weighted = stepped(one_step(), 0.5);
        let (start, acting) = (
            stepped(clipped(ClipAround::UpdateStart), 0.5),
            stepped(clipped(ClipAround::Acting), 0.5),
        );
        assert!(apart(&start, &weighted) < 1e-6);
        assert!(
            apart(&acting, &weighted) > 1e-4,
            "{}",
            apart(&acting, &weighted)
        );
    }

    #[test]
    fn the_kl_threshold_stops_the_epochs() {
        let kind = ActorKind::Gaussian;
        let base = Reinforce::new(kind, one_step(), 7);
        let ep = acted_by(&base, episode(kind, vec![5.0, 5.0, 0.0, 0.0]), 1.0);
        let config = |target_kl| ReinforceConfig {
            epochs: 8,
            target_kl,
            ..one_step()
        };
        let all = copy_with(&base, config(None))
            .update(std::slice::from_ref(&ep))
            .unwrap();
        assert_eq!(all.epochs, 8);
        // Below what one step moves the policy by: the first step only.
        let stopped = copy_with(&base, config(Some(all.kl / 1e6)))
            .update(std::slice::from_ref(&ep))
            .unwrap();
        assert_eq!(stopped.epochs, 1, "{stopped:?}");
        assert!(stopped.kl < all.kl);
    }

    #[test]
    fn reuse_keeps_the_batches_before_and_a_value_baseline_learns() {
        let kind = ActorKind::Categorical;
        let mut l = Reinforce::new(
            kind,
            ReinforceConfig {
                reuse_batches: 2,
                baseline: Baseline::Value,
                ..one_step()
            },
            7,
        );
        let obs = Tensor::from_slice(&[0.1f32; 8]).view([1, 8]);
        let critic = l.critic.as_ref().unwrap();
        let before = critic
            .scaled_value(&obs, &Tensor::from_slice(&[0.0f32]))
            .double_value(&[0]);
        for i in 0..3 {
            let ep = acted_by(&l, episode(kind, vec![50.0, 50.0, 50.0]), 1.0);
            let stats = l.update(&[ep]).unwrap();
            assert_eq!(stats.steps, 3, "env steps are the new batch's only");
            assert_eq!(l.history.len(), 1, "after update {i}");
        }
        let after = l
            .critic
            .as_ref()
            .unwrap()
            .scaled_value(&obs, &Tensor::from_slice(&[0.0f32]))
            .double_value(&[0]);
        assert!(
            after > before,
            "V moves towards the returns: {before} -> {after}"
        );
        assert!(l.vs.variables().contains_key("critic.l2.weight"));
    }

    #[test]
    fn update_raises_the_probability_of_better_actions() {
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let mut learner = Reinforce::new(kind, one_step(), 0);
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
        let mut learner = Reinforce::new(ActorKind::Categorical, one_step(), 0);
        assert!(matches!(
            learner.update(&[]),
            Err(LearnError::Batch(BatchError::EmptyBatch))
        ));
        let mut ragged = episode(ActorKind::Categorical, vec![1.0, 2.0]);
        ragged.observations.pop();
        assert!(matches!(
            learner.update(&[ragged]),
            Err(LearnError::Batch(BatchError::RaggedEpisode { .. }))
        ));
        let wrong = episode(ActorKind::Gaussian, vec![1.0]);
        assert!(matches!(
            learner.update(&[wrong]),
            Err(LearnError::Batch(BatchError::WrongActions(..)))
        ));
    }

    /// The continuous lander's sampled policy rarely came to rest: resting takes half a
    /// second with no engine firing, and one log-std for every state could not be narrow
    /// on the ground and wide in flight. With the log-std per state, one batch rewarding
    /// precision on the ground and spread in flight moves the two states' spreads apart.
    #[test]
    fn regression_a_per_state_log_std_narrows_on_the_ground_and_widens_in_flight() {
        let ground = [0.0f32, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0];
        let flight = [0.0f32, 1.0, 0.0, -0.5, 0.2, 0.0, 0.0, 0.0];
        let spreads = |state_std: bool| {
            let config = ReinforceConfig {
                state_dependent_std: state_std,
                ..one_step()
            };
            let mut learner = Reinforce::new(ActorKind::Gaussian, config, 0);
            let obs = Tensor::from_slice(&[ground, flight].concat()).view([2, 8]);
            let log_std = |l: &Reinforce| -> Vec<f32> {
                Vec::try_from(l.actor.mean_and_log_std(&obs).1.select(1, 0)).unwrap()
            };
            let (mean, before) = (
                Vec::<f32>::try_from(learner.actor.head(&obs).flatten(0, -1)).unwrap(),
                log_std(&learner),
            );
            // One-step episodes: near the mean is good on the ground and bad in flight.
            let mut batch = Vec::new();
            for (row, state) in [ground, flight].into_iter().enumerate() {
                let sigma = before[row].exp();
                for (offset, near) in [(0.1f32, true), (2.0, false), (-2.0, false)] {
                    let good = near == (row == 0);
                    let a = [mean[2 * row] + offset * sigma, mean[2 * row + 1]];
                    let ep = Episode {
                        observations: vec![state],
                        actions: Actions::Continuous(vec![a]),
                        log_probs: vec![0.0],
                        rewards: vec![if good { 1.0 } else { -1.0 }],
                        cut_at: None,
                    };
                    batch.push(acted_by(&learner, ep, 1.0));
                }
            }
            learner.update(&batch).unwrap();
            let after = log_std(&learner);
            (after[0] - before[0], after[1] - before[1])
        };
        let (ground_change, flight_change) = spreads(true);
        assert!(
            ground_change < -0.01 && flight_change > 0.01,
            "per state: {ground_change} {flight_change}"
        );
        let (ground_change, flight_change) = spreads(false);
        assert_eq!(ground_change, flight_change, "one log-std moves as one");
    }
}
