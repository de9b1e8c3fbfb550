//! A ROS 2 node on either middleware: the endpoints it creates, the graph it sees, its
//! parameters and its rosout log.
use ros2_client::dds::RosoutRaw;
use ros2_client::ros2::LogLevel;
use ros2_client::{
    CreateError, CreateResult, Message, MessageTypeName, Name, Parameter, ParameterValue,
    QosProfile, ServiceTypeName,
};
use serde::de::DeserializeOwned;
use serde::Serialize;

use super::pubsub::{Publisher, Subscription};
use super::service::{Client, Server, DDS_MAPPING};
use super::zenoh::client::ZenohClient;
use super::zenoh::entity::EntityOwner;
use super::zenoh::parameters::{Check, ZenohParameters};
use super::zenoh::publisher::ZenohPublisher;
use super::zenoh::server::ZenohServer;
use super::zenoh::subscription::ZenohSubscription;

/// Why a node could not start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Dds(#[from] ros2_client::dds::NodeCreateError),
    #[error(transparent)]
    Zenoh(#[from] CreateError),
}

// Few and long-lived (one per endpoint): their size does not matter, a box would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Node {
    Dds(ros2_client::dds::Node),
    Zenoh(ZenohNode),
}

/// A node over Zenoh: ros2-client's, with endpoints of its own (publishers, subscriptions,
/// clients, servers) that name their types' real hashes (zenoh/entity.rs).
pub struct ZenohNode {
    pub node: ros2_client::zenoh::Node,
    pub owner: EntityOwner,
    /// The node keeps its parameters itself, once it has any ([`Node::keep_parameters`]).
    pub parameters: Option<ZenohParameters>,
}

/// A topic's name, type and QoS, as the node's middleware knows it.
pub enum Topic {
    Dds(ros2_client::dds::rustdds::Topic),
    Zenoh(ros2_client::zenoh::Topic),
}

/// Endpoints are made from a topic of their node's own middleware.
fn foreign() -> CreateError {
    CreateError::BadParameter {
        reason: "a topic of the other middleware than its node's".into(),
    }
}

impl Node {
    pub fn create_topic(
        &self,
        name: &Name,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> CreateResult<Topic> {
        match self {
            Node::Dds(n) => n.create_topic(name, type_name, qos).map(Topic::Dds),
            Node::Zenoh(z) => Ok(Topic::Zenoh(z.node.create_topic(name, type_name, qos))),
        }
    }

    pub fn create_publisher<M: Serialize>(
        &mut self,
        topic: &Topic,
        qos: Option<QosProfile>,
    ) -> CreateResult<Publisher<M>> {
        match (self, topic) {
            (Node::Dds(n), Topic::Dds(t)) => n.create_publisher(t, qos).map(Publisher::Dds),
            (Node::Zenoh(z), Topic::Zenoh(t)) => {
                ZenohPublisher::new(&z.owner, t, qos).map(Publisher::Zenoh)
            }
            _ => Err(foreign()),
        }
    }

    pub fn create_subscription<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &Topic,
        qos: Option<QosProfile>,
    ) -> CreateResult<Subscription<M>> {
        match (self, topic) {
            (Node::Dds(n), Topic::Dds(t)) => n.create_subscription(t, qos).map(Subscription::Dds),
            (Node::Zenoh(z), Topic::Zenoh(t)) => {
                ZenohSubscription::new(&z.owner, t, qos).map(Subscription::Zenoh)
            }
            _ => Err(foreign()),
        }
    }

    /// A client of the service `name` (over Zenoh the QoS is rmw_zenoh's own).
    pub fn create_client<Req, Resp>(
        &mut self,
        name: &Name,
        type_name: &ServiceTypeName,
        request_qos: QosProfile,
        response_qos: QosProfile,
    ) -> CreateResult<Client<Req, Resp>>
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        match self {
            Node::Dds(n) => n
                .create_client(DDS_MAPPING, name, type_name, request_qos, response_qos)
                .map(Client::Dds),
            Node::Zenoh(z) => ZenohClient::new(&z.owner, name, type_name).map(Client::Zenoh),
        }
    }

    /// The server of the service `name` (over Zenoh the QoS is rmw_zenoh's own).
    pub fn create_server<Req, Resp>(
        &mut self,
        name: &Name,
        type_name: &ServiceTypeName,
        request_qos: QosProfile,
        response_qos: QosProfile,
    ) -> CreateResult<Server<Req, Resp>>
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        match self {
            Node::Dds(n) => n
                .create_server(DDS_MAPPING, name, type_name, request_qos, response_qos)
                .map(Server::Dds),
            Node::Zenoh(z) => ZenohServer::new(&z.owner, name, type_name).map(Server::Zenoh),
        }
    }

    /// Writers the graph has on `topic` (a fully qualified name).
    pub fn publisher_count(&self, topic: &str) -> usize {
        match self {
            Node::Dds(n) => n.publisher_count(topic),
            Node::Zenoh(z) => z.node.publisher_count(topic),
        }
    }

    /// Readers the graph has on `topic` (a fully qualified name).
    pub fn subscription_count(&self, topic: &str) -> usize {
        match self {
            Node::Dds(n) => n.subscription_count(topic),
            Node::Zenoh(z) => z.node.subscription_count(topic),
        }
    }

    pub fn fully_qualified_name(&self) -> String {
        match self {
            Node::Dds(n) => n.fully_qualified_name(),
            Node::Zenoh(z) => z.node.fully_qualified_name(),
        }
    }

    /// Over Zenoh, the node's parameters from now on: `values`, each set held to `check` and
    /// announced on `/parameter_events`. Over DDS they were declared in the node's options
    /// (ros2-client keeps them there), and this does nothing.
    pub fn keep_parameters(
        &mut self,
        values: Vec<Parameter>,
        check: Box<Check>,
    ) -> CreateResult<()> {
        if let Node::Zenoh(z) = self {
            z.parameters = Some(ZenohParameters::new(&z.node, values, check)?);
        }
        Ok(())
    }

    /// A parameter the node declared.
    pub fn get_parameter(&self, name: &str) -> Option<ParameterValue> {
        match self {
            Node::Dds(n) => n.get_parameter(name),
            Node::Zenoh(z) => z.parameters.as_ref()?.get(name),
        }
    }

    pub fn has_parameter(&self, name: &str) -> bool {
        self.get_parameter(name).is_some()
    }

    /// The parameters the node declared.
    pub fn list_parameters(&self) -> Vec<String> {
        match self {
            Node::Dds(n) => n.list_parameters(),
            Node::Zenoh(z) => z
                .parameters
                .as_ref()
                .map_or_else(Vec::new, ZenohParameters::names),
        }
    }

    /// Sets a parameter through the node's validator and announces it on
    /// `/parameter_events`.
    pub fn set_parameter(&self, name: &str, value: ParameterValue) -> Result<(), String> {
        match self {
            Node::Dds(n) => n.set_parameter(name, value),
            Node::Zenoh(z) => match &z.parameters {
                Some(kept) => kept.set(name, value),
                None => Err(format!("{name}: the node has no parameters")),
            },
        }
    }

    /// Writes `message` to `/rosout` (when the node's options enabled it); use [`rosout!`].
    pub fn log(&self, level: LogLevel, message: &str, file: &str, line: u32) {
        match self {
            Node::Dds(n) => n.rosout_raw(
                ros2_client::builtin_interfaces::Time::now(),
                level,
                n.base_name(),
                message,
                file,
                "",
                line,
            ),
            Node::Zenoh(z) => {
                if let Some(logger) = z.node.logger() {
                    logger.log_at(level, message, file, "", line);
                }
            }
        }
    }
}

/// `rosout!(node, LogLevel::Warn, "format", args...)`: a line on `/rosout` from `node`.
#[macro_export]
macro_rules! rosout {
    ($node:expr, $level:expr, $($arg:tt)+) => {
        $node.log($level, &format!($($arg)+), file!(), line!())
    };
}
