//! The two actors of the tutorial, on tch: obs → 64 → 64 → out with tanh.
//!
//! Tensor names (as saved in checkpoints): `actor.l0.weight` [64, 8], `actor.l0.bias` [64],
//! `actor.l1.weight` [64, 64], `actor.l1.bias` [64], `actor.l2.weight` [out, 64],
//! `actor.l2.bias` [out]: 4 logits; or the Gaussian's 2 means, then its 2 log-stds when
//! they are per state, or beside them `actor.log_std` [2].
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::spec::{FloatSpec, Range};

pub const OBS_DIM: i64 = 8;
pub const HIDDEN: i64 = 64;
pub const LOG_STD_INIT: FloatSpec = FloatSpec {
    name: "log_std_init",
    description: "Continuous: the Gaussian's log standard deviation at the start of a run (the tutorial's −0.5; SB3's log_std_init)",
    default: -0.5,
    range: Range::Within(-5.0, 1.0),
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActorKind {
    /// Logits of the 4 discrete actions.
    Categorical,
    /// Mean of the 2 continuous throttles, with a state-independent learnable log-std.
    Gaussian,
}

impl ActorKind {
    pub fn for_continuous(continuous: bool) -> Self {
        if continuous {
            ActorKind::Gaussian
        } else {
            ActorKind::Categorical
        }
    }

    /// Output width: 4 logits or 2 means.
    pub fn out_dim(self) -> i64 {
        match self {
            ActorKind::Categorical => 4,
            ActorKind::Gaussian => 2,
        }
    }
}

/// `input` → 64 → 64 → `out` with tanh: layers `l0`, `l1`, `l2` under `vs`.
fn mlp(vs: &nn::Path, input: i64, out: i64) -> nn::Sequential {
    nn::seq()
        .add(nn::linear(vs / "l0", input, HIDDEN, Default::default()))
        .add_fn(|x| x.tanh())
        .add(nn::linear(vs / "l1", HIDDEN, HIDDEN, Default::default()))
        .add_fn(|x| x.tanh())
        .add(nn::linear(vs / "l2", HIDDEN, out, Default::default()))
}

/// How the Gaussian actor's throttles are drawn (the categorical actor has none of these).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianHead {
    /// The mean through tanh, inside the throttles' range [−1, 1].
    pub bounded_mean: bool,
    /// The log standard deviation an output of the network per state, not one learnable
    /// number per throttle: a policy can then be precise where it must be (a lander at
    /// rest on its legs, which any engine firing wakes) and explore elsewhere.
    pub state_std: bool,
    /// The log standard deviation at the start, in every state.
    pub log_std_init: f64,
}

impl Default for GaussianHead {
    /// The tutorial's: an unbounded mean, one log-std per throttle from −0.5.
    fn default() -> Self {
        GaussianHead {
            bounded_mean: false,
            state_std: false,
            log_std_init: LOG_STD_INIT.default,
        }
    }
}

/// The range a per-state log-std is clamped to (σ from 0.007 to 2.7).
const STATE_LOG_STD: (f64, f64) = (-5.0, 1.0);

pub struct Actor {
    pub kind: ActorKind,
    net: nn::Sequential,
    /// The state-independent log-std (a Gaussian without `state_std`).
    log_std: Option<Tensor>,
    gaussian: GaussianHead,
}

impl Actor {
    /// Creates the actor's variables under `vs` (use `vs.root() / "actor"`), a Gaussian's
    /// head the tutorial's.
    pub fn new(vs: &nn::Path, kind: ActorKind) -> Self {
        Self::with_head(vs, kind, GaussianHead::default())
    }

    /// Creates the actor's variables under `vs`, a Gaussian's head as `gaussian` says.
    pub fn with_head(vs: &nn::Path, kind: ActorKind, gaussian: GaussianHead) -> Self {
        let is_gaussian = kind == ActorKind::Gaussian;
        let state_std = is_gaussian && gaussian.state_std;
        let out = kind.out_dim() * if state_std { 2 } else { 1 };
        let net = mlp(vs, OBS_DIM, out);
        let log_std = (is_gaussian && !state_std).then(|| {
            vs.var(
                "log_std",
                &[kind.out_dim()],
                nn::Init::Const(gaussian.log_std_init),
            )
        });
        if state_std {
            // Every state starts at the same spread: the log-std rows' weights near zero,
            // their biases the initial log-std.
            let l2 = vs / "l2";
            let (weight, bias) = (l2.get("weight").expect("l2"), l2.get("bias").expect("l2"));
            tch::no_grad(|| {
                let _ = weight.narrow(0, 2, 2).g_mul_scalar_(0.01);
                let _ = bias.narrow(0, 2, 2).fill_(gaussian.log_std_init);
            });
        }
        Actor {
            kind,
            net,
            log_std,
            gaussian: if is_gaussian {
                gaussian
            } else {
                GaussianHead::default()
            },
        }
    }

    /// The Gaussian's head (the default for the categorical actor).
    pub fn gaussian_head(&self) -> GaussianHead {
        self.gaussian
    }

    /// Logits (categorical) or means (Gaussian) for a batch of observations [N, 8].
    pub fn head(&self, obs: &Tensor) -> Tensor {
        match self.kind {
            ActorKind::Categorical => self.net.forward(obs),
            ActorKind::Gaussian => self.gaussian(obs).0,
        }
    }

    /// The Gaussian's means and log standard deviations for a batch of observations, both
    /// [N, 2].
    pub fn mean_and_log_std(&self, obs: &Tensor) -> (Tensor, Tensor) {
        let (mean, log_std) = self.gaussian(obs);
        let log_std = log_std.expand_as(&mean);
        (mean, log_std)
    }

    /// The means [N, 2] and the log standard deviations: [N, 2] per state, or the learnt
    /// [2], left to broadcast (expanded, its gradient would be summed in another order, and
    /// the tutorial's head would no longer learn bit for bit as it did).
    fn gaussian(&self, obs: &Tensor) -> (Tensor, Tensor) {
        let out = self.net.forward(obs);
        let mean = out.narrow(1, 0, 2);
        let mean = if self.gaussian.bounded_mean {
            mean.tanh()
        } else {
            mean
        };
        let log_std = match &self.log_std {
            Some(log_std) => log_std.shallow_clone(),
            None => out.narrow(1, 2, 2).clamp(STATE_LOG_STD.0, STATE_LOG_STD.1),
        };
        (mean, log_std)
    }

    /// log π(a | s) per sample, [N]. Actions are int64 [N] (categorical) or float [N, 2].
    pub fn log_prob(&self, obs: &Tensor, actions: &Tensor) -> Tensor {
        self.log_prob_and_entropy(obs, actions).0
    }

    /// The policy's entropy per observation, [N].
    pub fn entropy(&self, obs: &Tensor) -> Tensor {
        match self.kind {
            ActorKind::Categorical => categorical_entropy(&self.net.forward(obs)),
            ActorKind::Gaussian => {
                let (mean, log_std) = self.gaussian(obs);
                gaussian_entropy(&mean, &log_std)
            }
        }
    }

    /// log π(a | s) and the entropy per observation from one forward pass (the update
    /// needs both, and the pass is most of their cost).
    pub fn log_prob_and_entropy(&self, obs: &Tensor, actions: &Tensor) -> (Tensor, Tensor) {
        match self.kind {
            ActorKind::Categorical => {
                let logits = self.net.forward(obs);
                (
                    categorical_log_prob(&logits, actions),
                    categorical_entropy(&logits),
                )
            }
            ActorKind::Gaussian => {
                let (mean, log_std) = self.gaussian(obs);
                (
                    gaussian_log_prob(&mean, &log_std, actions),
                    gaussian_entropy(&mean, &log_std),
                )
            }
        }
    }

    /// −log π(a | s) per sample, for behaviour cloning. The Gaussian's log-std is held (no
    /// gradient): fitted to a deterministic expert it would shrink without bound, and a
    /// clone fine-tuned by REINFORCE needs its spread to explore.
    pub fn imitation_nll(&self, obs: &Tensor, actions: &Tensor) -> Tensor {
        match self.kind {
            ActorKind::Categorical => -categorical_log_prob(&self.net.forward(obs), actions),
            ActorKind::Gaussian => {
                let (mean, log_std) = self.gaussian(obs);
                -gaussian_log_prob(&mean, &log_std.detach(), actions)
            }
        }
    }

    /// The Gaussian's state-independent log standard deviation per throttle (None:
    /// categorical, or one per state).
    pub fn log_std(&self) -> Option<[f32; 2]> {
        self.log_std.as_ref().map(|t| {
            let v = Vec::<f32>::try_from(t.detach()).expect("a float log-std");
            [v[0], v[1]]
        })
    }

    /// The greedy action (argmax of the logits, or the Gaussian's mean), with the
    /// log-probability the policy gives it.
    pub fn greedy(&self, obs: &Tensor) -> (Tensor, Tensor) {
        tch::no_grad(|| match self.kind {
            ActorKind::Categorical => {
                let logits = self.net.forward(obs);
                let actions = logits.argmax(-1, false);
                let log_probs = categorical_log_prob(&logits, &actions);
                (actions, log_probs)
            }
            ActorKind::Gaussian => {
                let (mean, log_std) = self.gaussian(obs);
                let log_probs = gaussian_log_prob(&mean, &log_std, &mean);
                (mean, log_probs)
            }
        })
    }
}

fn categorical_entropy(logits: &Tensor) -> Tensor {
    let log_p = logits.log_softmax(-1, Kind::Float);
    -(log_p.exp() * &log_p).sum_dim_intlist(-1, false, Kind::Float)
}

/// The entropy per row of independent normals around `mean` [N, 2] with these log
/// standard deviations ([N, 2], or [2] for every row).
fn gaussian_entropy(mean: &Tensor, log_std: &Tensor) -> Tensor {
    let per_dim = log_std + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln();
    if log_std.dim() == 1 {
        per_dim.sum(Kind::Float) * mean.ones_like().select(1, 0)
    } else {
        per_dim.sum_dim_intlist(-1, false, Kind::Float)
    }
}

fn categorical_log_prob(logits: &Tensor, actions: &Tensor) -> Tensor {
    logits
        .log_softmax(-1, Kind::Float)
        .gather(1, &actions.unsqueeze(1), false)
        .squeeze_dim(1)
}

fn gaussian_log_prob(mean: &Tensor, log_std: &Tensor, actions: &Tensor) -> Tensor {
    let var = (log_std * 2.0).exp();
    let z = (actions - mean).square() / (var * 2.0);
    (-z - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln()).sum_dim_intlist(-1, false, Kind::Float)
}

/// A state-value network for the learned baseline: obs → 64 → 64 → 1 with tanh, in units of
/// [`VALUE_SCALE`] (returns are in the hundreds; the net learns them in hundreds). A
/// time-aware critic also sees how far into its episode each state is (the steps flown over
/// [`TIME_LIMIT`]): the time limit ends every episode at 1000 steps, and a value of the
/// state alone cannot tell a lander with 900 steps left from one with 10.
/// Tensor names: `critic.l0.weight` [64, 8] (time-aware: [64, 9]) ... `critic.l2.bias` [1].
pub struct Critic {
    net: nn::Sequential,
    time_aware: bool,
}

pub const VALUE_SCALE: f64 = 100.0;
/// LunarLander-v3's time limit, in steps: a time-aware critic's unit of time.
pub const TIME_LIMIT: f64 = 1000.0;

impl Critic {
    /// Creates the critic's variables under `vs` (use `vs.root() / "critic"`).
    pub fn new(vs: &nn::Path, time_aware: bool) -> Self {
        Critic {
            net: mlp(vs, OBS_DIM + i64::from(time_aware), 1),
            time_aware,
        }
    }

    /// V(s) / VALUE_SCALE per observation [N, 8], `elapsed` [N] the steps each was into its
    /// episode (read by a time-aware critic only), [N].
    pub fn scaled_value(&self, obs: &Tensor, elapsed: &Tensor) -> Tensor {
        let value = if self.time_aware {
            let input = Tensor::cat(&[obs, &(elapsed / TIME_LIMIT).unsqueeze(1)], 1);
            self.net.forward(&input)
        } else {
            self.net.forward(obs)
        };
        value.squeeze_dim(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    #[test]
    fn categorical_log_prob_is_log_softmax_of_the_taken_action() {
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::new(&(vs.root() / "actor"), ActorKind::Categorical);
        let obs = Tensor::from_slice(&[0.1f32; 16]).view([2, 8]);
        let logits = actor.head(&obs);
        let actions = Tensor::from_slice(&[3i64, 0]);
        let lp = actor.log_prob(&obs, &actions);
        for (row, a) in [(0i64, 3i64), (1, 0)] {
            let l: Vec<f32> = Vec::try_from(logits.get(row)).unwrap();
            let lse = l.iter().map(|x| x.exp()).sum::<f32>().ln();
            let expected = l[a as usize] - lse;
            assert!((lp.double_value(&[row]) as f32 - expected).abs() < 1e-5);
        }
    }

    #[test]
    fn gaussian_log_prob_matches_the_normal_density() {
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::new(&(vs.root() / "actor"), ActorKind::Gaussian);
        let obs = Tensor::from_slice(&[0.2f32; 8]).view([1, 8]);
        let mean: Vec<f32> = Vec::try_from(actor.head(&obs).get(0)).unwrap();
        let a = [mean[0] + 0.3, mean[1] - 1.0];
        let lp = actor.log_prob(&obs, &Tensor::from_slice(&a).view([1, 2]));
        // Hand-computed: σ = e^−0.5, log N(x; μ, σ) = −(x−μ)²/(2σ²) − ln σ − ½ ln 2π.
        let sigma = (-0.5f64).exp();
        let expected: f64 = [0.3f64, -1.0]
            .iter()
            .map(|d| -d * d / (2.0 * sigma * sigma) + 0.5 - 0.5 * (2.0 * std::f64::consts::PI).ln())
            .sum();
        assert!(
            (lp.double_value(&[0]) - expected).abs() < 1e-4,
            "{lp:?} vs {expected}"
        );
    }

    #[test]
    fn entropies_by_hand() {
        let vs = nn::VarStore::new(Device::Cpu);
        let c = Actor::new(&(vs.root() / "c"), ActorKind::Categorical);
        let g = Actor::new(&(vs.root() / "g"), ActorKind::Gaussian);
        let obs = Tensor::from_slice(&[0.4f32; 16]).view([2, 8]);
        let p: Vec<f32> = Vec::try_from(c.head(&obs).softmax(-1, Kind::Float).get(0)).unwrap();
        let h: f32 = -p.iter().map(|p| p * p.ln()).sum::<f32>();
        assert!((c.entropy(&obs).double_value(&[0]) as f32 - h).abs() < 1e-5);
        // Two dimensions of σ = e^−0.5: 2 · (−0.5 + ½ ln 2πe).
        let expected = 2.0 * (-0.5 + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln());
        let ge = g.entropy(&obs);
        assert_eq!(ge.size(), vec![2]);
        assert!((ge.double_value(&[1]) - expected).abs() < 1e-5);
    }

    /// A mean far outside [−1, 1] (the unbounded head's failure: every sample clipped to
    /// the same throttle) stays inside with the bounded mean; logits are never squashed.
    #[test]
    fn the_bounded_mean_stays_in_the_throttles_range() {
        let vs = nn::VarStore::new(Device::Cpu);
        let g = Actor::new(&(vs.root() / "g"), ActorKind::Gaussian);
        let bounded = GaussianHead {
            bounded_mean: true,
            ..GaussianHead::default()
        };
        let b = Actor::with_head(&(vs.root() / "b"), ActorKind::Gaussian, bounded);
        let c = Actor::with_head(&(vs.root() / "c"), ActorKind::Categorical, bounded);
        assert!(b.gaussian_head().bounded_mean && !c.gaussian_head().bounded_mean);
        let obs = Tensor::from_slice(&[50.0f32; 8]).view([1, 8]);
        tch::no_grad(|| {
            for (name, var) in vs.variables() {
                if name.ends_with("l2.bias") {
                    let _ = var.shallow_clone().fill_(4.0);
                }
            }
        });
        let mean = |a: &Actor| Vec::<f32>::try_from(a.greedy(&obs).0.view([-1])).unwrap();
        assert!(mean(&g).iter().any(|m| m.abs() > 1.0), "{:?}", mean(&g));
        assert!(mean(&b).iter().all(|m| m.abs() < 1.0), "{:?}", mean(&b));
        let logits = Vec::<f32>::try_from(c.head(&obs).view([-1])).unwrap();
        assert!(logits.iter().any(|l| l.abs() > 1.0), "{logits:?}");
    }

    /// A per-state log-std starts at `log_std_init` everywhere (the log-std rows' weights
    /// near zero), and is the network's: two states get two spreads once the weights move.
    #[test]
    fn a_state_dependent_log_std_starts_everywhere_at_its_initial_value() {
        let vs = nn::VarStore::new(Device::Cpu);
        let head = GaussianHead {
            state_std: true,
            log_std_init: -1.0,
            ..GaussianHead::default()
        };
        let g = Actor::with_head(&(vs.root() / "g"), ActorKind::Gaussian, head);
        assert_eq!(g.log_std(), None);
        let names: Vec<String> = vs.variables().into_keys().collect();
        assert!(!names.iter().any(|n| n.ends_with("log_std")), "{names:?}");
        let obs = Tensor::from_slice(&[
            0.9f32, 1.2, -0.5, -0.7, 0.3, 0.1, 1.0, 1.0, -0.9, 0.1, 0.6, 0.2, -0.3, -0.1, 0.0, 0.0,
        ])
        .view([2, 8]);
        let (mean, log_std) = g.mean_and_log_std(&obs);
        assert_eq!((mean.size(), log_std.size()), (vec![2, 2], vec![2, 2]));
        assert!((log_std + 1.0).abs().max().double_value(&[]) < 0.05);
        tch::no_grad(|| {
            let _ = vs.variables()["g.l2.weight"].narrow(0, 2, 2).fill_(0.5);
        });
        let log_std: Vec<f32> = Vec::try_from(g.mean_and_log_std(&obs).1.flatten(0, -1)).unwrap();
        assert!((log_std[0] - log_std[2]).abs() > 0.1, "{log_std:?}");
        // The entropy follows each state's spread; the log-prob is the normal density's.
        let entropy: Vec<f32> = Vec::try_from(g.entropy(&obs)).unwrap();
        let by_hand = |l: &[f32]| {
            l.iter()
                .map(|l| l + 0.5 * (2.0 * std::f32::consts::PI * std::f32::consts::E).ln())
                .sum::<f32>()
        };
        assert!((entropy[0] - by_hand(&log_std[0..2])).abs() < 1e-5);
        assert!((entropy[1] - by_hand(&log_std[2..4])).abs() < 1e-5);
        let (greedy, lp) = g.greedy(&obs);
        assert!(lp.allclose(&g.log_prob(&obs, &greedy), 1e-6, 1e-6, false));
        assert!((lp.double_value(&[0]) as f32 - (-by_hand(&log_std[0..2]) + 1.0)).abs() < 1e-4);
    }

    /// A time-aware critic reads the steps into the episode (its first layer one input
    /// wider); the critic of the state alone gives one state one value at any time.
    #[test]
    fn a_time_aware_critic_reads_the_time_into_the_episode() {
        let vs = nn::VarStore::new(Device::Cpu);
        let aware = Critic::new(&(vs.root() / "aware"), true);
        let plain = Critic::new(&(vs.root() / "plain"), false);
        let variables = vs.variables();
        assert_eq!(
            variables["aware.l0.weight"].size(),
            vec![HIDDEN, OBS_DIM + 1]
        );
        assert_eq!(variables["plain.l0.weight"].size(), vec![HIDDEN, OBS_DIM]);
        let obs = Tensor::from_slice(&[0.2f32; 16]).view([2, 8]);
        let elapsed = Tensor::from_slice(&[10.0f32, 990.0]);
        let values = |c: &Critic| Vec::<f32>::try_from(c.scaled_value(&obs, &elapsed)).unwrap();
        let (aware, plain) = (values(&aware), values(&plain));
        assert!((aware[0] - aware[1]).abs() > 1e-4, "{aware:?}");
        assert!((plain[0] - plain[1]).abs() < 1e-6, "{plain:?}");
    }

    #[test]
    fn greedy_is_argmax_and_mean() {
        let vs = nn::VarStore::new(Device::Cpu);
        let c = Actor::new(&(vs.root() / "c"), ActorKind::Categorical);
        let g = Actor::new(&(vs.root() / "g"), ActorKind::Gaussian);
        let obs = Tensor::from_slice(&[0.5f32; 8]).view([1, 8]);
        let (a, lp) = c.greedy(&obs);
        assert_eq!(
            a.int64_value(&[0]),
            c.head(&obs).argmax(-1, false).int64_value(&[0])
        );
        assert!(lp.allclose(&c.log_prob(&obs, &a), 1e-6, 1e-6, false));
        let (a, lp) = g.greedy(&obs);
        assert!(a.allclose(&g.head(&obs), 0.0, 0.0, false));
        assert!(lp.allclose(&g.log_prob(&obs, &a), 1e-6, 1e-6, false));
    }
}
