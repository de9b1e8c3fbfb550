//! REINFORCE's hyperparameters: names, defaults and ranges once (the CLI's flags read
//! them), the learning-rate schedule, and what checkpoints from before an option read as.
use serde::{Deserialize, Serialize};

use super::policy::{ActorKind, GaussianHead, LOG_STD_INIT};
use crate::spec::{Choice, FloatSpec, OutOfRange, Range};

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Option(#[from] OutOfRange),
    #[error("{0} must be at least 1")]
    Zero(&'static str),
    #[error("max_weight truncates the weighted loss, which clip_ratio replaces; set clip_ratio to none to truncate")]
    MaxWeightWithClip,
    #[error("gae_lambda estimates advantages against the learned value; it needs baseline value")]
    GaeWithoutValue,
    #[error("bootstrap_truncated takes the learned value of where the time limit cut an episode off; it needs baseline value")]
    BootstrapWithoutValue,
    #[error("time_aware_critic gives the learned value the time into the episode; it needs baseline value")]
    TimeAwareWithoutValue,
    #[error("a time-aware critic sees the time limit coming, and the limit ends an episode as any ending does; set bootstrap_truncated false")]
    TimeAwareWithBootstrap,
}

/// The discrete lander's default; the continuous one's is 0.002 ([`ReinforceConfig::defaults_for`]).
pub const LEARNING_RATE: FloatSpec = FloatSpec {
    name: "lr",
    description: "Adam's learning rate (at the start, with --lr-schedule linear; default 0.005 for the discrete lander, 0.002 for the continuous)",
    default: 5e-3,
    range: Range::Above(0.0),
};
pub const INIT_TEMPERATURE: FloatSpec = FloatSpec {
    name: "init_temperature",
    description: "With --init-from: the started-from policy's logits divided by this (a \
                  Gaussian's std multiplied by it), its greedy actions unchanged, so a sharp \
                  clone explores",
    default: 1.0,
    range: Range::Above(0.0),
};
pub const GAMMA: FloatSpec = FloatSpec {
    name: "gamma",
    description: "Discount of the reward-to-go (default 0.99 for the discrete lander, 0.995 for the continuous)",
    default: 0.99,
    range: Range::Within(0.0, 1.0),
};
/// At least 1: an on-policy action's weight is 1 and must stay so.
pub const MAX_WEIGHT: FloatSpec = FloatSpec {
    name: "max_weight",
    description: "Truncate each importance weight at this value, with the weighted loss (clip_ratio none; default: no truncation)",
    default: f64::INFINITY,
    range: Range::AtLeast(1.0),
};
/// The discrete lander's default; the continuous one's is 0 ([`ReinforceConfig::defaults_for`]).
pub const ENTROPY_COEF: FloatSpec = FloatSpec {
    name: "entropy_coef",
    description: "Weight of the policy's mean entropy, subtracted from the loss (0: none, the tutorial's; default 0.02 for the discrete lander, 0 for the continuous)",
    default: 0.02,
    range: Range::AtLeast(0.0),
};
/// A bonus that keeps every action likely while the policy is young, then stops so that it
/// can sharpen: only a sharp policy keeps its engines off long enough (25 steps) to come to
/// rest and earn the landing bonus. With the clipped surrogate the bonus holds the policy
/// near uniform while it lasts, so it stops at 30% of the run (docs/benchmarks.md has what
/// each schedule did).
pub const ENTROPY_UNTIL: FloatSpec = FloatSpec {
    name: "entropy_until",
    description: "Fraction of --total-steps after which the entropy bonus stops (1: throughout)",
    default: 0.3,
    range: Range::Within(0.0, 1.0),
};
pub const TARGET_KL: FloatSpec = FloatSpec {
    name: "target_kl",
    description: "Stop a batch's epochs once the mean KL divergence from the policy the update started from passes this (default: never)",
    default: f64::INFINITY,
    range: Range::Above(0.0),
};
pub const MAX_GRAD_NORM: FloatSpec = FloatSpec {
    name: "max_grad_norm",
    description: "Scale each gradient step down to this joint L2 norm of the actor's and critic's gradients, as PPO implementations do (default: none)",
    default: f64::INFINITY,
    range: Range::Above(0.0),
};

pub const CLIP_RATIO: FloatSpec = FloatSpec {
    name: "clip_ratio",
    description: "PPO's clipped surrogate: the importance ratio's gain is cut at 1 ± this (default: none, the weighted loss)",
    default: f64::INFINITY,
    range: Range::Between(0.0, 1.0),
};
pub const GAE_LAMBDA: FloatSpec = FloatSpec {
    name: "gae_lambda",
    description: "Generalised advantage estimation's λ with the value baseline (none: the reward-to-go minus V; default 0.95 for the discrete lander, 0.98 for the continuous)",
    default: f64::INFINITY,
    range: Range::Within(0.0, 1.0),
};

/// Hyperparameters; the defaults are what `lander learn` uses (docs/benchmarks.md has the
/// measurements behind them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReinforceConfig {
    pub gamma: f64,
    /// Adam's learning rate at the start of the run.
    pub learning_rate: f64,
    #[serde(default = "before_options::lr_schedule")]
    pub lr_schedule: LrSchedule,
    /// Whole episodes are collected until the batch holds at least this many steps.
    pub steps_per_batch: usize,
    /// Weigh actions an older policy took by π_θ / π_b (off when false: the plain loss).
    #[serde(default = "before_options::importance_weights")]
    pub importance_weights: bool,
    /// Passes over the batch (and the reused ones), each in `minibatches` gradient steps.
    #[serde(default = "before_options::one")]
    pub epochs: usize,
    /// Each epoch's gradient steps: the samples, shuffled, split into this many minibatches
    /// (1: one step on the whole batch).
    #[serde(default = "before_options::one")]
    pub minibatches: usize,
    /// How many batches each update learns from: this one and the ones before it.
    #[serde(default = "before_options::one")]
    pub reuse_batches: usize,
    /// Truncation of the importance weights (None: none).
    #[serde(default)]
    pub max_weight: Option<f64>,
    /// KL divergence that ends a batch's epochs (None: all epochs run).
    #[serde(default)]
    pub target_kl: Option<f64>,
    /// Each gradient step's joint norm is scaled down to this (None: never).
    #[serde(default)]
    pub max_grad_norm: Option<f64>,
    #[serde(default = "before_options::baseline")]
    pub baseline: Baseline,
    /// Weight of an entropy bonus in the loss (0: none).
    #[serde(default)]
    pub entropy_coef: f64,
    /// Fraction of the run's steps after which the entropy bonus stops.
    #[serde(default = "before_options::throughout")]
    pub entropy_until: f64,
    /// PPO's clip range ε (None: the importance-weighted loss).
    #[serde(default)]
    pub clip_ratio: Option<f64>,
    /// The policy the clip keeps each gradient step near.
    #[serde(default = "before_options::clip_around")]
    pub clip_around: ClipAround,
    /// GAE's λ for the value baseline's advantages (None: reward-to-go minus V). The
    /// discrete lander's 0.95 (PPO's usual) weighs each action by what followed it soon:
    /// over the topics 32 of 32 seeds passed against 31 with the reward-to-go.
    #[serde(default)]
    pub gae_lambda: Option<f64>,
    /// An episode the time limit cut off is worth, past its last step, the learned value
    /// of where it was cut (false: nothing, as if it had ended there).
    #[serde(default)]
    pub bootstrap_truncated: bool,
    /// The Gaussian actor's mean through tanh, inside the throttles' range [−1, 1] (the
    /// categorical actor has no mean: ignored there).
    #[serde(default)]
    pub bounded_mean: bool,
    /// The Gaussian's log standard deviation at the start of a run (the categorical actor
    /// has none: ignored there).
    #[serde(default = "before_options::log_std_init")]
    pub log_std_init: f64,
    /// The Gaussian's log standard deviation an output of the network per state (false:
    /// one learnable number per throttle).
    #[serde(default)]
    pub state_dependent_std: bool,
    /// The critic also sees how many steps into its episode each state is; the time limit
    /// then ends an episode as any ending does (no bootstrap). Measured, not the default:
    /// over the topics it passed seeds 0..15 and lost three of 16..31 (docs/benchmarks.md).
    #[serde(default)]
    pub time_aware_critic: bool,
}

/// The policy whose probabilities PPO's clipped ratio is taken against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClipAround {
    /// The policy the update started from, each sample weighted (outside the clip, no
    /// gradient) by that policy's probability of its action over the acting policy's: the
    /// decoupled objective of Hilton et al. (2021). Data an older policy acted keeps its
    /// whole gradient in the first step.
    UpdateStart,
    /// The policy that took the action (PPO as first written). On data one update old, the
    /// ratios start where the last update left them and many are past the clip already.
    Acting,
}

impl Choice for ClipAround {
    const ALL: &'static [Self] = &[ClipAround::UpdateStart, ClipAround::Acting];

    fn name(self) -> &'static str {
        match self {
            ClipAround::UpdateStart => "update-start",
            ClipAround::Acting => "acting",
        }
    }
}

/// What the advantage is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Baseline {
    /// The batch's mean return (the tutorial's).
    Mean,
    /// A learned state value V(s).
    Value,
}

impl Choice for Baseline {
    const ALL: &'static [Self] = &[Baseline::Mean, Baseline::Value];

    fn name(self) -> &'static str {
        match self {
            Baseline::Mean => "mean",
            Baseline::Value => "value",
        }
    }
}

/// What checkpoints saved before an option existed were trained with.
mod before_options {
    pub fn lr_schedule() -> super::LrSchedule {
        super::LrSchedule::Constant
    }

    pub fn importance_weights() -> bool {
        false
    }

    pub fn one() -> usize {
        1
    }

    pub fn baseline() -> super::Baseline {
        super::Baseline::Mean
    }

    pub fn throughout() -> f64 {
        1.0
    }

    pub fn clip_around() -> super::ClipAround {
        super::ClipAround::Acting
    }

    pub fn log_std_init() -> f64 {
        super::LOG_STD_INIT.default
    }
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        ReinforceConfig {
            gamma: GAMMA.default,
            learning_rate: LEARNING_RATE.default,
            lr_schedule: LrSchedule::Linear,
            steps_per_batch: 6000,
            importance_weights: true,
            epochs: 8,
            minibatches: 4,
            reuse_batches: 1,
            max_weight: None,
            target_kl: None,
            max_grad_norm: None,
            baseline: Baseline::Value,
            entropy_coef: ENTROPY_COEF.default,
            entropy_until: ENTROPY_UNTIL.default,
            clip_ratio: Some(0.2),
            clip_around: ClipAround::UpdateStart,
            gae_lambda: Some(0.95),
            bootstrap_truncated: true,
            bounded_mean: false,
            log_std_init: LOG_STD_INIT.default,
            state_dependent_std: false,
            time_aware_critic: false,
        }
    }
}

impl ReinforceConfig {
    /// The Gaussian actor's head these hyperparameters make.
    pub fn gaussian_head(&self) -> GaussianHead {
        GaussianHead {
            bounded_mean: self.bounded_mean,
            state_std: self.state_dependent_std,
            log_std_init: self.log_std_init,
        }
    }

    /// The defaults for an actor (docs/benchmarks.md has the measurements). The entropy
    /// bonus is the categorical actor's only: it keeps "no engine" likely while the policy
    /// is young, where the Gaussian actor's widens its throttle noise. The Gaussian learns
    /// at 0.002, with GAE: at the categorical's 0.005 (whose first update moved it by a KL
    /// of 6–11 on 3 of 8 seeds) 4 of 8 seeds ended with the main throttle's mean far
    /// outside [−1, 1] (engine never on, or always full), crashing every episode, and 1 of 8
    /// passed; at 0.002 with λ = 0.95, 5 of 16 passed and none saturated so. Its head is
    /// bounded, its log-std per state, and its truncated episodes bootstrapped: a sampled
    /// lander comes to rest only if no engine fires for half a second, which one log-std
    /// for every state rarely allows; with the three, 25 of 32 seeds passed against 11,
    /// and with γ = 0.995 and λ = 0.98 (the RL Zoo's longer horizon) on top, 28 of 32.
    pub fn defaults_for(kind: ActorKind) -> Self {
        let mut c = ReinforceConfig::default();
        if kind == ActorKind::Gaussian {
            c.entropy_coef = 0.0;
            c.learning_rate = 2e-3;
            c.gamma = 0.995;
            c.gae_lambda = Some(0.98);
            c.bounded_mean = true;
            c.state_dependent_std = true;
        }
        c
    }
}

/// How the learning rate moves over a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LrSchedule {
    /// The same rate throughout.
    Constant,
    /// Falls linearly from the rate to 5% of it at the run's last step.
    Linear,
}

impl Choice for LrSchedule {
    const ALL: &'static [Self] = &[LrSchedule::Linear, LrSchedule::Constant];

    fn name(self) -> &'static str {
        match self {
            LrSchedule::Constant => "constant",
            LrSchedule::Linear => "linear",
        }
    }
}

/// The linear schedule's floor, as a fraction of the initial rate.
const LINEAR_FLOOR: f64 = 0.05;

impl LrSchedule {
    /// The rate after `done` of `total` (steps, updates, ...) when the run starts at `lr`.
    pub fn rate_at(self, lr: f64, done: u64, total: u64) -> f64 {
        match self {
            LrSchedule::Constant => lr,
            LrSchedule::Linear => {
                let left = 1.0 - done as f64 / total.max(1) as f64;
                lr * left.max(LINEAR_FLOOR)
            }
        }
    }
}

impl ReinforceConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        LEARNING_RATE.check(self.learning_rate)?;
        GAMMA.check(self.gamma)?;
        LOG_STD_INIT.check(self.log_std_init)?;
        if let Some(c) = self.max_weight {
            MAX_WEIGHT.check(c)?;
        }
        if let Some(kl) = self.target_kl {
            TARGET_KL.check(kl)?;
        }
        if let Some(norm) = self.max_grad_norm {
            MAX_GRAD_NORM.check(norm)?;
        }
        if let Some(eps) = self.clip_ratio {
            CLIP_RATIO.check(eps)?;
            if self.max_weight.is_some() {
                return Err(ConfigError::MaxWeightWithClip);
            }
        }
        if let Some(lambda) = self.gae_lambda {
            GAE_LAMBDA.check(lambda)?;
            if self.baseline != Baseline::Value {
                return Err(ConfigError::GaeWithoutValue);
            }
        }
        if self.bootstrap_truncated && self.baseline != Baseline::Value {
            return Err(ConfigError::BootstrapWithoutValue);
        }
        if self.time_aware_critic {
            if self.baseline != Baseline::Value {
                return Err(ConfigError::TimeAwareWithoutValue);
            }
            if self.bootstrap_truncated {
                return Err(ConfigError::TimeAwareWithBootstrap);
            }
        }
        ENTROPY_COEF.check(self.entropy_coef)?;
        ENTROPY_UNTIL.check(self.entropy_until)?;
        for (name, value) in [
            ("steps_per_batch", self.steps_per_batch),
            ("epochs", self.epochs),
            ("minibatches", self.minibatches),
            ("reuse_batches", self.reuse_batches),
        ] {
            if value == 0 {
                return Err(ConfigError::Zero(name));
            }
        }
        Ok(())
    }

    /// The learning rate for the update after `done` of `total` env steps.
    pub fn learning_rate_at(&self, done: u64, total: u64) -> f64 {
        self.lr_schedule.rate_at(self.learning_rate, done, total)
    }

    /// The entropy bonus's weight for the update after `done` of `total` env steps.
    pub fn entropy_coef_at(&self, done: u64, total: u64) -> f64 {
        if (done as f64) < self.entropy_until * total as f64 {
            self.entropy_coef
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learning_rate_schedules_by_hand() {
        let mut c = ReinforceConfig {
            learning_rate: 0.01,
            lr_schedule: LrSchedule::Constant,
            ..Default::default()
        };
        assert_eq!(c.learning_rate_at(500, 1000), 0.01);
        c.lr_schedule = LrSchedule::Linear;
        assert_eq!(c.learning_rate_at(0, 1000), 0.01);
        assert!((c.learning_rate_at(250, 1000) - 0.0075).abs() < 1e-12);
        // Never below 5% of the rate, also past the end (a resumed, extended run).
        assert!((c.learning_rate_at(990, 1000) - 0.0005).abs() < 1e-12);
        assert!((c.learning_rate_at(5000, 1000) - 0.0005).abs() < 1e-12);
    }

    #[test]
    fn the_entropy_bonus_stops_at_its_fraction_of_the_run() {
        let mut c = ReinforceConfig {
            entropy_coef: 0.02,
            entropy_until: 0.5,
            ..Default::default()
        };
        assert_eq!(c.entropy_coef_at(0, 1000), 0.02);
        assert_eq!(c.entropy_coef_at(499, 1000), 0.02);
        assert_eq!(c.entropy_coef_at(500, 1000), 0.0);
        c.entropy_until = 1.0;
        assert_eq!(c.entropy_coef_at(999, 1000), 0.02);
        c.entropy_until = 0.0;
        assert_eq!(c.entropy_coef_at(0, 1000), 0.0);
    }

    #[test]
    fn checkpoints_from_before_the_options_read_as_constant_rate_without_weights() {
        let old = r#"{"gamma":0.99,"learning_rate":0.005,"steps_per_batch":6000}"#;
        let c: ReinforceConfig = serde_json::from_str(old).unwrap();
        assert_eq!(c.lr_schedule, LrSchedule::Constant);
        assert!(!c.importance_weights);
        // ...and the tutorial's one step on the batch alone, against its mean return.
        assert_eq!((c.epochs, c.reuse_batches), (1, 1));
        assert_eq!((c.max_weight, c.target_kl), (None, None));
        assert_eq!((c.clip_ratio, c.gae_lambda), (None, None));
        assert_eq!(c.clip_around, ClipAround::Acting);
        assert_eq!(c.baseline, Baseline::Mean);
        assert_eq!((c.entropy_coef, c.entropy_until), (0.0, 1.0));
    }

    #[test]
    fn out_of_range_options_are_refused() {
        let bad = [
            ReinforceConfig {
                epochs: 0,
                ..Default::default()
            },
            ReinforceConfig {
                reuse_batches: 0,
                ..Default::default()
            },
            ReinforceConfig {
                target_kl: Some(-0.1),
                ..Default::default()
            },
            ReinforceConfig {
                max_weight: Some(0.5),
                ..Default::default()
            },
            ReinforceConfig {
                entropy_until: 1.5,
                ..Default::default()
            },
            ReinforceConfig {
                clip_ratio: Some(0.0),
                ..Default::default()
            },
            ReinforceConfig {
                gae_lambda: Some(1.5),
                ..Default::default()
            },
            // GAE needs V(s); with the mean baseline it would be silently ignored.
            ReinforceConfig {
                gae_lambda: Some(0.95),
                baseline: Baseline::Mean,
                ..Default::default()
            },
            // Bootstrapping needs V(s) too.
            ReinforceConfig {
                bootstrap_truncated: true,
                baseline: Baseline::Mean,
                ..Default::default()
            },
            // Truncation of a loss the clip replaces would be silently ignored.
            ReinforceConfig {
                max_weight: Some(2.0),
                ..Default::default()
            },
        ];
        for c in bad {
            assert!(c.validate().is_err(), "{c:?}");
        }
        assert!(ReinforceConfig::default().validate().is_ok());
    }

    /// A time-aware critic needs a critic, and ends truncated episodes where the limit cut
    /// them: either mistake is a clear error before anything starts.
    #[test]
    fn a_time_aware_critic_needs_the_value_baseline_and_no_bootstrap() {
        let aware = ReinforceConfig {
            time_aware_critic: true,
            bootstrap_truncated: false,
            ..ReinforceConfig::default()
        };
        assert!(aware.validate().is_ok());
        let bootstrapped = ReinforceConfig {
            bootstrap_truncated: true,
            ..aware.clone()
        };
        assert!(matches!(
            bootstrapped.validate(),
            Err(ConfigError::TimeAwareWithBootstrap)
        ));
        let mean = ReinforceConfig {
            baseline: Baseline::Mean,
            gae_lambda: None,
            ..aware
        };
        assert!(matches!(
            mean.validate(),
            Err(ConfigError::TimeAwareWithoutValue)
        ));
    }
}
