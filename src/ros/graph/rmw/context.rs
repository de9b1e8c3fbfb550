//! A ROS 2 context on either middleware: a DDS participant, or a Zenoh session.
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ros2_client::{NodeName, NodeOptions};

use super::node::{Node, NodeError, ZenohNode};
use super::zenoh::entity::EntityOwner;

/// Cheap to clone: every clone shares the participant or the session.
#[derive(Clone)]
pub enum Context {
    Dds(ros2_client::dds::Context),
    /// With the number of nodes made so far: ros2-client numbers a context's nodes in that
    /// order, and the node's own endpoints name it by that number.
    Zenoh(ros2_client::zenoh::Context, Arc<AtomicU64>),
}

impl Context {
    pub fn domain_id(&self) -> u16 {
        match self {
            Context::Dds(c) => c.domain_id(),
            Context::Zenoh(c, _) => c.domain_id(),
        }
    }

    /// The node `name` in this context.
    pub fn new_node(&self, name: NodeName, options: NodeOptions) -> Result<Node, NodeError> {
        Ok(match self {
            Context::Dds(c) => Node::Dds(c.new_node(name, options)?),
            // Not ros2-client's parameter server: its queryables would answer the keys of the
            // node's own parameter services (`Node::keep_parameters`).
            Context::Zenoh(c, nodes) => {
                let node_id = nodes.fetch_add(1, Ordering::Relaxed);
                let owner =
                    EntityOwner::new(c.session().clone(), c.domain_id(), node_id, name.clone());
                Node::Zenoh(ZenohNode {
                    node: c.new_node(name, options.start_parameter_services(false))?,
                    owner,
                    parameters: None,
                })
            }
        })
    }
}
