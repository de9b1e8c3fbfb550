//! A training run: collect → update → log → checkpoint, with a greedy evaluation on fixed
//! validation seeds every few updates and the best greedy policy kept as its own checkpoint.
//! By default each update runs on a thread of its own while the landers collect the next
//! batch with the policy from before it (`RunOptions::overlap`).
//! Where the episodes come from (landers over ROS topics, or in-process ones) and where the
//! records go are the caller's: [`Landers`] (in `landers.rs`) and [`TrainingLog`] (in `update_record.rs`).
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::actor_copy::ActorCopy;
use super::budget::{Budget, GoOnFrom};
use super::checkpoint::{self, CheckpointError, Progress};
use super::episode::Episode;
use super::landers::Landers;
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
    /// Training ended at this many env steps on an update whose loss was not finite (the
    /// policy diverged); `learner` is the last checkpoint's, and the best stays served.
    pub diverged_at: Option<u64>,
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
            diverged_at: None,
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
                update
            }
            _ => {
                let update = learner.update(&episodes);
                if let Some(acting) = &mut acting {
                    acting.sync(&learner);
                }
                update
            }
        };
        // A diverged policy learns nothing more: the run ends on its last checkpoint and
        // serves its best (before the first checkpoint there is nothing to serve).
        let update = match update {
            Err(LearnError::NonFiniteLoss(_)) if checkpoint::paths(&o.policy).0.exists() => {
                return Ok(RunResult {
                    learner: checkpoint::load(&o.policy)?.0,
                    best,
                    landed_at,
                    stopped: false,
                    diverged_at: Some(progress.env_steps),
                });
            }
            update => update?,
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
                done = o.eval.validate(landers, &learner.actor, progress.updates, best.as_ref())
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
            // The batch flown during the last update is the drifted policy's: dropped, so
            // that the extension learns from the kept policy's own flights.
            if budget.extension.go_on_from == GoOnFrom::Best {
                learner = kept;
                if let Some(acting) = &mut acting {
                    acting.sync(&learner);
                }
                flown = None;
            }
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
        diverged_at: None,
    })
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
mod tests;
