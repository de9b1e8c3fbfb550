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
use crate::learn::rollout::{act, ActorAction, Decision, EpisodeBuilder};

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
    #[error(
        "{status_topic} says the lander is {}, but the policy is {actor:?}: {}",
        if *continuous { "continuous" } else { "discrete" },
        if *continuous {
            "learn with --continuous, or serve a policy trained on continuous landers"
        } else {
            "learn without --continuous, or serve a policy trained on discrete landers"
        }
    )]
    ActionSpace {
        status_topic: String,
        continuous: bool,
        actor: ActorKind,
    },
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

/// What to do after taking in a state.
#[derive(Clone, Debug, PartialEq)]
pub enum Next {
    /// Nothing (an old or repeated state, or a terminal state that finished nothing).
    Nothing,
    /// The state needs an action.
    Act,
    /// The sim re-published a state already answered: send this answer again.
    Resend(LanderState, ActorAction),
    /// An episode ended; here it is with its last state.
    Finished(Box<(Episode, LanderState)>),
}

/// Builds whole episodes from one lander's state stream by (episode, step) ids: each action
/// is paired with the state it answered and the reward of the state that followed. Every
/// non-terminal state gets an action (a learner or controller that joins mid-episode still
/// flies the lander), but only episodes followed from step 0 are returned; one whose stream
/// breaks (a sim restart, a lost state) is dropped.
#[derive(Debug, Default)]
pub struct EpisodeStream {
    building: EpisodeBuilder,
    /// Whether the episode in progress was followed from its first state.
    tracked: bool,
    /// The state answered last, and the answer.
    answered: Option<(LanderState, ActorAction)>,
    /// A state waiting for an action.
    waiting: Option<LanderState>,
    /// States of episodes below this id are old news (set after a reset call).
    floor: u64,
    pub dropped: u64,
}

impl EpisodeStream {
    pub fn waiting(&self) -> Option<&LanderState> {
        self.waiting.as_ref()
    }

    /// Records the decision sent for the waiting state; returns that state.
    pub fn answered(&mut self, decision: Decision) -> LanderState {
        let state = self.waiting.take().expect("answer only a waiting state");
        if self.tracked {
            self.building.act(state.observation(), decision);
        }
        self.answered = Some((state.clone(), decision.action));
        state
    }

    /// Starts over from `state` (what a reset call returned), ignoring older episodes.
    pub fn restart_with(&mut self, state: LanderState) {
        self.floor = state.episode;
        self.start(state);
    }

    fn start(&mut self, state: LanderState) -> Next {
        self.building = EpisodeBuilder::default();
        self.answered = None;
        self.tracked = state.step == 0;
        self.waiting = None;
        if state.is_last() {
            return Next::Nothing;
        }
        self.waiting = Some(state);
        Next::Act
    }

    pub fn receive(&mut self, state: LanderState) -> Next {
        if state.episode < self.floor {
            return Next::Nothing;
        }
        if let Some((last, action)) = &self.answered {
            if (state.episode, state.step) == (last.episode, last.step) {
                return Next::Resend(state, *action);
            }
            if state.episode == last.episode && state.step == last.step + 1 {
                self.answered = None;
                if self.tracked {
                    self.building.reward(state.reward);
                }
                if !state.is_last() {
                    self.waiting = Some(state);
                    return Next::Act;
                }
                let building = std::mem::take(&mut self.building);
                return match building.finish().filter(|_| self.tracked) {
                    Some(ep) => Next::Finished(Box::new((ep, state))),
                    None => Next::Nothing,
                };
            }
        }
        if self
            .waiting
            .as_ref()
            .is_some_and(|w| (w.episode, w.step) == (state.episode, state.step))
        {
            return Next::Nothing; // re-published before we answered
        }
        // Anything else breaks the episode in progress.
        if self.tracked && (self.building.steps() > 0 || self.answered.is_some()) {
            self.dropped += 1;
        }
        self.start(state)
    }
}

fn send(client: &LanderClient, state: &LanderState, action: ActorAction) {
    let (a, throttle) = match action {
        ActorAction::Discrete(a) => (a as i32, [0.0; 2]),
        ActorAction::Continuous(t) => (0, t),
    };
    client.answer(state, a, throttle);
}

/// One lander as the collector sees it.
struct Slot {
    client: LanderClient,
    stream: EpisodeStream,
}

impl Slot {
    /// Fails on a status saying the lander reads the other kind of command: the actor's
    /// answers would otherwise all fly as no-ops. The first status that agrees ends the
    /// checking (the status reader is dropped).
    fn check_action_space(&mut self, actor: &Actor) -> Result<(), LearnerError> {
        if let Some(status) = self.client.try_status() {
            if status.continuous != (actor.kind == ActorKind::Gaussian) {
                return Err(LearnerError::ActionSpace {
                    status_topic: self.client.topics().status.clone(),
                    continuous: status.continuous,
                    actor: actor.kind,
                });
            }
            self.client.stop_status();
        }
        Ok(())
    }

    fn receive(&mut self, state: LanderState, finished: &mut Vec<(Episode, LanderState)>) {
        match self.stream.receive(state) {
            Next::Resend(state, action) => send(&self.client, &state, action),
            Next::Finished(done) => finished.push(*done),
            Next::Act | Next::Nothing => {}
        }
    }
}

pub struct Collector {
    slots: Vec<Slot>,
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
                    stream: EpisodeStream::default(),
                })
            })
            .collect::<Result<Vec<_>, LearnerError>>()?;
        Ok(Collector { slots })
    }

    /// Episodes thrown away because their stream broke.
    pub fn dropped(&self) -> u64 {
        self.slots.iter().map(|s| s.stream.dropped).sum()
    }

    /// Runs until `enough` says the finished episodes suffice; one forward pass answers
    /// every lander with a state waiting.
    pub async fn run(
        &mut self,
        actor: &Actor,
        sample: bool,
        mut enough: impl FnMut(&[(Episode, LanderState)]) -> bool,
    ) -> Result<Vec<(Episode, LanderState)>, LearnerError> {
        let mut finished = Vec::new();
        while !enough(&finished) {
            // Everything already delivered, without waiting.
            for slot in &mut self.slots {
                slot.check_action_space(actor)?;
                while let Some(state) = slot.client.try_next_state()? {
                    slot.receive(state, &mut finished);
                }
            }
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&i| self.slots[i].stream.waiting().is_some())
                .collect();
            if waiting.is_empty() {
                let (next, i) = {
                    let futures = self.slots.iter().map(|s| Box::pin(s.client.next_state()));
                    let (next, i, _) = select_all(futures).await;
                    (next, i)
                };
                match next {
                    Ok(state) => self.slots[i].receive(state, &mut finished),
                    // A sim that went quiet may come back (a restart): keep waiting.
                    Err(e @ ClientError::Silent { .. }) => eprintln!("warning: {e}; still waiting"),
                    Err(e) => return Err(e.into()),
                }
                continue;
            }
            let obs: Vec<[f32; 8]> = waiting
                .iter()
                .map(|&i| {
                    self.slots[i]
                        .stream
                        .waiting()
                        .expect("waiting")
                        .observation()
                })
                .collect();
            for (&i, decision) in waiting.iter().zip(act(actor, &obs, sample)) {
                let slot = &mut self.slots[i];
                let state = slot.stream.answered(decision);
                send(&slot.client, &state, decision.action);
            }
        }
        Ok(finished)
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
            Reinforce::new(kind, o.reinforce.clone(), o.seed),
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
        let lr = learner
            .config
            .learning_rate_at(progress.env_steps, o.total_steps);
        learner.set_learning_rate(lr);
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
            episodes_dropped: collector.dropped(),
            mean_return: update.mean_return,
            loss: update.loss,
            steps_per_s: rate,
        });
        let summary = format!(
            "{:>8}/{} steps, {:>6.0} steps/s, mean return {:>7.1}, episodes {:>6}, max w {:.1}",
            progress.env_steps,
            o.total_steps,
            rate,
            update.mean_return,
            progress.episodes,
            update.max_weight
        );
        if o.progress_bar && std::io::stderr().is_terminal() {
            let width = 30;
            let filled = ((progress.env_steps.min(o.total_steps) as f64 / o.total_steps as f64)
                * width as f64) as usize;
            eprint!(
                "\r[{}{}] {summary}",
                "#".repeat(filled),
                " ".repeat(width - filled)
            );
        } else if o.progress_bar && progress.updates % 10 == 0 {
            eprintln!("{summary}");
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
                episodes_dropped: collector.dropped(),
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
    (learner, sidecar): &(Reinforce, checkpoint::Sidecar),
    namespace: &str,
    landers: usize,
    episodes: Option<u64>,
) -> Result<EvalReport, LearnerError> {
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
    learner: &Reinforce,
    namespace: &str,
    episodes: u64,
    seed: u64,
    sample: bool,
) -> Result<EvalReport, LearnerError> {
    let mut collector = Collector::new(context, lander_topics(namespace, 1), "evaluator")?;
    let mut done = Vec::new();
    for i in 0..episodes {
        let first = collector.slots[0].client.reset(Some(seed + i)).await?;
        collector.slots[0].stream.restart_with(first);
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

    fn state(episode: u64, step: u32, reward: f64, last: bool) -> LanderState {
        LanderState {
            episode,
            step,
            reward,
            terminated: last,
            x: step as f32,
            ..Default::default()
        }
    }

    fn fly(stream: &mut EpisodeStream, s: LanderState) -> Next {
        let next = stream.receive(s);
        if next == Next::Act {
            stream.answered(Decision {
                action: ActorAction::Discrete(2),
                log_prob: -1.0,
            });
        }
        next
    }

    #[test]
    fn pairs_actions_with_the_following_rewards() {
        let mut st = EpisodeStream::default();
        assert_eq!(fly(&mut st, state(1, 0, 0.0, false)), Next::Act);
        assert_eq!(fly(&mut st, state(1, 1, 1.5, false)), Next::Act);
        let Next::Finished(done) = fly(&mut st, state(1, 2, -100.0, true)) else {
            panic!("episode should finish")
        };
        let (ep, last) = *done;
        assert_eq!(ep.rewards, vec![1.5, -100.0]);
        assert_eq!(
            ep.observations.iter().map(|o| o[0]).collect::<Vec<_>>(),
            vec![0.0, 1.0]
        );
        assert_eq!((last.episode, last.step), (1, 2));
        assert_eq!(st.dropped, 0);
    }

    #[test]
    fn a_sim_restart_drops_the_broken_episode() {
        let mut st = EpisodeStream::default();
        fly(&mut st, state(7, 0, 0.0, false));
        fly(&mut st, state(7, 1, 0.5, false));
        // The sim restarted: episode ids begin again at 1.
        assert_eq!(fly(&mut st, state(1, 0, 0.0, false)), Next::Act);
        assert_eq!(st.dropped, 1);
        // A lost state (step 2 never seen) breaks the new one too; the lander is still flown.
        fly(&mut st, state(1, 1, 0.1, false));
        assert_eq!(fly(&mut st, state(1, 3, 0.1, false)), Next::Act);
        assert_eq!(st.dropped, 2);
        // ...but nothing is learnt from it.
        assert_eq!(fly(&mut st, state(1, 4, 0.1, true)), Next::Nothing);
        assert_eq!(fly(&mut st, state(2, 0, 0.0, false)), Next::Act);
        assert!(matches!(
            fly(&mut st, state(2, 1, 1.0, true)),
            Next::Finished(_)
        ));
    }

    #[test]
    fn a_republished_state_gets_the_same_answer_again() {
        let mut st = EpisodeStream::default();
        fly(&mut st, state(3, 0, 0.0, false));
        assert!(matches!(
            st.receive(state(3, 0, 0.0, false)),
            Next::Resend(_, ActorAction::Discrete(2))
        ));
        assert_eq!(fly(&mut st, state(3, 1, 0.2, false)), Next::Act);
        assert_eq!(st.dropped, 0);
    }

    #[test]
    fn joining_mid_episode_flies_but_does_not_learn() {
        let mut st = EpisodeStream::default();
        assert_eq!(fly(&mut st, state(4, 37, 0.0, false)), Next::Act);
        assert_eq!(fly(&mut st, state(4, 38, 0.5, true)), Next::Nothing);
        assert_eq!(st.dropped, 0);
    }

    #[test]
    fn after_a_reset_call_older_episodes_are_ignored() {
        let mut st = EpisodeStream::default();
        st.restart_with(state(9, 0, 0.0, false));
        // The auto-reset state of the episode before arrives late.
        assert_eq!(st.receive(state(8, 0, 0.0, false)), Next::Nothing);
        assert_eq!(st.waiting().map(|s| s.episode), Some(9));
    }
}
