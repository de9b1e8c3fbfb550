//! A warm start: a fresh run's actor copied from another policy's (a clone, a DAgger
//! policy, any checkpoint), with a fresh critic and optimizer.
use super::policy::ActorKind;
use super::reinforce::Reinforce;

/// Why a policy cannot start a run: its actor has other tensors than the run's.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum WarmStartError {
    #[error("its actor is {theirs:?}, this run's is {ours:?}")]
    Kind { theirs: ActorKind, ours: ActorKind },
    #[error(
        "its actor's log-std is {}, but --state-dependent-std is {ours_per_state}",
        if *ours_per_state { "one per throttle" } else { "per state" }
    )]
    LogStd { ours_per_state: bool },
}

impl Reinforce {
    /// Copies `other`'s actor weights into this learner's actor (a warm start: the critic
    /// and the optimizer stay fresh), its sampling spread widened by `temperature`: the
    /// categorical logits divided by it, the Gaussian's standard deviation multiplied by
    /// it; the greedy actions stay the same. A clone fitted to a deterministic expert
    /// samples nearly its greedy actions, and REINFORCE learns little from those.
    pub fn init_actor_from(
        &mut self,
        other: &Reinforce,
        temperature: f64,
    ) -> Result<(), WarmStartError> {
        let (theirs, ours) = (other.actor.kind, self.actor.kind);
        if theirs != ours {
            return Err(WarmStartError::Kind { theirs, ours });
        }
        let ours_per_state = self.actor.gaussian_head().state_std;
        if ours == ActorKind::Gaussian && other.actor.gaussian_head().state_std != ours_per_state {
            return Err(WarmStartError::LogStd { ours_per_state });
        }
        let source = other.vs.variables();
        let mut mine = self.vs.variables();
        for (name, value) in source.iter().filter(|(n, _)| n.starts_with("actor.")) {
            let var = mine
                .get_mut(name)
                .expect("the same actor kind and log-std have the same tensors");
            // The tensor names are policy.rs's: l2 is the logits' layer.
            let value = match (self.actor.kind, name.as_str()) {
                (ActorKind::Categorical, "actor.l2.weight" | "actor.l2.bias") => {
                    value / temperature
                }
                (ActorKind::Gaussian, "actor.log_std") => value + temperature.ln(),
                // A per-state log-std: the bias of its two outputs.
                (ActorKind::Gaussian, "actor.l2.bias") if self.actor.gaussian_head().state_std => {
                    let value = value.copy();
                    let _ = value.narrow(0, 2, 2).g_add_scalar_(temperature.ln());
                    value
                }
                _ => value.shallow_clone(),
            };
            tch::no_grad(|| var.copy_(&value));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::config::ReinforceConfig;
    use tch::{Kind, Tensor};

    /// `lander learn --init-from --init-temperature`: a wider spread around the same greedy
    /// actions.
    #[test]
    fn a_warm_start_at_a_temperature_widens_the_spread_and_keeps_the_greedy_actions() {
        let obs = Tensor::from_slice(&[
            0.1f32, 0.5, -0.2, 0.0, 0.3, 0.0, 0.0, 1.0, 0.0, -0.4, 0.2, 0.1, -0.3, 0.2, 1.0, 0.0,
        ])
        .view([2, 8]);
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let source = Reinforce::new(kind, ReinforceConfig::default(), 1);
            let mut target = Reinforce::new(kind, ReinforceConfig::default(), 2);
            target.init_actor_from(&source, 4.0).unwrap();
            let close = |a: &Tensor, b: &Tensor| (a - b).abs().max().double_value(&[]) < 1e-6;
            let ((ours, _), (theirs, _)) = (target.actor.greedy(&obs), source.actor.greedy(&obs));
            assert_eq!(ours, theirs, "{kind:?}: the greedy actions");
            match kind {
                ActorKind::Categorical => assert!(close(
                    &target.actor.head(&obs),
                    &(source.actor.head(&obs) / 4.0)
                )),
                ActorKind::Gaussian => {
                    let (t, s) = (
                        target.actor.log_std().unwrap(),
                        source.actor.log_std().unwrap(),
                    );
                    for k in 0..2 {
                        assert!((t[k] - s[k] - 4f32.ln()).abs() < 1e-6, "{t:?} {s:?}");
                    }
                }
            }
            let entropy = |l: &Reinforce| l.actor.entropy(&obs).mean(Kind::Float).double_value(&[]);
            assert!(entropy(&target) > entropy(&source), "{kind:?}");
        }
        // A per-state log-std: each state's σ times the temperature (entropy + 2 ln T).
        let per_state = ReinforceConfig {
            state_dependent_std: true,
            ..ReinforceConfig::default()
        };
        let source = Reinforce::new(ActorKind::Gaussian, per_state.clone(), 1);
        let mut target = Reinforce::new(ActorKind::Gaussian, per_state, 2);
        target.init_actor_from(&source, 4.0).unwrap();
        let gain = target.actor.entropy(&obs) - source.actor.entropy(&obs);
        assert!((gain - 2.0 * 4f64.ln()).abs().max().double_value(&[]) < 1e-5);
        assert_eq!(target.actor.greedy(&obs).0, source.actor.greedy(&obs).0);
    }

    /// `lander learn --init-from`: the clone's actor, a fresh critic.
    #[test]
    fn init_from_copies_the_actor_and_nothing_else() {
        let obs = Tensor::from_slice(&[0.1f32, 0.5, -0.2, 0.0, 0.3, 0.0, 0.0, 1.0]).view([1, 8]);
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let source = Reinforce::new(kind, ReinforceConfig::default(), 1);
            let mut target = Reinforce::new(kind, ReinforceConfig::default(), 2);
            let critic_before = target.critic.as_ref().unwrap().scaled_value(
                &obs,
                &Tensor::zeros([1], (tch::Kind::Float, tch::Device::Cpu)),
            );
            target.init_actor_from(&source, 1.0).unwrap();
            let same = |a: &Tensor, b: &Tensor| (a - b).abs().max().double_value(&[]) == 0.0;
            assert!(same(&target.actor.head(&obs), &source.actor.head(&obs)));
            assert!(same(
                &target.actor.entropy(&obs),
                &source.actor.entropy(&obs)
            ));
            let critic_after = target.critic.as_ref().unwrap().scaled_value(
                &obs,
                &Tensor::zeros([1], (tch::Kind::Float, tch::Device::Cpu)),
            );
            assert!(same(&critic_before, &critic_after));
        }
    }

    /// A warm start from an actor of other tensors is an error, not a panic (it was
    /// checked only by `lander learn`, and panicked for other callers).
    #[test]
    fn regression_a_warm_start_from_an_actor_of_other_tensors_is_an_error() {
        let config = |state_dependent_std| ReinforceConfig {
            state_dependent_std,
            ..ReinforceConfig::default()
        };
        let discrete = Reinforce::new(ActorKind::Categorical, config(false), 1);
        let per_state = Reinforce::new(ActorKind::Gaussian, config(true), 1);
        let mut one_log_std = Reinforce::new(ActorKind::Gaussian, config(false), 2);
        assert_eq!(
            one_log_std.init_actor_from(&discrete, 1.0),
            Err(WarmStartError::Kind {
                theirs: ActorKind::Categorical,
                ours: ActorKind::Gaussian
            })
        );
        let err = one_log_std.init_actor_from(&per_state, 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "its actor's log-std is per state, but --state-dependent-std is false"
        );
    }
}
