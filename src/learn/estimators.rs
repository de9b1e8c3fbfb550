//! What REINFORCE computes from a batch, as plain functions: the reward-to-go, generalised
//! advantage estimates, normalised advantages, PPO's clipped surrogate and the KL estimate
//! the update stops on.
use tch::{Kind, Tensor};

/// Discounted reward-to-go: out[t] = Σ_{t' ≥ t} γ^(t'−t) r[t'] + γ^(T−t) tail, with `tail`
/// what the episode was worth past its last step (0 when it ended; the value of where a
/// time limit cut it off, bootstrapping).
pub fn reward_to_go(rewards: &[f32], gamma: f32, tail: f32) -> Vec<f32> {
    let mut out = vec![0.0; rewards.len()];
    let mut running = tail;
    for t in (0..rewards.len()).rev() {
        running = rewards[t] + gamma * running;
        out[t] = running;
    }
    out
}

/// PPO's clipped surrogate loss, −mean(w · min(r·A, clip(r, 1 − ε, 1 + ε)·A)), with r the
/// ratio of the policy to the one the clip is around and w (1 when None) the weights that
/// take that policy's samples to it: r carries the gradient (inside the clip the step is
/// the weighted loss's), and a step gains nothing by moving r past 1 ± ε in the
/// advantage's direction.
pub fn clipped_surrogate(
    log_ratio: &Tensor,
    weights: Option<&Tensor>,
    adv: &Tensor,
    eps: f64,
) -> Tensor {
    let ratio = log_ratio.exp();
    let clipped = ratio.clamp(1.0 - eps, 1.0 + eps);
    let surrogate = (&ratio * adv).minimum(&(clipped * adv));
    match weights {
        Some(w) => -(w * surrogate).mean(Kind::Float),
        None => -surrogate.mean(Kind::Float),
    }
}

/// Generalised advantage estimates per episode (Schulman et al.): δ_t = r_t + γ V(s_{t+1}) −
/// V(s_t), with V after an episode's last step its `tails` entry (0 when it ended, as in
/// [`reward_to_go`]), and A_t = Σ_k (γλ)^k δ_{t+k}.
pub fn gae_advantages(
    rewards: &[f32],
    values: &[f32],
    lengths: &[usize],
    tails: &[f32],
    gamma: f32,
    lambda: f32,
) -> Vec<f32> {
    let mut out = vec![0.0; rewards.len()];
    let mut end = 0;
    for (&len, &tail) in lengths.iter().zip(tails) {
        let (start, stop) = (end, end + len);
        end = stop;
        let (mut running, mut next_value) = (0.0f32, tail);
        for t in (start..stop).rev() {
            let delta = rewards[t] + gamma * next_value - values[t];
            running = delta + gamma * lambda * running;
            out[t] = running;
            next_value = values[t];
        }
    }
    out
}

/// (ret − mean) / (std + 1e-8), with torch's (unbiased) std as the tutorial uses.
pub fn normalized_advantages(returns: &Tensor) -> Tensor {
    (returns - returns.mean(Kind::Float)) / (returns.std(true) + 1e-8)
}

/// Schulman's estimator of KL(π_ref ‖ π) from log-probabilities of actions: mean of
/// (r − 1) − log r with r = π/π_ref; never negative.
pub fn approx_kl(log_prob_ref: &Tensor, log_prob: &Tensor) -> f64 {
    let log_r = log_prob - log_prob_ref;
    (log_r.exp() - 1.0 - &log_r)
        .mean(Kind::Float)
        .double_value(&[])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_to_go_by_hand() {
        // γ = 0.5: [1, 2, 4] → [1 + 0.5·(2 + 0.5·4), 2 + 0.5·4, 4] = [3, 4, 4].
        assert_eq!(
            reward_to_go(&[1.0, 2.0, 4.0], 0.5, 0.0),
            vec![3.0, 4.0, 4.0]
        );
        assert_eq!(
            reward_to_go(&[1.0, 1.0, 1.0], 1.0, 0.0),
            vec![3.0, 2.0, 1.0]
        );
        assert!(reward_to_go(&[], 0.9, 5.0).is_empty());
        // Cut off by the time limit where the lander was worth 8: 4 + 0.5·8 at the end.
        assert_eq!(
            reward_to_go(&[1.0, 2.0, 4.0], 0.5, 8.0),
            vec![4.0, 6.0, 8.0]
        );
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

    #[test]
    fn gae_by_hand_and_lambda_one_is_the_reward_to_go_minus_v() {
        // Two episodes, [1, 2] and [4], V = [0.5, 1, 2], γ 0.5, λ 0.5:
        // δ = [1 + 0.5·1 − 0.5, 2 − 1] = [1, 1] → A = [1 + 0.25·1, 1] = [1.25, 1]; [4 − 2].
        let (rewards, values, lengths) = ([1.0, 2.0, 4.0], [0.5, 1.0, 2.0], [2, 1]);
        assert_eq!(
            gae_advantages(&rewards, &values, &lengths, &[0.0, 0.0], 0.5, 0.5),
            vec![1.25, 1.0, 2.0]
        );
        // λ = 1: Σ γ^k r minus V(s_t), episode by episode.
        let one = gae_advantages(&rewards, &values, &lengths, &[0.0, 0.0], 0.5, 1.0);
        let mut rtg = reward_to_go(&rewards[..2], 0.5, 0.0);
        rtg.extend(reward_to_go(&rewards[2..], 0.5, 0.0));
        for ((a, r), v) in one.iter().zip(&rtg).zip(values) {
            assert!((a - (r - v)).abs() < 1e-6, "{one:?} vs {rtg:?}");
        }
        // The second episode cut off where V is 6: δ = 4 + 0.5·6 − 2 = 5.
        let cut = gae_advantages(&rewards, &values, &lengths, &[0.0, 6.0], 0.5, 0.5);
        assert_eq!(cut, vec![1.25, 1.0, 5.0]);
    }

    #[test]
    fn the_clipped_surrogate_by_hand() {
        // r = [1, 1.5, 0.5, 1.5], A = [1, 1, −1, −1], ε 0.2: min(r·A, clip(r)·A) =
        // [1, 1.2, −0.8, −1.5]; only the first and last depend on r, with d/d log r = r·A.
        let log_ratio = || {
            Tensor::from_slice(&[1.0f32, 1.5, 0.5, 1.5])
                .log()
                .set_requires_grad(true)
        };
        let adv = Tensor::from_slice(&[1.0f32, 1.0, -1.0, -1.0]);
        let weights = Tensor::from_slice(&[2.0f32, 1.0, 1.0, 0.5]);
        // Weighted: −mean([2, 1.2, −0.8, −0.75]) and the gradients scaled by w.
        for (w, loss_by_hand, grad_by_hand) in [
            (None, 0.025, [-0.25f32, 0.0, 0.0, 0.375]),
            (Some(&weights), -0.4125, [-0.5, 0.0, 0.0, 0.1875]),
        ] {
            let log_ratio = log_ratio();
            let loss = clipped_surrogate(&log_ratio, w, &adv, 0.2);
            assert!((loss.double_value(&[]) - loss_by_hand).abs() < 1e-6);
            loss.backward();
            let grad: Vec<f32> = Vec::try_from(log_ratio.grad()).unwrap();
            for (g, e) in grad.iter().zip(grad_by_hand) {
                assert!((g - e).abs() < 1e-6, "{grad:?}");
            }
        }
    }
}
