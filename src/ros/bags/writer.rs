//! Writing a rosbag2 bag: `NAME.partial/` with the MCAP file, renamed to `NAME/` once its
//! summary and `metadata.yaml` are on disk.
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::learn::policy::ActorKind;
use crate::ros::bags::format::{io, mcap_err, space_name, BagError, BagType, STORAGE_FILE};
use crate::ros::graph::cdr::to_cdr;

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
        let data = to_cdr(message).expect("the messages a bag holds serialise");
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
