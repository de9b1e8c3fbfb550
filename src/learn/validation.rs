//! The greedy validations of a training run: how often, on which seeds, and when a pass
//! must be confirmed on more seeds before it counts.
//!
//! A run validates dozens of policies and keeps the best: on 32 episodes a policy landing
//! 85% shows ≥ 29 of 32 landed a quarter of the time, so the best of many is often one the
//! seeds flattered (the winner's curse). A validation that would pass the bar and be the
//! best so far is therefore flown again on seeds of its own, and judged on all its episodes.
use super::budget::LandingBar;
use super::checkpoint::Progress;
use super::report::EvalReport;

/// The greedy evaluations made during training.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSchedule {
    /// Updates between evaluations (0: none; the run's last update is always evaluated
    /// otherwise).
    pub every: u64,
    /// One episode per seed.
    pub seeds: Vec<u64>,
    /// Where a passing validation is flown again (one episode per seed; empty: it counts as
    /// it is).
    pub confirm: Vec<u64>,
}

impl EvalSchedule {
    pub fn off() -> Self {
        EvalSchedule {
            every: 0,
            seeds: Vec::new(),
            confirm: Vec::new(),
        }
    }

    /// `episodes` validation seeds from `first` on, and the `confirm` seeds after them.
    pub fn new(every: u64, first: u64, episodes: u64, confirm: u64) -> Self {
        let confirm_from = first + episodes;
        EvalSchedule {
            every,
            seeds: (first..confirm_from).collect(),
            confirm: (confirm_from..confirm_from + confirm).collect(),
        }
    }

    /// Whether the update that left `progress` is evaluated (`last`: the run's last one, or
    /// one the budget needs a verdict on).
    pub fn due(&self, progress: &Progress, last: bool) -> bool {
        self.every > 0
            && !self.seeds.is_empty()
            && (last || progress.updates.is_multiple_of(self.every))
    }

    /// Whether the validation `report` is flown again on the confirmation seeds before it
    /// is judged: when it passes `bar` and would be preferred to `best`, the only case where
    /// its luck would decide what is served (or when the run stops).
    pub fn must_confirm(
        &self,
        bar: &LandingBar,
        report: &EvalReport,
        best: Option<&EvalReport>,
    ) -> bool {
        !self.confirm.is_empty() && bar.passes(report) && bar.prefers(report, best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluations_fall_every_k_updates_and_on_the_last() {
        let at = |updates| Progress {
            updates,
            ..Default::default()
        };
        let s = EvalSchedule::new(5, 20_000, 3, 0);
        assert_eq!(s.seeds, vec![20_000, 20_001, 20_002]);
        assert!(!s.due(&at(4), false));
        assert!(s.due(&at(5), false));
        assert!(s.due(&at(7), true));
        assert!(!EvalSchedule::off().due(&at(5), true));
    }

    #[test]
    fn the_confirmation_seeds_follow_the_validation_seeds() {
        let s = EvalSchedule::new(5, 20_000, 3, 2);
        assert_eq!(s.seeds, vec![20_000, 20_001, 20_002]);
        assert_eq!(s.confirm, vec![20_003, 20_004]);
    }

    /// Only a validation whose luck would change what is served is flown again.
    #[test]
    fn only_a_pass_that_would_be_the_best_is_confirmed() {
        let report = |mean_return, landed| EvalReport {
            episodes: 32,
            mean_return,
            landed,
            ..Default::default()
        };
        let bar = LandingBar::DEFAULT;
        let s = EvalSchedule::new(5, 20_000, 32, 32);
        let (passing, better, failing) =
            (report(230.0, 0.95), report(260.0, 1.0), report(250.0, 0.8));
        assert!(s.must_confirm(&bar, &passing, None));
        assert!(
            s.must_confirm(&bar, &passing, Some(&failing)),
            "a pass beats a fail"
        );
        assert!(
            !s.must_confirm(&bar, &failing, None),
            "below the bar: judged as it is"
        );
        assert!(
            !s.must_confirm(&bar, &passing, Some(&better)),
            "not the best: never served"
        );
        assert!(s.must_confirm(&bar, &better, Some(&passing)));
        let unconfirmed = EvalSchedule::new(5, 20_000, 32, 0);
        assert!(!unconfirmed.must_confirm(&bar, &passing, None));
    }
}
