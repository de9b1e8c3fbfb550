//! A batch of whole episodes stacked into tensors for an update: the observations, the
//! actions, the acting policy's log-probabilities and the discounted returns, each episode
//! worth, past its last step, what [`tails`] says (0, or the learned value of where the
//! time limit cut it off).
use tch::Tensor;

use super::episode::{Actions, Episode};
use super::estimators::reward_to_go;
use super::policy::{ActorKind, Critic, OBS_DIM, VALUE_SCALE};

#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("a batch needs at least one non-empty episode")]
    EmptyBatch,
    #[error(
        "episode {index} has {obs} observations, {actions} actions, {log_probs} log-probs and {rewards} rewards"
    )]
    RaggedEpisode {
        index: usize,
        obs: usize,
        actions: usize,
        log_probs: usize,
        rewards: usize,
    },
    #[error("episode {0} has {1} actions, but the actor is {2:?}")]
    WrongActions(usize, &'static str, ActorKind),
}

/// A set of episodes as tensors.
pub struct Samples {
    pub obs: Tensor,
    /// How many steps into its episode each observation was, [N] floats.
    pub elapsed: Tensor,
    pub actions: Tensor,
    pub returns: Tensor,
    /// log π_b(a|s) of the policy that acted.
    pub behaviour: Tensor,
    /// Each step's reward, episode after episode.
    pub rewards: Vec<f32>,
    /// Each episode's length, in order.
    pub lengths: Vec<usize>,
    /// What each episode was worth past its last step ([`tails`]).
    pub tails: Vec<f32>,
}

/// Checks `episodes` and stacks them, the returns discounted by `gamma`, episode i worth
/// `tails[i]` past its last step.
pub fn stack(
    episodes: &[&Episode],
    kind: ActorKind,
    gamma: f32,
    tails: Vec<f32>,
) -> Result<Samples, BatchError> {
    let mut obs = Vec::new();
    let mut elapsed = Vec::new();
    let mut returns = Vec::new();
    let mut discrete = Vec::new();
    let mut continuous = Vec::new();
    let mut behaviour = Vec::new();
    let mut rewards = Vec::new();
    let mut lengths = Vec::new();
    for (index, (ep, &tail)) in episodes.iter().zip(&tails).enumerate() {
        if ep.observations.len() != ep.len()
            || ep.actions.len() != ep.len()
            || ep.log_probs.len() != ep.len()
        {
            return Err(BatchError::RaggedEpisode {
                index,
                obs: ep.observations.len(),
                actions: ep.actions.len(),
                log_probs: ep.log_probs.len(),
                rewards: ep.len(),
            });
        }
        behaviour.extend_from_slice(&ep.log_probs);
        match (&ep.actions, kind) {
            (Actions::Discrete(a), ActorKind::Categorical) => discrete.extend_from_slice(a),
            (Actions::Continuous(a), ActorKind::Gaussian) => {
                continuous.extend(a.iter().flatten().copied())
            }
            (Actions::Discrete(_), kind) => {
                return Err(BatchError::WrongActions(index, "discrete", kind))
            }
            (Actions::Continuous(_), kind) => {
                return Err(BatchError::WrongActions(index, "continuous", kind))
            }
        }
        obs.extend(ep.observations.iter().flatten().copied());
        elapsed.extend((0..ep.len()).map(|t| t as f32));
        returns.extend(reward_to_go(&ep.rewards, gamma, tail));
        rewards.extend_from_slice(&ep.rewards);
        lengths.push(ep.len());
    }
    let steps = returns.len() as i64;
    if steps == 0 {
        return Err(BatchError::EmptyBatch);
    }
    Ok(Samples {
        obs: Tensor::from_slice(&obs).view([steps, OBS_DIM]),
        elapsed: Tensor::from_slice(&elapsed),
        actions: match kind {
            ActorKind::Categorical => Tensor::from_slice(&discrete),
            ActorKind::Gaussian => Tensor::from_slice(&continuous).view([steps, 2]),
        },
        returns: Tensor::from_slice(&returns),
        behaviour: Tensor::from_slice(&behaviour),
        rewards,
        lengths,
        tails,
    })
}

/// What each episode was worth past its last step: with a `critic` (a learner that
/// bootstraps truncated episodes), its value of where the time limit cut the episode off
/// (one forward pass for all); else, and for episodes that ended, 0.
pub fn tails(episodes: &[&Episode], critic: Option<&Critic>) -> Vec<f32> {
    let mut tails = vec![0.0; episodes.len()];
    let Some(critic) = critic else {
        return tails;
    };
    let cut: Vec<(usize, [f32; 8])> = episodes
        .iter()
        .enumerate()
        .filter_map(|(i, ep)| ep.cut_at.map(|o| (i, o)))
        .collect();
    if cut.is_empty() {
        return tails;
    }
    let obs: Vec<f32> = cut.iter().flat_map(|(_, o)| *o).collect();
    let obs = Tensor::from_slice(&obs).view([cut.len() as i64, OBS_DIM]);
    let elapsed: Vec<f32> = cut.iter().map(|(i, _)| episodes[*i].len() as f32).collect();
    let elapsed = Tensor::from_slice(&elapsed);
    let values = tch::no_grad(|| critic.scaled_value(&obs, &elapsed) * VALUE_SCALE);
    let values = Vec::<f32>::try_from(values.flatten(0, -1)).expect("float values");
    for ((i, _), v) in cut.iter().zip(values) {
        tails[*i] = v;
    }
    tails
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_steps() -> Episode {
        Episode {
            observations: vec![[0.1; 8], [0.2; 8]],
            actions: Actions::Discrete(vec![0, 2]),
            log_probs: vec![-1.0; 2],
            rewards: vec![1.0, 2.0],
            cut_at: None,
        }
    }

    /// A truncated episode's returns carry the critic's value of where the time limit cut it
    /// off, discounted; an episode that ended, or a learner that does not bootstrap, gets
    /// nothing past its last step.
    #[test]
    fn truncated_episodes_are_bootstrapped_with_the_value_where_they_were_cut() {
        let mut cut = two_steps();
        cut.cut_at = Some([0.3; 8]);
        let ended = two_steps();
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let critic = Critic::new(&(vs.root() / "critic"), false);
        let obs = Tensor::from_slice(&[0.3f32; 8]).view([1, OBS_DIM]);
        let v = (critic.scaled_value(&obs, &Tensor::from_slice(&[2.0f32])) * VALUE_SCALE)
            .double_value(&[0]) as f32;
        let returns = |bootstrapping: bool| {
            let episodes = [&cut, &ended];
            let on = bootstrapping.then_some(&critic);
            let tails = tails(&episodes, on);
            let s = stack(&episodes, ActorKind::Categorical, 0.99, tails).unwrap();
            let elapsed = Vec::<f32>::try_from(s.elapsed).unwrap();
            assert_eq!(elapsed, vec![0.0, 1.0, 0.0, 1.0], "steps into each episode");
            (Vec::<f32>::try_from(s.returns).unwrap(), s.tails, v)
        };
        let (plain, tails, _) = returns(false);
        assert_eq!(plain, vec![1.0 + 0.99 * 2.0, 2.0, 1.0 + 0.99 * 2.0, 2.0]);
        assert_eq!(tails, vec![0.0, 0.0]);
        let (boot, tails, v) = returns(true);
        assert!(
            v.abs() > 1e-3,
            "an untrained critic still values the state: {v}"
        );
        assert_eq!(tails, vec![v, 0.0]);
        let expected = [
            1.0 + 0.99 * (2.0 + 0.99 * v),
            2.0 + 0.99 * v,
            1.0 + 0.99 * 2.0,
            2.0,
        ];
        for (b, e) in boot.iter().zip(expected) {
            assert!((b - e).abs() < 1e-4, "{boot:?} vs {expected:?}");
        }
    }
}
