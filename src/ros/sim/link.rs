//! The channels between a lander's node task and its process's batch endpoint: what they
//! share, what the endpoint sends a lander's task and what the task answers.
use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::time::{Duration, Instant};

use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender};

use crate::ros::graph::msgs::{LanderState, ThrustCommand};
use crate::ros::sim::options::{SimNodeError, SimNodeOptions};
use crate::ros::sim::session::{Mode, Rejection, SimSession};

/// What a lander's task and the batch endpoint share: the endpoint steps the lander
/// itself while it is in lock-step.
pub struct SharedLander {
    pub session: RefCell<SimSession>,
    /// The lander's `mode` parameter, kept current by its task.
    pub mode: Cell<Mode>,
}

impl SharedLander {
    pub fn new(options: &SimNodeOptions) -> Result<Rc<Self>, SimNodeError> {
        options.validate()?;
        Ok(Rc::new(SharedLander {
            session: RefCell::new(SimSession::new(options.lander, options.seed)?),
            mode: Cell::new(options.mode),
        }))
    }
}

/// A batched command's element, on its way to its lander's task.
pub enum BatchElement {
    /// For the task to apply (its lander is in real-time mode): it answers with a
    /// [`Reply`] for `round`, the command message it came in.
    Apply {
        command: ThrustCommand,
        publisher: [u8; 16],
        round: u64,
    },
    /// Applied in lock-step by the endpoint, which has sent the states: what it did.
    Applied {
        command: ThrustCommand,
        publisher: [u8; 16],
        verdict: Result<Vec<LanderState>, Rejection>,
    },
}

/// What a lander's task hands the batch endpoint: states it published, in answer to an
/// element of `round` (empty when that element was refused) or on its own (None).
pub struct Reply {
    pub lander: u32,
    pub round: Option<u64>,
    pub states: Vec<LanderState>,
}

/// One lander's end of the batch endpoint.
pub struct BatchLink {
    pub shared: Rc<SharedLander>,
    pub elements: UnboundedReceiver<BatchElement>,
    pub outlet: BatchOutlet,
}

/// Where a lander's states go to the batch endpoint.
pub struct BatchOutlet {
    pub index: u32,
    pub replies: UnboundedSender<Reply>,
    /// Elements refused for no lander, in the whole process (every status shows it).
    pub rejected: Rc<Cell<u64>>,
    /// When the last batched command came: while the batch is in use, a lander publishes
    /// on its own state topic only while someone reads it.
    pub last_used: Rc<Cell<Option<Instant>>>,
}

impl BatchOutlet {
    /// Whether a learner drove this process through the batch in the last second.
    pub fn in_use(&self) -> bool {
        self.last_used
            .get()
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
    }
}
