//! What the Zenoh side of the rmw layer adds to ros2-client's backend: sessions and the
//! router as rmw_zenoh configures them, the node's own endpoints naming their types' real
//! hashes, and a node's parameters.

pub mod client;
pub mod entity;
pub mod parameters;
pub mod publisher;
pub mod server;
pub mod session;
pub mod subscription;
pub mod type_hash;
