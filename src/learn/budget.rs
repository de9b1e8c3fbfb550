//! How long a run trains: the tutorial's `total_steps`, then, while the best validated
//! policy is below the landing bar, on a validation period at a time up to `max_steps`,
//! stopping at the first validation that passes.
use super::policy::ActorKind;
use super::report::EvalReport;
use crate::spec::{Choice, FloatSpec, Range};

/// What a served policy must do on its validation episodes: a mean greedy return of at
/// least `min_return` with at least `min_landed` of them landed (Gymnasium calls 200
/// solved; a hovering policy can score near 200 and land nothing), both at the lower end
/// of a one-sided confidence bound `z` standard errors wide (0: as measured).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingBar {
    pub min_return: f64,
    pub min_landed: f64,
    pub z: f64,
}

impl LandingBar {
    /// ≥ 200 and ≥ 90% landed, as measured: the bar every benchmark of the README holds a
    /// policy to on its 100 report episodes.
    pub const DEFAULT: LandingBar = LandingBar {
        min_return: 200.0,
        min_landed: 0.9,
        z: 0.0,
    };

    /// What a confirmation on fresh seeds must show for its policy to count as landing: the
    /// same bar at the lower end of its one-sided 90% confidence bound (z = 1.28). A policy
    /// just at the bar passes another 100 episodes half the time; this margin is what makes
    /// it pass them. On 64 episodes it asks ≥ 61 landed (a policy landing 90% shows that one
    /// time in nine, one landing 97% seven times in eight) and a mean return 1.28 standard
    /// errors above 200 (211 for a spread of 69 between episodes).
    pub const CONFIRMED: LandingBar = LandingBar {
        min_return: 200.0,
        min_landed: 0.9,
        z: 1.281_551_565_544_6,
    };

    pub fn passes(&self, r: &EvalReport) -> bool {
        r.episodes > 0
            && r.mean_return_bounds(self.z).0 >= self.min_return
            && r.landed_bounds(self.z).0 >= self.min_landed
    }

    /// Whether `candidate` is a better policy to serve than `best`: one that passes beats
    /// one that does not, and below a bar with a margin, one that passes the report's bar
    /// as measured beats one that does not either (a confirmation landing 92% beats a
    /// validation landing 80% with a higher mean); then the higher mean return wins; the
    /// first of equals stays.
    pub fn prefers(&self, candidate: &EvalReport, best: Option<&EvalReport>) -> bool {
        let rank = |r: &EvalReport| (self.passes(r), LandingBar::DEFAULT.passes(r), r.mean_return);
        best.is_none_or(|b| rank(candidate) > rank(b))
    }
}

/// What a restarted learning-rate schedule starts at, as a fraction of the run's rate: the
/// discrete lander's default ([`default_restart_rate`]).
pub const RESTART_RATE: FloatSpec = FloatSpec {
    name: "restart_rate",
    description: "With --restart-schedules: the restarted learning rate's start, as a fraction of --lr, never below the rate the run's schedule ended at (default 1 for the discrete lander, 0.25 for the continuous)",
    default: 1.0,
    range: Range::Within(0.0, 1.0),
};

/// [`RESTART_RATE`] by default for `kind`: the spec's for the discrete lander, a quarter
/// for the continuous one, whose policy blew up back at the full rate (a 20× jump from
/// where the schedule ended; seed 8: KL 77.9, a NaN loss) and at half of it (seed 19).
pub fn default_restart_rate(kind: ActorKind) -> f64 {
    match kind {
        ActorKind::Categorical => RESTART_RATE.default,
        ActorKind::Gaussian => 0.25,
    }
}

/// Which policy a run below the bar at `total_steps` goes on training.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoOnFrom {
    /// The last update's, where the run is.
    Last,
    /// The best validated one (its weights and Adam's moments as they were saved): a run
    /// that drifted down from its best does not start the extension from the drift.
    Best,
}

impl Choice for GoOnFrom {
    const ALL: &'static [Self] = &[GoOnFrom::Last, GoOnFrom::Best];

    fn name(self) -> &'static str {
        match self {
            GoOnFrom::Last => "last",
            GoOnFrom::Best => "best",
        }
    }
}

/// [`GoOnFrom`] by default for `kind`. The continuous lander goes on from its best policy:
/// of the 12 in-process seeds that train past 800k, 11 then pass against 10, and over the
/// topics seed 5, its one miss, lands. The discrete lander goes on from its last: from its
/// best (at the full rate or a quarter) it passed no more seeds over the topics, and served
/// policies with a wider spread (docs/benchmarks.md).
pub fn default_go_on_from(kind: ActorKind) -> GoOnFrom {
    match kind {
        ActorKind::Categorical => GoOnFrom::Last,
        ActorKind::Gaussian => GoOnFrom::Best,
    }
}

/// `max_steps` by default: 1.5M for the tutorial's 800k.
pub fn default_max_steps(total_steps: u64) -> u64 {
    total_steps.saturating_mul(15) / 8
}

/// A cap below the budget: it could never be reached without stopping short of the budget.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
#[error("max_steps ({max_steps}) must be at least total_steps ({total_steps})")]
pub struct CapBelowBudget {
    pub total_steps: u64,
    pub max_steps: u64,
}

/// What a run still below the landing bar at `total_steps` does: how far it may go on,
/// with which schedules, and from which policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extension {
    /// The cap (≥ `total_steps`; equal: no extension).
    pub max_steps: u64,
    /// The learning rate's and the entropy bonus's schedules start again over what is left
    /// up to the cap, the rate's from this fraction of its start (None: they stay where
    /// they ended).
    pub restart: Option<f64>,
    /// The policy it goes on from.
    pub go_on_from: GoOnFrom,
}

impl Extension {
    /// On up to `max_steps` at the schedules' end, from the last policy (`total_steps`:
    /// no extension).
    pub fn up_to(max_steps: u64) -> Self {
        Extension {
            max_steps,
            restart: None,
            go_on_from: GoOnFrom::Last,
        }
    }
}

/// The stopping rule of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Steps every run learns from (the figure benchmarks report at exactly this).
    pub total_steps: u64,
    pub bar: LandingBar,
    /// Past `total_steps`, while the best validated policy is below `bar`.
    pub extension: Extension,
}

/// Where an update stands in the learning rate's and the entropy bonus's schedules: `done`
/// of `of` env steps, the rate scaled by `rate_scale` (a restarted schedule's fraction of
/// the run's rate; 1 otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchedulePoint {
    pub done: u64,
    pub of: u64,
    pub rate_scale: f64,
}

impl Budget {
    /// `total_steps`, then on as `extension` says while the best validation is below `bar`;
    /// without a bar (no validations to decide by), exactly `total_steps`.
    pub fn new(
        total_steps: u64,
        extension: Extension,
        bar: Option<LandingBar>,
    ) -> Result<Self, CapBelowBudget> {
        if extension.max_steps < total_steps {
            return Err(CapBelowBudget {
                total_steps,
                max_steps: extension.max_steps,
            });
        }
        Ok(match bar {
            Some(bar) => Budget {
                total_steps,
                bar,
                extension,
            },
            None => Budget::fixed(total_steps),
        })
    }

    /// Where the update after `env_steps` stands in the schedules: the run's own up to
    /// `total_steps`; past it, with `restart`, schedules of their own over the steps left
    /// to the cap, the rate's from that fraction of its start. A run still below the bar at
    /// `total_steps` otherwise goes on at 5% of the rate and without the bonus, and learns
    /// little more.
    pub fn schedule_point(&self, env_steps: u64) -> SchedulePoint {
        let max_steps = self.extension.max_steps;
        match self.extension.restart {
            Some(rate_scale) if env_steps >= self.total_steps && max_steps > self.total_steps => {
                SchedulePoint {
                    done: env_steps - self.total_steps,
                    of: max_steps - self.total_steps,
                    rate_scale,
                }
            }
            _ => SchedulePoint {
                done: env_steps,
                of: self.total_steps,
                rate_scale: 1.0,
            },
        }
    }

    /// Exactly `total_steps`, whatever the validations say.
    pub fn fixed(total_steps: u64) -> Self {
        Budget {
            total_steps,
            bar: LandingBar::DEFAULT,
            extension: Extension::up_to(total_steps),
        }
    }

    /// Whether training goes on after `env_steps`, the best validated policy so far being
    /// `best`: always before `total_steps`, then while `best` is below the bar and the cap
    /// is not reached.
    pub fn goes_on(&self, env_steps: u64, best: Option<&EvalReport>) -> bool {
        env_steps < self.total_steps
            || (env_steps < self.extension.max_steps && !best.is_some_and(|b| self.bar.passes(b)))
    }

    /// What the run's end says of the bar, for the console.
    pub fn verdict(&self, env_steps: u64, landed_at: Option<u64>) -> String {
        let bar = format!(
            "the landing bar (greedy mean ≥ {}, ≥ {:.0}% landed {})",
            self.bar.min_return,
            100.0 * self.bar.min_landed,
            if self.bar.z > 0.0 {
                "in a confirmation on fresh seeds, with its margin"
            } else {
                "on the validation seeds"
            }
        );
        match landed_at {
            Some(at) => format!("{bar} was met at {at} env steps"),
            None if env_steps >= self.extension.max_steps
                && self.extension.max_steps > self.total_steps =>
            {
                format!("{bar} was not met by {env_steps} env steps (--max-steps)")
            }
            None => format!("{bar} was not met in {env_steps} env steps"),
        }
    }

    /// Whether the update that left `env_steps` must be validated whatever the schedule
    /// says: the first one at or past `total_steps` (where a fixed run ends, and where the
    /// rule first looks at the bar) and the one at the cap (the run's last).
    pub fn must_validate(&self, env_steps: u64, validated_past_total: bool) -> bool {
        (env_steps >= self.total_steps && !validated_past_total)
            || env_steps >= self.extension.max_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `total_steps`, on to `max_steps` below the default bar, from the last policy.
    fn extending(total_steps: u64, max_steps: u64, restart: Option<f64>) -> Budget {
        let extension = Extension {
            max_steps,
            restart,
            go_on_from: GoOnFrom::Last,
        };
        Budget::new(total_steps, extension, Some(LandingBar::DEFAULT)).unwrap()
    }

    fn report(mean_return: f64, landed: f64) -> EvalReport {
        EvalReport {
            episodes: 50,
            mean_return,
            landed,
            ..Default::default()
        }
    }

    #[test]
    fn the_bar_needs_both_the_return_and_the_landings() {
        let bar = LandingBar::DEFAULT;
        assert!(bar.passes(&report(200.0, 0.9)));
        assert!(
            !bar.passes(&report(250.0, 0.88)),
            "a hover scores but lands too little"
        );
        assert!(!bar.passes(&report(199.9, 1.0)));
        assert!(
            !bar.passes(&EvalReport::default()),
            "no episodes pass nothing"
        );
    }

    /// The confirmation's bar holds at the lower end of its bound: the margin grows with the
    /// episodes' spread and shrinks with their number.
    #[test]
    fn the_confirmation_bar_holds_at_the_lower_end_of_its_confidence_bound() {
        let bar = LandingBar::CONFIRMED;
        let at = |episodes, landed, mean_return, std_return| EvalReport {
            episodes,
            mean_return,
            std_return,
            landed,
            ..Default::default()
        };
        assert!(bar.passes(&at(64, 61.0 / 64.0, 250.0, 40.0)));
        assert!(
            !bar.passes(&at(64, 60.0 / 64.0, 250.0, 40.0)),
            "60 of 64 is below"
        );
        assert!(bar.passes(&at(32, 1.0, 250.0, 40.0)), "32 of 32 is enough");
        // 200 + 1.28 × 69 / 8 = 211: a mean of 205 with that spread is not enough.
        assert!(!bar.passes(&at(64, 1.0, 205.0, 69.0)));
        assert!(bar.passes(&at(64, 1.0, 212.0, 69.0)));
        assert!(
            bar.passes(&at(64, 1.0, 205.0, 20.0)),
            "consistent landings need less"
        );
        assert!(LandingBar::DEFAULT.passes(&at(64, 60.0 / 64.0, 205.0, 69.0)));
    }

    #[test]
    fn a_passing_policy_is_preferred_then_the_higher_return_and_ties_keep_the_first() {
        let bar = LandingBar::DEFAULT;
        assert!(bar.prefers(&report(-300.0, 0.0), None));
        assert!(bar.prefers(&report(120.0, 0.0), Some(&report(110.0, 0.0))));
        assert!(!bar.prefers(&report(110.0, 0.0), Some(&report(110.0, 0.0))));
        assert!(!bar.prefers(&report(90.0, 0.0), Some(&report(110.0, 0.0))));
        // A validation that decides: 92% landed at 230 beats 86% landed at 260.
        assert!(bar.prefers(&report(230.0, 0.92), Some(&report(260.0, 0.86))));
        assert!(!bar.prefers(&report(260.0, 0.86), Some(&report(230.0, 0.92))));
        assert!(bar.prefers(&report(240.0, 0.92), Some(&report(230.0, 0.96))));
    }

    #[test]
    fn the_rule_stops_at_the_bar_goes_on_below_it_and_never_past_the_cap() {
        let budget = extending(800_000, 1_500_000, None);
        let (below, passing) = (report(180.0, 0.7), report(250.0, 0.95));
        // Before total_steps it always goes on, passing or not.
        assert!(budget.goes_on(600_000, Some(&passing)));
        assert!(budget.goes_on(600_000, None));
        // At total_steps: stops at the bar, goes on below it or with no validation yet.
        assert!(!budget.goes_on(800_000, Some(&passing)));
        assert!(budget.goes_on(800_000, Some(&below)));
        assert!(budget.goes_on(1_100_000, None));
        // Never past the cap.
        assert!(!budget.goes_on(1_500_000, Some(&below)));
        assert!(!budget.goes_on(1_600_000, None));
        // A fixed budget is the tutorial's: exactly total_steps.
        assert!(!Budget::fixed(800_000).goes_on(800_000, Some(&below)));
        // Without validations there is nothing to decide by: exactly total_steps.
        assert_eq!(
            Budget::new(800_000, extending(800_000, 1_500_000, None).extension, None),
            Ok(Budget::fixed(800_000))
        );
        assert_eq!(
            Budget::new(
                800_000,
                Extension::up_to(700_000),
                Some(LandingBar::DEFAULT)
            ),
            Err(CapBelowBudget {
                total_steps: 800_000,
                max_steps: 700_000
            })
        );
        assert_eq!(default_max_steps(800_000), 1_500_000);
    }

    /// Past the budget, a run below the bar learns again at the rate's start, or a fraction
    /// of it (it went on at 5% of it and without the entropy bonus).
    #[test]
    fn past_the_budget_the_schedules_start_again_over_what_is_left() {
        let point = |done, of, rate_scale| SchedulePoint {
            done,
            of,
            rate_scale,
        };
        let budget = extending(800_000, 1_500_000, None);
        assert_eq!(budget.schedule_point(900_000), point(900_000, 800_000, 1.0));
        let restarting = extending(800_000, 1_500_000, Some(0.25));
        assert_eq!(
            restarting.schedule_point(400_000),
            point(400_000, 800_000, 1.0)
        );
        assert_eq!(restarting.schedule_point(800_000), point(0, 700_000, 0.25));
        assert_eq!(
            restarting.schedule_point(1_150_000),
            point(350_000, 700_000, 0.25)
        );
        let fixed = extending(800_000, 800_000, Some(1.0));
        assert_eq!(
            fixed.schedule_point(800_000),
            point(800_000, 800_000, 1.0),
            "no extension"
        );
    }

    #[test]
    fn the_first_update_past_total_steps_and_the_one_at_the_cap_are_validated() {
        let budget = extending(100, 200, None);
        assert!(!budget.must_validate(90, false));
        assert!(budget.must_validate(104, false));
        assert!(
            !budget.must_validate(150, true),
            "the schedule decides in between"
        );
        assert!(budget.must_validate(203, true));
        assert!(Budget::fixed(100).must_validate(100, false));
    }

    #[test]
    fn the_verdict_says_when_the_bar_was_met_or_that_it_was_not() {
        let budget = extending(100, 200, None);
        assert!(budget
            .verdict(120, Some(110))
            .ends_with("was met at 110 env steps"));
        assert!(budget
            .verdict(204, None)
            .ends_with("was not met by 204 env steps (--max-steps)"));
        assert!(Budget::fixed(100)
            .verdict(104, None)
            .ends_with("was not met in 104 env steps"));
    }
}
