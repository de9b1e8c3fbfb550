//! Policy networks on tch: the categorical actor for discrete thrust.
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

pub const OBS_DIM: i64 = 8;
pub const HIDDEN: i64 = 64;

/// obs → 64 → 64 → n_actions with tanh, giving the logits of a categorical distribution.
pub struct CategoricalActor {
    net: nn::Sequential,
}

impl CategoricalActor {
    pub fn new(vs: &nn::Path, n_actions: i64) -> Self {
        let net = nn::seq()
            .add(nn::linear(vs / "l0", OBS_DIM, HIDDEN, Default::default()))
            .add_fn(|x| x.tanh())
            .add(nn::linear(vs / "l1", HIDDEN, HIDDEN, Default::default()))
            .add_fn(|x| x.tanh())
            .add(nn::linear(vs / "l2", HIDDEN, n_actions, Default::default()));
        CategoricalActor { net }
    }

    pub fn logits(&self, obs: &Tensor) -> Tensor {
        self.net.forward(obs)
    }

    /// The most likely action for one observation.
    pub fn greedy(&self, obs: &[f32; 8]) -> i64 {
        let x = Tensor::from_slice(obs)
            .to_kind(Kind::Float)
            .to_device(Device::Cpu);
        tch::no_grad(|| self.logits(&x).argmax(-1, false).int64_value(&[]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actor_runs_on_libtorch() {
        let vs = nn::VarStore::new(Device::Cpu);
        let actor = CategoricalActor::new(&vs.root(), 4);
        let batch = Tensor::zeros([5, OBS_DIM], (Kind::Float, Device::Cpu));
        assert_eq!(actor.logits(&batch).size(), vec![5, 4]);
        let a = actor.greedy(&[0.1; 8]);
        assert!((0..4).contains(&a));
    }
}
