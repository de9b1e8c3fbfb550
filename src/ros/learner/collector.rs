//! Drives several landers in lock-step from one node: one batched forward pass for every
//! lander with a state waiting, whole episodes out. What pairs states with actions is
//! `episode_stream.rs`; this module only moves messages.
use std::future::Future;
use std::pin::Pin;
use std::time::{Duration, Instant};

use futures::future::select_all;
use indicatif::ProgressBar;
use ros2_client::{Context, Node, NodeOptions};

use crate::learn::policy::{Actor, ActorKind};
use crate::learn::report::{Ending, Finished};
use crate::learn::rollout::{act, ActorAction, Decision};
use crate::learn::trainer::Landers;
use crate::ros::graph::msgs::{
    LanderState, LanderStates, ThrustCommand, ThrustCommands, OUTCOME_CRASHED, OUTCOME_LANDED,
};
use crate::ros::graph::setup::{new_node, SetupError};
use crate::ros::learner::client::{BatchClient, ClientError, LanderClient, LanderTopics};
use crate::ros::learner::episode_stream::{EpisodeStream, Next};
use crate::ros::learner::fleet::{Interface, BATCH_DISCOVERY};

#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// DAgger's labeller failed in a way waiting does not mend.
    #[error("{0}")]
    Expert(String),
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

/// A round's commands for one sim go out in this many messages (its landers split by
/// index), each answered by a message of states: the sim steps one group while the
/// learner computes the other's actions, where one message keeps each waiting on the
/// other. Two groups took 18.8–19.6 s for 400k training steps against 22.5–26.6 s for one;
/// four were no faster than two (docs/benchmarks.md).
pub const PIPELINE_GROUPS: usize = 2;

/// What chooses the actions for the states waiting on the landers: a policy, the expert's
/// heuristic (`lander expert`), or DAgger's mix of the two.
#[allow(async_fn_in_trait)] // used by generics in this crate, never as `dyn` or across threads
pub trait Pilot {
    /// The action space it flies, checked against each sim's status.
    fn kind(&self) -> ActorKind;

    /// One decision per state, in order; `landers[i]` is the lander `states[i]` waits on.
    async fn decide(
        &mut self,
        landers: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError>;
}

/// An actor's actions, greedy or sampled, in one forward pass.
pub struct Policy<'a> {
    pub actor: &'a Actor,
    pub sample: bool,
}

impl Pilot for Policy<'_> {
    fn kind(&self) -> ActorKind {
        self.actor.kind
    }

    async fn decide(
        &mut self,
        _: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let obs: Vec<[f32; 8]> = states.iter().map(|s| s.observation()).collect();
        Ok(act(self.actor, &obs, self.sample))
    }
}

/// An evaluation's pilot: greedy on the landers flying validation episodes, sampling on
/// the others (they go on training).
struct Evaluating<'a> {
    actor: &'a Actor,
    /// By lander index.
    validating: &'a [bool],
}

impl Pilot for Evaluating<'_> {
    fn kind(&self) -> ActorKind {
        self.actor.kind
    }

    async fn decide(
        &mut self,
        landers: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let observations = |validating: bool| -> Vec<[f32; 8]> {
            landers
                .iter()
                .zip(states)
                .filter(|(&l, _)| self.validating[l] == validating)
                .map(|(_, s)| s.observation())
                .collect()
        };
        let (greedy, sampled) = (observations(true), observations(false));
        let mut greedy = act(self.actor, &greedy, false).into_iter();
        let mut sampled = act(self.actor, &sampled, true).into_iter();
        Ok(landers
            .iter()
            .map(|&l| {
                let next = if self.validating[l] {
                    greedy.next()
                } else {
                    sampled.next()
                };
                next.expect("one decision per state")
            })
            .collect())
    }
}

/// The command answering `state` with `action`.
fn command(state: &LanderState, action: ActorAction) -> ThrustCommand {
    let (action, throttle) = match action {
        ActorAction::Discrete(a) => (a as i32, [0.0; 2]),
        ActorAction::Continuous(t) => (0, t),
    };
    ThrustCommand {
        episode: state.episode,
        step: state.step,
        action,
        throttle,
    }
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
    fn check_action_space(&mut self, kind: ActorKind) -> Result<(), CollectError> {
        if let Some(status) = self.client.try_status() {
            if status.continuous != (kind == ActorKind::Gaussian) {
                return Err(CollectError::ActionSpace {
                    status_topic: self.client.topics().status.clone(),
                    continuous: status.continuous,
                    actor: kind,
                });
            }
            self.client.stop_status();
        }
        Ok(())
    }

    /// Takes in a state; the episode it finished, if it did. A command to send again goes
    /// to `outbox`.
    fn receive(
        &mut self,
        state: LanderState,
        lander: usize,
        outbox: &mut Vec<(usize, ThrustCommand)>,
    ) -> Option<Finished> {
        match self.stream.receive(state) {
            Next::Resend(state, action) => outbox.push((lander, command(&state, action))),
            Next::Finished(done) => {
                let (episode, last) = *done;
                let ending = match last.outcome {
                    OUTCOME_LANDED => Ending::Landed,
                    OUTCOME_CRASHED => Ending::Crashed,
                    _ => Ending::Truncated,
                };
                return Some(Finished {
                    episode,
                    ending,
                    lander,
                });
            }
            Next::Act | Next::Nothing => {}
        }
        None
    }
}

/// `msg`'s commands for a sim of `landers` landers, split into [`PIPELINE_GROUPS`]
/// messages by lander index (some may be empty).
fn pipeline_groups(msg: ThrustCommands, landers: usize) -> Vec<ThrustCommands> {
    let mut groups = vec![ThrustCommands::default(); PIPELINE_GROUPS];
    for (lander, command) in msg.landers.into_iter().zip(msg.commands) {
        let g = &mut groups[pipeline_group(lander, landers)];
        g.landers.push(lander);
        g.commands.push(command);
    }
    groups
}

/// Which of [`PIPELINE_GROUPS`] lander `lander` of a sim of `landers` is sent in.
fn pipeline_group(lander: u32, landers: usize) -> usize {
    (lander as usize * PIPELINE_GROUPS / landers).min(PIPELINE_GROUPS - 1)
}

/// What the wait for the next state brought.
enum Received {
    /// A state of lander i on its own topic.
    One(Result<LanderState, ClientError>, usize),
    /// A message from batch endpoint k.
    Batch(Result<LanderStates, ClientError>, usize),
}

/// A sim process's batch endpoint and the collector's landers it serves, `first..first + len`.
struct BatchGroup {
    client: BatchClient,
    first: usize,
    len: usize,
    /// When each pipeline group's last command message went out, until its states came.
    sent: [Option<Instant>; PIPELINE_GROUPS],
}

/// Keeps an episode that ended on an active lander (which is then done, with `one_each`).
/// Lander i reset with `seeds[i]`.
fn seeded_resets(seeds: &[u64]) -> Vec<(usize, Option<u64>)> {
    seeds.iter().map(|&s| Some(s)).enumerate().collect()
}

/// What [`Collector::run`] has a lander do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flying {
    /// Nothing: its state waits.
    No,
    /// Episode after episode.
    On,
    /// One episode, then nothing.
    Once,
}

fn take(done: Finished, flying: &mut [Flying], finished: &mut Vec<Finished>) {
    match flying[done.lander] {
        Flying::No => {}
        Flying::On => finished.push(done),
        Flying::Once => {
            flying[done.lander] = Flying::No;
            finished.push(done);
        }
    }
}

/// Training episodes on a lander that an evaluation reset go on from seeds counted up from
/// here (validation and report seeds stay below), so evaluations never make the training
/// data replay the validation seeds' random streams.
pub const FRESH_SEEDS: u64 = 1 << 32;

/// One ROS node (`/lander/<name>` by default) with the endpoints of every lander it drives.
pub struct Collector {
    // Declared before the node: endpoints go first.
    slots: Vec<Slot>,
    /// The batch endpoints some of the landers are driven through (the others: their own
    /// topics).
    batches: Vec<BatchGroup>,
    /// Commands to send at the end of the round, by lander.
    outbox: Vec<(usize, ThrustCommand)>,
    /// The next of [`FRESH_SEEDS`].
    fresh_seed: u64,
    /// Training episodes the landers an evaluation did not need finished meanwhile: the
    /// next [`Landers::fly`] returns them first.
    carried: Vec<Finished>,
    node: Node,
    /// Warnings are printed above it (hidden: printed plainly).
    progress: ProgressBar,
    /// Since when no lander has sent a state while the collector waited for one (after
    /// [`SILENCE`]; None while they talk).
    silent_since: Option<Instant>,
    /// Round trips through the batch endpoints (a command message out, the message of
    /// the states it stepped in), while they are recorded.
    round_trips: Option<Vec<Duration>>,
}

/// No state from any lander for this long, while waiting for one, is reported: a sim
/// stopped, or the network between it and this node is down (lock-step sims re-publish an
/// unanswered state every 200 ms, so a live one is never this quiet).
const SILENCE: Duration = Duration::from_millis(750);

impl Collector {
    /// The node `home/name` with the endpoints of the landers of `groups` (each
    /// namespace, one sim process, with its landers' topics): each lander's own, or its
    /// sim's batch endpoint, as `interface` says.
    pub fn new(
        context: &Context,
        (home, name): (&str, &str),
        groups: Vec<(String, Vec<LanderTopics>)>,
        interface: Interface,
    ) -> Result<Self, CollectError> {
        let mut node = new_node(context, home, name, NodeOptions::new().enable_rosout(true))?;
        let batched: Vec<bool> = match interface {
            Interface::Batched => vec![true; groups.len()],
            Interface::PerLander => vec![false; groups.len()],
            Interface::Auto => {
                let topics: Vec<String> = groups
                    .iter()
                    .map(|(ns, _)| BatchClient::states_topic(ns))
                    .collect();
                let offered = |node: &Node| -> Vec<bool> {
                    topics.iter().map(|t| node.publisher_count(t) > 0).collect()
                };
                let deadline = Instant::now() + BATCH_DISCOVERY;
                // Discovery runs on RustDDS's threads: polling it blocks nothing else.
                while !offered(&node).iter().all(|&b| b) && Instant::now() < deadline {
                    std::thread::sleep(Duration::from_millis(20));
                }
                offered(&node)
            }
        };
        let (mut slots, mut batches) = (Vec::new(), Vec::new());
        for ((namespace, topics), batched) in groups.into_iter().zip(batched) {
            if batched {
                batches.push(BatchGroup {
                    client: BatchClient::new(&mut node, &namespace)?,
                    first: slots.len(),
                    len: topics.len(),
                    sent: [None; PIPELINE_GROUPS],
                });
            }
            for t in topics {
                slots.push(Slot {
                    client: LanderClient::with_streams(&mut node, t, !batched)?,
                    stream: EpisodeStream::default(),
                });
            }
        }
        Ok(Collector {
            slots,
            batches,
            outbox: Vec::new(),
            fresh_seed: FRESH_SEEDS,
            carried: Vec::new(),
            node,
            progress: ProgressBar::hidden(),
            silent_since: None,
            round_trips: None,
        })
    }

    /// The node, for the endpoints of the caller's own (the learner's statistics).
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// Records the batch endpoints' round trips from now on ([`Self::round_trips`]).
    pub fn record_round_trips(&mut self) {
        self.round_trips = Some(Vec::new());
    }

    /// The round trips recorded since [`Self::record_round_trips`] (none if it was not
    /// called), in the order they ended.
    pub fn round_trips(&self) -> &[Duration] {
        self.round_trips.as_deref().unwrap_or_default()
    }

    /// How many of the sims are driven through their batch endpoints.
    pub fn batched(&self) -> usize {
        self.batches.len()
    }

    /// Takes in a message of states from batch endpoint `k` (landers it names that this
    /// collector does not drive are ignored).
    fn deliver(
        &mut self,
        k: usize,
        msg: LanderStates,
        flying: &mut [Flying],
        finished: &mut Vec<Finished>,
    ) {
        let (first, len) = (self.batches[k].first, self.batches[k].len);
        // A message of stepped states answers the last command message of its group.
        if let (Some(trips), Some(&lander)) = (&mut self.round_trips, msg.landers.first()) {
            if let Some(sent) = self.batches[k].sent[pipeline_group(lander, len)].take() {
                trips.push(sent.elapsed());
            }
        }
        for (&local, state) in msg.landers.iter().zip(msg.states) {
            let local = local as usize;
            if local < len {
                let i = first + local;
                if let Some(done) = self.slots[i].receive(state, i, &mut self.outbox) {
                    take(done, flying, finished);
                }
            }
        }
    }

    /// Sends the round's commands: [`PIPELINE_GROUPS`] messages (at most) through each
    /// batch endpoint, one on the thrust topic of each lander driven on its own topics.
    fn flush(&mut self) {
        if self.outbox.is_empty() {
            return;
        }
        let mut messages = vec![ThrustCommands::default(); self.batches.len()];
        for (i, c) in self.outbox.drain(..) {
            let group = self
                .batches
                .iter()
                .position(|b| (b.first..b.first + b.len).contains(&i));
            match group {
                Some(k) => {
                    messages[k].landers.push((i - self.batches[k].first) as u32);
                    messages[k].commands.push(c);
                }
                None => self.slots[i].client.send(c),
            }
        }
        let now = Instant::now();
        for (b, msg) in self.batches.iter_mut().zip(messages) {
            for (g, group) in pipeline_groups(msg, b.len).into_iter().enumerate() {
                if !group.commands.is_empty() {
                    b.sent[g] = Some(now);
                }
                b.client.send(group);
            }
        }
    }

    /// Prints warnings above `bar` instead of through it.
    pub fn set_progress_bar(&mut self, bar: ProgressBar) {
        self.progress = bar;
    }

    /// Starts each `(index, seed)` lander over with a reset call (`seed` as Gymnasium's
    /// `reset(seed)`), the calls in flight at once (a sim answers its reset services every
    /// 10 ms: one after another, ten resets took ~40 ms).
    pub async fn reset_many(
        &mut self,
        resets: &[(usize, Option<u64>)],
    ) -> Result<(), CollectError> {
        let calls = resets
            .iter()
            .map(|&(i, seed)| self.slots[i].client.reset(seed));
        let firsts = futures::future::try_join_all(calls).await?;
        for (&(i, _), first) in resets.iter().zip(firsts) {
            self.slots[i].stream.restart_with(first);
        }
        Ok(())
    }

    /// One episode from each of `seeds` (reset calls), in the order of `seeds`, on as many
    /// landers at once as there are; what those landers were flying is abandoned.
    pub async fn seeded(
        &mut self,
        pilot: &mut impl Pilot,
        seeds: &[u64],
    ) -> Result<Vec<Finished>, CollectError> {
        let mut done = Vec::with_capacity(seeds.len());
        for chunk in seeds.chunks(self.slots.len()) {
            let mut flying = vec![Flying::No; self.slots.len()];
            self.reset_many(&seeded_resets(chunk)).await?;
            flying[..chunk.len()].fill(Flying::Once);
            let mut all_done = |f: &[Finished]| f.len() >= chunk.len();
            let mut flown = self
                .run(pilot, &mut flying, &mut all_done, Vec::new())
                .await?;
            // Lander i flew chunk[i].
            flown.sort_by_key(|f| f.lander);
            done.extend(flown);
        }
        Ok(done)
    }

    /// [`Landers::evaluate`] with the landers it does not use waiting, not training
    /// (DAgger labels every state it flies).
    pub async fn evaluate_alone(
        &mut self,
        actor: &Actor,
        seeds: &[u64],
    ) -> Result<Vec<Finished>, CollectError> {
        self.evaluation(actor, seeds, Flying::No).await
    }

    /// The validation episodes of `seeds`, greedy on the first landers, the others doing
    /// `others` meanwhile (their training episodes are kept for the next
    /// [`Landers::fly`]); then the validation landers start over from fresh seeds.
    async fn evaluation(
        &mut self,
        actor: &Actor,
        seeds: &[u64],
        others: Flying,
    ) -> Result<Vec<Finished>, CollectError> {
        let n = self.slots.len();
        let mut done = Vec::with_capacity(seeds.len());
        for chunk in seeds.chunks(n) {
            let mut flying = vec![others; n];
            self.reset_many(&seeded_resets(chunk)).await?;
            flying[..chunk.len()].fill(Flying::Once);
            let validating: Vec<bool> = flying.iter().map(|f| *f == Flying::Once).collect();
            let mut pilot = Evaluating {
                actor,
                validating: &validating,
            };
            let mut all_validated =
                |f: &[Finished]| f.iter().filter(|e| validating[e.lander]).count() >= chunk.len();
            let flown = self
                .run(&mut pilot, &mut flying, &mut all_validated, Vec::new())
                .await?;
            let (validated, training): (Vec<_>, Vec<_>) =
                flown.into_iter().partition(|f| validating[f.lander]);
            done.extend(validated);
            self.carried.extend(training);
        }
        // Their streams now continue the validation seeds': start them over elsewhere.
        let fresh: Vec<u64> = (0..seeds.len().min(n) as u64)
            .map(|k| self.fresh_seed + k)
            .collect();
        self.fresh_seed += fresh.len() as u64;
        self.reset_many(&seeded_resets(&fresh)).await?;
        Ok(done)
    }

    /// Reports, once per silence, that no lander has sent a state for [`SILENCE`].
    fn note_silence(&mut self) {
        if self.silent_since.is_none() {
            self.silent_since = Some(Instant::now() - SILENCE);
            let n = self.slots.len();
            self.progress.suspend(|| {
                eprintln!(
                    "warning: no state from any of the {n} lander{} for {:.2} s: they went silent (a sim stopped, or the network to it is down); waiting for them",
                    if n == 1 { "" } else { "s" },
                    SILENCE.as_secs_f64()
                )
            });
        }
    }

    /// Flies the landers as `flying` says until `enough` says the finished episodes
    /// (after those `finished` already holds) suffice; one call of the pilot answers every
    /// flying lander with a state waiting. An episode that ends on a lander no longer
    /// flying (its last answer was already on its way) is not returned.
    pub async fn run(
        &mut self,
        pilot: &mut impl Pilot,
        flying: &mut [Flying],
        enough: &mut dyn FnMut(&[Finished]) -> bool,
        mut finished: Vec<Finished>,
    ) -> Result<Vec<Finished>, CollectError> {
        while !enough(&finished) {
            self.flush();
            // Everything already delivered, without waiting.
            for (i, slot) in self.slots.iter_mut().enumerate() {
                slot.check_action_space(pilot.kind())?;
                while let Some(state) = slot.client.try_next_state()? {
                    if let Some(done) = slot.receive(state, i, &mut self.outbox) {
                        take(done, flying, &mut finished);
                    }
                }
            }
            for k in 0..self.batches.len() {
                while let Some(msg) = self.batches[k].client.try_next() {
                    self.deliver(k, msg, flying, &mut finished);
                }
            }
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&i| flying[i] != Flying::No && self.slots[i].stream.waiting().is_some())
                .collect();
            if waiting.is_empty() {
                self.flush();
                let next = {
                    type Wait<'a> = Pin<Box<dyn Future<Output = Received> + 'a>>;
                    let batches = self.batches.iter().enumerate().map(|(k, b)| {
                        Box::pin(async move { Received::Batch(b.client.next().await, k) })
                            as Wait<'_>
                    });
                    // Landers on their own topics (a batched one's states come in its batch).
                    let own = self
                        .slots
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| s.client.has_streams());
                    let own = own.map(|(i, s)| {
                        Box::pin(async move { Received::One(s.client.next_state().await, i) })
                            as Wait<'_>
                    });
                    tokio::time::timeout(SILENCE, select_all(batches.chain(own)))
                        .await
                        .map(|(next, _, _)| next)
                };
                let Ok(next) = next else {
                    self.note_silence();
                    continue;
                };
                if let Some(since) = self.silent_since.take() {
                    let n = self.slots.len();
                    self.progress.suspend(|| {
                        eprintln!(
                            "warning: the landers are back after {:.1} s of silence ({n} lander{})",
                            since.elapsed().as_secs_f64(),
                            if n == 1 { "" } else { "s" }
                        )
                    });
                }
                match next {
                    Received::One(Ok(state), i) => {
                        if let Some(done) = self.slots[i].receive(state, i, &mut self.outbox) {
                            take(done, flying, &mut finished);
                        }
                    }
                    Received::Batch(Ok(msg), k) => {
                        self.deliver(k, msg, flying, &mut finished);
                    }
                    Received::One(Err(e), _) | Received::Batch(Err(e), _) => return Err(e.into()),
                }
                continue;
            }
            let states: Vec<&LanderState> = waiting
                .iter()
                .filter_map(|&i| self.slots[i].stream.waiting())
                .collect();
            let decisions = pilot.decide(&waiting, &states).await?;
            for (&i, decision) in waiting.iter().zip(decisions) {
                let state = self.slots[i].stream.answered(decision);
                self.outbox.push((i, command(&state, decision.action)));
            }
        }
        self.flush();
        Ok(finished)
    }
}

impl Landers for Collector {
    type Error = CollectError;

    async fn fly(
        &mut self,
        actor: &Actor,
        sample: bool,
        enough: &mut dyn FnMut(&[Finished]) -> bool,
    ) -> Result<Vec<Finished>, CollectError> {
        let mut all = vec![Flying::On; self.slots.len()];
        let carried = std::mem::take(&mut self.carried);
        self.run(&mut Policy { actor, sample }, &mut all, enough, carried)
            .await
    }

    /// The validation episodes fly greedy on the first landers; the others go on flying
    /// training episodes meanwhile (sampled), kept for the next [`Landers::fly`].
    async fn evaluate(
        &mut self,
        actor: &Actor,
        seeds: &[u64],
    ) -> Result<Vec<Finished>, CollectError> {
        self.evaluation(actor, seeds, Flying::On).await
    }

    fn dropped(&self) -> u64 {
        self.slots.iter().map(|s| s.stream.dropped).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_evaluation_flies_its_validation_landers_greedy_and_the_others_sampled() {
        tch::manual_seed(0);
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let actor = Actor::new(&(vs.root() / "actor"), ActorKind::Categorical);
        let states: Vec<LanderState> = (0..4)
            .map(|i| LanderState {
                x: i as f32 * 0.3 - 0.5,
                vy: -(i as f32) * 0.4,
                ..Default::default()
            })
            .collect();
        let refs: Vec<&LanderState> = states.iter().collect();
        // Lander indices of the four states; landers 0 and 5 fly validation episodes.
        let landers = [5, 1, 0, 3];
        let validating = [true, false, false, false, false, true];
        let mut pilot = Evaluating {
            actor: &actor,
            validating: &validating,
        };
        let mut sampled_differ = [false; 4];
        for _ in 0..50 {
            let decisions = futures::executor::block_on(pilot.decide(&landers, &refs)).unwrap();
            assert_eq!(decisions.len(), 4);
            for (k, decision) in decisions.iter().enumerate() {
                let greedy = act(&actor, &[states[k].observation()], false)[0];
                if validating[landers[k]] {
                    // A forward pass of two states need not sum as one of one does.
                    assert_eq!(decision.action, greedy.action, "state {k}");
                    assert!((decision.log_prob - greedy.log_prob).abs() < 1e-5);
                } else {
                    sampled_differ[k] |= decision.action != greedy.action;
                }
            }
        }
        assert_eq!(
            sampled_differ,
            [false, true, false, true],
            "only the others sample"
        );
    }

    #[test]
    fn a_rounds_commands_split_into_pipeline_groups_by_lander_index() {
        let command = |step| ThrustCommand {
            step,
            ..Default::default()
        };
        let msg = ThrustCommands {
            landers: vec![15, 0, 8, 7],
            commands: vec![command(1), command(2), command(3), command(4)],
        };
        let groups = pipeline_groups(msg, 16);
        assert_eq!(groups.len(), PIPELINE_GROUPS);
        assert_eq!(groups[0].landers, vec![0, 7]);
        assert_eq!(groups[1].landers, vec![15, 8]);
        let steps: Vec<u32> = groups[1].commands.iter().map(|c| c.step).collect();
        assert_eq!(steps, vec![1, 3], "each command stays with its lander");
        // One lander: one group holds it, the other is empty (and not sent).
        let one = pipeline_groups(
            ThrustCommands {
                landers: vec![0],
                commands: vec![command(0)],
            },
            1,
        );
        assert_eq!(one.iter().map(|g| g.landers.len()).sum::<usize>(), 1);
    }
}
