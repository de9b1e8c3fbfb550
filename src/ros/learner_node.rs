//! `lander learn`, `lander control`, `lander eval`: REINFORCE over topic traffic, then the
//! greedy policy as a controller.
//!
//! The learner sees the sim only through its topics (`collector.rs`, one node for every
//! lander it drives); a training run is collect → update → log (`training_log.rs`) →
//! checkpoint.
use std::path::PathBuf;
use std::time::{Duration, Instant};

use ros2_client::Context;
use serde::Serialize;

use super::collector::{lander_topics, CollectError, Collector};
use super::msgs::{LanderState, OUTCOME_CRASHED, OUTCOME_LANDED};
use super::setup::SetupError;
use super::training_log::{CsvLog, Display, LogError, TrainingLog};
use crate::learn::checkpoint::{self, CheckpointError, Progress, Sidecar};
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::{Episode, LearnError, Reinforce, ReinforceConfig};

#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    #[error(transparent)]
    Collect(#[from] CollectError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot open the CSV log {0}")]
    Log(#[from] LogError),
    #[error("{0}")]
    Options(String),
}

/// Hyperparameters and run options of `lander learn`.
#[derive(Clone, Debug)]
pub struct LearnOptions {
    pub reinforce: ReinforceConfig,
    pub total_steps: u64,
    pub seed: i64,
    pub continuous: bool,
    pub namespace: String,
    pub landers: usize,
    /// Checkpoint path (NAME.safetensors + NAME.json).
    pub policy: PathBuf,
    pub resume: bool,
    pub checkpoint_every: u64,
    pub csv: Option<PathBuf>,
    pub stats_topic: String,
    /// After training: serve the greedy policy for this many episodes (None: until Ctrl-C).
    pub serve_episodes: Option<u64>,
    pub display: Display,
}

impl LearnOptions {
    /// Refuses what would panic or never finish, before DDS starts.
    pub fn validate(&self) -> Result<(), LearnerError> {
        self.reinforce.validate()?;
        let positive = [
            ("landers", self.landers as u64),
            ("checkpoint_every", self.checkpoint_every),
            ("serve_episodes", self.serve_episodes.unwrap_or(1)),
        ];
        for (name, value) in positive {
            if value == 0 {
                return Err(LearnerError::Options(format!("{name} must be at least 1")));
            }
        }
        Ok(())
    }
}

/// Outcome counts of greedy (or sampled) episodes.
#[derive(Clone, Debug, Default, Serialize)]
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
    pub fn from_episodes(done: &[(Episode, LanderState)]) -> Self {
        let n = done.len().max(1) as f64;
        let returns: Vec<f64> = done.iter().map(|(e, _)| e.total_reward()).collect();
        let mean = returns.iter().sum::<f64>() / n;
        let frac = |code: u8| done.iter().filter(|(_, s)| s.outcome == code).count() as f64 / n;
        EvalReport {
            episodes: done.len(),
            mean_return: mean,
            std_return: (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt(),
            landed: frac(OUTCOME_LANDED),
            crashed: frac(OUTCOME_CRASHED),
            truncated: done.iter().filter(|(_, s)| s.truncated).count() as f64 / n,
            mean_length: done.iter().map(|(e, _)| e.len() as f64).sum::<f64>() / n,
        }
    }
}

/// The learner of a fresh run, or of the run saved at `o.policy`.
fn start_or_resume(o: &LearnOptions) -> Result<(Reinforce, Progress), LearnerError> {
    let kind = ActorKind::for_continuous(o.continuous);
    if !o.resume {
        return Ok((
            Reinforce::new(kind, o.reinforce.clone(), o.seed),
            Progress::default(),
        ));
    }
    let (learner, sidecar) = checkpoint::load(&o.policy)?;
    if learner.actor.kind != kind {
        return Err(LearnerError::Options(format!(
            "{} holds a {:?} actor, but the lander is {}",
            o.policy.display(),
            learner.actor.kind,
            if o.continuous {
                "continuous"
            } else {
                "discrete"
            }
        )));
    }
    Ok((learner, sidecar.progress))
}

/// Trains, checkpoints, then serves the greedy policy. Returns the serving report.
pub async fn learn(context: &Context, o: &LearnOptions) -> Result<EvalReport, LearnerError> {
    o.validate()?;
    let (mut learner, mut progress) = start_or_resume(o)?;
    let csv = o
        .csv
        .as_deref()
        .map(|p| CsvLog::open(p, o.resume))
        .transpose()?;
    let mut collector = Collector::new(context, "learner", lander_topics(&o.namespace, o.landers))?;
    let mut log = TrainingLog::new(
        collector.node_mut(),
        &o.stats_topic,
        csv,
        o.display,
        o.total_steps,
    )?;
    collector.set_progress_bar(log.bar());
    let start = Instant::now() - Duration::from_secs_f64(progress.wall_seconds);
    let batch = learner.config.steps_per_batch;
    while progress.env_steps < o.total_steps {
        let t = Instant::now();
        let episodes: Vec<Episode> = collector
            .run(&learner.actor, true, |eps| {
                eps.iter().map(|(e, _)| e.len()).sum::<usize>() >= batch
            })
            .await?
            .into_iter()
            .map(|(e, _)| e)
            .collect();
        let lr = learner
            .config
            .learning_rate_at(progress.env_steps, o.total_steps);
        learner.set_learning_rate(lr);
        let update = learner.update(&episodes)?;
        progress.record(&update, start.elapsed().as_secs_f64());
        let rate = update.steps as f64 / t.elapsed().as_secs_f64();
        log.update(
            &progress,
            &update,
            lr,
            rate,
            collector.dropped(),
            o.total_steps,
        );
        if progress.updates % o.checkpoint_every == 0 {
            checkpoint::save(&learner, o.seed, &progress, &o.policy)?;
        }
    }
    log.finish();
    checkpoint::save(&learner, o.seed, &progress, &o.policy)?;
    serve(
        &mut collector,
        &learner.actor,
        o.serve_episodes,
        Some((&mut log, &progress)),
    )
    .await
}

/// Serves `actor` greedily on the landers until `episodes` have ended (None: forever),
/// publishing the running result on the learner's statistics topic when there is one.
async fn serve(
    collector: &mut Collector,
    actor: &Actor,
    episodes: Option<u64>,
    mut log: Option<(&mut TrainingLog, &Progress)>,
) -> Result<EvalReport, LearnerError> {
    let mut served: Vec<(Episode, LanderState)> = Vec::new();
    loop {
        let want = episodes.map_or(1, |n| (n as usize).saturating_sub(served.len()).max(1));
        let done = collector.run(actor, false, |eps| eps.len() >= want).await?;
        served.extend(done);
        let report = EvalReport::from_episodes(&served);
        if let Some((log, progress)) = log.as_mut() {
            log.serving(
                progress,
                served.len() as u64,
                report.mean_return,
                collector.dropped(),
            );
        }
        if episodes.is_some_and(|n| served.len() as u64 >= n) {
            return Ok(report);
        }
    }
}

/// `lander control`: serves a saved policy (greedy) on the landers.
pub async fn control(
    context: &Context,
    (learner, _): &(Reinforce, Sidecar),
    namespace: &str,
    landers: usize,
    episodes: Option<u64>,
) -> Result<EvalReport, LearnerError> {
    if landers == 0 || episodes == Some(0) {
        return Err(LearnerError::Options(
            "landers and episodes must be at least 1".into(),
        ));
    }
    let mut collector = Collector::new(context, "controller", lander_topics(namespace, landers))?;
    serve(&mut collector, &learner.actor, episodes, None).await
}

/// `lander eval`: `episodes` seeded episodes (seed, seed+1, ...) through the sim node's reset
/// service, greedy unless `sample`.
pub async fn eval(
    context: &Context,
    learner: &Reinforce,
    namespace: &str,
    episodes: u64,
    seed: u64,
    sample: bool,
) -> Result<EvalReport, LearnerError> {
    if episodes == 0 {
        return Err(LearnerError::Options("episodes must be at least 1".into()));
    }
    let mut collector = Collector::new(context, "evaluator", lander_topics(namespace, 1))?;
    let mut done = Vec::new();
    for i in 0..episodes {
        collector.reset(0, Some(seed + i)).await?;
        done.extend(
            collector
                .run(&learner.actor, sample, |eps| !eps.is_empty())
                .await?,
        );
    }
    Ok(EvalReport::from_episodes(&done))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> LearnOptions {
        LearnOptions {
            reinforce: ReinforceConfig::default(),
            total_steps: 1000,
            seed: 0,
            continuous: false,
            namespace: "/lander".into(),
            landers: 1,
            policy: "p".into(),
            resume: false,
            checkpoint_every: 10,
            csv: None,
            stats_topic: "/lander/learner/stats".into(),
            serve_episodes: None,
            display: Display::Quiet,
        }
    }

    /// `checkpoint_every` 0 used to panic (a remainder by zero) after the first update.
    #[test]
    fn regression_options_that_would_panic_are_refused_before_dds() {
        assert!(options().validate().is_ok());
        let mut bad = vec![options(); 5];
        bad[0].checkpoint_every = 0;
        bad[1].landers = 0;
        bad[2].serve_episodes = Some(0);
        bad[3].reinforce.learning_rate = f64::NAN;
        bad[4].reinforce.steps_per_batch = 0;
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }
}
