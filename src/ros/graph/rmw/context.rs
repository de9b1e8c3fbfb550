//! A ROS 2 context on either middleware: a DDS participant, or a Zenoh session.
use ros2_client::{NodeName, NodeOptions};

use super::node::{Node, NodeError};

/// Cheap to clone: every clone shares the participant or the session.
#[derive(Clone)]
pub enum Context {
    Dds(ros2_client::dds::Context),
    Zenoh(ros2_client::zenoh::Context),
}

impl Context {
    pub fn domain_id(&self) -> u16 {
        match self {
            Context::Dds(c) => c.domain_id(),
            Context::Zenoh(c) => c.domain_id(),
        }
    }

    /// The node `name` in this context.
    pub fn new_node(&self, name: NodeName, options: NodeOptions) -> Result<Node, NodeError> {
        Ok(match self {
            Context::Dds(c) => Node::Dds(c.new_node(name, options)?),
            // Not ros2-client's parameter server: its queryables would answer the keys of the
            // node's own parameter services (`Node::keep_parameters`).
            Context::Zenoh(c) => Node::Zenoh(
                c.new_node(name, options.start_parameter_services(false))?,
                None,
            ),
        })
    }
}
