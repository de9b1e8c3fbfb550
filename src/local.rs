//! In-process landers for the learning core: the simulator core stepped in this process,
//! fed to the same training loop as the landers over ROS topics (no DDS). What `lander
//! bench learn` measures and tunes with: several landers step together with one batched
//! forward pass, and episodes in flight when a batch closes finish under the next policy,
//! as over topics.
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::learn::budget::{Budget, CapBelowBudget, Extension, LandingBar};
use crate::learn::checkpoint::{self, CheckpointError, Progress};
use crate::learn::config::ReinforceConfig;
use crate::learn::landers::Landers;
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::{LearnError, Reinforce};
use crate::learn::report::{Ending, EvalReport, Finished};
use crate::learn::rollout::{act, ActorAction, EpisodeBuilder};
use crate::learn::run_log::{CsvLog, Display, LogError, RunLog};
use crate::learn::serve::Serve;
use crate::learn::trainer::{self, best_at_budget_path, RunOptions, TrainError};
use crate::learn::update_record::{TrainingLog, UpdateRecord};
use crate::learn::validation::EvalSchedule;
use crate::sim::{Action, LanderConfig, LunarLander, Outcome, SimError};

pub struct LocalLanders {
    config: LanderConfig,
    envs: Vec<LunarLander>,
    building: Vec<EpisodeBuilder>,
}

/// The simulator's action for an actor's.
pub fn action(a: ActorAction) -> Action {
    match a {
        ActorAction::Discrete(a) => Action::Discrete(a),
        ActorAction::Continuous([main, side]) => Action::Continuous([main as f64, side as f64]),
    }
}

fn ending(outcome: Option<Outcome>) -> Ending {
    match outcome {
        Some(Outcome::Landed) => Ending::Landed,
        Some(Outcome::Crashed) => Ending::Crashed,
        _ => Ending::Truncated,
    }
}

/// Steps the envs in `live` once with one forward pass; returns the episodes that ended.
fn step_all(
    envs: &mut [LunarLander],
    building: &mut [EpisodeBuilder],
    live: &[usize],
    actor: &Actor,
    sample: bool,
) -> Result<Vec<Finished>, SimError> {
    let obs: Vec<[f32; 8]> = live.iter().map(|&i| envs[i].observation()).collect();
    let decisions = act(actor, &obs, sample);
    let mut actions = live.iter().zip(&decisions).peekable();
    // `live` is in index order: each env meets its action, if it has one.
    let stepping = envs.iter_mut().enumerate().filter_map(|(i, env)| {
        let (_, d) = actions.next_if(|(&j, _)| j == i)?;
        Some((env, action(d.action)))
    });
    let steps = LunarLander::step_many(stepping);
    let mut done = Vec::new();
    for (((&i, o), decision), step) in live.iter().zip(&obs).zip(decisions).zip(steps) {
        let step = step?;
        building[i].act(*o, decision);
        building[i].reward(step.reward);
        if envs[i].is_done() {
            let ending = ending(step.outcome);
            let cut_at = (ending == Ending::Truncated).then(|| envs[i].observation());
            let episode = std::mem::take(&mut building[i])
                .finish(cut_at)
                .expect("every action has its reward");
            done.push(Finished {
                episode,
                ending,
                lander: i,
            });
        }
    }
    Ok(done)
}

impl LocalLanders {
    /// `landers` landers seeded `seed`, `seed + 1`, ... (as `lander sim --landers`).
    pub fn new(config: LanderConfig, landers: usize, seed: u64) -> Result<Self, SimError> {
        Ok(LocalLanders {
            config,
            envs: (0..landers as u64)
                .map(|i| LunarLander::new(config, seed + i))
                .collect::<Result<_, _>>()?,
            building: vec![EpisodeBuilder::default(); landers],
        })
    }

    /// One episode from each of `seeds`, in their order, on fresh landers, `landers` at a
    /// time.
    pub fn seeded(
        &self,
        actor: &Actor,
        seeds: &[u64],
        sample: bool,
    ) -> Result<Vec<Finished>, SimError> {
        let mut done = Vec::with_capacity(seeds.len());
        for chunk in seeds.chunks(self.envs.len().max(1)) {
            let mut envs: Vec<LunarLander> = chunk
                .iter()
                .map(|&s| LunarLander::new(self.config, s))
                .collect::<Result<_, _>>()?;
            let mut building = vec![EpisodeBuilder::default(); envs.len()];
            let mut flown = Vec::with_capacity(chunk.len());
            loop {
                let live: Vec<usize> = (0..envs.len()).filter(|&i| !envs[i].is_done()).collect();
                if live.is_empty() {
                    break;
                }
                flown.extend(step_all(&mut envs, &mut building, &live, actor, sample)?);
            }
            // Lander i flew chunk[i].
            flown.sort_by_key(|f| f.lander);
            done.extend(flown);
        }
        Ok(done)
    }
}

impl Landers for LocalLanders {
    type Error = SimError;

    async fn fly(
        &mut self,
        actor: &Actor,
        sample: bool,
        enough: &mut dyn FnMut(&[Finished]) -> bool,
    ) -> Result<Vec<Finished>, SimError> {
        let all: Vec<usize> = (0..self.envs.len()).collect();
        let mut finished = Vec::new();
        while !enough(&finished) {
            let done = step_all(&mut self.envs, &mut self.building, &all, actor, sample)?;
            for f in &done {
                self.envs[f.lander].reset(None);
            }
            finished.extend(done);
        }
        Ok(finished)
    }

    /// As over topics, the first landers (one per seed, at most all) abandon the training
    /// episodes they were flying and start over; the others' go on afterwards. The
    /// validation episodes fly on landers of their own. Abandoning matters: it drops the
    /// episodes in flight, the long ones most often, and in-process runs that kept them
    /// hovered to the end more often (docs/benchmarks.md).
    async fn evaluate(&mut self, actor: &Actor, seeds: &[u64]) -> Result<Vec<Finished>, SimError> {
        for i in 0..seeds.len().min(self.envs.len()) {
            self.building[i] = EpisodeBuilder::default();
            self.envs[i].reset(None);
        }
        self.seeded(actor, seeds, false)
    }

    fn dropped(&self) -> u64 {
        0
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot open the CSV log {0}")]
    Log(#[from] LogError),
    #[error(transparent)]
    Budget(#[from] CapBelowBudget),
    #[error("cannot start a runtime")]
    Runtime(#[source] std::io::Error),
    #[error(transparent)]
    Train(#[from] TrainError<SimError>),
}

/// What `lander bench learn` runs for every seed.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub reinforce: ReinforceConfig,
    pub lander: LanderConfig,
    pub landers: usize,
    pub total_steps: u64,
    /// Past `total_steps`, while the best validation is below the landing bar.
    pub extension: Extension,
    pub checkpoint_every: u64,
    /// `RunOptions::overlap`.
    pub overlap: bool,
    pub eval: EvalSchedule,
    pub serve: Serve,
    /// Seeds the served policy is reported on (greedy and sampled).
    pub report_seeds: Vec<u64>,
    pub display: Display,
}

/// One seed's run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRun {
    pub seed: i64,
    /// Batch mean return around 100k, 200k, 400k, 600k and 800k steps (those reached).
    pub mean_return: BTreeMap<u64, f64>,
    /// Landed fraction of the last batches.
    pub batch_landed_at_end: f64,
    pub train_wall_s: f64,
    /// The best greedy evaluation on the validation seeds during training.
    pub best_validation: Option<EvalReport>,
    /// Env steps trained (past `total_steps` when the rule went on).
    pub trained_steps: u64,
    /// Env steps at which the best validation first met the landing bar (None: never).
    pub landed_at_steps: Option<u64>,
    /// The policy served at exactly `total_steps` (the best validated one then), greedy on
    /// the report seeds: what a run of exactly `total_steps` serves.
    pub greedy_at_total: EvalReport,
    pub greedy: EvalReport,
    pub sampled: EvalReport,
}

impl BenchRun {
    pub fn summary(&self) -> String {
        let curve: Vec<String> = self
            .mean_return
            .iter()
            .map(|(m, v)| format!("{}k {v:7.1}", m / 1000))
            .collect();
        let e = |r: &EvalReport| {
            format!(
                "mean {:.1} (std {:.1}), landed {:.0}%, crashed {:.0}%, truncated {:.0}%",
                r.mean_return,
                r.std_return,
                100.0 * r.landed,
                100.0 * r.crashed,
                100.0 * r.truncated
            )
        };
        let landed_at = self
            .landed_at_steps
            .map_or("never".to_string(), |n| n.to_string());
        format!(
            "seed {}: {} | batch landed {:.0}% | wall {:.1} s | landed at {landed_at} of {} steps | greedy at the budget {} | greedy {} | sampled {}",
            self.seed,
            curve.join("  "),
            100.0 * self.batch_landed_at_end,
            self.train_wall_s,
            self.trained_steps,
            e(&self.greedy_at_total),
            e(&self.greedy),
            e(&self.sampled)
        )
    }
}

/// The medians over the seeds, beside the runs.
#[derive(Clone, Debug, Serialize)]
pub struct BenchSummary {
    pub runs: Vec<BenchRun>,
    pub median_mean_return_at_end: f64,
    pub median_greedy_mean_return: f64,
    pub min_greedy_landed: f64,
    pub median_train_wall_s: f64,
    /// Seeds whose served policy passes the landing bar on the report seeds: after the
    /// stopping rule, and at exactly `total_steps`.
    pub passed: usize,
    pub passed_at_total: usize,
    /// Median and largest env steps to the bar over the seeds that met it on validation.
    pub median_landed_at_steps: Option<f64>,
    pub max_landed_at_steps: Option<u64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

impl BenchSummary {
    pub fn new(runs: Vec<BenchRun>) -> Self {
        let at_end = |r: &BenchRun| r.mean_return.values().last().copied().unwrap_or(f64::NAN);
        let bar = LandingBar::DEFAULT;
        let landed_at: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.landed_at_steps.map(|n| n as f64))
            .collect();
        BenchSummary {
            median_mean_return_at_end: median(runs.iter().map(at_end).collect()),
            median_greedy_mean_return: median(runs.iter().map(|r| r.greedy.mean_return).collect()),
            min_greedy_landed: runs
                .iter()
                .map(|r| r.greedy.landed)
                .fold(f64::INFINITY, f64::min),
            median_train_wall_s: median(runs.iter().map(|r| r.train_wall_s).collect()),
            passed: runs.iter().filter(|r| bar.passes(&r.greedy)).count(),
            passed_at_total: runs
                .iter()
                .filter(|r| bar.passes(&r.greedy_at_total))
                .count(),
            median_landed_at_steps: Some(median(landed_at.clone())).filter(|m| m.is_finite()),
            max_landed_at_steps: runs.iter().filter_map(|r| r.landed_at_steps).max(),
            runs,
        }
    }
}

/// The console and CSV log, keeping each batch's (env steps, mean return, landed).
struct Recorder {
    run: RunLog,
    batches: Vec<(u64, f64, f64)>,
}

impl TrainingLog for Recorder {
    fn update(&mut self, r: &UpdateRecord, total_steps: u64) {
        self.run.update(r, total_steps);
        self.batches
            .push((r.progress.env_steps, r.update.mean_return, r.landed));
    }
}

/// Mean of the three batches up to the one nearest `mark` (what bench-learn.sh reports).
fn around(batches: &[(u64, f64, f64)], mark: u64, value: impl Fn(&(u64, f64, f64)) -> f64) -> f64 {
    let i = (0..batches.len())
        .min_by_key(|&k| batches[k].0.abs_diff(mark))
        .unwrap_or(0);
    let near = &batches[i.saturating_sub(2)..=i];
    near.iter().map(value).sum::<f64>() / near.len() as f64
}

/// Trains from scratch with `seed` on in-process landers (checkpoints and CSV in `dir`),
/// then reports the served policy on the report seeds.
pub fn bench_run(o: &BenchOptions, seed: i64, dir: &Path) -> Result<BenchRun, BenchError> {
    let budget = Budget::new(o.total_steps, o.extension, o.eval.bar())?;
    let kind = ActorKind::for_continuous(o.lander.continuous);
    let learner = Reinforce::new(kind, o.reinforce.clone(), seed);
    let mut progress = Progress::default();
    // As `lander sim --landers N`: the landers' own seeds are 0..N whatever the learner's.
    let mut landers = LocalLanders::new(o.lander, o.landers, 0)?;
    let csv = CsvLog::open(&dir.join("progress.csv"), false)?;
    let policy = dir.join("policy");
    let mut log = Recorder {
        run: RunLog::new(Some(csv), o.display, o.total_steps),
        batches: Vec::new(),
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .build()
        .map_err(BenchError::Runtime)?;
    let start = Instant::now();
    let result = runtime.block_on(trainer::train(
        learner,
        &mut progress,
        &mut landers,
        &mut log,
        &RunOptions {
            budget,
            seed,
            policy: policy.clone(),
            checkpoint_every: o.checkpoint_every,
            overlap: o.overlap,
            eval: o.eval.clone(),
            best: None,
        },
        std::future::pending(),
    ))?;
    let train_wall_s = start.elapsed().as_secs_f64();
    log.run.finish();
    log.run.note(&result.verdict(&budget, progress.env_steps));
    let best_validation = result.best.clone();
    let landed_at_steps = result.landed_at;
    let served = result.served(o.serve, &policy, &log.run)?;
    let report = |actor: &Actor, sample| -> Result<EvalReport, SimError> {
        let done = landers.seeded(actor, &o.report_seeds, sample)?;
        Ok(EvalReport::from_episodes(&done))
    };
    let greedy = report(&served.actor, false)?;
    // A run that went past the budget kept the best policy as it stood there.
    let at_budget = best_at_budget_path(&policy);
    let greedy_at_total = match o.serve {
        Serve::Best if checkpoint::paths(&at_budget).0.exists() => {
            report(&checkpoint::load(&at_budget)?.0.actor, false)?
        }
        _ => greedy.clone(),
    };
    let marks = [100_000, 200_000, 400_000, 600_000, 800_000];
    let b = &log.batches;
    let mut mean_return: BTreeMap<u64, f64> = marks
        .iter()
        .filter(|&&m| m <= o.total_steps)
        .map(|&m| (m, around(b, m, |x| x.1)))
        .collect();
    if mean_return.is_empty() {
        mean_return.insert(o.total_steps, around(b, o.total_steps, |x| x.1));
    }
    Ok(BenchRun {
        seed,
        mean_return,
        batch_landed_at_end: around(b, o.total_steps, |x| x.2),
        train_wall_s,
        best_validation,
        trained_steps: progress.env_steps,
        landed_at_steps,
        greedy_at_total,
        greedy,
        sampled: report(&served.actor, true)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::config::ReinforceConfig;
    use crate::learn::policy::ActorKind;
    use crate::learn::reinforce::Reinforce;

    fn block_on<F: std::future::Future>(f: F) -> F::Output {
        tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap()
            .block_on(f)
    }

    #[test]
    fn an_evaluation_abandons_the_training_episodes_of_the_landers_it_uses() {
        let learner = Reinforce::new(ActorKind::Categorical, ReinforceConfig::default(), 3);
        let mut landers = LocalLanders::new(LanderConfig::default(), 3, 7).unwrap();
        // Until the first episode ends: the other landers are mid-episode.
        block_on(landers.fly(&learner.actor, true, &mut |f| !f.is_empty())).unwrap();
        let before: Vec<usize> = landers.building.iter().map(|b| b.steps()).collect();
        assert!(
            before[0] + before[1] > 0 && before[2] > 0,
            "pick another seed: {before:?}"
        );
        let done = block_on(landers.evaluate(&learner.actor, &[20_000, 20_001])).unwrap();
        assert_eq!(done.len(), 2);
        let after: Vec<usize> = landers.building.iter().map(|b| b.steps()).collect();
        assert_eq!(
            after,
            vec![0, 0, before[2]],
            "the third lander's episode goes on"
        );
    }

    #[test]
    fn flown_episodes_are_whole_and_replay_on_the_core() {
        let learner = Reinforce::new(ActorKind::Categorical, ReinforceConfig::default(), 3);
        let mut landers = LocalLanders::new(LanderConfig::default(), 3, 7).unwrap();
        let every_lander = |f: &[Finished]| (0..3).all(|i| f.iter().any(|e| e.lander == i));
        let done = block_on(landers.fly(&learner.actor, true, &mut |f| every_lander(f))).unwrap();
        // The first episode of lander i is seed 7 + i: its actions replay to its rewards.
        let first = done.iter().find(|f| f.lander == 1).unwrap();
        let mut env = LunarLander::new(LanderConfig::default(), 8).unwrap();
        let crate::learn::episode::Actions::Discrete(actions) = &first.episode.actions else {
            panic!("discrete")
        };
        for (t, &a) in actions.iter().enumerate() {
            assert_eq!(env.observation(), first.episode.observations[t]);
            let step = env.step(Action::Discrete(a)).unwrap();
            assert_eq!(step.reward as f32, first.episode.rewards[t]);
        }
        assert!(env.is_done());
    }

    #[test]
    fn evaluation_flies_one_greedy_episode_per_seed() {
        let learner = Reinforce::new(ActorKind::Gaussian, ReinforceConfig::default(), 3);
        let config = LanderConfig {
            continuous: true,
            ..Default::default()
        };
        let mut landers = LocalLanders::new(config, 2, 0).unwrap();
        let done = block_on(landers.evaluate(&learner.actor, &[5, 6, 7])).unwrap();
        assert_eq!(done.len(), 3);
        let again = block_on(landers.evaluate(&learner.actor, &[5, 6, 7])).unwrap();
        assert_eq!(done, again, "greedy on the same seeds is deterministic");
    }
}
