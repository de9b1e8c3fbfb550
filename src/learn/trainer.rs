//! A training run: collect → update → log → checkpoint, with a greedy evaluation on fixed
//! validation seeds every few updates and the best greedy policy kept as its own checkpoint.
//! By default each update runs on a thread of its own while the landers collect the next
//! batch with the policy from before it (`RunOptions::overlap`).
//! Where the episodes come from (landers over ROS topics, or in-process ones) and where the
//! records go are the caller's: [`Landers`] (in `landers.rs`) and [`TrainingLog`] (in `update_record.rs`).
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::actor_copy::ActorCopy;
use super::budget::Budget;
use super::checkpoint::{self, CheckpointError, Progress};
use super::episode::Episode;
use super::landers::Landers;
use super::policy::Actor;
use super::reinforce::{LearnError, Reinforce, UpdateStats};
use super::report::{EvalReport, Finished};
use super::update_record::{TrainingLog, UpdateRecord};
use super::validation::EvalSchedule;

#[derive(Clone, Debug)]
pub struct RunOptions {
    /// How long it trains: `total_steps`, then on while the best validation is below the
    /// landing bar, up to the cap.
    pub budget: Budget,
    pub seed: i64,
    /// Checkpoint path of the latest policy; the best greedy one goes to [`best_path`].
    pub policy: PathBuf,
    pub checkpoint_every: u64,
    pub eval: EvalSchedule,
    /// The best evaluation of the run so far (a resumed run's, from its best checkpoint):
    /// by the budget's bar ([`super::budget::LandingBar::prefers`]).
    pub best: Option<EvalReport>,
    /// Fly the next batch while each update runs on a thread of its own, so that the
    /// landers do not wait for it: every batch after the first is then flown by the policy
    /// one update old, which the importance weights correct for.
    pub overlap: bool,
}

/// Where the best greedy policy of a run at `policy` is kept: `NAME-best`.
pub fn best_path(policy: &Path) -> PathBuf {
    checkpoint::with_suffix(policy, "best")
}

/// Where a run that goes past `total_steps` keeps the best greedy policy as it stood there,
/// `NAME-best-at-budget`: what a run of exactly `total_steps` would serve.
pub fn best_at_budget_path(policy: &Path) -> PathBuf {
    checkpoint::with_suffix(policy, "best-at-budget")
}

#[derive(Debug, thiserror::Error)]
pub enum TrainError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Landers(E),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// How a run ended.
pub struct RunResult {
    /// The learner as the run left it.
    pub learner: Reinforce,
    /// The best greedy evaluation, saved at [`best_path`] (None when no evaluation ran).
    pub best: Option<EvalReport>,
    /// The env steps at which the best validated policy first met the landing bar (None:
    /// it never did, or the run resumed past it).
    pub landed_at: Option<u64>,
    /// `stop` completed before `total_steps`: the last update's policy is checkpointed.
    pub stopped: bool,
}

/// Trains `learner` from `progress` on `landers` as long as `o.budget` says (to
/// `total_steps`, then on while the best validation is below the bar, up to the cap), or
/// until `stop` completes: then the batch in flight is abandoned and the last update's
/// policy saved.
/// With `o.overlap`, each update runs on its own thread while the landers fly the next
/// batch with the policy from before it.
pub async fn train<L: Landers>(
    mut learner: Reinforce,
    progress: &mut Progress,
    landers: &mut L,
    log: &mut impl TrainingLog,
    o: &RunOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<RunResult, TrainError<L::Error>> {
    let start = Instant::now() - Duration::from_secs_f64(progress.wall_seconds);
    let batch = learner.config.steps_per_batch;
    let mut best = o.best.clone();
    let budget = o.budget;
    let mut landed_at = None;
    // A resumed run past total_steps has made that validation already; before it, an older
    // run's policy at the budget is not this one's.
    let mut validated_past_total = progress.env_steps >= budget.total_steps;
    if !validated_past_total {
        let (stale, _) = checkpoint::paths(&best_at_budget_path(&o.policy));
        match std::fs::remove_file(&stale) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(CheckpointError::Io {
                    path: stale,
                    source: e,
                }
                .into())
            }
            _ => {}
        }
    }
    tokio::pin!(stop);
    let stopped = |learner: Reinforce, progress: &Progress, best, landed_at| {
        checkpoint::save(&learner, o.seed, progress, &o.policy)?;
        Ok(RunResult {
            learner,
            best,
            landed_at,
            stopped: true,
        })
    };
    let mut enough =
        |done: &[Finished]| done.iter().map(|f| f.episode.len()).sum::<usize>() >= batch;
    // What the landers fly while the learner's actor is updated.
    let mut acting = o.overlap.then(|| ActorCopy::of(&learner));
    // The next batch, flown during the last update.
    let mut flown = None;
    while budget.goes_on(progress.env_steps, best.as_ref()) {
        let t = Instant::now();
        let done = match flown.take() {
            Some(done) => done,
            None => {
                let actor = acting.as_ref().map_or(&learner.actor, |a| &a.actor);
                let done = tokio::select! {
                    biased;
                    _ = &mut stop => None,
                    done = landers.fly(actor, true, &mut enough) => Some(done),
                };
                let Some(done) = done else {
                    return stopped(learner, progress, best, landed_at);
                };
                done.map_err(TrainError::Landers)?
            }
        };
        let landed = EvalReport::from_episodes(&done).landed;
        let episodes: Vec<Episode> = done.into_iter().map(|f| f.episode).collect();
        let steps: usize = episodes.iter().map(Episode::len).sum();
        learner.schedule(budget.schedule_point(progress.env_steps));
        let learning_rate = learner.learning_rate();
        // Past total_steps another batch is likely but not sure: one flown for nothing (the
        // validation passed) is dropped.
        let another = budget.goes_on(progress.env_steps + steps as u64, best.as_ref());
        let mut stopped_flying = false;
        let update = match &mut acting {
            Some(acting) if another => {
                let in_flight = update_on_its_own_thread(learner, episodes);
                let next = tokio::select! {
                    biased;
                    _ = &mut stop => None,
                    done = landers.fly(&acting.actor, true, &mut enough) => Some(done),
                };
                let (updated, update) = finished(in_flight).await;
                learner = updated;
                acting.sync(&learner);
                match next {
                    None => stopped_flying = true,
                    Some(next) => flown = Some(next.map_err(TrainError::Landers)?),
                }
                update?
            }
            _ => {
                let update = learner.update(&episodes)?;
                if let Some(acting) = &mut acting {
                    acting.sync(&learner);
                }
                update
            }
        };
        progress.record(&update, start.elapsed().as_secs_f64());
        let steps_per_s = update.steps as f64 / t.elapsed().as_secs_f64();
        // A stop during the flight or the evaluation still logs the update it saves.
        let mut stopping = stopped_flying;
        let must = budget.must_validate(progress.env_steps, validated_past_total);
        let at_budget = must && !validated_past_total;
        let eval = if !stopping && o.eval.due(progress, must) {
            validated_past_total |= progress.env_steps >= budget.total_steps;
            let evaluated = tokio::select! {
                biased;
                _ = &mut stop => None,
                done = validate(landers, &learner.actor, &o.eval, progress.updates, best.as_ref())
                    => Some(done),
            };
            match evaluated {
                None => {
                    stopping = true;
                    None
                }
                Some(done) => {
                    let report = done.map_err(TrainError::Landers)?;
                    if budget.bar.prefers(&report, best.as_ref()) {
                        checkpoint::save_with_eval(
                            &learner,
                            o.seed,
                            progress,
                            Some(&report),
                            &best_path(&o.policy),
                        )?;
                        best = Some(report.clone());
                    }
                    if landed_at.is_none() && best.as_ref().is_some_and(|b| budget.bar.passes(b)) {
                        landed_at = Some(progress.env_steps);
                    }
                    Some(report)
                }
            }
        } else {
            None
        };
        log.update(
            &UpdateRecord {
                progress: progress.clone(),
                update,
                landed,
                learning_rate,
                steps_per_s,
                episodes_dropped: landers.dropped(),
                eval,
                best: best.clone(),
                landed_at,
            },
            budget.total_steps.max(progress.env_steps),
        );
        if stopping {
            return stopped(learner, progress, best, landed_at);
        }
        if at_budget && best.is_some() && budget.goes_on(progress.env_steps, best.as_ref()) {
            let (kept, sidecar) = checkpoint::load(&best_path(&o.policy))?;
            checkpoint::save_with_eval(
                &kept,
                o.seed,
                &sidecar.progress,
                sidecar.eval.as_ref(),
                &best_at_budget_path(&o.policy),
            )?;
        }
        if progress.updates.is_multiple_of(o.checkpoint_every) {
            checkpoint::save(&learner, o.seed, progress, &o.policy)?;
        }
    }
    checkpoint::save(&learner, o.seed, progress, &o.policy)?;
    Ok(RunResult {
        learner,
        best,
        landed_at,
        stopped: false,
    })
}

/// The greedy evaluation of `actor` on the validation seeds after update `updates`, or,
/// when that would pass and be the best so far, its confirmation on fresh seeds instead.
async fn validate<L: Landers>(
    landers: &mut L,
    actor: &Actor,
    eval: &EvalSchedule,
    updates: u64,
    best: Option<&EvalReport>,
) -> Result<EvalReport, L::Error> {
    let report = EvalReport::from_episodes(&landers.evaluate(actor, &eval.seeds).await?);
    if !eval.must_confirm(&report, best) {
        return Ok(report);
    }
    let confirmation = landers
        .evaluate(actor, &eval.confirm_seeds(updates))
        .await?;
    Ok(EvalReport::from_episodes(&confirmation))
}

type InFlight = tokio::task::JoinHandle<(Reinforce, Result<UpdateStats, LearnError>)>;

fn update_on_its_own_thread(mut learner: Reinforce, episodes: Vec<Episode>) -> InFlight {
    tokio::task::spawn_blocking(move || {
        let update = learner.update(&episodes);
        (learner, update)
    })
}

/// The learner back from its thread, and what its update did.
async fn finished(in_flight: InFlight) -> (Reinforce, Result<UpdateStats, LearnError>) {
    match in_flight.await {
        Ok(done) => done,
        Err(e) => match e.try_into_panic() {
            Ok(panic) => std::panic::resume_unwind(panic),
            Err(e) => panic!("the update's thread was cancelled: {e}"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::config::ReinforceConfig;
    use crate::learn::episode::Actions;
    use crate::learn::policy::ActorKind;
    use crate::learn::report::Ending;

    /// Ten-step episodes to learn from; evaluations whose returns follow a script.
    struct Scripted {
        eval_returns: Vec<f32>,
        evals: usize,
        /// What the actor of each `fly` said for one observation: which policy flew.
        flown_by: Vec<f64>,
        /// The same of each `evaluate`.
        evaluated_by: Vec<f64>,
        /// The seeds of each `evaluate`.
        evaluated_on: Vec<Vec<u64>>,
        /// "fly" and "evaluate", in the order they were called.
        calls: Vec<&'static str>,
        /// Calls of `fly` so far, for a stop to watch.
        flights: std::rc::Rc<std::cell::Cell<usize>>,
    }

    impl Scripted {
        fn new(eval_returns: Vec<f32>) -> Self {
            Scripted {
                eval_returns,
                evals: 0,
                flown_by: Vec::new(),
                evaluated_by: Vec::new(),
                evaluated_on: Vec::new(),
                calls: Vec::new(),
                flights: Default::default(),
            }
        }
    }

    fn fingerprint(actor: &Actor) -> f64 {
        actor
            .head(&tch::Tensor::from_slice(&[0.1f32; 8]).view([1, 8]))
            .double_value(&[0, 0])
    }

    fn finished(reward: f32, ending: Ending) -> Finished {
        Finished {
            episode: Episode {
                observations: vec![[0.1; 8]; 10],
                actions: Actions::Discrete(vec![2; 10]),
                log_probs: vec![-1.4; 10],
                rewards: (0..10).map(|i| reward + i as f32).collect(),
                cut_at: None,
            },
            ending,
            lander: 0,
        }
    }

    #[derive(Debug, thiserror::Error)]
    #[error("never")]
    struct Never;

    impl Landers for Scripted {
        type Error = Never;

        async fn fly(
            &mut self,
            actor: &Actor,
            _: bool,
            enough: &mut dyn FnMut(&[Finished]) -> bool,
        ) -> Result<Vec<Finished>, Never> {
            self.flown_by.push(fingerprint(actor));
            self.calls.push("fly");
            self.flights.set(self.flights.get() + 1);
            let mut done = vec![];
            while !enough(&done) {
                done.push(finished(-1.0, Ending::Crashed));
            }
            Ok(done)
        }

        async fn evaluate(&mut self, actor: &Actor, seeds: &[u64]) -> Result<Vec<Finished>, Never> {
            self.evaluated_by.push(fingerprint(actor));
            self.evaluated_on.push(seeds.to_vec());
            self.calls.push("evaluate");
            let r = self.eval_returns[self.evals] / 10.0 - 4.5;
            self.evals += 1;
            Ok(seeds.iter().map(|_| finished(r, Ending::Landed)).collect())
        }

        fn dropped(&self) -> u64 {
            0
        }
    }

    /// A run of `total_steps` from seed 1, its checkpoints in `dir`.
    fn options(dir: &Path, total_steps: u64, eval: EvalSchedule, overlap: bool) -> RunOptions {
        RunOptions {
            budget: Budget::fixed(total_steps),
            seed: 1,
            policy: dir.join("p"),
            checkpoint_every: 100,
            eval,
            best: None,
            overlap,
        }
    }

    /// A learner that updates after every ten-step episode.
    fn ten_step_learner() -> Reinforce {
        let config = ReinforceConfig {
            steps_per_batch: 10,
            ..Default::default()
        };
        Reinforce::new(ActorKind::Categorical, config, 1)
    }

    fn block_on<F: std::future::Future>(f: F) -> F::Output {
        tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap()
            .block_on(f)
    }

    /// A whole run, never stopped.
    fn run_through(
        learner: Reinforce,
        progress: &mut Progress,
        landers: &mut Scripted,
        log: &mut impl TrainingLog,
        o: &RunOptions,
    ) -> RunResult {
        block_on(train(
            learner,
            progress,
            landers,
            log,
            o,
            std::future::pending(),
        ))
        .unwrap()
    }

    /// A whole run of the ten-step learner on landers whose evaluations follow `script`.
    fn run_script(o: &RunOptions, script: &[f32]) -> (Progress, Kept, Scripted, RunResult) {
        let (mut progress, mut log) = (Progress::default(), Kept(vec![]));
        let mut landers = Scripted::new(script.to_vec());
        let result = run_through(ten_step_learner(), &mut progress, &mut landers, &mut log, o);
        (progress, log, landers, result)
    }

    struct Kept(Vec<UpdateRecord>);

    impl TrainingLog for Kept {
        fn update(&mut self, record: &UpdateRecord, _: u64) {
            self.0.push(record.clone());
        }
    }

    /// In both modes the best policy saved is the one evaluated.
    #[test]
    fn the_best_greedy_evaluation_is_kept_as_its_own_checkpoint() {
        for overlap in [false, true] {
            let dir = tempfile::tempdir().unwrap();
            let learner = ten_step_learner();
            // Evaluations after updates 1, 2, 3 and 4 (the last): 10, 50, 30, 20 per episode.
            let mut landers = Scripted::new(vec![10.0, 50.0, 30.0, 20.0]);
            let mut log = Kept(vec![]);
            let o = RunOptions {
                checkpoint_every: 10,
                ..options(dir.path(), 40, EvalSchedule::new(1, 20_000, 2, 0), overlap)
            };
            let mut progress = Progress::default();
            let result = run_through(learner, &mut progress, &mut landers, &mut log, &o);
            assert!(!result.stopped);
            let logged: Vec<(u64, f64)> = log
                .0
                .iter()
                .map(|r| (r.progress.updates, r.eval.as_ref().unwrap().mean_return))
                .collect();
            assert_eq!(logged, vec![(1, 10.0), (2, 50.0), (3, 30.0), (4, 20.0)]);
            assert_eq!(result.best.as_ref().unwrap().mean_return, 50.0);
            assert_eq!(log.0[3].best.as_ref().unwrap().mean_return, 50.0);
            let (best_learner, best) = checkpoint::load(&best_path(&o.policy)).unwrap();
            assert_eq!(best.progress.updates, 2, "saved after the second update");
            assert_eq!(best.eval.unwrap().mean_return, 50.0);
            assert_eq!(
                fingerprint(&best_learner.actor),
                landers.evaluated_by[1],
                "overlap {overlap}: the policy saved is the one evaluated"
            );
            let (_, latest) = checkpoint::load(&o.policy).unwrap();
            assert_eq!(latest.progress.updates, 4);
            assert!(latest.eval.is_none());
            // Every batch crashed: the landed fraction says so beside the mean return.
            assert!(log.0.iter().all(|r| r.landed == 0.0));
            let calls = if overlap {
                // Every update but the last runs while the next batch flies; each
                // evaluation follows its update.
                vec![
                    "fly", "fly", "evaluate", "fly", "evaluate", "fly", "evaluate", "evaluate",
                ]
            } else {
                vec![
                    "fly", "evaluate", "fly", "evaluate", "fly", "evaluate", "fly", "evaluate",
                ]
            };
            assert_eq!(landers.calls, calls, "overlap {overlap}");
        }
    }

    /// Train until it lands: past total_steps the run goes on, an evaluation period at a
    /// time, while the best validation is below the bar; it stops at the first that passes,
    /// and never goes past the cap.
    #[test]
    fn past_the_budget_the_run_goes_on_until_a_validation_passes_or_the_cap() {
        use crate::learn::budget::LandingBar;
        for (script, updates, landed_at) in [
            (vec![50.0, 150.0, 180.0, 250.0], 8, Some(80)),
            (vec![50.0, 150.0, 160.0, 170.0, 180.0], 10, None),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let o = RunOptions {
                budget: Budget::new(40, 100, Some(LandingBar::DEFAULT)).unwrap(),
                ..options(dir.path(), 40, EvalSchedule::new(2, 20_000, 2, 0), true)
            };
            let (progress, log, landers, result) = run_script(&o, &script);
            assert_eq!(progress.updates, updates, "{script:?}");
            assert_eq!(
                landers.evals,
                script.len(),
                "every second update, {script:?}"
            );
            assert_eq!(result.landed_at, landed_at);
            assert_eq!(log.0.last().unwrap().landed_at, landed_at);
            // A batch flown during the last update is not learnt from.
            assert_eq!(progress.env_steps, 10 * updates);
            // The best policy at the budget is kept beside: the one of update 4 (150).
            let (_, at_budget) = checkpoint::load(&best_at_budget_path(&o.policy)).unwrap();
            assert_eq!(at_budget.eval.unwrap().mean_return, 150.0);
        }
        // A fixed budget stops at total_steps below the bar, as before the rule.
        let dir = tempfile::tempdir().unwrap();
        let o = options(dir.path(), 40, EvalSchedule::new(2, 20_000, 2, 0), true);
        let mut progress = Progress::default();
        let mut landers = Scripted::new(vec![50.0, 150.0]);
        let result = run_through(
            ten_step_learner(),
            &mut progress,
            &mut landers,
            &mut Kept(vec![]),
            &o,
        );
        assert_eq!((progress.updates, result.landed_at), (4, None));
    }

    /// The winner's curse: a validation that passes on its seeds is flown again on fresh
    /// seeds, and that confirmation is the policy's evaluation; only one that meets the
    /// confirmation's bar stops the run (one lucky validation used to stop it and be served).
    #[test]
    fn regression_a_lucky_validation_neither_stops_the_run_nor_is_served_unconfirmed() {
        // Validations at updates 2, 4, 6 and 8; 250 passes and 100 is its confirmation.
        let script = vec![50.0, 150.0, 250.0, 100.0, 260.0, 240.0];
        // 16 confirmation episodes all landed are ≥ 90% at the confirmation's confidence.
        for (confirm, updates, best) in [(16, 8, 240.0), (0, 6, 250.0)] {
            let dir = tempfile::tempdir().unwrap();
            let eval = EvalSchedule::new(2, 20_000, 2, confirm);
            let o = RunOptions {
                budget: Budget::new(40, 100, eval.bar()).unwrap(),
                ..options(dir.path(), 40, eval, true)
            };
            let (progress, log, landers, result) = run_script(&o, &script);
            assert_eq!(progress.updates, updates, "confirm {confirm}");
            assert_eq!(result.landed_at, Some(10 * updates));
            let best_report = result.best.unwrap();
            assert_eq!(best_report.mean_return, best);
            let evals: Vec<f64> = log
                .0
                .iter()
                .filter_map(|r| r.eval.as_ref().map(|e| e.mean_return))
                .collect();
            if confirm == 0 {
                assert_eq!(evals, vec![50.0, 150.0, 250.0]);
                continue;
            }
            // The unconfirmed pass is judged by its confirmation (100: below 150, the best).
            assert_eq!(evals, vec![50.0, 150.0, 100.0, 240.0]);
            assert_eq!(log.0[5].best.as_ref().unwrap().mean_return, 150.0);
            let validation = vec![20_000, 20_001];
            assert_eq!(
                landers.evaluated_on,
                vec![
                    validation.clone(),
                    validation.clone(),
                    validation.clone(),
                    (30_096..30_112).collect(),
                    validation,
                    (30_128..30_144).collect(),
                ]
            );
            let (_, saved) = checkpoint::load(&best_path(&o.policy)).unwrap();
            assert_eq!(
                saved.eval.unwrap(),
                best_report,
                "the served policy's report"
            );
        }
    }

    /// SIGINT/SIGTERM (issue 13): the run ends at once, with the last update's policy saved.
    /// An update running when the stop comes is let finish and saved.
    #[test]
    fn a_stop_ends_the_run_with_a_checkpoint_of_the_last_update() {
        for (overlap, saved_updates) in [(false, 3), (true, 4)] {
            let dir = tempfile::tempdir().unwrap();
            let o = options(dir.path(), 1000, EvalSchedule::off(), overlap);
            let mut progress = Progress::default();
            let updates = std::rc::Rc::new(std::cell::Cell::new(0));
            let logged = updates.clone();
            struct Counting(std::rc::Rc<std::cell::Cell<u64>>);
            impl TrainingLog for Counting {
                fn update(&mut self, record: &UpdateRecord, _: u64) {
                    self.0.set(record.progress.updates);
                }
            }
            let seen = updates.clone();
            let stop = std::future::poll_fn(move |_| {
                if seen.get() >= 3 {
                    std::task::Poll::Ready(())
                } else {
                    std::task::Poll::Pending
                }
            });
            let result = block_on(train(
                ten_step_learner(),
                &mut progress,
                &mut Scripted::new(vec![]),
                &mut Counting(updates),
                &o,
                stop,
            ))
            .unwrap();
            assert!(result.stopped);
            let (_, saved) = checkpoint::load(&o.policy).unwrap();
            assert_eq!(
                saved.progress.updates, saved_updates,
                "overlap {overlap}: no checkpoint was due before the stop"
            );
            assert_eq!(saved.progress, progress);
            assert_eq!(logged.get(), saved_updates, "every saved update is logged");
        }
    }

    /// A stop that comes during an evaluation: the update before it is saved and logged
    /// (it was saved but not logged, so the CSV lacked a row the checkpoint counted).
    #[test]
    fn regression_a_stop_during_an_evaluation_logs_the_update_it_saves() {
        // Without overlap the stop comes between update 2 and its evaluation; with overlap
        // the second batch flies during update 1, so it comes before update 1's evaluation.
        for (overlap, logged, evals) in [(false, vec![1, 2], 1), (true, vec![1], 0)] {
            let dir = tempfile::tempdir().unwrap();
            let o = options(
                dir.path(),
                1000,
                EvalSchedule::new(1, 20_000, 2, 0),
                overlap,
            );
            let mut landers = Scripted::new(vec![10.0; 10]);
            let flights = landers.flights.clone();
            // Ready once the second batch is flown.
            let stop = std::future::poll_fn(move |_| {
                if flights.get() >= 2 {
                    std::task::Poll::Ready(())
                } else {
                    std::task::Poll::Pending
                }
            });
            let mut progress = Progress::default();
            let mut log = Kept(vec![]);
            let result = block_on(train(
                ten_step_learner(),
                &mut progress,
                &mut landers,
                &mut log,
                &o,
                stop,
            ))
            .unwrap();
            assert!(result.stopped);
            let (_, saved) = checkpoint::load(&o.policy).unwrap();
            let updates: Vec<u64> = log.0.iter().map(|r| r.progress.updates).collect();
            assert_eq!(updates, logged, "overlap {overlap}");
            assert_eq!(Some(&saved.progress.updates), logged.last());
            let last = log.0.last().unwrap();
            assert!(last.eval.is_none(), "the evaluation was cut short");
            assert_eq!(landers.evals, evals, "overlap {overlap}");
        }
    }

    /// A killed run resumes from its checkpoint and appends to its CSV: an update saved
    /// before it is logged would be missing from the CSV for good.
    #[test]
    fn a_checkpoint_is_never_ahead_of_the_log() {
        struct Checking {
            policy: PathBuf,
            logged: Vec<u64>,
        }
        impl TrainingLog for Checking {
            fn update(&mut self, record: &UpdateRecord, _: u64) {
                let saved = checkpoint::sidecar_if_any(&self.policy)
                    .unwrap()
                    .map_or(0, |s| s.progress.updates);
                assert!(
                    saved < record.progress.updates,
                    "update {saved} saved first"
                );
                self.logged.push(record.progress.updates);
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let o = RunOptions {
            checkpoint_every: 1,
            ..options(dir.path(), 40, EvalSchedule::new(1, 20_000, 2, 0), true)
        };
        let mut log = Checking {
            policy: o.policy.clone(),
            logged: vec![],
        };
        let mut progress = Progress::default();
        run_through(
            ten_step_learner(),
            &mut progress,
            &mut Scripted::new(vec![10.0; 4]),
            &mut log,
            &o,
        );
        assert_eq!(log.logged, vec![1, 2, 3, 4]);
        let (_, latest) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(latest.progress.updates, 4);
    }

    /// With overlap, the landers fly each batch but the first with the policy from before
    /// the update that runs meanwhile; without, with the latest one. Either way the run
    /// makes the same updates on the same number of steps.
    #[test]
    fn overlapped_updates_learn_from_batches_one_update_old() {
        let mut flown_by = Vec::new();
        // Copies of one set of weights: tests running in parallel share torch's seed.
        let base = ten_step_learner();
        for overlap in [false, true] {
            let mut learner = ten_step_learner();
            learner.vs.copy(&base.vs).unwrap();
            let dir = tempfile::tempdir().unwrap();
            let o = options(dir.path(), 40, EvalSchedule::off(), overlap);
            let mut progress = Progress::default();
            let mut landers = Scripted::new(vec![]);
            let mut log = Kept(vec![]);
            let result = run_through(learner, &mut progress, &mut landers, &mut log, &o);
            assert_eq!((progress.updates, progress.env_steps), (4, 40));
            assert_eq!(log.0.len(), 4);
            // The served learner is the one after the last update, not the acting copy.
            let last = fingerprint(&result.learner.actor);
            assert!(!landers.flown_by.contains(&last));
            flown_by.push(landers.flown_by);
        }
        let (serial, overlapped) = (&flown_by[0], &flown_by[1]);
        assert_eq!(serial.len(), 4);
        assert!(serial.windows(2).all(|w| w[0] != w[1]), "{serial:?}");
        // θ0, θ0 (during update 1), θ1 (during update 2), θ2 (during update 3); the last
        // update has no batch after it. The first batch is the same in both modes, so θ1 is.
        assert_eq!(
            overlapped,
            &vec![serial[0], serial[0], serial[1], serial[2]]
        );
    }

    #[test]
    fn the_best_policy_sits_beside_the_latest() {
        for p in ["runs/policy", "runs/policy.safetensors", "runs/policy.json"] {
            assert_eq!(best_path(Path::new(p)), Path::new("runs/policy-best"));
        }
        assert_eq!(best_path(Path::new("p")), Path::new("p-best"));
    }
}
