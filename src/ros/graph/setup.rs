//! Creating nodes and endpoints: one error type that names what failed and keeps
//! ros2-client's error as its cause.
use ros2_client::names::NameError;
use ros2_client::{Name, NodeName, NodeOptions};

use super::rmw::context::Context;
use super::rmw::node::{Node, NodeError};

#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("{name:?} is not a valid ROS 2 name")]
    Name {
        name: String,
        #[source]
        source: NameError,
    },
    #[error("cannot create the node {name}")]
    Node {
        name: String,
        #[source]
        source: NodeError,
    },
    #[error("cannot create {what}")]
    Endpoint {
        what: String,
        #[source]
        source: ros2_client::CreateError,
    },
}

/// A topic or service name (relative names resolve in the node's namespace).
pub fn name(s: &str) -> Result<Name, SetupError> {
    Name::parse(s).map_err(|source| SetupError::Name {
        name: s.to_string(),
        source,
    })
}

fn node_name(namespace: &str, base: &str) -> Result<NodeName, SetupError> {
    NodeName::new(namespace, base).map_err(|source| SetupError::Name {
        name: format!("{}/{base}", namespace.trim_end_matches('/')),
        source,
    })
}

/// The node `namespace/base` in `context`.
pub fn new_node(
    context: &Context,
    namespace: &str,
    base: &str,
    options: NodeOptions,
) -> Result<Node, SetupError> {
    context
        .new_node(node_name(namespace, base)?, options)
        .map_err(|source| SetupError::Node {
            name: format!("{}/{base}", namespace.trim_end_matches('/')),
            source,
        })
}

/// Names the endpoint a ros2-client creation call was making when it failed.
pub fn endpoint<T>(
    what: impl FnOnce() -> String,
    result: Result<T, ros2_client::CreateError>,
) -> Result<T, SetupError> {
    result.map_err(|source| SetupError::Endpoint {
        what: what(),
        source,
    })
}
