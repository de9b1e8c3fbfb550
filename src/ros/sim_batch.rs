//! The batched interface of a `lander sim --landers N` process: one node
//! (`<namespace>/sim_batch`) that reads `<namespace>/batch/thrust`
//! (`lander_msgs/ThrustCommands`) and publishes `<namespace>/batch/states`
//! (`lander_msgs/LanderStates`), so that a learner driving all N landers exchanges two
//! messages per round instead of 2N.
//!
//! Each element of a command message goes to its lander's node task, which applies it
//! exactly as a command on its own thrust topic (same checks, same counters) and replies
//! with the states it led to; once every element is answered, the states go out as one
//! message. States a lander publishes on its own (a reset, a lock-step resend, a real-time
//! tick) go out as they come, several at once when they queue up.
use std::cell::Cell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::ros2::LogLevel;
use ros2_client::{rosout, NodeOptions};
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};

use super::msgs::{LanderState, LanderStates, ThrustCommand, ThrustCommands};
use super::qos::{default_qos, lock_step_qos};
use super::setup::{endpoint, name, new_node, SetupError};
use super::sim_node::{self, SimNodeError, SimNodeOptions};

/// A batched command's element, on its way to its lander's task.
pub struct BatchCommand {
    pub command: ThrustCommand,
    pub publisher: [u8; 16],
    /// The command message it came in; the reply carries it back.
    pub round: u64,
}

/// What a lander's task hands the batch endpoint: states it published, in answer to an
/// element of `round` (empty when that element was refused) or on its own (None).
pub struct Reply {
    pub lander: u32,
    pub round: Option<u64>,
    pub states: Vec<LanderState>,
}

/// One lander's end of the batch endpoint.
pub struct BatchLink {
    pub commands: UnboundedReceiver<BatchCommand>,
    pub outlet: BatchOutlet,
}

/// Where a lander's states go to the batch endpoint.
pub struct BatchOutlet {
    pub index: u32,
    pub replies: UnboundedSender<Reply>,
    /// Elements refused for no lander, in the whole process (every status shows it).
    pub rejected: Rc<Cell<u64>>,
    /// When the last batched command came: while the batch is in use, a lander publishes
    /// on its own state topic only while someone reads it.
    pub last_used: Rc<Cell<Option<Instant>>>,
}

impl BatchOutlet {
    /// Whether a learner drove this process through the batch in the last second.
    pub fn in_use(&self) -> bool {
        self.last_used
            .get()
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
    }
}

/// The batch endpoint's side of the links.
pub struct BatchHub {
    landers: Vec<UnboundedSender<BatchCommand>>,
    replies: UnboundedReceiver<Reply>,
    rejected: Rc<Cell<u64>>,
    last_used: Rc<Cell<Option<Instant>>>,
}

/// The hub and one link per lander, `0..landers`.
pub fn links(landers: usize) -> (BatchHub, Vec<BatchLink>) {
    let (reply_tx, replies) = unbounded_channel();
    let rejected = Rc::new(Cell::new(0));
    let last_used = Rc::new(Cell::new(None));
    let (senders, links) = (0..landers)
        .map(|i| {
            let (tx, commands) = unbounded_channel();
            let link = BatchLink {
                commands,
                outlet: BatchOutlet {
                    index: i as u32,
                    replies: reply_tx.clone(),
                    rejected: rejected.clone(),
                    last_used: last_used.clone(),
                },
            };
            (tx, link)
        })
        .unzip();
    let hub = BatchHub {
        landers: senders,
        replies,
        rejected,
        last_used,
    };
    (hub, links)
}

/// How long the hub waits for a lander's task to answer an element (they answer at once;
/// this only guards against a task that has ended).
const REPLY_PATIENCE: Duration = Duration::from_secs(1);

impl BatchHub {
    /// Sends each element of `msg` to its lander; the elements sent.
    fn dispatch(&mut self, msg: ThrustCommands, publisher: [u8; 16], round: u64) -> usize {
        let paired = msg.landers.len().min(msg.commands.len());
        let mut refused = (msg.landers.len().max(msg.commands.len()) - paired) as u64;
        let mut sent = 0;
        for (&lander, command) in msg.landers.iter().zip(msg.commands) {
            let delivered = self.landers.get(lander as usize).is_some_and(|tx| {
                tx.send(BatchCommand {
                    command,
                    publisher,
                    round,
                })
                .is_ok()
            });
            if delivered {
                sent += 1;
            } else {
                refused += 1;
            }
        }
        self.rejected.set(self.rejected.get() + refused);
        sent
    }

    /// Runs the endpoint in `namespace` until `shutdown` completes.
    pub async fn run(
        mut self,
        context: ros2_client::Context,
        namespace: &str,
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
                        self.dispatch(msg, info.publisher_gid().to_bytes16(), round);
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
    context: ros2_client::Context,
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
            let (hub, links) = links(options.len());
            for (o, link) in options.into_iter().zip(links) {
                nodes.spawn_local(sim_node::run_linked(
                    context.clone(),
                    o,
                    Some(link),
                    stopping(),
                ));
            }
            let (hub_context, hub_namespace, hub_stop) =
                (context.clone(), namespace.to_string(), stopping());
            nodes.spawn_local(async move {
                hub.run(hub_context, &hub_namespace, hub_stop)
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

    fn command(step: u32) -> ThrustCommand {
        ThrustCommand {
            episode: 1,
            step,
            ..Default::default()
        }
    }

    #[test]
    fn elements_go_to_their_landers_and_unmatched_ones_are_counted() {
        let (mut hub, mut links) = links(3);
        let msg = ThrustCommands {
            // 7 names no lander; the fourth lander index has no command beside it.
            landers: vec![2, 7, 0, 1],
            commands: vec![command(5), command(6), command(7)],
        };
        assert_eq!(hub.dispatch(msg, [0; 16], 9), 2);
        assert_eq!(links[0].outlet.rejected.get(), 2);
        let to_2 = links[2].commands.try_recv().unwrap();
        assert_eq!((to_2.command.step, to_2.round), (5, 9));
        assert_eq!(links[0].commands.try_recv().unwrap().command.step, 7);
        assert!(links[1].commands.try_recv().is_err());
    }

    #[test]
    fn a_lander_whose_task_ended_is_refused_not_awaited() {
        let (mut hub, mut links) = links(2);
        drop(links.remove(1));
        let msg = ThrustCommands {
            landers: vec![0, 1],
            commands: vec![command(0), command(0)],
        };
        assert_eq!(hub.dispatch(msg, [0; 16], 1), 1);
        assert_eq!(links[0].outlet.rejected.get(), 1);
    }
}
