//! `lander learn`, `lander control`, `lander eval`: REINFORCE over topic traffic, then the
//! greedy policy as a controller.
//!
//! The learner sees the sim only through its topics (`collector.rs`, one node for every
//! lander it drives); the run itself is the learning core's `trainer::train`, its records
//! go to the CSV, the console and the statistics topic (`training_log.rs`).
use std::path::PathBuf;

use crate::learn::budget::{Budget, CapBelowBudget, Extension};
use crate::learn::checkpoint::{self, CheckpointError, Progress, Sidecar};
use crate::learn::config::{ConfigError, ReinforceConfig, INIT_TEMPERATURE};
use crate::learn::landers::Landers;
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::{LearnError, Reinforce};
use crate::learn::report::{EvalReport, EvalTally, Finished};
use crate::learn::run_log::{CsvLog, Display, LogError, RunLog};
use crate::learn::serve::Serve;
use crate::learn::tensorboard::{TensorBoardError, TensorBoardLog};
use crate::learn::trainer::{self, best_path, RunOptions, TrainError};
use crate::learn::validation::EvalSchedule;
use crate::learn::warm_start::WarmStartError;
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::setup::SetupError;
use crate::ros::learner::collector::{CollectError, Collector, Link};
use crate::ros::learner::fleet::{Fleet, Interface};
use crate::ros::learner::pilot::Policy;
use crate::ros::learner::training_log::StatsLog;

#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    #[error(transparent)]
    Collect(#[from] CollectError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot open the CSV log {0}")]
    Log(#[from] LogError),
    #[error(transparent)]
    TensorBoard(#[from] TensorBoardError),
    #[error(transparent)]
    Train(#[from] TrainError<CollectError>),
    #[error(transparent)]
    Budget(#[from] CapBelowBudget),
    #[error("{0}")]
    Options(String),
    #[error("{} cannot start this run: {source}", path.display())]
    WarmStart {
        path: PathBuf,
        source: WarmStartError,
    },
}

/// The policy a fresh run starts from.
#[derive(Clone, Debug)]
pub struct InitFrom {
    pub path: PathBuf,
    /// `Reinforce::init_actor_from`'s.
    pub temperature: f64,
}

/// Hyperparameters and run options of `lander learn`.
#[derive(Clone, Debug)]
pub struct LearnOptions {
    pub reinforce: ReinforceConfig,
    pub total_steps: u64,
    /// Past `total_steps`, while the best validated policy is below the landing bar.
    pub extension: Extension,
    pub seed: i64,
    pub continuous: bool,
    pub fleet: Fleet,
    pub interface: Interface,
    /// The learner's node name (in the fleet's first namespace).
    pub node_name: String,
    /// Checkpoint path (NAME.safetensors + NAME.json); the best greedy policy goes to
    /// NAME-best.
    pub policy: PathBuf,
    pub resume: bool,
    /// Start from this checkpoint's actor (fresh critic and optimizer).
    pub init_from: Option<InitFrom>,
    pub checkpoint_every: u64,
    /// `RunOptions::overlap`.
    pub overlap: bool,
    pub eval: EvalSchedule,
    pub csv: Option<PathBuf>,
    /// TensorBoard event files go into this folder.
    pub tensorboard: Option<PathBuf>,
    pub stats_topic: String,
    /// After training: serve the greedy policy for this many episodes (None: until Ctrl-C).
    pub serve_episodes: Option<u64>,
    pub serve: Serve,
    pub display: Display,
}

impl LearnOptions {
    /// How long the run trains: the cap applies only with validations to decide by.
    pub fn budget(&self) -> Result<Budget, CapBelowBudget> {
        Budget::new(self.total_steps, self.extension, self.eval.bar())
    }

    /// Refuses what would panic or never finish, before DDS starts.
    pub fn validate(&self) -> Result<(), LearnerError> {
        self.reinforce.validate()?;
        if let Some(init) = &self.init_from {
            INIT_TEMPERATURE
                .check(init.temperature)
                .map_err(ConfigError::from)?;
        }
        let positive = [
            ("landers", self.fleet.landers as u64),
            ("checkpoint_every", self.checkpoint_every),
            ("serve_episodes", self.serve_episodes.unwrap_or(1)),
        ];
        for (name, value) in positive {
            if value == 0 {
                return Err(LearnerError::Options(format!("{name} must be at least 1")));
            }
        }
        self.budget()?;
        if self.eval.every > 0 && self.eval.seeds.is_empty() {
            return Err(LearnerError::Options(
                "eval_episodes must be at least 1 when evaluating".into(),
            ));
        }
        Ok(())
    }
}

/// The learner of a fresh run, or of the run saved at `o.policy` (with the evaluation of
/// its best policy so far).
fn start_or_resume(
    o: &LearnOptions,
) -> Result<(Reinforce, Progress, Option<EvalReport>), LearnerError> {
    let kind = ActorKind::for_continuous(o.continuous);
    let check_kind = |learner: &Reinforce, path: &std::path::Path| {
        if learner.actor.kind == kind {
            return Ok(());
        }
        Err(LearnerError::Options(format!(
            "{} holds a {:?} actor, but the lander is {}",
            path.display(),
            learner.actor.kind,
            if o.continuous {
                "continuous"
            } else {
                "discrete"
            }
        )))
    };
    if !o.resume {
        let mut learner = Reinforce::new(kind, o.reinforce.clone(), o.seed);
        if let Some(init) = &o.init_from {
            let (from, _) = checkpoint::load(&init.path)?;
            check_kind(&from, &init.path)?;
            learner
                .init_actor_from(&from, init.temperature)
                .map_err(|source| LearnerError::WarmStart {
                    path: init.path.clone(),
                    source,
                })?;
        }
        return Ok((learner, Progress::default(), None));
    }
    let (learner, sidecar) = checkpoint::load(&o.policy)?;
    check_kind(&learner, &o.policy)?;
    let best = checkpoint::sidecar_if_any(&best_path(&o.policy))?.and_then(|s| s.eval);
    Ok((learner, sidecar.progress, best))
}

/// What a run of `lander learn` did.
#[derive(Clone, Debug)]
pub struct LearnReport {
    /// Env steps trained, and when the best validation first met the landing bar.
    pub env_steps: u64,
    pub landed_at: Option<u64>,
    /// [`Budget::verdict`]: the bar met at how many steps, or not.
    pub verdict: String,
    /// The best greedy validation (what picked the served policy).
    pub best_validation: Option<EvalReport>,
    /// The served episodes (None when `stop` came while serving).
    pub served: Option<EvalReport>,
    /// How the landers were reached.
    pub link: Link,
}

/// Trains, checkpoints, then serves the greedy policy (the best one unless `o.serve` says
/// the latest) until `stop` completes. None when `stop` completed during training (the
/// last update's policy is checkpointed).
pub async fn learn(
    context: &Context,
    o: &LearnOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<Option<LearnReport>, LearnerError> {
    o.validate()?;
    let budget = o.budget()?;
    let (learner, mut progress, best) = start_or_resume(o)?;
    let csv = o
        .csv
        .as_deref()
        .map(|p| CsvLog::open(p, o.resume))
        .transpose()?;
    let tensorboard = o
        .tensorboard
        .as_deref()
        .map(TensorBoardLog::create)
        .transpose()?;
    // After the logs: the collector waits for the sims to show, up to seconds.
    let node = (o.fleet.home(), o.node_name.as_str());
    let mut collector = Collector::new(context, node, o.fleet.groups(), o.interface)?;
    let run = RunLog::new(csv, o.display, o.total_steps).with_tensorboard(tensorboard);
    collector.set_progress_bar(run.bar());
    let mut log = StatsLog::new(collector.node_mut(), &o.stats_topic, run)?;
    tokio::pin!(stop);
    // A resumed run goes on from the landers as they are.
    if progress.updates == 0 {
        tokio::select! {
            biased;
            _ = &mut stop => return Ok(None),
            started = collector.start_from_seeds() => started?,
        }
    }
    let result = trainer::train(
        learner,
        &mut progress,
        &mut collector,
        &mut log,
        &RunOptions {
            budget,
            seed: o.seed,
            policy: o.policy.clone(),
            checkpoint_every: o.checkpoint_every,
            overlap: o.overlap,
            eval: o.eval.clone(),
            best,
        },
        &mut stop,
    )
    .await?;
    log.run.finish();
    if result.stopped {
        log.run.note(&format!(
            "stopped after {} updates ({} env steps); the policy is saved at {}",
            progress.updates,
            progress.env_steps,
            o.policy.display()
        ));
        return Ok(None);
    }
    let mut report = LearnReport {
        env_steps: progress.env_steps,
        landed_at: result.landed_at,
        verdict: result.verdict(&budget, progress.env_steps),
        best_validation: result.best.clone(),
        served: None,
        link: collector.link(),
    };
    let served = result.served(o.serve, &o.policy, &log.run)?;
    let serving = serve(
        &mut collector,
        &served.actor,
        o.serve_episodes,
        Some((&mut log, &progress)),
    );
    tokio::select! {
        served = serving => report.served = Some(served?),
        _ = &mut stop => {}
    }
    Ok(Some(report))
}

/// Serves `actor` greedily on the landers until `episodes` have ended (None: forever),
/// publishing the running result on the learner's statistics topic when there is one.
async fn serve(
    collector: &mut Collector,
    actor: &Actor,
    episodes: Option<u64>,
    mut log: Option<(&mut StatsLog, &Progress)>,
) -> Result<EvalReport, LearnerError> {
    // Regression: every episode served was kept, so `lander control` grew ~35 MB a minute.
    let mut served = EvalTally::default();
    loop {
        let want = episodes.map_or(1, |n| (n as usize).saturating_sub(served.episodes()).max(1));
        let done = collector
            .fly(actor, false, &mut |eps: &[Finished]| eps.len() >= want)
            .await?;
        served.add_up_to(&done, episodes);
        let report = served.report();
        if let Some((log, progress)) = log.as_mut() {
            log.serving(progress, &report, collector.dropped());
        }
        if episodes.is_some_and(|n| served.episodes() as u64 >= n) {
            return Ok(report);
        }
    }
}

/// `lander control`: serves a saved policy (greedy) on the landers.
pub async fn control(
    context: &Context,
    (learner, _): &(Reinforce, Sidecar),
    (fleet, node, interface): (&Fleet, &str, Interface),
    episodes: Option<u64>,
) -> Result<EvalReport, LearnerError> {
    if fleet.is_empty() || episodes == Some(0) {
        return Err(LearnerError::Options(
            "landers and episodes must be at least 1".into(),
        ));
    }
    let mut collector = Collector::new(context, (fleet.home(), node), fleet.groups(), interface)?;
    serve(&mut collector, &learner.actor, episodes, None).await
}

/// `lander eval`: `episodes` seeded episodes (seed, seed+1, ...) through the sim nodes'
/// reset services, greedy unless `sample`, on as many landers at once as `landers`; the
/// episodes in the order of their seeds.
pub async fn eval(
    context: &Context,
    learner: &Reinforce,
    (fleet, node, interface): (&Fleet, &str, Interface),
    episodes: u64,
    seed: u64,
    sample: bool,
) -> Result<Vec<Finished>, LearnerError> {
    if episodes == 0 || fleet.is_empty() {
        return Err(LearnerError::Options(
            "episodes and landers must be at least 1".into(),
        ));
    }
    let mut collector = Collector::new(context, (fleet.home(), node), fleet.groups(), interface)?;
    let seeds: Vec<u64> = (seed..seed + episodes).collect();
    let pilot = &mut Policy {
        actor: &learner.actor,
        sample,
    };
    Ok(collector.seeded(pilot, &seeds).await?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> LearnOptions {
        LearnOptions {
            reinforce: ReinforceConfig::default(),
            total_steps: 1000,
            extension: Extension::up_to(1000),
            seed: 0,
            continuous: false,
            fleet: Fleet::new("/lander", 1),
            interface: Interface::Auto,
            node_name: "learner".into(),
            policy: "p".into(),
            resume: false,
            init_from: None,
            checkpoint_every: 10,
            overlap: true,
            eval: EvalSchedule::off(),
            csv: None,
            tensorboard: None,
            stats_topic: "/lander/learner/stats".into(),
            serve_episodes: None,
            serve: Serve::Best,
            display: Display::Quiet,
        }
    }

    /// `checkpoint_every` 0 used to panic (a remainder by zero) after the first update.
    #[test]
    fn regression_options_that_would_panic_are_refused_before_dds() {
        assert!(options().validate().is_ok());
        let mut bad = vec![options(); 8];
        bad[0].checkpoint_every = 0;
        bad[1].fleet.landers = 0;
        bad[2].serve_episodes = Some(0);
        bad[3].reinforce.learning_rate = f64::NAN;
        bad[4].reinforce.steps_per_batch = 0;
        bad[5].reinforce.epochs = 0;
        bad[6].eval = EvalSchedule::new(5, 20_000, 0, 32);
        // A cap below the budget.
        bad[7].extension.max_steps = 999;
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }
}
