//! The batched interface of a `lander sim --landers N` process: one node
//! (`<namespace>/sim_batch`) that reads `<namespace>/batch/thrust`
//! (`lander_msgs/ThrustCommands`) and publishes `<namespace>/batch/states`
//! (`lander_msgs/LanderStates`), so that a learner driving all N landers exchanges two
//! messages per round instead of 2N.
//!
//! The endpoint applies the elements of a command message for landers in lock-step itself,
//! exactly as a command on each lander's own thrust topic (same checks, same counters), and
//! steps those landers together ([`SimSession::command_lock_step_many`]): their states go
//! out as one message at once, and each lander's task is told what its command did (it
//! logs refusals and publishes on its own topics). Elements for a lander in real-time mode
//! go to its task, which answers with what it held; the message goes out once every one of
//! them is answered. States a lander publishes on its own (a reset, a lock-step resend, a
//! real-time tick) go out as they come, several at once when they queue up. It also hands out
//! the landers to commanders that claim one (`<namespace>/claim`, [`Claims`]).
use std::cell::{Cell, RefMut};
use std::rc::Rc;
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::ros2::LogLevel;
use ros2_client::NodeOptions;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};

use crate::ros::graph::msgs::{
    claim_service_type, ClaimRequest, ClaimResponse, LanderStates, ThrustCommand, ThrustCommands,
    CLAIM_GRANTED,
};
use crate::ros::graph::qos::{default_qos, lock_step_qos};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::setup::{endpoint, name, new_node, SetupError};
use crate::ros::sim::claims::Claims;
use crate::ros::sim::link::{BatchElement, BatchLink, BatchOutlet, Reply, SharedLander};
use crate::ros::sim::node;
use crate::ros::sim::options::{SimNodeError, SimNodeOptions};
use crate::ros::sim::session::{Mode, SimSession};
use crate::rosout;

/// The endpoint's end of one lander.
struct LanderEnd {
    shared: Rc<SharedLander>,
    elements: UnboundedSender<BatchElement>,
}

/// The batch endpoint's side of the links.
pub struct BatchHub {
    landers: Vec<LanderEnd>,
    replies: UnboundedReceiver<Reply>,
    rejected: Rc<Cell<u64>>,
    last_used: Rc<Cell<Option<Instant>>>,
}

/// The hub and one link per lander: lander i is batch index i.
pub fn links(landers: Vec<Rc<SharedLander>>) -> (BatchHub, Vec<BatchLink>) {
    let (reply_tx, replies) = unbounded_channel();
    let rejected = Rc::new(Cell::new(0));
    let last_used = Rc::new(Cell::new(None));
    let (ends, links) = landers
        .into_iter()
        .enumerate()
        .map(|(i, shared)| {
            let (tx, elements) = unbounded_channel();
            let link = BatchLink {
                shared: shared.clone(),
                elements,
                outlet: BatchOutlet {
                    index: i as u32,
                    replies: reply_tx.clone(),
                    rejected: rejected.clone(),
                    last_used: last_used.clone(),
                },
            };
            (
                LanderEnd {
                    shared,
                    elements: tx,
                },
                link,
            )
        })
        .unzip();
    let hub = BatchHub {
        landers: ends,
        replies,
        rejected,
        last_used,
    };
    (hub, links)
}

/// How long the hub waits for a lander's task to answer an element (they answer at once;
/// this only guards against a task that has ended).
const REPLY_PATIENCE: Duration = Duration::from_secs(1);
/// How often the endpoint looks for claims whose claimant is gone.
const CLAIMS_CHECK: Duration = Duration::from_millis(250);

impl BatchHub {
    /// Applies the elements of `msg` for landers in lock-step, each lander's in the
    /// order they come (a lander named twice steps twice), into `out`, and sends the
    /// others to their landers' tasks: how many of those there are, to be answered.
    fn command(
        &mut self,
        msg: ThrustCommands,
        publisher: [u8; 16],
        round: u64,
        out: &mut LanderStates,
    ) -> usize {
        let paired = msg.landers.len().min(msg.commands.len());
        let mut refused = (msg.landers.len().max(msg.commands.len()) - paired) as u64;
        let mut sent = 0;
        // Lock-step elements in waves, each lander at most once in a wave.
        let mut waves: Vec<Vec<(usize, ThrustCommand)>> = Vec::new();
        for (&lander, command) in msg.landers.iter().zip(msg.commands) {
            let index = lander as usize;
            let Some(end) = self.landers.get(index).filter(|e| !e.elements.is_closed()) else {
                refused += 1;
                continue;
            };
            if end.shared.mode.get() == Mode::LockStep {
                match waves
                    .iter_mut()
                    .find(|w| w.iter().all(|(l, _)| *l != index))
                {
                    Some(wave) => wave.push((index, command)),
                    None => waves.push(vec![(index, command)]),
                }
            } else if end
                .elements
                .send(BatchElement::Apply {
                    command,
                    publisher,
                    round,
                })
                .is_ok()
            {
                sent += 1;
            } else {
                refused += 1;
            }
        }
        for wave in waves {
            let mut sessions: Vec<RefMut<SimSession>> = wave
                .iter()
                .map(|(l, _)| self.landers[*l].shared.session.borrow_mut())
                .collect();
            let verdicts = SimSession::command_lock_step_many(
                sessions
                    .iter_mut()
                    .map(|s| &mut **s)
                    .zip(wave.iter().map(|(_, c)| c)),
            );
            drop(sessions);
            for ((lander, command), verdict) in wave.into_iter().zip(verdicts) {
                if let Ok(states) = &verdict {
                    for state in states {
                        out.landers.push(lander as u32);
                        out.states.push(state.clone());
                    }
                }
                // A task that ended has nothing left to tell.
                let _ = self.landers[lander].elements.send(BatchElement::Applied {
                    command,
                    publisher,
                    verdict,
                });
            }
        }
        self.rejected.set(self.rejected.get() + refused);
        sent
    }

    /// Runs the endpoint in `namespace` until `shutdown` completes, handing out `claims` on
    /// the landers, whose thrust topics are `thrust_topics` (in batch-index order).
    pub async fn run(
        mut self,
        context: Context,
        namespace: &str,
        mut claims: Claims,
        thrust_topics: Vec<String>,
        shutdown: impl std::future::Future<Output = ()>,
    ) -> Result<(), SetupError> {
        let mut node = new_node(
            &context,
            namespace,
            "sim_batch",
            NodeOptions::new().enable_rosout(true),
        )?;
        let qos = default_qos();
        let states_topic = endpoint(
            || "the topic batch/states".into(),
            node.create_topic(&name("batch/states")?, LanderStates::type_name(), &qos),
        )?;
        let commands_topic = endpoint(
            || "the topic batch/thrust".into(),
            node.create_topic(&name("batch/thrust")?, ThrustCommands::type_name(), &qos),
        )?;
        let states = endpoint(
            || "a writer of batch/states".into(),
            node.create_publisher::<LanderStates>(&states_topic, None),
        )?;
        let commands = endpoint(
            || "a reader of batch/thrust".into(),
            node.create_subscription::<ThrustCommands>(&commands_topic, Some(lock_step_qos())),
        )?;
        let claim = endpoint(
            || "the service claim".into(),
            node.create_server::<ClaimRequest, ClaimResponse>(
                &name("claim")?,
                &claim_service_type(),
                qos.clone(),
                qos.clone(),
            ),
        )?;
        let mut claim_requests = Box::pin(claim.receive_request_stream());
        let mut claims_check = tokio::time::interval(CLAIMS_CHECK);
        let publish = |out: &mut LanderStates| {
            if !out.states.is_empty() {
                if let Err(e) = states.publish(std::mem::take(out)) {
                    rosout!(
                        node,
                        LogLevel::Error,
                        "publishing batch/states failed: {e:?}"
                    );
                }
            }
        };
        let mut command_stream = Box::pin(commands.async_stream());
        let mut round = 0u64;
        let mut undecodable = 0u64;
        tokio::pin!(shutdown);
        loop {
            let mut out = LanderStates::default();
            tokio::select! {
                _ = &mut shutdown => break,
                received = command_stream.next() => {
                    let Some(received) = received else { break };
                    let Ok((msg, info)) = received else {
                        undecodable += 1;
                        self.rejected.set(self.rejected.get() + 1);
                        if undecodable.is_power_of_two() {
                            rosout!(node, LogLevel::Warn,
                                "undecodable message on batch/thrust ({undecodable} so far)");
                        }
                        continue;
                    };
                    round += 1;
                    self.last_used.set(Some(Instant::now()));
                    let mut pending =
                        self.command(msg, info.publisher_gid().to_bytes16(), round, &mut out);
                    while pending > 0 {
                        let reply =
                            match tokio::time::timeout(REPLY_PATIENCE, self.replies.recv()).await {
                                Ok(Some(reply)) => reply,
                                _ => break,
                            };
                        if reply.round == Some(round) {
                            pending -= 1;
                        }
                        add(&mut out, reply);
                    }
                }
                Some(reply) = self.replies.recv() => add(&mut out, reply),
                Some(request) = claim_requests.next() => {
                    let Ok((id, req)) = request else {
                        rosout!(node, LogLevel::Warn, "undecodable claim request");
                        continue;
                    };
                    let commanded = |i: usize| node.publisher_count(&thrust_topics[i]) > 0;
                    let now = Instant::now();
                    let verdict = if req.release {
                        claims.release(&req.claimant, &req.lander, now).map(|l| {
                            let changed = !l.is_empty();
                            (l.join(","), changed)
                        })
                    } else {
                        claims.claim(&req.claimant, &req.lander, commanded, now)
                    };
                    let answer = match verdict {
                        Ok((lander, changed)) => {
                            // A request sent again (its answer was lost) changes nothing.
                            if changed {
                                let what = if req.release { "released" } else { "claimed" };
                                rosout!(node, LogLevel::Info, "{} {what} {lander}", req.claimant);
                            }
                            ClaimResponse { verdict: CLAIM_GRANTED, lander, reason: String::new() }
                        }
                        Err(e) => ClaimResponse {
                            verdict: e.verdict(),
                            lander: String::new(),
                            reason: e.to_string(),
                        },
                    };
                    if let Err(e) = claim.send_response(id, answer) {
                        rosout!(node, LogLevel::Warn, "answering a claim failed: {e:?}");
                    }
                }
                _ = claims_check.tick() => {
                    let commanded = |i: usize| node.publisher_count(&thrust_topics[i]) > 0;
                    for (lander, claimant) in claims.expire(commanded, Instant::now()) {
                        rosout!(node, LogLevel::Info,
                            "{lander} is free again: its claimant {claimant} has no command writer left");
                    }
                }
            }
            // Whatever else is queued goes in the same message.
            while let Ok(reply) = self.replies.try_recv() {
                add(&mut out, reply);
            }
            publish(&mut out);
        }
        Ok(())
    }
}

/// Runs a sim process: a node per lander of `options` (lander i is batch index i) and the
/// batch endpoint in `namespace`, until `shutdown` completes or one of them fails (then
/// the others stop too).
pub async fn run_process(
    context: Context,
    options: Vec<SimNodeOptions>,
    namespace: &str,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), SimNodeError> {
    let (stop, stopped) = tokio::sync::watch::channel(false);
    let stopping = || {
        let mut stopped = stopped.clone();
        async move {
            let _ = stopped.changed().await;
        }
    };
    let local = tokio::task::LocalSet::new();
    local
        .run_until(async {
            let mut nodes = tokio::task::JoinSet::new();
            let shared = options
                .iter()
                .map(SharedLander::new)
                .collect::<Result<Vec<_>, _>>()?;
            let (hub, links) = links(shared);
            let namespaces = options.iter().map(|o| o.namespace.clone()).collect();
            let thrust_topics = options
                .iter()
                .map(|o| node::full_name(&o.namespace, &o.command_topic))
                .collect();
            for (o, link) in options.into_iter().zip(links) {
                nodes.spawn_local(node::run_linked(context.clone(), o, Some(link), stopping()));
            }
            let (hub_context, hub_namespace, hub_stop) =
                (context.clone(), namespace.to_string(), stopping());
            nodes.spawn_local(async move {
                hub.run(
                    hub_context,
                    &hub_namespace,
                    Claims::new(namespaces),
                    thrust_topics,
                    hub_stop,
                )
                .await
                .map_err(SimNodeError::from)
            });
            let first = tokio::select! {
                _ = shutdown => None,
                Some(ended) = nodes.join_next() => Some(ended),
            };
            let _ = stop.send(true);
            let mut result = match first {
                Some(ended) => ended.map_err(|_| SimNodeError::Panicked)?,
                None => Ok(()),
            };
            while let Some(ended) = nodes.join_next().await {
                let ended = ended.map_err(|_| SimNodeError::Panicked)?;
                result = result.and(ended);
            }
            result
        })
        .await
}

fn add(out: &mut LanderStates, reply: Reply) {
    for state in reply.states {
        out.landers.push(reply.lander);
        out.states.push(state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::sim::session::Rejection;

    fn command(step: u32) -> ThrustCommand {
        ThrustCommand {
            episode: 1,
            step,
            ..Default::default()
        }
    }

    fn landers(n: usize) -> (BatchHub, Vec<BatchLink>) {
        let shared = (0..n)
            .map(|_| SharedLander::new(&SimNodeOptions::default()).unwrap())
            .collect();
        links(shared)
    }

    fn applied(link: &mut BatchLink) -> Vec<(u32, Result<usize, Rejection>)> {
        std::iter::from_fn(|| link.elements.try_recv().ok())
            .map(|e| match e {
                BatchElement::Applied {
                    command, verdict, ..
                } => (command.step, verdict.map(|states| states.len())),
                BatchElement::Apply { .. } => panic!("a lock-step element sent to apply"),
            })
            .collect()
    }

    #[test]
    fn lock_step_elements_are_applied_in_order_and_unmatched_ones_are_counted() {
        let (mut hub, mut links) = landers(3);
        let msg = ThrustCommands {
            // 7 names no lander; lander 2 is named twice, its second command answering
            // the state its first leads to; the last index has no command beside it.
            landers: vec![2, 7, 0, 2, 0, 1],
            commands: vec![command(0), command(0), command(0), command(1), command(5)],
        };
        let mut out = LanderStates::default();
        assert_eq!(
            hub.command(msg, [0; 16], 9, &mut out),
            0,
            "nothing to await"
        );
        assert_eq!(links[0].outlet.rejected.get(), 2);
        let answered: Vec<_> = out
            .landers
            .iter()
            .zip(&out.states)
            .map(|(l, s)| (*l, s.step))
            .collect();
        assert_eq!(answered, vec![(2, 1), (0, 1), (2, 2)]);
        assert_eq!(applied(&mut links[2]), vec![(0, Ok(1)), (1, Ok(1))]);
        assert_eq!(
            applied(&mut links[0]),
            vec![(0, Ok(1)), (5, Err(Rejection::Future))]
        );
        assert!(applied(&mut links[1]).is_empty());
        let steps: Vec<_> = links
            .iter()
            .map(|l| l.shared.session.borrow().current().step)
            .collect();
        assert_eq!(steps, vec![1, 0, 2]);
    }

    #[test]
    fn elements_for_a_lander_in_real_time_go_to_its_task() {
        let (mut hub, mut links) = landers(2);
        links[1].shared.mode.set(Mode::RealTime);
        let msg = ThrustCommands {
            landers: vec![1, 0],
            commands: vec![command(0), command(0)],
        };
        let mut out = LanderStates::default();
        assert_eq!(hub.command(msg, [0; 16], 4, &mut out), 1);
        assert_eq!(out.landers, vec![0]);
        match links[1].elements.try_recv() {
            Ok(BatchElement::Apply { command, round, .. }) => {
                assert_eq!((command.step, round), (0, 4))
            }
            _ => panic!("not sent to apply"),
        }
        assert_eq!(links[1].shared.session.borrow().current().step, 0);
    }

    #[test]
    fn a_lander_whose_task_ended_is_refused_not_awaited() {
        let (mut hub, mut links) = landers(2);
        drop(links.remove(1));
        let msg = ThrustCommands {
            landers: vec![0, 1],
            commands: vec![command(0), command(0)],
        };
        let mut out = LanderStates::default();
        assert_eq!(hub.command(msg, [0; 16], 1, &mut out), 0);
        assert_eq!(out.landers, vec![0]);
        assert_eq!(links[0].outlet.rejected.get(), 1);
    }
}
