//! Reading rosbag2 bags back: the (state, expert action) pairs for cloning, and a lander's
//! markers for `lander render --bag`.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::learn::imitation::{Demos, Label};
use crate::learn::policy::ActorKind;
use crate::ros::bags::format::{io, space_name, BagError, BagType};
use crate::ros::graph::cdr::{from_cdr, CdrError};
use crate::ros::graph::msgs::{LanderState, MarkerArray, SimStatus, ThrustCommand};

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
        let bad = |source: CdrError| BagError::BadMessage {
            path: file.clone(),
            topic: topic.clone(),
            ty: ty.clone(),
            source,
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
                from_cdr(&message.data).map_err(|source| BagError::BadMessage {
                    path: file.clone(),
                    topic: topic.clone(),
                    ty: BagType::Markers.name().into(),
                    source,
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
    use crate::ros::bags::format::STORAGE_FILE;
    use crate::ros::bags::writer::BagWriter;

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
