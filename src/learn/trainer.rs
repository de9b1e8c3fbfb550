//! A training run: collect → update → log → checkpoint, with a greedy evaluation on fixed
//! validation seeds every few updates and the best greedy policy kept as its own checkpoint.
//! Where the episodes come from (landers over ROS topics, or in-process ones) and where the
//! records go are the caller's: [`Landers`] and [`TrainingLog`].
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::checkpoint::{self, CheckpointError, Progress};
use super::policy::Actor;
use super::reinforce::{Episode, LearnError, Reinforce, UpdateStats};
use super::report::{EvalReport, Finished};
use super::run_log::RunLog;
use crate::spec::Choice;

/// A source of episodes: the landers a learner flies.
#[allow(async_fn_in_trait)] // used by generics in this crate, never as `dyn` or across threads
pub trait Landers {
    type Error: std::error::Error + Send + Sync + 'static;

    /// Flies every lander with `actor` (sampling, or greedy) until `enough` says the
    /// episodes finished so far suffice; episodes still in flight go on at the next call.
    async fn fly(
        &mut self,
        actor: &Actor,
        sample: bool,
        enough: &mut dyn FnMut(&[Finished]) -> bool,
    ) -> Result<Vec<Finished>, Self::Error>;

    /// One greedy episode from each of `seeds` (Gymnasium's `reset(seed)`), on as many
    /// landers at once as there are. Training episodes interrupted by it are not learnt
    /// from, and the training data goes on from random streams of its own (not the
    /// validation seeds'). Landers it does not need may go on flying training episodes
    /// meanwhile; the next `fly` returns those first.
    async fn evaluate(
        &mut self,
        actor: &Actor,
        seeds: &[u64],
    ) -> Result<Vec<Finished>, Self::Error>;

    /// Episodes thrown away because their stream broke.
    fn dropped(&self) -> u64;
}

/// Everything an update reports.
#[derive(Clone, Debug)]
pub struct UpdateRecord {
    pub progress: Progress,
    pub update: UpdateStats,
    /// Fraction of the batch's episodes that landed: a hovering policy earns a mean return
    /// near a landing one's, but lands nothing.
    pub landed: f64,
    pub learning_rate: f64,
    pub steps_per_s: f64,
    pub episodes_dropped: u64,
    /// The greedy evaluation made after this update, if one was.
    pub eval: Option<EvalReport>,
    /// The best greedy evaluation so far.
    pub best: Option<EvalReport>,
}

/// Where a run's records go (CSV, a ROS topic, a progress bar).
pub trait TrainingLog {
    fn update(&mut self, record: &UpdateRecord, total_steps: u64);
}

/// The greedy evaluations made during training.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSchedule {
    /// Updates between evaluations (0: none; the run's last update is always evaluated
    /// otherwise).
    pub every: u64,
    /// One episode per seed.
    pub seeds: Vec<u64>,
}

impl EvalSchedule {
    pub fn off() -> Self {
        EvalSchedule {
            every: 0,
            seeds: Vec::new(),
        }
    }

    /// `episodes` validation seeds from `first` on.
    pub fn new(every: u64, first: u64, episodes: u64) -> Self {
        EvalSchedule {
            every,
            seeds: (first..first + episodes).collect(),
        }
    }

    fn due(&self, progress: &Progress, last: bool) -> bool {
        self.every > 0
            && !self.seeds.is_empty()
            && (last || progress.updates.is_multiple_of(self.every))
    }
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub total_steps: u64,
    pub seed: i64,
    /// Checkpoint path of the latest policy; the best greedy one goes to [`best_path`].
    pub policy: PathBuf,
    pub checkpoint_every: u64,
    pub eval: EvalSchedule,
    /// The best evaluation of the run so far (a resumed run's, from its best checkpoint).
    pub best: Option<EvalReport>,
}

/// Where the best greedy policy of a run at `policy` is kept: `NAME-best`.
pub fn best_path(policy: &Path) -> PathBuf {
    checkpoint::with_suffix(policy, "best")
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
#[derive(Clone, Debug, Default)]
pub struct RunResult {
    /// The best greedy evaluation, saved at [`best_path`] (None when no evaluation ran).
    pub best: Option<EvalReport>,
    /// `stop` completed before `total_steps`: the last update's policy is checkpointed.
    pub stopped: bool,
}

/// Which policy a run serves after training.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Serve {
    /// The best greedy evaluation's (the latest when no evaluation ran).
    Best,
    Latest,
}

impl Choice for Serve {
    const ALL: &'static [Self] = &[Serve::Best, Serve::Latest];

    fn name(self) -> &'static str {
        match self {
            Serve::Best => "best",
            Serve::Latest => "latest",
        }
    }
}

impl RunResult {
    /// The learner to serve: `latest` itself, or the best one loaded from beside `policy`.
    pub fn served(
        &self,
        serve: Serve,
        latest: Reinforce,
        policy: &Path,
        log: &RunLog,
    ) -> Result<Reinforce, CheckpointError> {
        match (serve, &self.best) {
            (Serve::Best, Some(best)) => {
                let path = best_path(policy);
                log.note(&format!(
                    "serving the best greedy policy, {}: mean return {:.1}, landed {:.0}% on the validation seeds",
                    path.display(),
                    best.mean_return,
                    100.0 * best.landed
                ));
                Ok(checkpoint::load(&path)?.0)
            }
            _ => Ok(latest),
        }
    }
}

/// Trains `learner` from `progress` to `o.total_steps` on `landers`, or until `stop`
/// completes: then the batch in flight is abandoned and the last update's policy saved.
pub async fn train<L: Landers>(
    learner: &mut Reinforce,
    progress: &mut Progress,
    landers: &mut L,
    log: &mut impl TrainingLog,
    o: &RunOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<RunResult, TrainError<L::Error>> {
    let start = Instant::now() - Duration::from_secs_f64(progress.wall_seconds);
    let batch = learner.config.steps_per_batch;
    let mut best = o.best.clone();
    tokio::pin!(stop);
    let stopped = |learner: &Reinforce, progress: &Progress, best| {
        checkpoint::save(learner, o.seed, progress, &o.policy)?;
        Ok(RunResult {
            best,
            stopped: true,
        })
    };
    while progress.env_steps < o.total_steps {
        let t = Instant::now();
        let mut enough =
            |done: &[Finished]| done.iter().map(|f| f.episode.len()).sum::<usize>() >= batch;
        let flown = tokio::select! {
            biased;
            _ = &mut stop => None,
            done = landers.fly(&learner.actor, true, &mut enough) => Some(done),
        };
        let Some(done) = flown else {
            return stopped(learner, progress, best);
        };
        let done = done.map_err(TrainError::Landers)?;
        let landed = EvalReport::from_episodes(&done).landed;
        let episodes: Vec<Episode> = done.into_iter().map(|f| f.episode).collect();
        learner.schedule(progress.env_steps, o.total_steps);
        let learning_rate = learner.learning_rate();
        let update = learner.update(&episodes)?;
        progress.record(&update, start.elapsed().as_secs_f64());
        let steps_per_s = update.steps as f64 / t.elapsed().as_secs_f64();
        let eval = if o.eval.due(progress, progress.env_steps >= o.total_steps) {
            let evaluated = tokio::select! {
                biased;
                _ = &mut stop => None,
                done = landers.evaluate(&learner.actor, &o.eval.seeds) => Some(done),
            };
            let Some(done) = evaluated else {
                return stopped(learner, progress, best);
            };
            let done = done.map_err(TrainError::Landers)?;
            let report = EvalReport::from_episodes(&done);
            if report.beats(best.as_ref()) {
                checkpoint::save_with_eval(
                    learner,
                    o.seed,
                    progress,
                    Some(&report),
                    &best_path(&o.policy),
                )?;
                best = Some(report.clone());
            }
            Some(report)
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
            },
            o.total_steps,
        );
        if progress.updates.is_multiple_of(o.checkpoint_every) {
            checkpoint::save(learner, o.seed, progress, &o.policy)?;
        }
    }
    checkpoint::save(learner, o.seed, progress, &o.policy)?;
    Ok(RunResult {
        best,
        stopped: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::config::ReinforceConfig;
    use crate::learn::policy::ActorKind;
    use crate::learn::reinforce::Actions;
    use crate::learn::report::Ending;

    /// Ten-step episodes to learn from; evaluations whose returns follow a script.
    struct Scripted {
        eval_returns: Vec<f32>,
        evals: usize,
    }

    fn finished(reward: f32, ending: Ending) -> Finished {
        Finished {
            episode: Episode {
                observations: vec![[0.1; 8]; 10],
                actions: Actions::Discrete(vec![2; 10]),
                log_probs: vec![-1.4; 10],
                rewards: (0..10).map(|i| reward + i as f32).collect(),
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
            _: &Actor,
            _: bool,
            enough: &mut dyn FnMut(&[Finished]) -> bool,
        ) -> Result<Vec<Finished>, Never> {
            let mut done = vec![];
            while !enough(&done) {
                done.push(finished(-1.0, Ending::Crashed));
            }
            Ok(done)
        }

        async fn evaluate(&mut self, _: &Actor, seeds: &[u64]) -> Result<Vec<Finished>, Never> {
            let r = self.eval_returns[self.evals] / 10.0 - 4.5;
            self.evals += 1;
            Ok(seeds.iter().map(|_| finished(r, Ending::Landed)).collect())
        }

        fn dropped(&self) -> u64 {
            0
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

    struct Kept(Vec<UpdateRecord>);

    impl TrainingLog for Kept {
        fn update(&mut self, record: &UpdateRecord, _: u64) {
            self.0.push(record.clone());
        }
    }

    #[test]
    fn the_best_greedy_evaluation_is_kept_as_its_own_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let mut learner = ten_step_learner();
        let mut landers = Scripted {
            // Evaluations after updates 1, 2 and 3 (the last): 10, 50, 30 per episode.
            eval_returns: vec![10.0, 50.0, 30.0],
            evals: 0,
        };
        let mut log = Kept(vec![]);
        let o = RunOptions {
            total_steps: 30,
            seed: 1,
            policy: dir.path().join("p"),
            checkpoint_every: 10,
            eval: EvalSchedule::new(1, 20_000, 2),
            best: None,
        };
        let mut progress = Progress::default();
        let result = block_on(train(
            &mut learner,
            &mut progress,
            &mut landers,
            &mut log,
            &o,
            std::future::pending(),
        ))
        .unwrap();
        assert!(!result.stopped);
        let means: Vec<f64> = log
            .0
            .iter()
            .map(|r| r.eval.as_ref().unwrap().mean_return)
            .collect();
        assert_eq!(means, vec![10.0, 50.0, 30.0]);
        assert_eq!(result.best.as_ref().unwrap().mean_return, 50.0);
        assert_eq!(log.0[2].best.as_ref().unwrap().mean_return, 50.0);
        let (_, best) = checkpoint::load(&best_path(&o.policy)).unwrap();
        assert_eq!(best.progress.updates, 2, "saved after the second update");
        assert_eq!(best.eval.unwrap().mean_return, 50.0);
        let (_, latest) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(latest.progress.updates, 3);
        assert!(latest.eval.is_none());
        // Every batch crashed: the landed fraction says so beside the mean return.
        assert!(log.0.iter().all(|r| r.landed == 0.0));
    }

    /// SIGINT/SIGTERM (issue 13): the run ends at once, with the last update's policy saved.
    #[test]
    fn a_stop_ends_the_run_with_a_checkpoint_of_the_last_update() {
        let dir = tempfile::tempdir().unwrap();
        let mut learner = ten_step_learner();
        let mut landers = Scripted {
            eval_returns: vec![],
            evals: 0,
        };
        let o = RunOptions {
            total_steps: 1000,
            seed: 1,
            policy: dir.path().join("p"),
            checkpoint_every: 100,
            eval: EvalSchedule::off(),
            best: None,
        };
        let mut progress = Progress::default();
        let updates = std::rc::Rc::new(std::cell::Cell::new(0));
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
            &mut learner,
            &mut progress,
            &mut landers,
            &mut Counting(updates),
            &o,
            stop,
        ))
        .unwrap();
        assert!(result.stopped);
        let (_, saved) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(
            saved.progress.updates, 3,
            "no checkpoint was due before the stop"
        );
        assert_eq!(saved.progress, progress);
    }

    #[test]
    fn the_best_policy_sits_beside_the_latest() {
        for p in ["runs/policy", "runs/policy.safetensors", "runs/policy.json"] {
            assert_eq!(best_path(Path::new(p)), Path::new("runs/policy-best"));
        }
        assert_eq!(best_path(Path::new("p")), Path::new("p-best"));
    }

    #[test]
    fn evaluations_fall_every_k_updates_and_on_the_last() {
        let at = |updates| Progress {
            updates,
            ..Default::default()
        };
        let s = EvalSchedule::new(5, 20_000, 3);
        assert_eq!(s.seeds, vec![20_000, 20_001, 20_002]);
        assert!(!s.due(&at(4), false));
        assert!(s.due(&at(5), false));
        assert!(s.due(&at(7), true));
        assert!(!EvalSchedule::off().due(&at(5), true));
    }
}
