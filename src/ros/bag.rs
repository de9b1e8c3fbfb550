//! rosbag2 bags in ROS 2's default storage, MCAP (`mcap` crate): a directory with
//! `metadata.yaml` and one `.mcap` file holding the `ros2msg` schemas and the CDR messages,
//! as `ros2 bag record` writes them. `lander record` and `lander dagger` write them;
//! `lander clone` and `lander dagger --resume` read the (state, expert action) pairs back.
//!
//! A bag is written into `NAME.partial/` and renamed to `NAME/` once the MCAP summary and
//! `metadata.yaml` are on disk, so a bag that exists is complete. `metadata.yaml` is written
//! as JSON, which is YAML too. The action space is an MCAP metadata record (`lander`,
//! `action_space`), falling back to the `SimStatus` messages of bags recorded by other tools.
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::msgs::{LanderState, MarkerArray, SimStatus, ThrustCommand};
use crate::learn::imitation::{Demos, Label};
use crate::learn::policy::ActorKind;

const STORAGE_FILE: &str = "bag_0.mcap";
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
    fn schema(self) -> String {
        let with_time =
            |text: &str| format!("{text}{SEPARATOR}MSG: builtin_interfaces/Time\n{TIME_MSG}");
        match self {
            BagType::State => with_time(include_str!("../../msgs/msg/LanderState.msg")),
            BagType::Command => include_str!("../../msgs/msg/ThrustCommand.msg").to_string(),
            BagType::Status => with_time(include_str!("../../msgs/msg/SimStatus.msg")),
            BagType::Stats => with_time(include_str!("../../msgs/msg/LearnerStats.msg")),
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
    #[error("{path}: a {ty} message on {topic} does not decode: {reason}")]
    BadMessage {
        path: PathBuf,
        topic: String,
        ty: String,
        reason: String,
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

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn mcap_err(path: &Path) -> impl FnOnce(mcap::McapError) -> BagError + '_ {
    move |source| BagError::Mcap {
        path: path.to_path_buf(),
        source,
    }
}

fn space_name(kind: ActorKind) -> &'static str {
    match kind {
        ActorKind::Categorical => "discrete",
        ActorKind::Gaussian => "continuous",
    }
}

/// CDR as RustDDS and rosbag2 store it: the encapsulation header (little endian), then
/// the message.
fn cdr<T: Serialize>(message: &T) -> Vec<u8> {
    let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
    bytes.extend(
        cdr_encoding::to_vec::<T, byteorder::LittleEndian>(message).expect("lander_msgs serialise"),
    );
    bytes
}

fn from_cdr<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    match bytes {
        [0x00, 0x01, _, _, body @ ..] => {
            cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
                .map(|(m, _)| m)
                .map_err(|e| e.to_string())
        }
        [0x00, 0x00, _, _, body @ ..] => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body)
            .map(|(m, _)| m)
            .map_err(|e| e.to_string()),
        _ => Err("no CDR encapsulation header".into()),
    }
}

struct Channel {
    id: u16,
    ty: BagType,
    count: u64,
}

/// Writes one bag; [`BagWriter::finish`] makes it visible under its name.
pub struct BagWriter {
    dir: PathBuf,
    partial: PathBuf,
    /// The MCAP file, in `partial`.
    file: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, Channel>,
    schemas: HashMap<BagType, u16>,
    times: Option<(u64, u64)>,
    sequence: u32,
}

/// The reliable, volatile, keep-last-10 profile the sim node offers, in rosbag2's
/// version-9 form.
fn offered_qos() -> serde_json::Value {
    let zero = serde_json::json!({"sec": 0, "nsec": 0});
    serde_json::json!([{
        "history": "keep_last", "depth": 10, "reliability": "reliable",
        "durability": "volatile", "deadline": zero, "lifespan": zero,
        "liveliness": "automatic", "liveliness_lease_duration": zero,
        "avoid_ros_namespace_conventions": false,
    }])
}

impl BagWriter {
    /// Starts the bag `dir` (which must not exist yet) for landers of `kind`.
    pub fn create(dir: &Path, kind: ActorKind) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::Exists(dir.to_path_buf()));
        }
        let mut partial = dir.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        if partial.exists() {
            // What an earlier run killed before it finished left behind.
            std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
        }
        std::fs::create_dir_all(&partial).map_err(io(&partial))?;
        let file_path = partial.join(STORAGE_FILE);
        let file = File::create(&file_path).map_err(io(&file_path))?;
        let mut mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(None)
            .library(concat!("lander ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(mcap_err(&file_path))?;
        mcap.write_metadata(&mcap::records::Metadata {
            name: "lander".into(),
            metadata: BTreeMap::from([("action_space".into(), space_name(kind).into())]),
        })
        .map_err(mcap_err(&file_path))?;
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            partial,
            file: file_path,
            mcap,
            channels: BTreeMap::new(),
            schemas: HashMap::new(),
            times: None,
            sequence: 0,
        })
    }

    /// Writes `message` (of type `ty`) on `topic` at `time_ns` (nanoseconds since the epoch).
    pub fn write<T: Serialize>(
        &mut self,
        topic: &str,
        ty: BagType,
        message: &T,
        time_ns: u64,
    ) -> Result<(), BagError> {
        if !self.channels.contains_key(topic) {
            let schema = match self.schemas.get(&ty) {
                Some(&id) => id,
                None => {
                    let id = self
                        .mcap
                        .add_schema(ty.name(), "ros2msg", ty.schema().as_bytes())
                        .map_err(mcap_err(&self.file))?;
                    self.schemas.insert(ty, id);
                    id
                }
            };
            let qos = serde_json::to_string(&offered_qos()).expect("QoS serialises");
            let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos)]);
            let id = self
                .mcap
                .add_channel(schema, topic, "cdr", &metadata)
                .map_err(mcap_err(&self.file))?;
            self.channels
                .insert(topic.to_string(), Channel { id, ty, count: 0 });
        }
        let channel = self.channels.get_mut(topic).expect("added above");
        channel.count += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.times = Some(match self.times {
            None => (time_ns, time_ns),
            Some((a, b)) => (a.min(time_ns), b.max(time_ns)),
        });
        let data = cdr(message);
        let result = self.mcap.write_to_known_channel(&header, &data);
        result.map_err(mcap_err(&self.file))
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.channels.values().map(|c| c.count).sum()
    }

    /// Closes the MCAP file (its summary and index), writes `metadata.yaml`, and renames
    /// the bag into place. Returns its directory.
    pub fn finish(mut self) -> Result<PathBuf, BagError> {
        self.mcap.finish().map_err(mcap_err(&self.file))?;
        let count = self.message_count();
        let file_path = self.file.clone();
        let mut file = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| BagError::Io {
                path: file_path.clone(),
                source: e.into_error(),
            })?;
        file.flush().map_err(io(&file_path))?;
        file.sync_all().map_err(io(&file_path))?;
        let (start, end) = self.times.unwrap_or((0, 0));
        let nanos = |n: u64| serde_json::json!({ "nanoseconds": n });
        let since = |n: u64| serde_json::json!({ "nanoseconds_since_epoch": n });
        let topics: Vec<serde_json::Value> = self
            .channels
            .iter()
            .map(|(topic, c)| {
                serde_json::json!({
                    "topic_metadata": {
                        "name": topic,
                        "type": c.ty.name(),
                        "serialization_format": "cdr",
                        "offered_qos_profiles": offered_qos(),
                        "type_description_hash": "",
                    },
                    "message_count": c.count,
                })
            })
            .collect();
        let metadata = serde_json::json!({
            "rosbag2_bagfile_information": {
                "version": 9,
                "storage_identifier": "mcap",
                "relative_file_paths": [STORAGE_FILE],
                "duration": nanos(end - start),
                "starting_time": since(start),
                "message_count": count,
                "topics_with_message_count": topics,
                "compression_format": "",
                "compression_mode": "",
                "files": [{
                    "path": STORAGE_FILE,
                    "starting_time": since(start),
                    "duration": nanos(end - start),
                    "message_count": count,
                }],
                "custom_data": {},
                "ros_distro": "kilted",
            }
        });
        let yaml = self.partial.join("metadata.yaml");
        let text = serde_json::to_string_pretty(&metadata).expect("metadata serialises");
        std::fs::write(&yaml, text).map_err(io(&yaml))?;
        std::fs::rename(&self.partial, &self.dir).map_err(io(&self.dir))?;
        Ok(self.dir)
    }
}

/// Where one bag's MCAP file is: `bag/metadata.yaml` beside `bag/*.mcap`, or an `.mcap`
/// file named directly.
fn mcap_file(path: &Path) -> Result<PathBuf, BagError> {
    let not_a_bag = |reason: &str| BagError::NotABag {
        path: path.to_path_buf(),
        reason: reason.into(),
    };
    if !path.exists() {
        return Err(not_a_bag("no such file or directory"));
    }
    if path.is_file() {
        return if path.extension().is_some_and(|e| e == "mcap") {
            Ok(path.to_path_buf())
        } else {
            Err(not_a_bag("neither a bag directory nor an .mcap file"))
        };
    }
    if !path.join("metadata.yaml").is_file() {
        return Err(not_a_bag(
            "no metadata.yaml (a bag that was not closed, or not a bag)",
        ));
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(io(path))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    match files.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(not_a_bag(
            "no .mcap file (this lander reads MCAP storage only)",
        )),
        _ => Err(not_a_bag(
            "more than one .mcap file (split bags are not read)",
        )),
    }
}

fn corrupt(file: &Path) -> impl Fn(mcap::McapError) -> BagError + Copy + '_ {
    move |source| BagError::Corrupt {
        path: file.to_path_buf(),
        source,
    }
}

/// A bag's MCAP file and its bytes, once its summary is found: a bag cut short (a killed
/// writer, a truncated copy) has none, since the summary is written last.
fn open(path: &Path) -> Result<(PathBuf, Vec<u8>), BagError> {
    let file = mcap_file(path)?;
    let bytes = std::fs::read(&file).map_err(io(&file))?;
    mcap::read::footer(&bytes).map_err(corrupt(&file))?;
    Ok((file, bytes))
}

/// One namespace's states and expert actions, by (episode, step).
#[derive(Default)]
struct Lander {
    /// Non-terminal states: observation and the log time it was first recorded.
    states: BTreeMap<(u64, u32), ([f32; 8], u64)>,
    thrust: BTreeMap<(u64, u32), ThrustCommand>,
    labels: BTreeMap<(u64, u32), ThrustCommand>,
}

/// (log time, namespace, episode, step): the order the states were recorded in.
type RecordingOrder = (u64, usize, u64, u32);

/// The (state, expert action) pairs of a bag, in the order the states were recorded, for
/// an actor of `kind`. A state is paired with the command that answered it (the expert's,
/// when it flew) or, in DAgger's bags, with the expert's label on `NS/expert_label`.
pub fn read_demos(path: &Path, kind: ActorKind) -> Result<Demos, BagError> {
    let (file, bytes) = open(path)?;
    let corrupt = corrupt(&file);
    let mut space = None;
    for record in mcap::read::LinearReader::new(&bytes).map_err(corrupt)? {
        if let mcap::records::Record::Metadata(m) = record.map_err(corrupt)? {
            if m.name == "lander" {
                space = m.metadata.get("action_space").cloned();
            }
        }
    }
    let mut landers: BTreeMap<String, Lander> = BTreeMap::new();
    let mut topics = Vec::new();
    for message in mcap::MessageStream::new(&bytes).map_err(corrupt)? {
        let message = message.map_err(corrupt)?;
        let topic = message.channel.topic.clone();
        let ty = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        if !topics.contains(&topic) {
            topics.push(topic.clone());
        }
        let bad = |reason: String| BagError::BadMessage {
            path: file.clone(),
            topic: topic.clone(),
            ty: ty.clone(),
            reason,
        };
        let (namespace, leaf) = topic.rsplit_once('/').unwrap_or(("", topic.as_str()));
        match (ty.as_str(), leaf) {
            ("lander_msgs/msg/LanderState", "state") => {
                let s: LanderState = from_cdr(&message.data).map_err(bad)?;
                if !s.is_last() {
                    landers
                        .entry(namespace.to_string())
                        .or_default()
                        .states
                        .entry((s.episode, s.step))
                        .or_insert((s.observation(), message.log_time));
                }
            }
            ("lander_msgs/msg/ThrustCommand", "thrust" | "expert_label") => {
                let c: ThrustCommand = from_cdr(&message.data).map_err(bad)?;
                let l = landers.entry(namespace.to_string()).or_default();
                let map = if leaf == "thrust" {
                    &mut l.thrust
                } else {
                    &mut l.labels
                };
                map.entry((c.episode, c.step)).or_insert(c);
            }
            ("lander_msgs/msg/SimStatus", _) if space.is_none() => {
                let s: SimStatus = from_cdr(&message.data).map_err(bad)?;
                space = Some(
                    if s.continuous {
                        "continuous"
                    } else {
                        "discrete"
                    }
                    .into(),
                );
            }
            _ => {}
        }
    }
    let found = match space.as_deref() {
        Some("discrete") => ActorKind::Categorical,
        Some("continuous") => ActorKind::Gaussian,
        _ => return Err(BagError::NoActionSpace { path: file }),
    };
    if found != kind {
        return Err(BagError::ActionSpace {
            path: file,
            found: space_name(found),
            expected: space_name(kind),
            hint: if found == ActorKind::Gaussian {
                ": add --continuous"
            } else {
                ": drop --continuous"
            },
        });
    }
    let mut pairs: Vec<(RecordingOrder, [f32; 8], Label)> = Vec::new();
    for (index, lander) in landers.values().enumerate() {
        // DAgger's labels, if the namespace has them; otherwise what was flown.
        let answers = if lander.labels.is_empty() {
            &lander.thrust
        } else {
            &lander.labels
        };
        for (&(episode, step), &(observation, time)) in &lander.states {
            if let Some(c) = answers.get(&(episode, step)) {
                let label = Label {
                    action: c.action as i64,
                    throttle: c.throttle,
                };
                pairs.push(((time, index, episode, step), observation, label));
            }
        }
    }
    if pairs.is_empty() {
        return Err(BagError::NoDemos {
            path: file,
            topics: if topics.is_empty() {
                "none".into()
            } else {
                topics.join(", ")
            },
        });
    }
    pairs.sort_by_key(|(order, _, _)| *order);
    let mut demos = Demos::new(kind);
    for (_, observation, label) in pairs {
        demos.push(observation, &label);
    }
    Ok(demos)
}

/// The marker arrays recorded on `NS/markers` (`namespace` NS), with their log times, in
/// recording order.
pub fn read_markers(path: &Path, namespace: &str) -> Result<Vec<(u64, MarkerArray)>, BagError> {
    let (file, bytes) = open(path)?;
    let corrupt = corrupt(&file);
    let topic = format!("{}/markers", namespace.trim_end_matches('/'));
    let mut out = Vec::new();
    let mut topics = Vec::new();
    for message in mcap::MessageStream::new(&bytes).map_err(corrupt)? {
        let message = message.map_err(corrupt)?;
        if !topics.contains(&message.channel.topic) {
            topics.push(message.channel.topic.clone());
        }
        if message.channel.topic == topic {
            let m: MarkerArray =
                from_cdr(&message.data).map_err(|reason| BagError::BadMessage {
                    path: file.clone(),
                    topic: topic.clone(),
                    ty: BagType::Markers.name().into(),
                    reason,
                })?;
            out.push((message.log_time, m));
        }
    }
    if out.is_empty() {
        return Err(BagError::NoMarkers {
            path: file,
            topic,
            topics: topics.join(", "),
        });
    }
    out.sort_by_key(|(t, _)| *t);
    Ok(out)
}

/// [`read_demos`] over several bags, in order.
pub fn read_all(paths: &[PathBuf], kind: ActorKind) -> Result<Demos, BagError> {
    let mut all = Demos::new(kind);
    for path in paths {
        all.extend(read_demos(path, kind)?);
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(episode: u64, step: u32, x: f32, last: bool) -> LanderState {
        LanderState {
            episode,
            step,
            x,
            y: 1.0,
            terminated: last,
            ..LanderState::default()
        }
    }

    fn command(episode: u64, step: u32, action: i32) -> ThrustCommand {
        ThrustCommand {
            episode,
            step,
            action,
            throttle: [action as f32 * 0.25, -0.5],
        }
    }

    /// A bag of one lander's 3-step episode, flown with actions 2, 1 and the last state
    /// answered by nothing; plus a re-published state and a repeated command.
    fn write_bag(dir: &Path, kind: ActorKind) -> PathBuf {
        let mut bag = BagWriter::create(dir, kind).unwrap();
        let (s, c) = ("/l/state", "/l/thrust");
        bag.write(s, BagType::State, &state(1, 0, 0.5, false), 1010)
            .unwrap();
        bag.write(s, BagType::State, &state(1, 0, 0.5, false), 1020)
            .unwrap();
        bag.write(c, BagType::Command, &command(1, 0, 2), 1030)
            .unwrap();
        bag.write(c, BagType::Command, &command(1, 0, 3), 1040)
            .unwrap();
        bag.write(s, BagType::State, &state(1, 1, 0.25, false), 1050)
            .unwrap();
        bag.write(c, BagType::Command, &command(1, 1, 1), 1060)
            .unwrap();
        bag.write(s, BagType::State, &state(1, 2, 0.0, true), 1070)
            .unwrap();
        let status = SimStatus {
            continuous: kind == ActorKind::Gaussian,
            ..SimStatus::default()
        };
        bag.write("/l/sim_status", BagType::Status, &status, 5_000)
            .unwrap();
        bag.finish().unwrap()
    }

    #[test]
    fn a_bag_round_trips_its_pairs_in_recording_order() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = write_bag(&tmp.path().join("demos"), ActorKind::Categorical);
        assert!(dir.join("metadata.yaml").is_file() && dir.join(STORAGE_FILE).is_file());
        assert!(!tmp.path().join("demos.partial").exists());
        let demos = read_demos(&dir, ActorKind::Categorical).unwrap();
        // The first answer of a state counts; the terminal state has none.
        assert_eq!(demos.discrete, vec![2, 1]);
        assert_eq!(demos.observations[0][..2], [0.5, 1.0]);
        assert_eq!(demos.observations[1][0], 0.25);
        let continuous = write_bag(&tmp.path().join("c"), ActorKind::Gaussian);
        let demos = read_demos(&continuous, ActorKind::Gaussian).unwrap();
        assert_eq!(demos.continuous, vec![[0.5, -0.5], [0.25, -0.5]]);
        // The .mcap file alone reads too.
        assert_eq!(
            read_demos(&dir.join(STORAGE_FILE), ActorKind::Categorical)
                .unwrap()
                .len(),
            2
        );
    }

    #[test]
    fn an_existing_bag_is_never_overwritten() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = write_bag(&tmp.path().join("demos"), ActorKind::Categorical);
        let err = BagWriter::create(&dir, ActorKind::Categorical)
            .err()
            .unwrap();
        assert!(matches!(err, BagError::Exists(_)), "{err}");
    }

    #[test]
    fn bad_bags_are_refused_naming_the_file_and_the_fault() {
        let tmp = tempfile::tempdir().unwrap();
        let message = |path: &Path, kind| read_demos(path, kind).unwrap_err().to_string();

        let missing = tmp.path().join("nothing-here");
        let e = message(&missing, ActorKind::Categorical);
        assert!(
            e.contains("nothing-here") && e.contains("no such file"),
            "{e}"
        );

        let good = write_bag(&tmp.path().join("good"), ActorKind::Categorical);
        let cut = tmp.path().join("cut");
        std::fs::create_dir(&cut).unwrap();
        std::fs::copy(good.join("metadata.yaml"), cut.join("metadata.yaml")).unwrap();
        let bytes = std::fs::read(good.join(STORAGE_FILE)).unwrap();
        std::fs::write(cut.join(STORAGE_FILE), &bytes[..bytes.len() / 2]).unwrap();
        let e = message(&cut, ActorKind::Categorical);
        assert!(
            e.contains("cut/bag_0.mcap") && e.contains("truncated or corrupt"),
            "{e}"
        );

        let unclosed = tmp.path().join("unclosed");
        std::fs::create_dir(&unclosed).unwrap();
        std::fs::write(unclosed.join(STORAGE_FILE), &bytes).unwrap();
        let e = message(&unclosed, ActorKind::Categorical);
        assert!(e.contains("no metadata.yaml"), "{e}");

        let mut status_only =
            BagWriter::create(&tmp.path().join("status"), ActorKind::Categorical).unwrap();
        status_only
            .write("/l/sim_status", BagType::Status, &SimStatus::default(), 1)
            .unwrap();
        let status_only = status_only.finish().unwrap();
        let e = message(&status_only, ActorKind::Categorical);
        assert!(
            e.contains("status/bag_0.mcap has no demonstrations") && e.contains("/l/sim_status"),
            "{e}"
        );

        let e = message(&good, ActorKind::Gaussian);
        assert!(
            e.contains(
                "good/bag_0.mcap holds discrete demonstrations, but continuous ones were asked for"
            ),
            "{e}"
        );
    }
}
