//! Imitation over the topics: the expert node (`lander expert`: labels, and a pilot) and
//! behaviour cloning and DAgger (`lander clone`, `lander dagger`). Uses
//! [`crate::ros::graph`], the learner's fleet ([`crate::ros::learner`]), bags
//! ([`crate::ros::bags`]) and the cores.

pub mod expert;
pub mod learning;
