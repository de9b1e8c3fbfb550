//! `lander learn`, `lander control`, `lander eval`: REINFORCE over topic traffic, then the
//! greedy policy as a controller.
//!
//! The learner sees the sim only through its topics. It drives one or more landers in
//! lock-step (one forward pass for every lander with a state waiting), builds whole episodes
//! by (episode, step) ids, and drops an episode whose stream breaks (a sim node restarted, a
//! state went missing) instead of learning from it.
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use futures::future::select_all;
use ros2_client::{Context, Name, NodeName, NodeOptions, Publisher};
use serde::Serialize;

use super::client::{ClientError, LanderClient, LanderTopics};
use super::msgs::{LanderState, LearnerStats, Time, OUTCOME_CRASHED, OUTCOME_LANDED};
use super::qos::default_qos;
use crate::learn::checkpoint::{self, CheckpointError, Progress};
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::{Episode, LearnError, Reinforce, ReinforceConfig};
use crate::learn::rollout::{act, ActorAction, EpisodeBuilder};

#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot create the learner node: {0}")]
    Create(String),
    #[error("{path}: {source}")]
    Log {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Config(String),
}

/// The landers to drive: `namespace` for one, `namespace_0 .. namespace_{n-1}` for several
/// (what `lander sim --landers n` creates).
pub fn lander_topics(namespace: &str, landers: usize) -> Vec<LanderTopics> {
    if landers == 1 {
        vec![LanderTopics::in_namespace(namespace)]
    } else {
        (0..landers)
            .map(|i| {
                LanderTopics::in_namespace(&format!("{}_{i}", namespace.trim_end_matches('/')))
            })
            .collect()
    }
}

/// One lander as the collector sees it.
struct Slot {
    client: LanderClient,
    building: EpisodeBuilder,
    /// (episode, step) of the state answered last, and the answer (re-sent if the sim
    /// re-publishes that state because our answer was lost).
    answered: Option<(u64, u32, ActorAction)>,
    /// A state waiting for an action.
    waiting: Option<LanderState>,
    /// States of episodes below this id are old news (set after a reset call).
    floor: u64,
}

/// Finished episodes of one lander, and what was thrown away.
#[derive(Default)]
struct Harvest {
    episodes: Vec<(Episode, LanderState)>,
    dropped: u64,
}

impl Slot {
    fn answer(&mut self, action: ActorAction) {
        let state = self.waiting.take().expect("answer only waiting states");
        let (a, throttle) = match action {
            ActorAction::Discrete(a) => (a as i32, [0.0; 2]),
            ActorAction::Continuous(t) => (0, t),
        };
        self.client.answer(&state, a, throttle);
        self.building.act(state.observation(), action);
        self.answered = Some((state.episode, state.step, action));
    }

    /// Takes in one state from the sim.
    fn receive(&mut self, state: LanderState, harvest: &mut Harvest) {
        if state.episode < self.floor {
            return;
        }
        if let Some((e, k, action)) = self.answered {
            if (state.episode, state.step) == (e, k) {
                // The sim re-published a state we answered: our answer was lost.
                let (a, throttle) = match action {
                    ActorAction::Discrete(a) => (a as i32, [0.0; 2]),
                    ActorAction::Continuous(t) => (0, t),
                };
                self.client.answer(&state, a, throttle);
                return;
            }
            if state.episode == e && state.step == k + 1 {
                self.building.reward(state.reward);
                self.answered = None;
                if state.is_last() {
                    if let Some(ep) = std::mem::take(&mut self.building).finish() {
                        harvest.episodes.push((ep, state));
                    }
                } else {
                    self.waiting = Some(state);
                }
                return;
            }
        }
        if self
            .waiting
            .as_ref()
            .is_some_and(|w| (w.episode, w.step) == (state.episode, state.step))
        {
            return; // a re-published state we have not answered yet
        }
        // Anything else breaks the episode being built, unless it is a fresh start.
        if self.building.steps() > 0 || self.answered.is_some() {
            harvest.dropped += 1;
        }
        self.building = EpisodeBuilder::default();
        self.answered = None;
        self.waiting = (state.step == 0 && !state.is_last()).then_some(state);
    }
}

pub struct Collector {
    slots: Vec<Slot>,
    pub dropped: u64,
}

impl Collector {
    pub fn new(
        context: &Context,
        topics: Vec<LanderTopics>,
        node_base: &str,
    ) -> Result<Self, LearnerError> {
        let slots = topics
            .into_iter()
            .enumerate()
            .map(|(i, t)| {
                let name = NodeName::new("/lander", &format!("{node_base}_{i}"))
                    .map_err(|e| LearnerError::Create(format!("{e:?}")))?;
                Ok(Slot {
                    client: LanderClient::new(context, name, t)?,
                    building: EpisodeBuilder::default(),
                    answered: None,
                    waiting: None,
                    floor: 0,
                })
            })
            .collect::<Result<Vec<_>, LearnerError>>()?;
        Ok(Collector { slots, dropped: 0 })
    }

    /// Runs until `enough` says the finished episodes suffice; one forward pass answers
    /// every lander with a state waiting.
    pub async fn run(
        &mut self,
        actor: &Actor,
        sample: bool,
        mut enough: impl FnMut(&[(Episode, LanderState)]) -> bool,
    ) -> Result<Vec<(Episode, LanderState)>, LearnerError> {
        let mut harvest = Harvest::default();
        while !enough(&harvest.episodes) {
            // Everything already delivered, without waiting.
            for slot in &mut self.slots {
                while let Some(state) = slot.client.try_next_state()? {
                    slot.receive(state, &mut harvest);
                }
            }
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&i| self.slots[i].waiting.is_some())
                .collect();
            if waiting.is_empty() {
                let next = select_all(self.slots.iter().map(|s| Box::pin(s.client.next_state())));
                let (state, i, _) = next.await;
                self.slots[i].receive(state?, &mut harvest);
                continue;
            }
            let obs: Vec<[f32; 8]> = waiting
                .iter()
                .map(|&i| {
                    self.slots[i]
                        .waiting
                        .as_ref()
                        .expect("waiting")
                        .observation()
                })
                .collect();
            for (&i, action) in waiting.iter().zip(act(actor, &obs, sample)) {
                self.slots[i].answer(action);
            }
        }
        self.dropped += harvest.dropped;
        Ok(harvest.episodes)
    }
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
    pub progress_bar: bool,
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

fn wall_time() -> Time {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_nanos(now.as_nanos() as u64)
}

struct StatsOut {
    _node: ros2_client::Node,
    publisher: Publisher<LearnerStats>,
}

impl StatsOut {
    fn new(context: &Context, topic: &str) -> Result<Self, LearnerError> {
        let create = |e: String| LearnerError::Create(e);
        let mut node = context
            .new_node(
                NodeName::new("/lander", "learner").map_err(|e| create(format!("{e:?}")))?,
                NodeOptions::new().enable_rosout(true),
            )
            .map_err(|e| create(format!("{e:?}")))?;
        let topic = node
            .create_topic(
                &Name::parse(topic).map_err(|e| create(format!("{e:?}")))?,
                LearnerStats::type_name(),
                &default_qos(),
            )
            .map_err(|e| create(format!("{e:?}")))?;
        let publisher = node
            .create_publisher(&topic, None)
            .map_err(|e| create(format!("{e:?}")))?;
        Ok(StatsOut {
            _node: node,
            publisher,
        })
    }

    fn publish(&self, stats: LearnerStats) {
        let _ = self.publisher.publish(stats);
    }
}

fn open_csv(path: &Path, append: bool) -> Result<std::fs::File, LearnerError> {
    let err = |source| LearnerError::Log {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let fresh = !append || !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(append)
        .write(true)
        .truncate(!append)
        .open(path)
        .map_err(err)?;
    if fresh {
        writeln!(f, "env_steps,wall_seconds,mean_return,episodes,loss").map_err(err)?;
    }
    Ok(f)
}

/// Trains, checkpoints, then serves the greedy policy. Returns the serving report.
pub async fn learn(context: &Context, o: &LearnOptions) -> Result<EvalReport, LearnerError> {
    let kind = ActorKind::for_continuous(o.continuous);
    let (mut learner, mut progress) = if o.resume {
        let (l, sidecar) = checkpoint::load(&o.policy)?;
        if l.actor.kind != kind {
            return Err(LearnerError::Config(format!(
                "{} holds a {:?} actor, but the lander is {}",
                o.policy.display(),
                l.actor.kind,
                if o.continuous {
                    "continuous"
                } else {
                    "discrete"
                }
            )));
        }
        (l, sidecar.progress)
    } else {
        (
            Reinforce::new(kind, o.reinforce.clone(), o.seed)?,
            Progress::default(),
        )
    };
    let mut csv = o
        .csv
        .as_deref()
        .map(|p| open_csv(p, o.resume))
        .transpose()?;
    let stats = StatsOut::new(context, &o.stats_topic)?;
    let mut collector = Collector::new(context, lander_topics(&o.namespace, o.landers), "learner")?;
    let start = Instant::now() - Duration::from_secs_f64(progress.wall_seconds);
    let batch = learner.config.steps_per_batch;
    while progress.env_steps < o.total_steps {
        let t = Instant::now();
        let done = collector
            .run(&learner.actor, true, |eps| {
                eps.iter().map(|(e, _)| e.len()).sum::<usize>() >= batch
            })
            .await?;
        let episodes: Vec<Episode> = done.into_iter().map(|(e, _)| e).collect();
        let update = learner.update(&episodes)?;
        progress.env_steps += update.steps as u64;
        progress.updates += 1;
        progress.episodes += update.episodes as u64;
        progress.mean_return = update.mean_return;
        progress.wall_seconds = start.elapsed().as_secs_f64();
        let rate = update.steps as f64 / t.elapsed().as_secs_f64();
        if let Some(f) = csv.as_mut() {
            let _ = writeln!(
                f,
                "{},{:.3},{:.3},{},{:.6}",
                progress.env_steps,
                progress.wall_seconds,
                update.mean_return,
                progress.episodes,
                update.loss
            );
        }
        stats.publish(LearnerStats {
            stamp: wall_time(),
            phase: "training".into(),
            env_steps: progress.env_steps,
            updates: progress.updates,
            episodes: progress.episodes,
            episodes_dropped: collector.dropped,
            mean_return: update.mean_return,
            loss: update.loss,
            steps_per_s: rate,
        });
        if o.progress_bar && std::io::stderr().is_terminal() {
            let width = 30;
            let filled = ((progress.env_steps.min(o.total_steps) as f64 / o.total_steps as f64)
                * width as f64) as usize;
            eprint!(
                "\r[{}{}] {:>8}/{} steps  {:>6.0} steps/s  mean return {:>7.1}  episodes {:>6}",
                "#".repeat(filled),
                " ".repeat(width - filled),
                progress.env_steps,
                o.total_steps,
                rate,
                update.mean_return,
                progress.episodes
            );
        } else if o.progress_bar && progress.updates % 10 == 0 {
            eprintln!(
                "{}/{} steps, {:.0} steps/s, mean return {:.1}, episodes {}",
                progress.env_steps, o.total_steps, rate, update.mean_return, progress.episodes
            );
        }
        if progress.updates % o.checkpoint_every == 0 {
            checkpoint::save(&learner, o.seed, &progress, &o.policy)?;
        }
    }
    if o.progress_bar && std::io::stderr().is_terminal() {
        eprintln!();
    }
    checkpoint::save(&learner, o.seed, &progress, &o.policy)?;
    serve(
        &mut collector,
        &learner.actor,
        o.serve_episodes,
        Some(&stats),
        &progress,
    )
    .await
}

/// Serves `actor` greedily on the landers until `episodes` have ended (None: forever).
async fn serve(
    collector: &mut Collector,
    actor: &Actor,
    episodes: Option<u64>,
    stats: Option<&StatsOut>,
    progress: &Progress,
) -> Result<EvalReport, LearnerError> {
    let mut served: Vec<(Episode, LanderState)> = Vec::new();
    loop {
        let want = episodes
            .map_or(1, |n| n as usize - served.len().min(n as usize))
            .max(1);
        let done = collector.run(actor, false, |eps| eps.len() >= want).await?;
        served.extend(done);
        let report = EvalReport::from_episodes(&served);
        if let Some(s) = stats {
            s.publish(LearnerStats {
                stamp: wall_time(),
                phase: "serving".into(),
                env_steps: progress.env_steps,
                updates: progress.updates,
                episodes: served.len() as u64,
                episodes_dropped: collector.dropped,
                mean_return: report.mean_return,
                loss: 0.0,
                steps_per_s: 0.0,
            });
        }
        if episodes.is_some_and(|n| served.len() as u64 >= n) {
            return Ok(report);
        }
    }
}

/// `lander control`: serves a saved policy (greedy) on the landers.
pub async fn control(
    context: &Context,
    policy: &Path,
    namespace: &str,
    landers: usize,
    episodes: Option<u64>,
) -> Result<EvalReport, LearnerError> {
    tch::set_num_threads(1);
    let (learner, sidecar) = checkpoint::load(policy)?;
    let mut collector = Collector::new(context, lander_topics(namespace, landers), "controller")?;
    serve(
        &mut collector,
        &learner.actor,
        episodes,
        None,
        &sidecar.progress,
    )
    .await
}

/// `lander eval`: `episodes` seeded episodes (seed, seed+1, ...) through the sim node's reset
/// service, greedy unless `sample`.
pub async fn eval(
    context: &Context,
    policy: &Path,
    namespace: &str,
    episodes: u64,
    seed: u64,
    sample: bool,
) -> Result<EvalReport, LearnerError> {
    tch::set_num_threads(1);
    let (learner, _) = checkpoint::load(policy)?;
    let mut collector = Collector::new(context, lander_topics(namespace, 1), "evaluator")?;
    let mut done = Vec::new();
    for i in 0..episodes {
        let first = collector.slots[0].client.reset(Some(seed + i)).await?;
        collector.restart_with(first);
        done.extend(
            collector
                .run(&learner.actor, sample, |eps| !eps.is_empty())
                .await?,
        );
    }
    Ok(EvalReport::from_episodes(&done))
}

impl Collector {
    /// Starts building from `state` (the answer of a reset call) on the first lander,
    /// abandoning whatever was in progress there.
    fn restart_with(&mut self, state: LanderState) {
        let slot = &mut self.slots[0];
        slot.building = EpisodeBuilder::default();
        slot.answered = None;
        slot.floor = state.episode;
        slot.waiting = Some(state);
    }
}
