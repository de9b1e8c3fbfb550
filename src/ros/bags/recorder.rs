//! `lander record`: a lander's topics (state, thrust, sim_status and markers; every lander of
//! a `--landers N` sim) and the learner's statistics into a rosbag2 bag (`writer.rs`), as `ros2
//! bag record` would, until Ctrl-C or until `--episodes` have ended, so a run can be replayed
//! in Foxglove or with `ros2 bag play`. Readers are best effort like every lock-step endpoint:
//! a killed recorder never stalls the sim's writers. Commands sent through the sim's batch
//! endpoint are recorded under each lander's own thrust topic.
use std::collections::HashSet;
use std::path::PathBuf;
use std::pin::Pin;
use std::time::Duration;

use futures::stream::{select_all, Stream, StreamExt};
use ros2_client::NodeOptions;

use crate::learn::policy::ActorKind;
use crate::ros::bags::format::{BagError, BagType};
use crate::ros::bags::writer::BagWriter;
use crate::ros::graph::msgs::{
    wall_clock_nanos, LanderState, LearnerStats, MarkerArray, SimStatus, ThrustCommand,
    ThrustCommands,
};
use crate::ros::graph::qos::{default_qos, lock_step_qos};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::pubsub::Subscription;
use crate::ros::graph::setup::{endpoint, name, new_node, SetupError};
use crate::ros::learner::client::LanderTopics;
use crate::ros::learner::fleet::Fleet;

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("no status on {topic} for {seconds} s: is `lander sim` running on this domain?")]
    NoSim { topic: String, seconds: u64 },
    #[error("{0}")]
    Options(String),
}

#[derive(Clone, Debug)]
pub struct RecordOptions {
    pub fleet: Fleet,
    pub node_name: String,
    pub out: PathBuf,
    /// Stop once this many episodes have ended (None: until stopped).
    pub episodes: Option<u64>,
    /// The learner's statistics topic, recorded too.
    pub stats_topic: String,
    /// How long to wait for the first sim status (it names the action space).
    pub patience: Duration,
}

/// What a recording holds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RecordReport {
    pub bag: PathBuf,
    pub messages: u64,
    pub episodes_ended: u64,
}

enum Received {
    State(LanderState),
    Command(ThrustCommand),
    Status(SimStatus),
    Markers(MarkerArray),
    Stats(LearnerStats),
}

/// One message, its topic and type.
type Item = (String, BagType, Received);

struct Readers {
    topics: LanderTopics,
    states: Subscription<LanderState>,
    commands: Subscription<ThrustCommand>,
    status: Subscription<SimStatus>,
    markers: Subscription<MarkerArray>,
    markers_topic: String,
}

/// A best-effort reader of `t` on `node`.
fn reader<M: serde::de::DeserializeOwned + 'static>(
    node: &mut Node,
    t: &str,
    type_name: ros2_client::MessageTypeName,
) -> Result<Subscription<M>, SetupError> {
    let topic = endpoint(
        || format!("the topic {t}"),
        node.create_topic(&name(t)?, type_name, &default_qos()),
    )?;
    endpoint(
        || format!("a reader of {t}"),
        node.create_subscription(&topic, Some(lock_step_qos())),
    )
}

fn readers(node: &mut Node, topics: LanderTopics) -> Result<Readers, SetupError> {
    let markers_topic = topics.beside("markers");
    Ok(Readers {
        states: reader(node, &topics.state, LanderState::type_name())?,
        commands: reader(node, &topics.command, ThrustCommand::type_name())?,
        status: reader(node, &topics.status, SimStatus::type_name())?,
        markers: reader(node, &markers_topic, MarkerArray::type_name())?,
        markers_topic,
        topics,
    })
}

fn write(bag: &mut BagWriter, (topic, ty, message): &Item, time: u64) -> Result<(), BagError> {
    match message {
        Received::State(m) => bag.write(topic, *ty, m, time),
        Received::Command(m) => bag.write(topic, *ty, m, time),
        Received::Status(m) => bag.write(topic, *ty, m, time),
        Received::Markers(m) => bag.write(topic, *ty, m, time),
        Received::Stats(m) => bag.write(topic, *ty, m, time),
    }
}

/// Records until `stop` resolves or `o.episodes` have ended; the bag is closed (complete
/// and readable) either way.
pub async fn record(
    context: &Context,
    o: &RecordOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<RecordReport, RecordError> {
    if o.fleet.is_empty() || o.episodes == Some(0) {
        return Err(RecordError::Options(
            "landers and episodes must be at least 1".into(),
        ));
    }
    if o.out.exists() {
        return Err(BagError::Exists(o.out.clone()).into());
    }
    let mut node = new_node(context, o.fleet.home(), &o.node_name, NodeOptions::new())?;
    let groups = o.fleet.groups();
    let all: Vec<Readers> = groups
        .iter()
        .flat_map(|(_, topics)| topics.iter().cloned())
        .map(|t| readers(&mut node, t))
        .collect::<Result<_, _>>()?;
    let stats: Subscription<LearnerStats> =
        reader(&mut node, &o.stats_topic, LearnerStats::type_name())?;
    // Commands sent through a sim's batch endpoint are recorded as each lander's own, so
    // that a bag reads the same whichever interface the pilot flew with.
    let batches: Vec<(Subscription<ThrustCommands>, Vec<String>)> = groups
        .iter()
        .map(|(ns, topics)| {
            let topic = format!("{}/batch/thrust", ns.trim_end_matches('/'));
            let commands = topics.iter().map(|t| t.command.clone()).collect();
            Ok((
                reader(&mut node, &topic, ThrustCommands::type_name())?,
                commands,
            ))
        })
        .collect::<Result<_, SetupError>>()?;
    let mut streams: Vec<Pin<Box<dyn Stream<Item = Item> + '_>>> = Vec::new();
    let stats_topic = o.stats_topic.clone();
    streams.push(Box::pin(stats.async_stream().filter_map(move |m| {
        let item = m
            .ok()
            .map(|(m, _)| (stats_topic.clone(), BagType::Stats, Received::Stats(m)));
        async move { item }
    })));
    for (batch, command_topics) in &batches {
        streams.push(Box::pin(batch.async_stream().flat_map(move |m| {
            let items: Vec<Item> = m.ok().map_or_else(Vec::new, |(m, _)| {
                m.landers
                    .iter()
                    .zip(m.commands)
                    .filter_map(|(&i, c)| {
                        let topic = command_topics.get(i as usize)?.clone();
                        Some((topic, BagType::Command, Received::Command(c)))
                    })
                    .collect()
            });
            futures::stream::iter(items)
        })));
    }
    for r in &all {
        let t = &r.topics;
        let (state, command, status) = (t.state.clone(), t.command.clone(), t.status.clone());
        streams.push(Box::pin(r.states.async_stream().filter_map(move |m| {
            let item = m
                .ok()
                .map(|(m, _)| (state.clone(), BagType::State, Received::State(m)));
            async move { item }
        })));
        streams.push(Box::pin(r.commands.async_stream().filter_map(move |m| {
            let item = m
                .ok()
                .map(|(m, _)| (command.clone(), BagType::Command, Received::Command(m)));
            async move { item }
        })));
        let markers = r.markers_topic.clone();
        streams.push(Box::pin(r.markers.async_stream().filter_map(move |m| {
            let item = m
                .ok()
                .map(|(m, _)| (markers.clone(), BagType::Markers, Received::Markers(m)));
            async move { item }
        })));
        streams.push(Box::pin(r.status.async_stream().filter_map(move |m| {
            let item = m
                .ok()
                .map(|(m, _)| (status.clone(), BagType::Status, Received::Status(m)));
            async move { item }
        })));
    }
    let mut messages = select_all(streams);
    tokio::pin!(stop);
    // Until a status names the action space, messages wait here.
    let mut early: Vec<(Item, u64)> = Vec::new();
    let deadline = tokio::time::sleep(o.patience);
    tokio::pin!(deadline);
    let kind = loop {
        tokio::select! {
            Some(item) = messages.next() => {
                let status = match &item.2 {
                    Received::Status(s) => Some(s.continuous),
                    _ => None,
                };
                early.push((item, wall_clock_nanos()));
                if let Some(continuous) = status {
                    break ActorKind::for_continuous(continuous);
                }
            }
            _ = &mut deadline => {
                return Err(RecordError::NoSim {
                    topic: all[0].topics.status.clone(),
                    seconds: o.patience.as_secs(),
                });
            }
            _ = &mut stop => {
                return Err(RecordError::Options("stopped before any sim status arrived: nothing recorded".into()));
            }
        }
    };
    let mut bag = BagWriter::create(&o.out, kind)?;
    eprintln!(
        "recording {} {} lander(s) into {}",
        o.fleet.len(),
        if kind == ActorKind::Gaussian {
            "continuous"
        } else {
            "discrete"
        },
        o.out.display()
    );
    let mut ended: HashSet<(String, u64)> = HashSet::new();
    let mut take = |bag: &mut BagWriter, item: &Item, time: u64| -> Result<bool, BagError> {
        write(bag, item, time)?;
        if let (topic, _, Received::State(s)) = item {
            if s.is_last() {
                ended.insert((topic.clone(), s.episode));
            }
        }
        Ok(o.episodes.is_some_and(|n| ended.len() as u64 >= n))
    };
    let mut done = false;
    for (item, time) in &early {
        done |= take(&mut bag, item, *time)?;
    }
    while !done {
        tokio::select! {
            Some(item) = messages.next() => done = take(&mut bag, &item, wall_clock_nanos())?,
            _ = &mut stop => break,
        }
    }
    let messages = bag.message_count();
    let episodes_ended = ended.len() as u64;
    Ok(RecordReport {
        bag: bag.finish()?,
        messages,
        episodes_ended,
    })
}
