//! What a sim node is started with ([`SimNodeOptions`], checked before DDS starts) and what
//! can go wrong running one ([`SimNodeError`]): shared by the node and the batch endpoint.
use std::time::Duration;

use crate::ros::graph::setup::SetupError;
use crate::ros::sim::session::Mode;
use crate::sim::{LanderConfig, FPS};
use crate::spec::{FloatSpec, OutOfRange, Range};

/// One lander's node: its names, mode, lander, seed and outputs.
#[derive(Clone, Debug)]
pub struct SimNodeOptions {
    pub namespace: String,
    pub node_name: String,
    /// Relative names resolve in the namespace.
    pub state_topic: String,
    pub command_topic: String,
    pub status_topic: String,
    pub reset_service: String,
    pub mode: Mode,
    pub lander: LanderConfig,
    pub seed: u64,
    /// Real-time: steps per second.
    pub rate_hz: f64,
    /// Real-time: how long a command is held before the lander falls back to no-op.
    pub command_timeout: Duration,
    /// Lock-step: re-publish the current state when no answer came for this long (a
    /// volatile topic loses what was published before a subscriber matched).
    pub resend_after: Duration,
    /// Publish `/clock`. One clock per graph: of several landers, only the first does.
    pub publish_clock: bool,
    /// `visualization_msgs/MarkerArray` topic (None: no markers).
    pub markers_topic: Option<String>,
    /// At most this many marker arrays a second, whatever the step rate.
    pub markers_hz: f64,
    /// `sensor_msgs/CompressedImage` (PNG) topic of the lander's picture (None: no images).
    pub image_topic: Option<String>,
    /// At most this many images a second, whatever the step rate.
    pub image_hz: f64,
    /// The service that answers with the picture of a state (`lander_msgs/srv/Render`).
    pub render_service: String,
    /// This lander's place among the process's landers: its markers are shifted by
    /// `index * LANDER_SPACING` metres in x.
    pub index: usize,
    /// Real-time: take every publisher's commands, instead of only the episode's first
    /// commander's until it is silent for `command_timeout`.
    pub any_commander: bool,
}

/// Marker arrays a second at most.
pub const MARKERS_HZ: FloatSpec = FloatSpec {
    name: "markers_hz",
    description: "Marker arrays a second at most, however fast the sim steps",
    default: 30.0,
    range: Range::Above(0.0),
};

/// Images a second at most.
pub const IMAGE_HZ: FloatSpec = FloatSpec {
    name: "image_hz",
    description: "Camera images (600 x 400 PNG) a second at most, however fast the sim steps",
    default: 10.0,
    range: Range::Above(0.0),
};

/// Real-time steps per second.
pub const RATE: FloatSpec = FloatSpec {
    name: "rate",
    description: "Real-time steps per second",
    default: FPS,
    range: Range::Above(0.0),
};
/// Real-time: how long a command is held before the lander falls back to no-op.
pub const COMMAND_TIMEOUT: FloatSpec = FloatSpec {
    name: "command_timeout",
    description: "Real-time: seconds a command is held before falling back to no-op",
    default: 0.5,
    range: Range::Above(0.0),
};

impl Default for SimNodeOptions {
    /// `/lander/sim` in lock-step, seed 0, what `lander sim` starts without flags.
    fn default() -> Self {
        SimNodeOptions {
            namespace: "/lander".into(),
            node_name: "sim".into(),
            state_topic: "state".into(),
            command_topic: "thrust".into(),
            status_topic: "sim_status".into(),
            reset_service: "reset".into(),
            mode: Mode::default(),
            lander: LanderConfig::default(),
            seed: 0,
            rate_hz: RATE.default,
            command_timeout: Duration::from_secs_f64(COMMAND_TIMEOUT.default),
            resend_after: Duration::from_millis(200),
            publish_clock: true,
            markers_topic: Some("markers".into()),
            markers_hz: MARKERS_HZ.default,
            image_topic: Some("image/compressed".into()),
            image_hz: IMAGE_HZ.default,
            render_service: "render".into(),
            index: 0,
            any_commander: false,
        }
    }
}

impl SimNodeOptions {
    /// Refuses what would panic or never step, before DDS starts.
    pub fn validate(&self) -> Result<(), SimNodeError> {
        self.lander.validate()?;
        RATE.check(self.rate_hz)?;
        COMMAND_TIMEOUT.check(self.command_timeout.as_secs_f64())?;
        MARKERS_HZ.check(self.markers_hz)?;
        IMAGE_HZ.check(self.image_hz)?;
        if self.resend_after.is_zero() {
            return Err(SimNodeError::ResendAfter);
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    #[error(transparent)]
    Env(#[from] crate::ros::graph::context::EnvError),
    #[error(transparent)]
    Start(#[from] crate::ros::graph::context::StartError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    #[error(transparent)]
    Option(#[from] OutOfRange),
    #[error("resend_after must be longer than zero")]
    ResendAfter,
    #[error("a lander's node panicked")]
    Panicked,
}
