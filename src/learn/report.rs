//! How episodes ended, and what a set of them adds up to (a batch's landed fraction, an
//! evaluation's mean return and outcome fractions).
use serde::{Deserialize, Serialize};

use super::episode::Episode;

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

/// One episode of a seeded evaluation, a row of `--episodes-csv`: what to hold beside
/// another simulator's episode of the same seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    pub seed: u64,
    #[serde(rename = "return")]
    pub episode_return: f64,
    pub length: usize,
    pub ending: Ending,
}

impl EpisodeRow {
    pub fn new(seed: u64, f: &Finished) -> Self {
        EpisodeRow {
            seed,
            episode_return: f.episode.total_reward(),
            length: f.episode.len(),
            ending: f.ending,
        }
    }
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
        let mut tally = EvalTally::default();
        done.iter().for_each(|f| tally.add(f));
        tally.report()
    }

    /// The landed fraction's 95% confidence interval (Wilson's score interval for a
    /// binomial proportion): what `episodes` episodes can tell. 10 episodes all landed
    /// say only ≥ 72%; 50 tell a policy landing 90% from one landing 70%.
    pub fn landed_interval(&self) -> (f64, f64) {
        self.landed_bounds(1.959_963_984_540_054)
    }

    /// The landed fraction's Wilson score interval `z` standard errors wide (0: the
    /// fraction itself at both ends).
    pub fn landed_bounds(&self, z: f64) -> (f64, f64) {
        if self.episodes == 0 {
            return (0.0, 1.0);
        }
        let (n, p) = (self.episodes as f64, self.landed);
        let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
        let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
        ((centre - half).max(0.0), (centre + half).min(1.0))
    }

    /// The mean return ± `z` standard errors (the episodes' spread over √episodes).
    pub fn mean_return_bounds(&self, z: f64) -> (f64, f64) {
        let half = z * self.std_return / (self.episodes.max(1) as f64).sqrt();
        (self.mean_return - half, self.mean_return + half)
    }

    /// `mean return 251.3, landed 47 of 50 (94%; 95% interval 84–98%)`.
    pub fn summary(&self) -> String {
        let (low, high) = self.landed_interval();
        format!(
            "mean return {:.1}, landed {} of {} ({:.0}%; 95% interval {:.0}–{:.0}%)",
            self.mean_return,
            (self.landed * self.episodes as f64).round(),
            self.episodes,
            100.0 * self.landed,
            100.0 * low,
            100.0 * high
        )
    }
}

/// What an [`EvalReport`] says of the episodes added so far, without keeping them: a
/// controller that serves for hours keeps a few numbers, not every episode it flew.
#[derive(Clone, Debug, Default)]
pub struct EvalTally {
    episodes: usize,
    /// Welford's running mean and sum of squared deviations of the returns.
    mean: f64,
    m2: f64,
    landed: usize,
    crashed: usize,
    truncated: usize,
    steps: usize,
}

impl EvalTally {
    pub fn add(&mut self, f: &Finished) {
        self.episodes += 1;
        let r = f.episode.total_reward();
        let delta = r - self.mean;
        self.mean += delta / self.episodes as f64;
        self.m2 += delta * (r - self.mean);
        match f.ending {
            Ending::Landed => self.landed += 1,
            Ending::Crashed => self.crashed += 1,
            Ending::Truncated => self.truncated += 1,
        }
        self.steps += f.episode.len();
    }

    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Counts in the episodes of `done` until the tally holds `limit` (None: every one).
    /// Several landers can end an episode in the same round; the ones past the limit are
    /// not counted.
    pub fn add_up_to(&mut self, done: &[Finished], limit: Option<u64>) {
        let room = limit.map_or(usize::MAX, |n| (n as usize).saturating_sub(self.episodes));
        done.iter().take(room).for_each(|f| self.add(f));
    }

    pub fn report(&self) -> EvalReport {
        let n = self.episodes.max(1) as f64;
        EvalReport {
            episodes: self.episodes,
            mean_return: self.mean,
            std_return: (self.m2 / n).sqrt(),
            landed: self.landed as f64 / n,
            crashed: self.crashed as f64 / n,
            truncated: self.truncated as f64 / n,
            mean_length: self.steps as f64 / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::episode::Actions;

    fn finished(rewards: Vec<f32>, ending: Ending) -> Finished {
        let n = rewards.len();
        Finished {
            episode: Episode {
                observations: vec![[0.0; 8]; n],
                actions: Actions::Discrete(vec![0; n]),
                log_probs: vec![0.0; n],
                rewards,
                cut_at: None,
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
        assert_eq!(EvalReport::from_episodes(&[]), EvalReport::default());
    }

    /// Regression: `lander control` and `lander expert --pilot` kept every episode they flew
    /// to report on them (~35 MB a minute with 16 landers); the tally keeps a few numbers and
    /// says the same as the two-pass sums.
    #[test]
    fn the_running_tally_reports_what_the_episodes_say() {
        let endings = [Ending::Landed, Ending::Crashed, Ending::Truncated];
        let done: Vec<Finished> = (0..50)
            .map(|i| finished(vec![(i * 37 % 23) as f32 - 7.5; 1 + i % 5], endings[i % 3]))
            .collect();
        let mut tally = EvalTally::default();
        done.iter().for_each(|f| tally.add(f));
        let r = tally.report();
        let returns: Vec<f64> = done.iter().map(|f| f.episode.total_reward()).collect();
        let mean = returns.iter().sum::<f64>() / 50.0;
        let var = returns.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 50.0;
        assert_eq!(r.episodes, 50);
        assert!((r.mean_return - mean).abs() < 1e-9);
        assert!((r.std_return - var.sqrt()).abs() < 1e-9);
        assert_eq!(r.landed, 17.0 / 50.0);
        assert_eq!(
            r.mean_length,
            done.iter().map(|f| f.episode.len()).sum::<usize>() as f64 / 50.0
        );
    }

    /// Regression: `lander learn --serve-episodes 1` on four landers reported 2 episodes
    /// when two landers ended theirs in the same round (a CI run caught it).
    #[test]
    fn regression_a_tally_with_a_limit_counts_no_episode_past_it() {
        let done = vec![
            finished(vec![1.0], Ending::Landed),
            finished(vec![2.0], Ending::Crashed),
        ];
        let mut tally = EvalTally::default();
        tally.add_up_to(&done, Some(1));
        assert_eq!(tally.report().episodes, 1);
        assert_eq!(tally.report().landed, 1.0);
        tally.add_up_to(&done, Some(1));
        assert_eq!(tally.episodes(), 1, "full: nothing more");
        tally.add_up_to(&done, Some(3));
        assert_eq!(tally.episodes(), 3);
        tally.add_up_to(&done, None);
        assert_eq!(tally.episodes(), 5);
    }

    #[test]
    fn the_landed_interval_by_hand_and_what_ten_episodes_cannot_tell() {
        let at = |episodes, landed| EvalReport {
            episodes,
            landed,
            ..Default::default()
        };
        // Wilson's interval for 45 of 50: 0.786 to 0.957 (by hand from the formula).
        let (low, high) = at(50, 0.9).landed_interval();
        assert!(
            (low - 0.7864).abs() < 1e-3 && (high - 0.9565).abs() < 1e-3,
            "{low} {high}"
        );
        // 10 of 10 cannot tell a 72% lander from a perfect one; 50 of 50 says ≥ 92.9%.
        assert!((at(10, 1.0).landed_interval().0 - 0.7225).abs() < 1e-3);
        assert!((at(50, 1.0).landed_interval().0 - 0.9287).abs() < 1e-3);
        // 50 episodes tell 90% from 70% (each outside the other's interval); 10 do not.
        assert!(at(50, 0.7).landed_interval().1 < 0.9 && at(50, 0.9).landed_interval().0 > 0.7);
        assert!(at(10, 0.9).landed_interval().0 < 0.7);
        assert_eq!(at(0, 0.0).landed_interval(), (0.0, 1.0));
        assert_eq!(
            at(50, 0.94).summary(),
            "mean return 0.0, landed 47 of 50 (94%; 95% interval 84–98%)"
        );
    }
}
