//! A ROS 2 node on either middleware: the endpoints it creates, the graph it sees, its
//! parameters and its rosout log.
use ros2_client::dds::RosoutRaw;
use ros2_client::ros2::LogLevel;
use ros2_client::{
    CreateError, CreateResult, Message, MessageTypeName, Name, ParameterValue, QosProfile,
    ServiceTypeName,
};
use serde::de::DeserializeOwned;
use serde::Serialize;

use super::pubsub::{Publisher, Subscription};
use super::service::{Client, Server, DDS_MAPPING};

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
    Zenoh(ros2_client::zenoh::Node),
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
            Node::Zenoh(n) => Ok(Topic::Zenoh(n.create_topic(name, type_name, qos))),
        }
    }

    pub fn create_publisher<M: Serialize>(
        &mut self,
        topic: &Topic,
        qos: Option<QosProfile>,
    ) -> CreateResult<Publisher<M>> {
        match (self, topic) {
            (Node::Dds(n), Topic::Dds(t)) => n.create_publisher(t, qos).map(Publisher::Dds),
            (Node::Zenoh(n), Topic::Zenoh(t)) => n.create_publisher(t, qos).map(Publisher::Zenoh),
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
            (Node::Zenoh(n), Topic::Zenoh(t)) => {
                n.create_subscription(t, qos).map(Subscription::Zenoh)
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
            Node::Zenoh(n) => n.create_client(name, type_name).map(Client::Zenoh),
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
            Node::Zenoh(n) => n.create_server(name, type_name).map(Server::Zenoh),
        }
    }

    /// Writers the graph has on `topic` (a fully qualified name).
    pub fn publisher_count(&self, topic: &str) -> usize {
        match self {
            Node::Dds(n) => n.publisher_count(topic),
            Node::Zenoh(n) => n.publisher_count(topic),
        }
    }

    /// Readers the graph has on `topic` (a fully qualified name).
    pub fn subscription_count(&self, topic: &str) -> usize {
        match self {
            Node::Dds(n) => n.subscription_count(topic),
            Node::Zenoh(n) => n.subscription_count(topic),
        }
    }

    pub fn fully_qualified_name(&self) -> String {
        match self {
            Node::Dds(n) => n.fully_qualified_name(),
            Node::Zenoh(n) => n.fully_qualified_name(),
        }
    }

    /// A parameter declared in the node's options.
    pub fn get_parameter(&self, name: &str) -> Option<ParameterValue> {
        match self {
            Node::Dds(n) => n.get_parameter(name),
            Node::Zenoh(n) => n.parameter_server()?.get_parameter(name),
        }
    }

    pub fn has_parameter(&self, name: &str) -> bool {
        self.get_parameter(name).is_some()
    }

    /// The parameters declared in the node's options.
    pub fn list_parameters(&self) -> Vec<String> {
        match self {
            Node::Dds(n) => n.list_parameters(),
            Node::Zenoh(n) => n
                .parameter_server()
                .map_or_else(Vec::new, |s| s.parameter_names()),
        }
    }

    /// Sets a parameter through the node's validator and announces it on
    /// `/parameter_events`.
    pub fn set_parameter(&self, name: &str, value: ParameterValue) -> Result<(), String> {
        match self {
            Node::Dds(n) => n.set_parameter(name, value),
            Node::Zenoh(n) => match n.parameter_server() {
                Some(server) => server.set_parameter(name, value),
                None => Err(format!("{name}: the node serves no parameters")),
            },
        }
    }

    /// The parameter services ros2-client's Zenoh backend runs for the node (DDS: none; the
    /// node serves its own, see `ros/sim/parameters.rs`).
    pub fn zenoh_parameter_server(&self) -> Option<&ros2_client::zenoh::ParameterServer> {
        match self {
            Node::Dds(_) => None,
            Node::Zenoh(n) => n.parameter_server(),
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
            Node::Zenoh(n) => {
                if let Some(logger) = n.logger() {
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
