//! The greedy validations of a training run: how often, on which seeds, and how a pass is
//! confirmed before it counts.
//!
//! A run validates dozens of policies on the same seeds and keeps the best, so the best is
//! often one those seeds flatter (the winner's curse): seed 25 of the continuous lander's
//! in-process runs served a policy that landed 63 of 64 validation episodes and 90% of 300
//! others. A validation that passes the report's bar and would be the best so far is
//! therefore flown again on fresh seeds, seeds no validation of the run has flown, and that
//! confirmation is the policy's evaluation from then on: it counts as landing (the run
//! stops, it is served first) only if the confirmation meets [`LandingBar::CONFIRMED`].
use super::budget::LandingBar;
use super::checkpoint::Progress;
use super::landers::Landers;
use super::policy::Actor;
use super::report::EvalReport;

/// The greedy evaluations made during training.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSchedule {
    /// Updates between evaluations (0: none; the run's last update is always evaluated
    /// otherwise).
    pub every: u64,
    /// One episode per seed.
    pub seeds: Vec<u64>,
    /// Episodes of a confirmation (0: a validation counts as it is, against the report's
    /// bar).
    pub confirm_episodes: u64,
    /// The confirmations' seeds: after update u, `confirm_episodes` of them from
    /// `confirm_from + u × confirm_episodes` on, so that no two confirmations share one.
    pub confirm_from: u64,
}

impl EvalSchedule {
    pub fn off() -> Self {
        EvalSchedule {
            every: 0,
            seeds: Vec::new(),
            confirm_episodes: 0,
            confirm_from: 0,
        }
    }

    /// `episodes` validation seeds from `first` on; confirmations of `confirm_episodes`
    /// from `first + 10000` on (past every validation seed of a run of fewer than 10000).
    pub fn new(every: u64, first: u64, episodes: u64, confirm_episodes: u64) -> Self {
        EvalSchedule {
            every,
            seeds: (first..first + episodes).collect(),
            confirm_episodes,
            confirm_from: first + 10_000,
        }
    }

    /// Whether the update that left `progress` is evaluated (`last`: the run's last one, or
    /// one the budget needs a verdict on).
    pub fn due(&self, progress: &Progress, last: bool) -> bool {
        self.every > 0
            && !self.seeds.is_empty()
            && (last || progress.updates.is_multiple_of(self.every))
    }

    /// The bar a run's evaluations are judged by (None: no validation, nothing to judge):
    /// the confirmation's when validations are confirmed, the report's when not.
    pub fn bar(&self) -> Option<LandingBar> {
        (self.every > 0).then_some(if self.confirm_episodes > 0 {
            LandingBar::CONFIRMED
        } else {
            LandingBar::DEFAULT
        })
    }

    /// The seeds of the confirmation after update `updates`.
    pub fn confirm_seeds(&self, updates: u64) -> Vec<u64> {
        let first = self.confirm_from + updates * self.confirm_episodes;
        (first..first + self.confirm_episodes).collect()
    }

    /// The greedy evaluation of `actor` on the validation seeds after update `updates`,
    /// or, when that would pass and be the best so far, its confirmation on fresh seeds
    /// instead.
    pub async fn validate<L: Landers>(
        &self,
        landers: &mut L,
        actor: &Actor,
        updates: u64,
        best: Option<&EvalReport>,
    ) -> Result<EvalReport, L::Error> {
        let report = EvalReport::from_episodes(&landers.evaluate(actor, &self.seeds).await?);
        if !self.must_confirm(&report, best) {
            return Ok(report);
        }
        let confirmation = landers
            .evaluate(actor, &self.confirm_seeds(updates))
            .await?;
        Ok(EvalReport::from_episodes(&confirmation))
    }

    /// Whether the validation `report` is confirmed before it is judged: when it passes the
    /// report's bar and would be the best so far were it confirmed (`best` does not land by
    /// the confirmation's bar, or has a lower mean return).
    pub fn must_confirm(&self, report: &EvalReport, best: Option<&EvalReport>) -> bool {
        self.confirm_episodes > 0
            && LandingBar::DEFAULT.passes(report)
            && best.is_none_or(|b| {
                !LandingBar::CONFIRMED.passes(b) || report.mean_return > b.mean_return
            })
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

    /// Every confirmation flies seeds of its own, past the validation seeds.
    #[test]
    fn no_two_confirmations_share_a_seed() {
        let s = EvalSchedule::new(5, 20_000, 32, 4);
        assert_eq!(s.confirm_seeds(0), vec![30_000, 30_001, 30_002, 30_003]);
        assert_eq!(s.confirm_seeds(10), vec![30_040, 30_041, 30_042, 30_043]);
        assert_eq!(s.confirm_seeds(11)[0], 30_044);
    }

    #[test]
    fn confirmed_validations_are_judged_by_the_confirmation_bar() {
        assert_eq!(
            EvalSchedule::new(5, 20_000, 32, 64).bar(),
            Some(LandingBar::CONFIRMED)
        );
        assert_eq!(
            EvalSchedule::new(5, 20_000, 32, 0).bar(),
            Some(LandingBar::DEFAULT)
        );
        assert_eq!(EvalSchedule::off().bar(), None);
    }

    /// Only a validation that could change what is served is confirmed.
    #[test]
    fn only_a_pass_that_would_be_the_best_is_confirmed() {
        let report = |mean_return, landed| EvalReport {
            episodes: 32,
            mean_return,
            landed,
            ..Default::default()
        };
        let s = EvalSchedule::new(5, 20_000, 32, 64);
        let passing = report(230.0, 0.91);
        let (landing, below_it, failing) =
            (report(260.0, 1.0), report(260.0, 0.92), report(250.0, 0.8));
        assert!(s.must_confirm(&passing, None));
        assert!(
            s.must_confirm(&passing, Some(&failing)),
            "a pass beats a fail"
        );
        assert!(
            s.must_confirm(&passing, Some(&below_it)),
            "a best below the confirmation's bar lands no better"
        );
        assert!(
            !s.must_confirm(&failing, None),
            "below the bar: judged as it is"
        );
        assert!(!s.must_confirm(&passing, Some(&landing)), "never served");
        assert!(s.must_confirm(&report(270.0, 0.95), Some(&landing)));
        let unconfirmed = EvalSchedule::new(5, 20_000, 32, 0);
        assert!(!unconfirmed.must_confirm(&passing, None));
    }
}
