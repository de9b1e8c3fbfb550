//! Drives several landers in lock-step from one node: one batched forward pass for each
//! group of landers in its turn (`turns.rs`), whole episodes out. What pairs states with
//! actions is `episode_stream.rs`, what chooses them `pilot.rs`; this module only moves
//! messages.
use std::future::Future;
use std::pin::Pin;
use std::time::{Duration, Instant};

use futures::future::select_all;
use indicatif::ProgressBar;
use ros2_client::NodeOptions;

use crate::learn::landers::Landers;
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::report::{Ending, Finished};
use crate::learn::rollout::ActorAction;
use crate::ros::graph::msgs::{
    LanderState, LanderStates, ThrustCommand, ThrustCommands, OUTCOME_CRASHED, OUTCOME_LANDED,
};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::setup::new_node;
use crate::ros::learner::client::{BatchClient, ClientError, LanderClient, LanderTopics};
pub use crate::ros::learner::collect_error::CollectError;
use crate::ros::learner::discovery;
use crate::ros::learner::episode_stream::{EpisodeStream, Next};
use crate::ros::learner::fleet::Interface;
use crate::ros::learner::pilot::{Evaluating, Pilot, Policy};
use crate::ros::learner::turns::{Turns, PATIENCE};

/// A round's commands for one sim go out in this many messages (its landers split by
/// index), each answered by a message of states: the sim steps one group while the
/// learner computes the other's actions, where one message keeps each waiting on the
/// other. Two groups took 18.8–19.6 s for 400k training steps against 22.5–26.6 s for one;
/// four were no faster than two (docs/benchmarks.md).
pub const PIPELINE_GROUPS: usize = 2;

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

/// The groups that take turns: each batch endpoint's pipeline groups, then the landers on
/// their own topics (of `n` in all) as one.
/// `batched`: each endpoint's landers, `(first, len)`.
fn turn_groups(batched: &[(usize, usize)], n: usize) -> Vec<Vec<usize>> {
    let mut groups = Vec::new();
    let mut own: Vec<usize> = (0..n).collect();
    for &(first, len) in batched {
        let mut pipelined = vec![Vec::new(); PIPELINE_GROUPS];
        for local in 0..len {
            pipelined[pipeline_group(local as u32, len)].push(first + local);
        }
        own.retain(|i| !(first..first + len).contains(i));
        groups.extend(pipelined);
    }
    groups.push(own);
    groups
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
    /// Sim processes (namespaces) the landers are in.
    sims: usize,
    /// The order in which the landers' states are taken in and answered.
    turns: Turns,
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

/// How a collector reaches its landers: how many of its sims through their batch
/// endpoints, the others' landers through each lander's own topics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Link {
    pub landers: usize,
    pub sims: usize,
    pub batched: usize,
}

impl std::fmt::Display for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let Link {
            landers,
            sims,
            batched,
        } = self;
        let plural = if *sims == 1 { "" } else { "s" };
        write!(f, "{landers} landers in {sims} sim{plural}, ")?;
        match *batched {
            0 => write!(f, "each through its own topics"),
            b if b == *sims => write!(f, "through the batch endpoint{plural}"),
            b => write!(
                f,
                "{b} through their batch endpoints, the others' landers through their own topics"
            ),
        }
    }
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
                let seen = |topic: &str| node.publisher_count(topic) > 0;
                discovery::batch_endpoints(
                    groups.len(),
                    |i| {
                        let (namespace, landers) = &groups[i];
                        (
                            seen(&BatchClient::states_topic(namespace)),
                            landers.iter().all(|t| seen(&t.state)),
                        )
                    },
                    |unseen| {
                        for &i in unseen {
                            let (namespace, landers) = &groups[i];
                            eprintln!(
                                "waiting for the {} landers of {namespace} to show (up to {} s; is `lander sim --landers {}` running on this ROS_DOMAIN_ID?)",
                                landers.len(),
                                discovery::SIM_DISCOVERY.as_secs(),
                                landers.len()
                            );
                        }
                    },
                )
            }
        };
        let sims = groups.len();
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
        let batched: Vec<(usize, usize)> = batches.iter().map(|b| (b.first, b.len)).collect();
        let turns = Turns::new(turn_groups(&batched, slots.len()));
        Ok(Collector {
            slots,
            batches,
            sims,
            turns,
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

    /// How the landers are reached.
    pub fn link(&self) -> Link {
        Link {
            landers: self.slots.len(),
            sims: self.sims,
            batched: self.batches.len(),
        }
    }

    /// Holds a message of states from batch endpoint `k` for their groups' turns (landers it
    /// names that this collector does not drive are ignored).
    fn deliver(&mut self, k: usize, msg: LanderStates) {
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
                self.turns.hold(first + local, state);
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

    /// Waits until every lander has sent a state (as long as that takes, reporting
    /// silences), then starts lander i over from seed i, as `lander sim` seeds its landers
    /// and `lander bench learn` its in-process ones: a run then begins the same however
    /// the sims were flown before.
    pub async fn start_from_seeds(&mut self) -> Result<(), CollectError> {
        let n = self.slots.len();
        let mut heard = vec![false; n];
        while !heard.iter().all(|&h| h) {
            self.wait_for_a_message().await?;
            for (i, _) in self.turns.release(|_| true) {
                heard[i] = true;
            }
        }
        let seeds: Vec<u64> = (0..n as u64).collect();
        self.reset_many(&seeded_resets(&seeds)).await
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

    /// Reports, the first time, that a group's turn was answered without all of its states.
    fn note_irregular_turn(&mut self) {
        if self.turns.irregular == 0 {
            self.progress.suspend(|| {
                eprintln!(
                    "warning: some landers did not answer within {:.2} s; the others fly on without them, and from here this run no longer repeats from its seed",
                    PATIENCE.as_secs_f64()
                )
            });
        }
    }

    /// How many turns were answered without all of their group's states (0: the run
    /// repeats from its seed).
    pub fn irregular_turns(&self) -> u64 {
        self.turns.irregular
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
    /// (after those `finished` already holds) suffice. The landers' groups take turns
    /// ([`Turns`]): a turn takes in its group's states, and once every flying lander of
    /// the group has one waiting, `enough` is asked, then one call of the pilot answers
    /// them all. So which episodes a batch holds and which policy flew each step do not
    /// depend on when messages arrive. An episode that ends on a lander no longer flying
    /// (its last answer was already on its way) is not returned.
    pub async fn run(
        &mut self,
        pilot: &mut impl Pilot,
        flying: &mut [Flying],
        enough: &mut dyn FnMut(&[Finished]) -> bool,
        mut finished: Vec<Finished>,
    ) -> Result<Vec<Finished>, CollectError> {
        if enough(&finished) {
            return Ok(finished);
        }
        loop {
            self.flush();
            // Everything already delivered, without waiting.
            for (i, slot) in self.slots.iter_mut().enumerate() {
                slot.check_action_space(pilot.kind())?;
                while let Some(state) = slot.client.try_next_state()? {
                    self.turns.hold(i, state);
                }
            }
            for k in 0..self.batches.len() {
                while let Some(msg) = self.batches[k].client.try_next() {
                    self.deliver(k, msg);
                }
            }
            let stopped = self.turns.release(|l| flying[l] == Flying::No);
            self.take_in(stopped, flying, &mut finished);
            let Some(g) = self.turns.current(|l| flying[l] != Flying::No) else {
                if enough(&finished) {
                    break;
                }
                self.wait_for_a_message().await?;
                continue;
            };
            let held = self.turns.take(g);
            self.take_in(held, flying, &mut finished);
            let mut flying_members = 0;
            let mut waiting = Vec::new();
            for &l in self
                .turns
                .members(g)
                .iter()
                .filter(|&&l| flying[l] != Flying::No)
            {
                flying_members += 1;
                if self.slots[l].stream.waiting().is_some() {
                    waiting.push(l);
                }
            }
            let complete = waiting.len() == flying_members;
            if !complete && !self.turns.out_of_patience() {
                self.wait_for_a_message().await?;
                continue;
            }
            if enough(&finished) {
                break;
            }
            if !complete {
                self.note_irregular_turn();
            }
            let states: Vec<&LanderState> = waiting
                .iter()
                .filter_map(|&i| self.slots[i].stream.waiting())
                .collect();
            if !states.is_empty() {
                let decisions = pilot.decide(&waiting, &states).await?;
                for (&i, decision) in waiting.iter().zip(decisions) {
                    let state = self.slots[i].stream.answered(decision);
                    self.outbox.push((i, command(&state, decision.action)));
                }
            }
            self.turns.end_turn(complete);
        }
        self.flush();
        Ok(finished)
    }

    /// Takes in `states` (lander, state) in order; the episodes they finish go to `finished`.
    fn take_in(
        &mut self,
        states: Vec<(usize, LanderState)>,
        flying: &mut [Flying],
        finished: &mut Vec<Finished>,
    ) {
        for (i, state) in states {
            if let Some(done) = self.slots[i].receive(state, i, &mut self.outbox) {
                take(done, flying, finished);
            }
        }
    }

    /// Waits for the next message from any lander or batch endpoint (its states are held
    /// for their groups' turns), or [`SILENCE`], which it reports.
    async fn wait_for_a_message(&mut self) -> Result<(), CollectError> {
        self.flush();
        let next = {
            type Wait<'a> = Pin<Box<dyn Future<Output = Received> + 'a>>;
            let batches = self.batches.iter().enumerate().map(|(k, b)| {
                Box::pin(async move { Received::Batch(b.client.next().await, k) }) as Wait<'_>
            });
            // Landers on their own topics (a batched one's states come in its batch).
            let own = self
                .slots
                .iter()
                .enumerate()
                .filter(|(_, s)| s.client.has_streams());
            let own = own.map(|(i, s)| {
                Box::pin(async move { Received::One(s.client.next_state().await, i) }) as Wait<'_>
            });
            tokio::time::timeout(SILENCE, select_all(batches.chain(own)))
                .await
                .map(|(next, _, _)| next)
        };
        let Ok(next) = next else {
            self.note_silence();
            return Ok(());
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
            Received::One(Ok(state), i) => self.turns.hold(i, state),
            Received::Batch(Ok(msg), k) => self.deliver(k, msg),
            Received::One(Err(e), _) | Received::Batch(Err(e), _) => return Err(e.into()),
        }
        Ok(())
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

    #[test]
    fn each_sims_pipeline_groups_take_turns_then_the_landers_on_their_own_topics() {
        // Landers 0..4 on their own topics, 4..8 and 8..11 through two batch endpoints.
        let groups = turn_groups(&[(4, 4), (8, 3)], 11);
        assert_eq!(
            groups,
            vec![
                vec![4, 5],
                vec![6, 7],
                vec![8, 9],
                vec![10],
                vec![0, 1, 2, 3]
            ]
        );
    }
}
