//! Rust mirrors of the `lander_msgs` interfaces (`msgs/`) and the standard messages the nodes
//! use. Field order and types follow the `.msg` files exactly: CDR has no field names, so a
//! mismatch would garble data silently (`tests/msgs_cdr.rs` checks every field against an
//! independent encoder).
use ros2_client::{Message, MessageTypeName, ServiceTypeName};
use serde::{Deserialize, Serialize};

use crate::sim::{Outcome, Step};

/// `builtin_interfaces/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// Nanoseconds since the Unix epoch, by the wall clock (0 before it).
pub fn wall_clock_nanos() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

impl Time {
    pub fn from_nanos(nanos: u64) -> Self {
        Time {
            sec: (nanos / 1_000_000_000) as i32,
            nanosec: (nanos % 1_000_000_000) as u32,
        }
    }
}

/// `rosgraph_msgs/Clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}
impl Message for Clock {}

impl Clock {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("rosgraph_msgs", "Clock")
    }
}

pub const OUTCOME_NONE: u8 = 0;
pub const OUTCOME_LANDED: u8 = 1;
pub const OUTCOME_CRASHED: u8 = 2;
pub const OUTCOME_TRUNCATED: u8 = 3;

pub fn outcome_code(outcome: Option<Outcome>) -> u8 {
    match outcome {
        None => OUTCOME_NONE,
        Some(Outcome::Landed) => OUTCOME_LANDED,
        Some(Outcome::Crashed) => OUTCOME_CRASHED,
        Some(Outcome::Truncated) => OUTCOME_TRUNCATED,
    }
}

/// `lander_msgs/LanderState`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LanderState {
    pub stamp: Time,
    pub episode: u64,
    pub step: u32,
    pub x: f32,
    pub y: f32,
    pub vx: f32,
    pub vy: f32,
    pub angle: f32,
    pub angular_velocity: f32,
    pub leg0_contact: f32,
    pub leg1_contact: f32,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub outcome: u8,
    pub position: [f64; 2],
    pub velocity: [f64; 2],
    pub angle_rad: f64,
    pub angular_velocity_rad: f64,
    pub legs_contact: [bool; 2],
    pub main_engine: f32,
    pub side_engine: f32,
}
impl Message for LanderState {}

impl LanderState {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "LanderState")
    }

    /// The 8 observation values, in Gymnasium's order.
    pub fn observation(&self) -> [f32; 8] {
        [
            self.x,
            self.y,
            self.vx,
            self.vy,
            self.angle,
            self.angular_velocity,
            self.leg0_contact,
            self.leg1_contact,
        ]
    }

    pub fn is_last(&self) -> bool {
        self.terminated || self.truncated
    }

    /// The state the simulator is in: `step` is the step that led here (None after a reset).
    pub fn new(
        stamp: Time,
        episode: u64,
        steps: u32,
        observation: [f32; 8],
        pose: &crate::sim::env::LanderPose,
        step: Option<&Step>,
    ) -> Self {
        let [x, y, vx, vy, angle, angular_velocity, leg0_contact, leg1_contact] = observation;
        let thrust = step.map(|s| s.thrust).unwrap_or_default();
        LanderState {
            stamp,
            episode,
            step: steps,
            x,
            y,
            vx,
            vy,
            angle,
            angular_velocity,
            leg0_contact,
            leg1_contact,
            reward: step.map_or(0.0, |s| s.reward),
            terminated: step.is_some_and(|s| s.terminated),
            truncated: step.is_some_and(|s| s.truncated),
            outcome: outcome_code(step.and_then(|s| s.outcome)),
            position: pose.position,
            velocity: pose.velocity,
            angle_rad: pose.angle,
            angular_velocity_rad: pose.angular_velocity,
            legs_contact: pose.legs_contact,
            main_engine: thrust.main as f32,
            side_engine: (thrust.side * thrust.direction) as f32,
        }
    }
}

/// `lander_msgs/ThrustCommand`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ThrustCommand {
    pub episode: u64,
    pub step: u32,
    pub action: i32,
    pub throttle: [f32; 2],
}
impl Message for ThrustCommand {}

impl ThrustCommand {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "ThrustCommand")
    }
}

/// `lander_msgs/LanderStates`: several landers' states in one message.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LanderStates {
    pub landers: Vec<u32>,
    pub states: Vec<LanderState>,
}
impl Message for LanderStates {}

impl LanderStates {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "LanderStates")
    }
}

/// `lander_msgs/ThrustCommands`: commands for several landers in one message.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ThrustCommands {
    pub landers: Vec<u32>,
    pub commands: Vec<ThrustCommand>,
}
impl Message for ThrustCommands {}

impl ThrustCommands {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "ThrustCommands")
    }
}

/// `lander_msgs/SimStatus`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SimStatus {
    pub stamp: Time,
    pub episode: u64,
    pub step: u32,
    pub mode: String,
    pub continuous: bool,
    pub steps_total: u64,
    pub commands_applied: u64,
    pub commands_repeated: u64,
    pub rejected_stale: u64,
    pub rejected_future: u64,
    pub rejected_other_episode: u64,
    pub rejected_invalid_action: u64,
    pub rejected_malformed: u64,
    pub rejected_not_owner: u64,
    pub rejected_batch_element: u64,
    pub command_publishers: u32,
}
impl Message for SimStatus {}

impl SimStatus {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "SimStatus")
    }
}

/// `lander_msgs/LearnerStats`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnerStats {
    pub stamp: Time,
    pub phase: String,
    pub env_steps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub episodes_dropped: u64,
    pub mean_return: f64,
    pub loss: f64,
    pub steps_per_s: f64,
    pub landed_fraction: f64,
    pub learning_rate: f64,
    pub max_weight: f64,
    pub kl: f64,
    pub epochs: u32,
    pub entropy: f64,
    pub entropy_coef: f64,
    pub eval_episodes: u32,
    pub eval_mean_return: f64,
    pub eval_landed_fraction: f64,
    pub eval_landed_low: f64,
    pub eval_landed_high: f64,
    pub best_eval_mean_return: f64,
    pub best_eval_landed_fraction: f64,
    pub landed_at_steps: u64,
}
impl Message for LearnerStats {}

impl LearnerStats {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("lander_msgs", "LearnerStats")
    }
}

/// `lander_msgs/srv/Reset` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ResetRequest {
    pub use_seed: bool,
    pub seed: u64,
}
impl Message for ResetRequest {}

/// `lander_msgs/srv/Reset` response.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ResetResponse {
    pub state: LanderState,
}
impl Message for ResetResponse {}

pub fn reset_service_type() -> ServiceTypeName {
    ServiceTypeName::new("lander_msgs", "Reset")
}

/// `lander_msgs/srv/Claim` request: a lander for `claimant`, or its landers back.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClaimRequest {
    pub claimant: String,
    pub release: bool,
    pub lander: String,
}
impl Message for ClaimRequest {}

/// `lander_msgs/srv/Claim` response: `verdict` is [`CLAIM_GRANTED`] or why not.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClaimResponse {
    pub verdict: u8,
    pub lander: String,
    pub reason: String,
}

pub const CLAIM_GRANTED: u8 = 0;
pub const CLAIM_UNKNOWN_LANDER: u8 = 1;
pub const CLAIM_TAKEN: u8 = 2;
pub const CLAIM_COMMANDED: u8 = 3;
pub const CLAIM_FULL: u8 = 4;
pub const CLAIM_NOT_HELD: u8 = 5;
impl Message for ClaimResponse {}

pub fn claim_service_type() -> ServiceTypeName {
    ServiceTypeName::new("lander_msgs", "Claim")
}

/// `lander_msgs/srv/Render` request: the state to draw, by (episode, step).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RenderRequest {
    pub episode: u64,
    pub step: u32,
}
impl Message for RenderRequest {}

/// `lander_msgs/srv/Render` response: the picture of the state (episode, step).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RenderResponse {
    pub episode: u64,
    pub step: u32,
    pub image: CompressedImage,
}
impl Message for RenderResponse {}

pub fn render_service_type() -> ServiceTypeName {
    ServiceTypeName::new("lander_msgs", "Render")
}

/// `lander_msgs/srv/Label` request: states keyed by (lander, episode, step).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LabelRequest {
    pub lander: Vec<u32>,
    pub episode: Vec<u64>,
    pub step: Vec<u32>,
    /// 8 values per state.
    pub observations: Vec<f32>,
}
impl Message for LabelRequest {}

/// `lander_msgs/srv/Label` response: the keys as asked, one discrete action and two
/// throttles per state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LabelResponse {
    pub lander: Vec<u32>,
    pub episode: Vec<u64>,
    pub step: Vec<u32>,
    pub action: Vec<i32>,
    /// 2 values per state.
    pub throttle: Vec<f32>,
}
impl Message for LabelResponse {}

pub fn label_service_type() -> ServiceTypeName {
    ServiceTypeName::new("lander_msgs", "Label")
}

/// `builtin_interfaces/Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

/// `std_msgs/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `geometry_msgs/Point` (also the layout of `geometry_msgs/Vector3`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    /// No rotation.
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `std_msgs/ColorRGBA`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRgba {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// `sensor_msgs/CompressedImage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}
impl Message for CompressedImage {}

impl CompressedImage {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("sensor_msgs", "CompressedImage")
    }
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/MeshFile`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

pub const MARKER_LINE_STRIP: i32 = 4;
pub const MARKER_LINE_LIST: i32 = 5;
pub const MARKER_TRIANGLE_LIST: i32 = 11;
pub const MARKER_ADD: i32 = 0;
pub const MARKER_DELETE: i32 = 2;

/// `visualization_msgs/Marker` (Kilted's, with texture and mesh-file fields).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    #[serde(rename = "type")]
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    /// `geometry_msgs/Vector3`.
    pub scale: Point,
    pub color: ColorRgba,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRgba>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UvCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}
impl Message for MarkerArray {}

impl MarkerArray {
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("visualization_msgs", "MarkerArray")
    }
}
