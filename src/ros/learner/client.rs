//! A lock-step client of the sim node over topics: what the learner and `lander bench
//! topics` use to drive a lander. Runs no ros2-client spinner (see `parameters.rs`).
use std::time::Duration;

use futures::StreamExt;
use ros2_client::MessageTypeName;

use crate::ros::graph::msgs::{
    reset_service_type, LanderState, LanderStates, ResetRequest, ResetResponse, SimStatus,
    ThrustCommand, ThrustCommands,
};
use crate::ros::graph::qos::{default_qos, lock_step_qos};
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::pubsub::{Publisher, Subscription};
use crate::ros::graph::rmw::service::Client;
use crate::ros::graph::setup::{endpoint, name, SetupError};

#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error("no state from the sim node on {topic} for {seconds} s: is `lander sim` running on this domain?")]
    Silent { topic: String, seconds: f64 },
    #[error("the state stream ended")]
    Closed,
    #[error("no answer from the reset service {service} for {seconds} s")]
    ResetUnanswered { service: String, seconds: f64 },
}

/// Names of one lander's topics.
#[derive(Clone, Debug)]
pub struct LanderTopics {
    pub state: String,
    pub command: String,
    pub reset: String,
    pub status: String,
}

impl LanderTopics {
    /// The default topics of a sim node in `namespace` (e.g. "/lander").
    pub fn in_namespace(namespace: &str) -> Self {
        let ns = namespace.trim_end_matches('/');
        LanderTopics {
            state: format!("{ns}/state"),
            command: format!("{ns}/thrust"),
            reset: format!("{ns}/reset"),
            status: format!("{ns}/sim_status"),
        }
    }
}

impl LanderTopics {
    /// Another topic of the lander's namespace (its state topic's).
    pub fn beside(&self, leaf: &str) -> String {
        let ns = self.state.rsplit_once('/').map_or("", |(ns, _)| ns);
        format!("{ns}/{leaf}")
    }
}

/// One lander's endpoints, on a node that may serve several landers (the node must outlive
/// them).
pub struct LanderClient {
    topics: LanderTopics,
    /// The state and command topics (None when the lander is driven through the batch
    /// endpoint: a reader of its state topic would make the sim publish there too).
    streams: Option<(Subscription<LanderState>, Publisher<ThrustCommand>)>,
    reset: Client<ResetRequest, ResetResponse>,
    /// Until `stop_status`.
    status: Option<Subscription<SimStatus>>,
    /// How long to wait for a state before giving up.
    pub patience: Duration,
}

impl LanderClient {
    /// The endpoints for `topics`, created on `node`.
    pub fn new(node: &mut Node, topics: LanderTopics) -> Result<Self, ClientError> {
        Self::with_streams(node, topics, true)
    }

    /// The endpoints for `topics`; without `streams`, only the reset service and the
    /// status (states and commands go through a [`BatchClient`]).
    pub fn with_streams(
        node: &mut Node,
        topics: LanderTopics,
        streams: bool,
    ) -> Result<Self, ClientError> {
        let qos = default_qos();
        let topic = |node: &Node, t: &str, type_name: MessageTypeName| {
            endpoint(
                || format!("the topic {t}"),
                node.create_topic(&name(t)?, type_name, &qos),
            )
        };
        let status_topic = topic(node, &topics.status, SimStatus::type_name())?;
        let reset = endpoint(
            || format!("a client of {}", topics.reset),
            node.create_client(
                &name(&topics.reset)?,
                &reset_service_type(),
                qos.clone(),
                qos.clone(),
            ),
        )?;
        let streams = if streams {
            let state_topic = topic(node, &topics.state, LanderState::type_name())?;
            let command_topic = topic(node, &topics.command, ThrustCommand::type_name())?;
            let states = endpoint(
                || format!("a reader of {}", topics.state),
                node.create_subscription(&state_topic, Some(lock_step_qos())),
            )?;
            let commands = endpoint(
                || format!("a writer of {}", topics.command),
                node.create_publisher(&command_topic, Some(lock_step_qos())),
            )?;
            Some((states, commands))
        } else {
            None
        };
        let status = endpoint(
            || format!("a reader of {}", topics.status),
            node.create_subscription(&status_topic, Some(lock_step_qos())),
        )?;
        Ok(LanderClient {
            streams,
            reset,
            status: Some(status),
            topics,
            patience: Duration::from_secs(10),
        })
    }

    /// A state already delivered, if any (undecodable ones are skipped; none without
    /// streams).
    pub fn try_next_state(&self) -> Result<Option<LanderState>, ClientError> {
        let Some((states, _)) = &self.streams else {
            return Ok(None);
        };
        loop {
            match states.take() {
                Ok(Some((state, _))) => return Ok(Some(state)),
                Ok(None) => return Ok(None),
                Err(_) => continue,
            }
        }
    }

    /// Whether this lander's states and commands go over its own topics.
    pub fn has_streams(&self) -> bool {
        self.streams.is_some()
    }

    pub fn topics(&self) -> &LanderTopics {
        &self.topics
    }

    /// The newest sim status already delivered, if any (none after `stop_status`).
    pub fn try_status(&self) -> Option<SimStatus> {
        let mut newest = None;
        while let Some(Ok(Some((status, _)))) = self.status.as_ref().map(|s| s.take()) {
            newest = Some(status);
        }
        newest
    }

    /// Drops the status reader: a client that has what it needed from it leaves DDS one
    /// reader less to feed.
    pub fn stop_status(&mut self) {
        self.status = None;
    }

    /// The next state the sim publishes (states with undecodable payloads are skipped;
    /// without streams, none ever comes).
    pub async fn next_state(&self) -> Result<LanderState, ClientError> {
        let Some((states, _)) = &self.streams else {
            return std::future::pending().await;
        };
        loop {
            // A state already waiting needs no wake-up round trip.
            if let Some(state) = self.try_next_state()? {
                return Ok(state);
            }
            let mut stream = Box::pin(states.async_stream());
            match tokio::time::timeout(self.patience, stream.next()).await {
                Err(_) => {
                    return Err(ClientError::Silent {
                        topic: self.topics.state.clone(),
                        seconds: self.patience.as_secs_f64(),
                    })
                }
                Ok(None) => return Err(ClientError::Closed),
                Ok(Some(Ok((state, _)))) => return Ok(state),
                Ok(Some(Err(_))) => continue,
            }
        }
    }

    /// Calls the reset service (Gymnasium's `reset(seed)`) and returns the first state.
    /// Requests sent before the service is discovered are lost, so it asks again every
    /// 300 ms (a repeated request only starts one more episode).
    pub async fn reset(&self, seed: Option<u64>) -> Result<LanderState, ClientError> {
        let request = ResetRequest {
            use_seed: seed.is_some(),
            seed: seed.unwrap_or(0),
        };
        let deadline = tokio::time::Instant::now() + self.patience;
        while tokio::time::Instant::now() < deadline {
            let next = tokio::time::Instant::now() + Duration::from_millis(300);
            let attempt =
                tokio::time::timeout_at(next, self.reset.async_call_service(request.clone()));
            if let Ok(Ok(response)) = attempt.await {
                return Ok(response.state);
            }
            // Over Zenoh a call no server answers yet fails at once.
            tokio::time::sleep_until(next).await;
        }
        Err(ClientError::ResetUnanswered {
            service: self.topics.reset.clone(),
            seconds: self.patience.as_secs_f64(),
        })
    }

    /// Answers `state` with a discrete action and throttles (the sim reads the one its
    /// action space uses).
    pub fn answer(&self, state: &LanderState, action: i32, throttle: [f32; 2]) {
        self.send(ThrustCommand {
            episode: state.episode,
            step: state.step,
            action,
            throttle,
        });
    }

    /// Publishes `command` on the lander's thrust topic (nothing without streams).
    pub fn send(&self, command: ThrustCommand) {
        // A failed write is seen as a resend of the state, which is answered again.
        if let Some((_, commands)) = &self.streams {
            let _ = commands.publish(command);
        }
    }
}

/// The batch endpoint of a `lander sim --landers N` process in `namespace`: every lander's
/// states in one message per round, and one message of commands back.
pub struct BatchClient {
    states: Subscription<LanderStates>,
    commands: Publisher<ThrustCommands>,
}

impl BatchClient {
    /// `namespace/batch/states`, where a sim process publishes its landers' states.
    pub fn states_topic(namespace: &str) -> String {
        format!("{}/batch/states", namespace.trim_end_matches('/'))
    }

    pub fn new(node: &mut Node, namespace: &str) -> Result<Self, ClientError> {
        let qos = default_qos();
        let ns = namespace.trim_end_matches('/');
        let states_name = Self::states_topic(namespace);
        let commands_name = format!("{ns}/batch/thrust");
        let states_topic = endpoint(
            || format!("the topic {states_name}"),
            node.create_topic(&name(&states_name)?, LanderStates::type_name(), &qos),
        )?;
        let commands_topic = endpoint(
            || format!("the topic {commands_name}"),
            node.create_topic(&name(&commands_name)?, ThrustCommands::type_name(), &qos),
        )?;
        Ok(BatchClient {
            states: endpoint(
                || format!("a reader of {states_name}"),
                node.create_subscription(&states_topic, Some(lock_step_qos())),
            )?,
            commands: endpoint(
                || format!("a writer of {commands_name}"),
                node.create_publisher(&commands_topic, Some(lock_step_qos())),
            )?,
        })
    }

    /// A message already delivered, if any (undecodable ones are skipped).
    pub fn try_next(&self) -> Option<LanderStates> {
        loop {
            match self.states.take() {
                Ok(Some((states, _))) => return Some(states),
                Ok(None) => return None,
                Err(_) => continue,
            }
        }
    }

    /// The next message of states.
    pub async fn next(&self) -> Result<LanderStates, ClientError> {
        loop {
            if let Some(states) = self.try_next() {
                return Ok(states);
            }
            match Box::pin(self.states.async_stream()).next().await {
                None => return Err(ClientError::Closed),
                Some(Ok((states, _))) => return Ok(states),
                Some(Err(_)) => continue,
            }
        }
    }

    /// Publishes the commands, one message for all (nothing when there are none).
    pub fn send(&self, commands: ThrustCommands) {
        if !commands.commands.is_empty() {
            // A lost message is seen as the landers' resends, which are answered again.
            let _ = self.commands.publish(commands);
        }
    }
}
