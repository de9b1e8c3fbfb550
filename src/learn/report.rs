//! How episodes ended, and what a set of them adds up to (a batch's landed fraction, an
//! evaluation's mean return and outcome fractions).
use serde::{Deserialize, Serialize};

use super::reinforce::Episode;

/// How an episode ended, as the lander says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Ending {
    /// Came to rest (+100).
    Landed,
    /// Body contact or out of bounds (−100).
    Crashed,
    /// Reached the time limit (a hover ends like this).
    Truncated,
}

/// A whole episode, how it ended, and which lander flew it.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    pub episode: Episode,
    pub ending: Ending,
    pub lander: usize,
}

/// Outcome counts of a set of episodes (greedy or sampled).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    pub episodes: usize,
    pub mean_return: f64,
    pub std_return: f64,
    pub landed: f64,
    pub crashed: f64,
    pub truncated: f64,
    pub mean_length: f64,
}

impl EvalReport {
    pub fn from_episodes(done: &[Finished]) -> Self {
        let n = done.len().max(1) as f64;
        let returns: Vec<f64> = done.iter().map(|f| f.episode.total_reward()).collect();
        let mean = returns.iter().sum::<f64>() / n;
        let fraction = |e: Ending| done.iter().filter(|f| f.ending == e).count() as f64 / n;
        EvalReport {
            episodes: done.len(),
            mean_return: mean,
            std_return: (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt(),
            landed: fraction(Ending::Landed),
            crashed: fraction(Ending::Crashed),
            truncated: fraction(Ending::Truncated),
            mean_length: done.iter().map(|f| f.episode.len() as f64).sum::<f64>() / n,
        }
    }

    /// Whether this evaluation beats `best` (a higher mean return; the first of equals
    /// stays).
    pub fn beats(&self, best: Option<&EvalReport>) -> bool {
        best.is_none_or(|b| self.mean_return > b.mean_return)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::reinforce::Actions;

    fn finished(rewards: Vec<f32>, ending: Ending) -> Finished {
        let n = rewards.len();
        Finished {
            episode: Episode {
                observations: vec![[0.0; 8]; n],
                actions: Actions::Discrete(vec![0; n]),
                log_probs: vec![0.0; n],
                rewards,
            },
            ending,
            lander: 0,
        }
    }

    #[test]
    fn fractions_and_moments_by_hand() {
        let r = EvalReport::from_episodes(&[
            finished(vec![100.0, 100.0], Ending::Landed),
            finished(vec![-50.0, -50.0], Ending::Crashed),
            finished(vec![0.0; 4], Ending::Truncated),
            finished(vec![150.0, 50.0], Ending::Landed),
        ]);
        assert_eq!(r.episodes, 4);
        assert_eq!(r.mean_return, 75.0);
        assert_eq!((r.landed, r.crashed, r.truncated), (0.5, 0.25, 0.25));
        assert_eq!(r.mean_length, 2.5);
        // Returns 200, −100, 0, 200 around 75: squares 15625, 30625, 5625, 15625.
        assert!((r.std_return - (67500.0f64 / 4.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn a_better_mean_return_is_the_new_best_and_ties_keep_the_first() {
        let at = |mean_return| EvalReport {
            mean_return,
            ..Default::default()
        };
        assert!(at(-300.0).beats(None));
        assert!(at(120.0).beats(Some(&at(110.0))));
        assert!(!at(110.0).beats(Some(&at(110.0))));
        assert!(!at(90.0).beats(Some(&at(110.0))));
    }
}
