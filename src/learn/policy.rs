//! The two actors of the tutorial, on tch: obs → 64 → 64 → out with tanh.
//!
//! Tensor names (as saved in checkpoints): `actor.l0.weight` [64, 8], `actor.l0.bias` [64],
//! `actor.l1.weight` [64, 64], `actor.l1.bias` [64], `actor.l2.weight` [out, 64],
//! `actor.l2.bias` [out], and for the Gaussian actor `actor.log_std` [2].
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

pub const OBS_DIM: i64 = 8;
pub const HIDDEN: i64 = 64;
/// The Gaussian actor's initial log standard deviation (the tutorial's −0.5).
pub const INITIAL_LOG_STD: f64 = -0.5;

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

/// obs → 64 → 64 → `out` with tanh: layers `l0`, `l1`, `l2` under `vs`.
fn mlp(vs: &nn::Path, out: i64) -> nn::Sequential {
    nn::seq()
        .add(nn::linear(vs / "l0", OBS_DIM, HIDDEN, Default::default()))
        .add_fn(|x| x.tanh())
        .add(nn::linear(vs / "l1", HIDDEN, HIDDEN, Default::default()))
        .add_fn(|x| x.tanh())
        .add(nn::linear(vs / "l2", HIDDEN, out, Default::default()))
}

pub struct Actor {
    pub kind: ActorKind,
    net: nn::Sequential,
    log_std: Option<Tensor>,
    /// The Gaussian's mean through tanh, inside the throttles' range [−1, 1].
    bounded_mean: bool,
}

impl Actor {
    /// Creates the actor's variables under `vs` (use `vs.root() / "actor"`).
    pub fn new(vs: &nn::Path, kind: ActorKind) -> Self {
        let net = mlp(vs, kind.out_dim());
        let log_std = (kind == ActorKind::Gaussian).then(|| {
            vs.var(
                "log_std",
                &[kind.out_dim()],
                nn::Init::Const(INITIAL_LOG_STD),
            )
        });
        Actor {
            kind,
            net,
            log_std,
            bounded_mean: false,
        }
    }

    /// This actor with its Gaussian mean through tanh (`bounded`; the categorical actor's
    /// logits stay as they are): an unbounded mean can leave the throttles' range and stay
    /// there, where every sample is clipped to the same throttle.
    pub fn with_bounded_mean(mut self, bounded: bool) -> Self {
        self.bounded_mean = bounded && self.kind == ActorKind::Gaussian;
        self
    }

    pub fn bounded_mean(&self) -> bool {
        self.bounded_mean
    }

    /// Logits (categorical) or means (Gaussian) for a batch of observations [N, 8].
    pub fn head(&self, obs: &Tensor) -> Tensor {
        let out = self.net.forward(obs);
        if self.bounded_mean {
            out.tanh()
        } else {
            out
        }
    }

    /// log π(a | s) per sample, [N]. Actions are int64 [N] (categorical) or float [N, 2].
    pub fn log_prob(&self, obs: &Tensor, actions: &Tensor) -> Tensor {
        self.log_prob_of(&self.head(obs), actions)
    }

    /// The policy's entropy per observation, [N] (the Gaussian's is the same everywhere).
    pub fn entropy(&self, obs: &Tensor) -> Tensor {
        self.entropy_of(&self.head(obs))
    }

    /// log π(a | s) and the entropy per observation from one forward pass (the update
    /// needs both, and the pass is most of their cost).
    pub fn log_prob_and_entropy(&self, obs: &Tensor, actions: &Tensor) -> (Tensor, Tensor) {
        let head = self.head(obs);
        (self.log_prob_of(&head, actions), self.entropy_of(&head))
    }

    fn entropy_of(&self, head: &Tensor) -> Tensor {
        match &self.log_std {
            None => {
                let log_p = head.log_softmax(-1, Kind::Float);
                -(log_p.exp() * &log_p).sum_dim_intlist(-1, false, Kind::Float)
            }
            Some(log_std) => {
                let per_dim =
                    log_std + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln();
                per_dim.sum(Kind::Float) * head.ones_like().select(1, 0)
            }
        }
    }

    /// log π(a | s) from the head's output for s.
    fn log_prob_of(&self, head: &Tensor, actions: &Tensor) -> Tensor {
        match &self.log_std {
            None => categorical_log_prob(head, actions),
            Some(log_std) => gaussian_log_prob(head, log_std, actions),
        }
    }

    /// −log π(a | s) per sample, for behaviour cloning. The Gaussian's log-std is held (no
    /// gradient): fitted to a deterministic expert it would shrink without bound, and a
    /// clone fine-tuned by REINFORCE needs its spread to explore.
    pub fn imitation_nll(&self, obs: &Tensor, actions: &Tensor) -> Tensor {
        let head = self.head(obs);
        match &self.log_std {
            None => -categorical_log_prob(&head, actions),
            Some(log_std) => -gaussian_log_prob(&head, &log_std.detach(), actions),
        }
    }

    /// The Gaussian's log standard deviation per throttle (None: categorical).
    pub fn log_std(&self) -> Option<[f32; 2]> {
        self.log_std.as_ref().map(|t| {
            let v = Vec::<f32>::try_from(t.detach()).expect("a float log-std");
            [v[0], v[1]]
        })
    }

    /// The greedy action (argmax of the logits, or the Gaussian's mean), with the
    /// log-probability the policy gives it.
    pub fn greedy(&self, obs: &Tensor) -> (Tensor, Tensor) {
        tch::no_grad(|| {
            let head = self.head(obs);
            let actions = match self.log_std {
                None => head.argmax(-1, false),
                Some(_) => head.shallow_clone(),
            };
            let log_probs = self.log_prob_of(&head, &actions);
            (actions, log_probs)
        })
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
/// [`VALUE_SCALE`] (returns are in the hundreds; the net learns them in hundreds).
/// Tensor names: `critic.l0.weight` [64, 8] ... `critic.l2.bias` [1].
pub struct Critic {
    net: nn::Sequential,
}

pub const VALUE_SCALE: f64 = 100.0;

impl Critic {
    /// Creates the critic's variables under `vs` (use `vs.root() / "critic"`).
    pub fn new(vs: &nn::Path) -> Self {
        Critic { net: mlp(vs, 1) }
    }

    /// V(s) / VALUE_SCALE per observation, [N].
    pub fn scaled_value(&self, obs: &Tensor) -> Tensor {
        self.net.forward(obs).squeeze_dim(1)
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
        let b = Actor::new(&(vs.root() / "b"), ActorKind::Gaussian).with_bounded_mean(true);
        let c = Actor::new(&(vs.root() / "c"), ActorKind::Categorical).with_bounded_mean(true);
        assert!(b.bounded_mean() && !c.bounded_mean());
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
