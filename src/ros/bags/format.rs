//! rosbag2 bags in ROS 2's default storage, MCAP (`mcap` crate): a directory with
//! `metadata.yaml` and one `.mcap` file holding the `ros2msg` schemas and the CDR messages,
//! as `ros2 bag record` writes them ([`super::writer`]). `lander record` and `lander dagger`
//! write them; `lander clone` and `lander dagger --resume` read the (state, expert action)
//! pairs back ([`super::reader`]). This file holds what both sides share: the message types
//! and their schemas, the CDR framing and the errors.
//!
//! A bag is written into `NAME.partial/` and renamed to `NAME/` once the MCAP summary and
//! `metadata.yaml` are on disk, so a bag that exists is complete. `metadata.yaml` is written
//! as JSON, which is YAML too. The action space is an MCAP metadata record (`lander`,
//! `action_space`), falling back to the `SimStatus` messages of bags recorded by other tools.
use std::path::{Path, PathBuf};

use crate::learn::policy::ActorKind;
use crate::ros::graph::cdr::CdrError;

pub(super) const STORAGE_FILE: &str = "bag_0.mcap";
const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";
const SEPARATOR: &str =
    "================================================================================\n";

/// The message types a lander bag holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BagType {
    State,
    Command,
    Status,
    Stats,
    Markers,
}

/// `visualization_msgs/msg/MarkerArray`'s definition with its dependencies (Kilted's, the
/// comments left out), as rosbag2 stores it.
const MARKER_ARRAY_MSG: &str = "\
visualization_msgs/Marker[] markers
================================================================================
MSG: visualization_msgs/Marker
int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ARROW_STRIP=12
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
visualization_msgs/UVCoordinate[] uv_coordinates
string text
string mesh_resource
visualization_msgs/MeshFile mesh_file
bool mesh_use_embedded_materials
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Pose
geometry_msgs/Point position
geometry_msgs/Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: std_msgs/ColorRGBA
float32 r
float32 g
float32 b
float32 a
================================================================================
MSG: builtin_interfaces/Duration
int32 sec
uint32 nanosec
================================================================================
MSG: sensor_msgs/CompressedImage
std_msgs/Header header
string format
uint8[] data
================================================================================
MSG: visualization_msgs/UVCoordinate
float32 u
float32 v
================================================================================
MSG: visualization_msgs/MeshFile
string filename
uint8[] data
";

impl BagType {
    pub fn name(self) -> &'static str {
        match self {
            BagType::State => "lander_msgs/msg/LanderState",
            BagType::Command => "lander_msgs/msg/ThrustCommand",
            BagType::Status => "lander_msgs/msg/SimStatus",
            BagType::Stats => "lander_msgs/msg/LearnerStats",
            BagType::Markers => "visualization_msgs/msg/MarkerArray",
        }
    }

    /// The `ros2msg` schema: the `.msg` text, then each dependency after a separator line,
    /// as rosbag2 writes it.
    pub(super) fn schema(self) -> String {
        let with_time =
            |text: &str| format!("{text}{SEPARATOR}MSG: builtin_interfaces/Time\n{TIME_MSG}");
        match self {
            BagType::State => with_time(include_str!("../../../msgs/msg/LanderState.msg")),
            BagType::Command => include_str!("../../../msgs/msg/ThrustCommand.msg").to_string(),
            BagType::Status => with_time(include_str!("../../../msgs/msg/SimStatus.msg")),
            BagType::Stats => with_time(include_str!("../../../msgs/msg/LearnerStats.msg")),
            BagType::Markers => MARKER_ARRAY_MSG.to_string(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0} already exists: give record/dagger a new bag name")]
    Exists(PathBuf),
    #[error("{path}: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("{path} is not a rosbag2 bag: {reason}")]
    NotABag { path: PathBuf, reason: String },
    #[error("{path} is truncated or corrupt: {source}")]
    Corrupt {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("{path}: a {ty} message on {topic} does not decode")]
    BadMessage {
        path: PathBuf,
        topic: String,
        ty: String,
        #[source]
        source: CdrError,
    },
    #[error("{path} has no demonstrations: it needs a lander_msgs/msg/LanderState topic NS/state and a ThrustCommand topic NS/thrust or NS/expert_label beside it (topics: {topics})")]
    NoDemos { path: PathBuf, topics: String },
    #[error("{path} has no markers on {topic} (its topics: {topics}): record with the sim's markers on, or name the lander with --namespace")]
    NoMarkers {
        path: PathBuf,
        topic: String,
        topics: String,
    },
    #[error("{path}: cannot tell the action space (no `lander` metadata record and no SimStatus messages)")]
    NoActionSpace { path: PathBuf },
    #[error("{path} holds {found} demonstrations, but {expected} ones were asked for{hint}")]
    ActionSpace {
        path: PathBuf,
        found: &'static str,
        expected: &'static str,
        hint: &'static str,
    },
}

pub(super) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

pub(super) fn mcap_err(path: &Path) -> impl FnOnce(mcap::McapError) -> BagError + '_ {
    move |source| BagError::Mcap {
        path: path.to_path_buf(),
        source,
    }
}

pub(super) fn space_name(kind: ActorKind) -> &'static str {
    match kind {
        ActorKind::Categorical => "discrete",
        ActorKind::Gaussian => "continuous",
    }
}
