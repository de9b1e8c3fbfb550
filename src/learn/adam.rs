//! Adam as libtorch computes it (β1 0.9, β2 0.999, ε 1e-8, no weight decay), written out
//! because tch keeps libtorch's optimizer state out of reach: its moments must go into
//! checkpoints for `--resume` to continue a run rather than restart the optimizer. The
//! gradients may be clipped to a global norm first, as `clip_grad_norm_` does.
use tch::{nn, Tensor};

pub const BETA1: f64 = 0.9;
pub const BETA2: f64 = 0.999;
pub const EPS: f64 = 1e-8;

/// Checkpoint names of a variable's moments.
pub fn moment_names(variable: &str) -> [String; 2] {
    [format!("adam.m.{variable}"), format!("adam.v.{variable}")]
}

struct Slot {
    name: String,
    param: Tensor,
    m: Tensor,
    v: Tensor,
}

pub struct Adam {
    slots: Vec<Slot>,
    /// Steps taken (the bias corrections depend on it).
    pub steps: u64,
    pub learning_rate: f64,
    /// The gradients' joint L2 norm is scaled down to this before each step (None: never).
    pub max_grad_norm: Option<f64>,
}

impl Adam {
    /// Optimises every variable of `vs`, with zero moments.
    pub fn new(vs: &nn::VarStore, learning_rate: f64) -> Self {
        let mut variables: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
        variables.sort_by(|a, b| a.0.cmp(&b.0));
        let slots = variables
            .into_iter()
            .map(|(name, param)| Slot {
                name,
                m: param.zeros_like(),
                v: param.zeros_like(),
                param,
            })
            .collect();
        Adam {
            slots,
            steps: 0,
            learning_rate,
            max_grad_norm: None,
        }
    }

    /// Backpropagates `loss` from zeroed gradients and takes one step.
    pub fn backward_step(&mut self, loss: &Tensor) {
        for s in &mut self.slots {
            s.param.zero_grad();
        }
        loss.backward();
        if let Some(max) = self.max_grad_norm {
            self.clip_grad_norm(max);
        }
        self.steps += 1;
        let t = self.steps as i32;
        let bias1 = 1.0 - BETA1.powi(t);
        let bias2_sqrt = (1.0 - BETA2.powi(t)).sqrt();
        let step_size = self.learning_rate / bias1;
        tch::no_grad(|| {
            for s in &mut self.slots {
                let g = s.param.grad();
                if !g.defined() {
                    continue;
                }
                s.m = &s.m * BETA1 + &g * (1.0 - BETA1);
                s.v = &s.v * BETA2 + g.square() * (1.0 - BETA2);
                let denom = s.v.sqrt() / bias2_sqrt + EPS;
                let _ = s.param.g_sub_(&(&s.m / denom * step_size));
            }
        });
    }

    /// Scales the gradients so that their joint norm is at most `max` (libtorch's
    /// `clip_grad_norm_`: by max / (norm + 1e-6) when that is below 1).
    fn clip_grad_norm(&mut self, max: f64) {
        tch::no_grad(|| {
            let grads: Vec<Tensor> = self
                .slots
                .iter()
                .map(|s| s.param.grad())
                .filter(Tensor::defined)
                .collect();
            let norms: Vec<Tensor> = grads.iter().map(Tensor::norm).collect();
            let total = Tensor::stack(&norms, 0).norm().double_value(&[]);
            let coef = max / (total + 1e-6);
            if coef < 1.0 {
                for mut g in grads {
                    let _ = g.g_mul_scalar_(coef);
                }
            }
        });
    }

    /// The moments, named by [`moment_names`].
    pub fn moments(&self) -> Vec<(String, Tensor)> {
        self.slots
            .iter()
            .flat_map(|s| {
                let [m, v] = moment_names(&s.name);
                [(m, s.m.shallow_clone()), (v, s.v.shallow_clone())]
            })
            .collect()
    }

    /// Takes up saved moments after `steps` steps; `moment` looks one up by name.
    pub fn restore(&mut self, steps: u64, mut moment: impl FnMut(&str) -> Tensor) {
        self.steps = steps;
        for s in &mut self.slots {
            let [m, v] = moment_names(&s.name);
            s.m = moment(&m);
            s.v = moment(&v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::{Module, OptimizerConfig};
    use tch::{Device, Kind};

    fn net(vs: &nn::VarStore) -> impl Module {
        nn::seq()
            .add(nn::linear(vs.root() / "a", 3, 5, Default::default()))
            .add_fn(|x| x.tanh())
            .add(nn::linear(vs.root() / "b", 5, 2, Default::default()))
    }

    fn loss(net: &impl Module, step: i64) -> Tensor {
        let x = Tensor::arange(12, (Kind::Float, Device::Cpu)).view([4, 3]) * 0.1 - step as f64;
        net.forward(&x).square().mean(Kind::Float)
    }

    #[test]
    fn matches_libtorchs_adam() {
        tch::manual_seed(3);
        let ours_vs = nn::VarStore::new(Device::Cpu);
        let ours_net = net(&ours_vs);
        let mut theirs_vs = nn::VarStore::new(Device::Cpu);
        let theirs_net = net(&theirs_vs);
        theirs_vs.copy(&ours_vs).unwrap();
        let mut ours = Adam::new(&ours_vs, 0.01);
        let mut theirs = nn::Adam::default().build(&theirs_vs, 0.01).unwrap();
        for step in 0..20 {
            if step == 10 {
                ours.learning_rate = 0.003;
                theirs.set_lr(0.003);
            }
            ours.backward_step(&loss(&ours_net, step));
            theirs.backward_step(&loss(&theirs_net, step));
        }
        let theirs_vars = theirs_vs.variables();
        for (name, t) in ours_vs.variables() {
            let diff = (&t - &theirs_vars[&name]).abs().max().double_value(&[]);
            assert!(diff < 1e-6, "{name}: {diff}");
        }
    }

    #[test]
    fn clipped_gradients_match_libtorchs_clip_grad_norm() {
        tch::manual_seed(4);
        let ours_vs = nn::VarStore::new(Device::Cpu);
        let ours_net = net(&ours_vs);
        let (mut theirs_vs, mut plain_vs) = (
            nn::VarStore::new(Device::Cpu),
            nn::VarStore::new(Device::Cpu),
        );
        let (theirs_net, plain_net) = (net(&theirs_vs), net(&plain_vs));
        theirs_vs.copy(&ours_vs).unwrap();
        plain_vs.copy(&ours_vs).unwrap();
        let mut ours = Adam::new(&ours_vs, 0.01);
        ours.max_grad_norm = Some(0.05);
        let mut plain = Adam::new(&plain_vs, 0.01);
        let mut theirs = nn::Adam::default().build(&theirs_vs, 0.01).unwrap();
        for step in 0..20 {
            ours.backward_step(&loss(&ours_net, step));
            plain.backward_step(&loss(&plain_net, step));
            theirs.backward_step_clip_norm(&loss(&theirs_net, step), 0.05);
        }
        let (theirs_vars, plain_vars) = (theirs_vs.variables(), plain_vs.variables());
        let mut moved_by_the_clip = 0.0f64;
        for (name, t) in ours_vs.variables() {
            let diff = (&t - &theirs_vars[&name]).abs().max().double_value(&[]);
            assert!(diff < 1e-6, "{name}: {diff}");
            moved_by_the_clip =
                moved_by_the_clip.max((&t - &plain_vars[&name]).abs().max().double_value(&[]));
        }
        assert!(moved_by_the_clip > 1e-4, "the clip never bound");
    }

    #[test]
    fn restored_moments_continue_the_same_trajectory() {
        tch::manual_seed(5);
        let vs = nn::VarStore::new(Device::Cpu);
        let n = net(&vs);
        let mut resumed_vs = nn::VarStore::new(Device::Cpu);
        let resumed_net = net(&resumed_vs);
        let mut adam = Adam::new(&vs, 0.01);
        for step in 0..5 {
            adam.backward_step(&loss(&n, step));
        }
        resumed_vs.copy(&vs).unwrap();
        let saved: std::collections::HashMap<String, Tensor> = adam
            .moments()
            .into_iter()
            .map(|(k, t)| (k, t.copy()))
            .collect();
        let mut resumed = Adam::new(&resumed_vs, 0.01);
        resumed.restore(adam.steps, |name| saved[name].shallow_clone());
        for step in 5..10 {
            adam.backward_step(&loss(&n, step));
            resumed.backward_step(&loss(&resumed_net, step));
        }
        let a = vs.variables();
        for (name, t) in resumed_vs.variables() {
            assert!(t.allclose(&a[&name], 0.0, 0.0, false), "{name}");
        }
    }
}
