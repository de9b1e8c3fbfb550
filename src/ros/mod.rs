//! The ROS 2 nodes (ros2-client on RustDDS): adapters over the simulation and learning cores,
//! in rooms by role. Each room may use [`graph`] and the cores; [`imitation`], [`bags`] and
//! [`bench`] also drive landers through [`learner`]'s fleet; [`bench`] starts [`sim`] nodes.
//! No room uses [`bench`], and the cores use none of them.

pub mod bags;
pub mod bench;
pub mod graph;
pub mod imitation;
pub mod learner;
pub mod sim;
