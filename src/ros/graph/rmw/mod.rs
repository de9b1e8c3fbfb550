//! The middleware under the graph, as ROS 2's rmw layer is: one set of types — context,
//! node, topic, publisher, subscription, service client and server — over DDS (RustDDS) or
//! Zenoh (rmw_zenoh's protocol), ros2-client's two backends; over Zenoh the endpoints are
//! the node's own (zenoh/), which name their types' real hashes.
//! `RMW_IMPLEMENTATION` chooses (middleware.rs); every node of the project is written once
//! against these types.

pub mod context;
pub mod middleware;
pub mod node;
pub mod pubsub;
pub mod service;
pub mod zenoh;
