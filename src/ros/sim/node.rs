//! `lander sim`: the simulator as a ROS 2 node.
//!
//! Publishes `<ns>/state` (`lander_msgs/LanderState`) after every step, `/clock`
//! (`rosgraph_msgs/Clock`, sim time) and `<ns>/sim_status` (2 Hz); subscribes
//! `<ns>/thrust` (`lander_msgs/ThrustCommand`); serves `<ns>/reset` (`lander_msgs/Reset`),
//! `<ns>/render` (`lander_msgs/Render`, the camera's picture) and the ROS 2 parameter
//! services; `<ns>/markers` and `<ns>/image/compressed` go out while someone subscribes. No ros2-client spinner runs (see `parameters.rs`). Of a
//! process with several landers, each is one such node, and all of them also take commands
//! and give states through the process's batch endpoint (`batch.rs`).
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::ros2::LogLevel;
use ros2_client::{MessageTypeName, NodeOptions, ParameterValue, QosProfile};

use crate::ros::graph::context::RosEnv;
use crate::ros::graph::msgs::{
    render_service_type, reset_service_type, Clock, CompressedImage, LanderState, MarkerArray,
    RenderRequest, RenderResponse, ResetRequest, ResetResponse, SimStatus, ThrustCommand,
};
use crate::ros::graph::qos::{clock_qos, default_qos, lock_step_qos};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::pubsub::Publisher;
use crate::ros::graph::setup::{endpoint, name, new_node};
use crate::ros::sim::link::{BatchElement, BatchLink, BatchOutlet, Reply, SharedLander};
use crate::ros::sim::options::{SimNodeError, SimNodeOptions};
use crate::ros::sim::parameters::{self, ParamKind, ParamSpec, ParameterServices};
use crate::ros::sim::session::{Mode, Rejection, SimSession};
use crate::ros::sim::throttled::ThrottledWriter;
use crate::ros::sim::{camera, markers};
use crate::rosout;

use crate::sim::config::{GRAVITY, TURBULENCE_POWER, WIND_POWER};
use crate::sim::{LanderConfig, PhysicsProfile, FPS};
use crate::spec::{names, Choice};

/// The sim node's parameters (`ros2 param describe /lander/sim NAME` shows these).
pub static PARAMETERS: [ParamSpec; 8] = [
    ParamSpec {
        name: "continuous",
        description: "Two continuous throttles instead of four discrete actions (from the next episode)",
        kind: ParamKind::Bool,
    },
    ParamSpec {
        name: GRAVITY.name,
        description: "Gravity in m/s² (from the next episode)",
        kind: ParamKind::Float(GRAVITY),
    },
    ParamSpec {
        name: "enable_wind",
        description: "Wind and turbulence (from the next episode)",
        kind: ParamKind::Bool,
    },
    ParamSpec {
        name: WIND_POWER.name,
        description: "Largest wind force with enable_wind (from the next episode)",
        kind: ParamKind::Float(WIND_POWER),
    },
    ParamSpec {
        name: TURBULENCE_POWER.name,
        description: "Largest turbulence torque with enable_wind (from the next episode)",
        kind: ParamKind::Float(TURBULENCE_POWER),
    },
    ParamSpec {
        name: "physics_profile",
        description: "Which solver steps the world: box2d (Box2D 2.3's own step) or rapier; from the next episode",
        kind: ParamKind::Choice(names::<PhysicsProfile>),
    },
    ParamSpec {
        name: "mode",
        description: "lock_step (steps when the command answering the last state arrives) or real_time (steps at --rate); applies at once",
        kind: ParamKind::Choice(names::<Mode>),
    },
    ParamSpec {
        name: "seed",
        description: "Seeds the next episode that starts without a seed of its own (Gymnasium's reset(seed)); the stream continues from it",
        kind: ParamKind::Integer {
            min: 0,
            max: i64::MAX,
        },
    },
];

/// The node's parameters, declared with the values the options give.
fn declare_parameters(o: &SimNodeOptions) -> NodeOptions {
    parameters::declare(&PARAMETERS, |spec| initial_value(o, spec)).enable_rosout(true)
}

/// What the options give parameter `spec` at the start.
fn initial_value(o: &SimNodeOptions, spec: &ParamSpec) -> ParameterValue {
    let l = &o.lander;
    match spec.name {
        "continuous" => ParameterValue::Boolean(l.continuous),
        "gravity" => ParameterValue::Double(l.gravity),
        "enable_wind" => ParameterValue::Boolean(l.enable_wind),
        "wind_power" => ParameterValue::Double(l.wind_power),
        "turbulence_power" => ParameterValue::Double(l.turbulence_power),
        "physics_profile" => ParameterValue::String(l.profile.name().into()),
        "mode" => ParameterValue::String(o.mode.name().into()),
        "seed" => ParameterValue::Integer(o.seed as i64),
        other => unreachable!("{other} is in PARAMETERS but has no value"),
    }
}

/// The lander options as the parameters say now (they apply from the next episode on).
fn lander_config(node: &Node) -> LanderConfig {
    let b = |n: &str| matches!(node.get_parameter(n), Some(ParameterValue::Boolean(true)));
    let d = |n: &str, default: f64| match node.get_parameter(n) {
        Some(ParameterValue::Double(x)) => x,
        _ => default,
    };
    LanderConfig {
        continuous: b("continuous"),
        gravity: d(GRAVITY.name, GRAVITY.default),
        enable_wind: b("enable_wind"),
        wind_power: d(WIND_POWER.name, WIND_POWER.default),
        turbulence_power: d(TURBULENCE_POWER.name, TURBULENCE_POWER.default),
        profile: choice(node, "physics_profile"),
    }
}

fn choice<T: Choice + Default>(node: &Node, name: &str) -> T {
    match node.get_parameter(name) {
        Some(ParameterValue::String(s)) => T::from_name(&s).unwrap_or_default(),
        _ => T::default(),
    }
}

/// Logs a kind of event at most once a second, with how many were not logged.
struct RateLimited {
    last: Option<Instant>,
    suppressed: u64,
}

impl RateLimited {
    fn new() -> Self {
        RateLimited {
            last: None,
            suppressed: 0,
        }
    }

    /// Some(count of suppressed events) when this event should be logged.
    fn check(&mut self) -> Option<u64> {
        let now = Instant::now();
        if self.last.is_some_and(|t| now - t < Duration::from_secs(1)) {
            self.suppressed += 1;
            return None;
        }
        self.last = Some(now);
        Some(std::mem::take(&mut self.suppressed))
    }
}

/// The markers' writer, and where the lander's markers go.
struct MarkerOutput {
    writer: ThrottledWriter<MarkerArray>,
    ns: String,
    index: usize,
}

struct Outputs {
    state: Publisher<LanderState>,
    /// The state topic's full name, to ask discovery whether anyone reads it.
    state_topic: String,
    /// Whether anyone read the state topic when discovery was last asked.
    state_readers: std::cell::Cell<bool>,
    clock: Option<Publisher<Clock>>,
    markers: Option<MarkerOutput>,
    image: Option<ThrottledWriter<CompressedImage>>,
    batch: Option<BatchOutlet>,
}

/// How states reach the batch endpoint.
#[derive(Clone, Copy)]
enum Via {
    /// Published on the lander's own account (a reset, a resend, a tick).
    Own,
    /// In answer to an element of the endpoint's command message `round`.
    Batch(u64),
    /// The endpoint applied the command and sent the states itself.
    Answered,
}

impl Outputs {
    /// Publishes `states` (the last is the session's current one) and, when their period
    /// has passed and someone subscribes to them, the markers and the image of the current
    /// scene: in lock-step at 10k steps a second they stay at `markers_hz` and `image_hz`,
    /// one picture of the newest scene, and nothing while no one watches. Through the batch endpoint too
    /// (`via`); while the batch is in use, on the state topic only while someone reads it.
    fn publish(&self, node: &Node, states: &[LanderState], session: &SimSession, via: Via) {
        let own_topic = match &self.batch {
            Some(link) => {
                let round = match via {
                    Via::Own => (!states.is_empty()).then_some(None),
                    Via::Batch(round) => Some(Some(round)),
                    Via::Answered => None,
                };
                if let Some(round) = round {
                    let _ = link.replies.send(Reply {
                        lander: link.index,
                        round,
                        states: states.to_vec(),
                    });
                }
                self.state_readers.get() || !link.in_use()
            }
            None => true,
        };
        for s in states.iter().filter(|_| own_topic) {
            if let Err(e) = self.state.publish(s.clone()) {
                rosout!(*node, LogLevel::Error, "publishing the state failed: {e:?}");
            }
        }
        if let (Some(clock), Some(last)) = (&self.clock, states.last()) {
            let _ = clock.publish(Clock { clock: last.stamp });
        }
        if let Some(m) = &self.markers {
            m.writer.offer(node, || {
                let state = session.current();
                markers::markers(&session.scene(), state, state.stamp, &m.ns, m.index)
            });
        }
        if let Some(image) = &self.image {
            image.offer(node, || {
                let state = session.current();
                camera::image(&session.picture((state.episode, state.step)), state.stamp)
            });
        }
    }
}

/// How often a lander driven through the batch endpoint asks discovery whether anyone
/// reads its own state topic (someone who starts `ros2 topic echo` sees states this soon).
const READERS_CHECK: Duration = Duration::from_millis(100);

/// The next element for this lander from the batch endpoint (never, without one).
async fn next_element(
    commands: &mut Option<tokio::sync::mpsc::UnboundedReceiver<BatchElement>>,
) -> Option<BatchElement> {
    match commands {
        Some(rx) => rx.recv().await,
        None => std::future::pending().await,
    }
}

/// `topic` resolved in `namespace`.
pub fn full_name(namespace: &str, topic: &str) -> String {
    if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("{}/{topic}", namespace.trim_end_matches('/'))
    }
}

/// Runs the node on the ROS environment's domain until `shutdown` completes.
pub async fn run(
    options: SimNodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), SimNodeError> {
    run_in(RosEnv::from_env()?.context()?, options, shutdown).await
}

/// Runs the node in `context` until `shutdown` completes.
pub async fn run_in(
    context: Context,
    options: SimNodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), SimNodeError> {
    run_linked(context, options, None, shutdown).await
}

/// Runs the node in `context` until `shutdown` completes, also commanded through `batch`
/// (the process's batch endpoint) when given.
pub async fn run_linked(
    context: Context,
    options: SimNodeOptions,
    batch: Option<BatchLink>,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), SimNodeError> {
    let (shared, mut batch_commands, batch) = match batch {
        Some(link) => (link.shared, Some(link.elements), Some(link.outlet)),
        None => (SharedLander::new(&options)?, None, None),
    };
    let session = &shared.session;
    let mut node = new_node(
        &context,
        &options.namespace,
        &options.node_name,
        declare_parameters(&options),
    )?;
    let qos = default_qos();
    let topic = |node: &Node, t: &str, type_name: MessageTypeName, qos: &QosProfile| {
        endpoint(
            || format!("the topic {t}"),
            node.create_topic(&name(t)?, type_name, qos),
        )
    };
    let state_topic = topic(&node, &options.state_topic, LanderState::type_name(), &qos)?;
    let command_topic = topic(
        &node,
        &options.command_topic,
        ThrustCommand::type_name(),
        &qos,
    )?;
    let status_topic = topic(&node, &options.status_topic, SimStatus::type_name(), &qos)?;
    let clock = if options.publish_clock {
        let clock_topic = topic(&node, "/clock", Clock::type_name(), &clock_qos())?;
        Some(endpoint(
            || "a writer of /clock".into(),
            node.create_publisher::<Clock>(&clock_topic, None),
        )?)
    } else {
        None
    };
    let markers = match &options.markers_topic {
        None => None,
        Some(t) => {
            let markers_topic = topic(&node, t, MarkerArray::type_name(), &qos)?;
            let writer = endpoint(
                || format!("a writer of {t}"),
                node.create_publisher::<MarkerArray>(&markers_topic, None),
            )?;
            Some(MarkerOutput {
                writer: ThrottledWriter::new(
                    writer,
                    full_name(&options.namespace, t),
                    options.markers_hz,
                ),
                ns: options.namespace.clone(),
                index: options.index,
            })
        }
    };
    let image = match &options.image_topic {
        None => None,
        Some(t) => {
            let image_topic = topic(&node, t, CompressedImage::type_name(), &qos)?;
            let writer = endpoint(
                || format!("a writer of {t}"),
                node.create_publisher::<CompressedImage>(&image_topic, None),
            )?;
            Some(ThrottledWriter::new(
                writer,
                full_name(&options.namespace, t),
                options.image_hz,
            ))
        }
    };
    let outputs = Outputs {
        state: endpoint(
            || format!("a writer of {}", options.state_topic),
            node.create_publisher::<LanderState>(&state_topic, None),
        )?,
        state_topic: full_name(&options.namespace, &options.state_topic),
        state_readers: std::cell::Cell::new(true),
        clock,
        markers,
        image,
        batch,
    };
    let status = endpoint(
        || format!("a writer of {}", options.status_topic),
        node.create_publisher::<SimStatus>(&status_topic, None),
    )?;
    let commands = endpoint(
        || format!("a reader of {}", options.command_topic),
        node.create_subscription::<ThrustCommand>(&command_topic, Some(lock_step_qos())),
    )?;
    let reset = endpoint(
        || format!("the service {}", options.reset_service),
        node.create_server::<ResetRequest, ResetResponse>(
            &name(&options.reset_service)?,
            &reset_service_type(),
            qos.clone(),
            qos.clone(),
        ),
    )?;
    let render = endpoint(
        || format!("the service {}", options.render_service),
        node.create_server::<RenderRequest, RenderResponse>(
            &name(&options.render_service)?,
            &render_service_type(),
            qos.clone(),
            qos.clone(),
        ),
    )?;
    let parameters =
        ParameterServices::new(&mut node, &PARAMETERS, |spec| initial_value(&options, spec))?;

    shared.mode.set(choice(&node, "mode"));
    rosout!(
        node,
        LogLevel::Info,
        "sim node up: {} mode, {}, domain {}",
        shared.mode.get().name(),
        if options.lander.continuous {
            "continuous"
        } else {
            "discrete"
        },
        context.domain_id()
    );
    {
        let session = session.borrow();
        outputs.publish(
            &node,
            std::slice::from_ref(session.current()),
            &session,
            Via::Own,
        );
    }

    let mut command_stream = Box::pin(commands.async_stream());
    let mut render_requests = Box::pin(render.receive_request_stream());
    let mut housekeeping = tokio::time::interval(Duration::from_millis(10));
    let mut real_time = tokio::time::interval(Duration::from_secs_f64(1.0 / options.rate_hz));
    real_time.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let timeout_steps = (options.command_timeout.as_secs_f64() * FPS)
        .ceil()
        .max(1.0) as u64;
    let mut last_progress = Instant::now();
    let mut last_status = Instant::now();
    session
        .borrow_mut()
        .require_owner((!options.any_commander).then_some(timeout_steps));
    let mut rejected_log: [RateLimited; 6] = std::array::from_fn(|_| RateLimited::new());
    let mut last_readers_check = Instant::now();
    tokio::pin!(shutdown);

    // What follows a command, from the thrust topic or the batch endpoint: its states
    // published (`via`), a refusal logged.
    macro_rules! answered {
        ($cmd:expr, $publisher:expr, $verdict:expr, $via:expr) => {{
            let (cmd, publisher, verdict, via): (
                ThrustCommand,
                [u8; 16],
                Result<Vec<LanderState>, Rejection>,
                Via,
            ) = ($cmd, $publisher, $verdict, $via);
            let mut session = session.borrow_mut();
            if session.note_publisher(publisher) {
                rosout!(node, LogLevel::Warn,
                    "{} publishers now command this lander on {}: their commands interleave",
                    session.status(shared.mode.get()).command_publishers, options.command_topic);
            }
            // The batch endpoint waits for an answer to every element it sent.
            let states = verdict.as_deref().unwrap_or_default();
            outputs.publish(&node, states, &session, via);
            if !states.is_empty() {
                last_progress = Instant::now();
            }
            if let Err(r) = verdict {
                let slot = match r {
                    Rejection::Stale => 0,
                    Rejection::Future => 1,
                    Rejection::OtherEpisode => 2,
                    Rejection::InvalidAction => 3,
                    Rejection::NotOwner => 5,
                };
                if let Some(n) = rejected_log[slot].check() {
                    let cur = session.current();
                    rosout!(node, LogLevel::Warn,
                        "command for episode {} step {} (action {}, throttle {:?}) refused: it {}; current is episode {} step {} ({n} more refusals of this kind not logged)",
                        cmd.episode, cmd.step, cmd.action, cmd.throttle, r.describe(), cur.episode, cur.step);
                }
            }
        }};
    }
    // A command to apply, from the thrust topic or the batch endpoint.
    macro_rules! apply {
        ($cmd:expr, $publisher:expr, $via:expr) => {{
            let (cmd, publisher): (ThrustCommand, [u8; 16]) = ($cmd, $publisher);
            let verdict = match shared.mode.get() {
                Mode::LockStep => session.borrow_mut().command_lock_step(&cmd),
                Mode::RealTime => session
                    .borrow_mut()
                    .command_real_time(&cmd, publisher)
                    .map(|()| Vec::new()),
            };
            answered!(cmd, publisher, verdict, $via);
        }};
    }

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            received = command_stream.next() => {
                let Some(received) = received else { break };
                let (cmd, info) = match received {
                    Ok(m) => m,
                    Err(e) => {
                        session.borrow_mut().note_malformed();
                        if let Some(n) = rejected_log[4].check() {
                            rosout!(node, LogLevel::Warn, "undecodable command ({n} more not logged): {e:?}");
                        }
                        continue;
                    }
                };
                apply!(cmd, info.publisher_gid().to_bytes16(), Via::Own);
            }
            Some(request) = render_requests.next() => match request {
                Ok((id, req)) => {
                    let answer = {
                        let session = session.borrow();
                        let picture = session.picture((req.episode, req.step));
                        camera::render_response(&picture, session.sim_time())
                    };
                    if let Err(e) = render.send_response(id, answer) {
                        rosout!(node, LogLevel::Warn, "answering a render request failed: {e:?}");
                    }
                }
                Err(e) => rosout!(node, LogLevel::Warn, "undecodable render request: {e:?}"),
            },
            Some(element) = next_element(&mut batch_commands) => match element {
                BatchElement::Apply { command, publisher, round } => {
                    apply!(command, publisher, Via::Batch(round));
                }
                BatchElement::Applied { command, publisher, verdict } => {
                    answered!(command, publisher, verdict, Via::Answered);
                }
            },
            _ = real_time.tick(), if shared.mode.get() == Mode::RealTime => {
                let session = &mut *session.borrow_mut();
                let states = session.tick_real_time(timeout_steps);
                outputs.publish(&node, &states, session, Via::Own);
            }
            _ = housekeeping.tick() => {
                let session = &mut *session.borrow_mut();
                let set = parameters.serve(&node);
                if !set.is_empty() {
                    shared.mode.set(choice(&node, "mode"));
                    if let Err(e) = session.set_next_config(lander_config(&node)) {
                        // The validator keeps each parameter in range: not expected.
                        rosout!(node, LogLevel::Error, "parameters not applied: {e}");
                    }
                    if set.iter().any(|n| n == "seed") {
                        if let Some(ParameterValue::Integer(seed)) = node.get_parameter("seed") {
                            session.seed_next_reset(seed as u64);
                        }
                    }
                }
                while let Ok(Some((id, req))) = reset.receive_request() {
                    // `ros2 service call .../reset lander_msgs/srv/Reset "{seed: 3}"` leaves
                    // use_seed false: say so rather than ignore the seed silently.
                    if !req.use_seed && req.seed != 0 {
                        rosout!(node, LogLevel::Warn,
                            "reset: seed {} ignored because use_seed is false, so the episode is not seeded (call with use_seed: true to seed it)",
                            req.seed);
                    }
                    let state = session.reset(req.use_seed.then_some(req.seed)).clone();
                    outputs.publish(&node, std::slice::from_ref(&state), session, Via::Own);
                    let _ = reset.send_response(id, ResetResponse { state });
                    last_progress = Instant::now();
                }
                if shared.mode.get() == Mode::LockStep && last_progress.elapsed() >= options.resend_after {
                    outputs.publish(&node, std::slice::from_ref(session.current()), session, Via::Own);
                    last_progress = Instant::now();
                }
                if last_status.elapsed() >= Duration::from_millis(500) {
                    let mut st = session.status(shared.mode.get());
                    if let Some(b) = &outputs.batch {
                        st.rejected_batch_element = b.rejected.get();
                    }
                    let _ = status.publish(st);
                    last_status = Instant::now();
                }
                if outputs.batch.is_some() && last_readers_check.elapsed() >= READERS_CHECK {
                    outputs
                        .state_readers
                        .set(node.subscription_count(&outputs.state_topic) > 0);
                    last_readers_check = Instant::now();
                }
            }
        }
    }
    // What the lander went through, for whoever reads the log of a run.
    let st = session.borrow().status(shared.mode.get());
    let refused = st.rejected_stale
        + st.rejected_future
        + st.rejected_other_episode
        + st.rejected_invalid_action
        + st.rejected_malformed
        + st.rejected_not_owner;
    rosout!(
        node,
        LogLevel::Info,
        "sim node shutting down after {} steps: {} commands applied, {} answered again (sent twice), {} refused",
        st.steps_total,
        st.commands_applied,
        st.commands_repeated,
        refused
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rate of 0 used to panic in tokio's interval when called as library code.
    #[test]
    fn regression_options_that_would_panic_are_refused() {
        assert!(SimNodeOptions::default().validate().is_ok());
        let bad = [
            SimNodeOptions {
                rate_hz: 0.0,
                ..Default::default()
            },
            SimNodeOptions {
                command_timeout: Duration::ZERO,
                ..Default::default()
            },
            SimNodeOptions {
                resend_after: Duration::ZERO,
                ..Default::default()
            },
        ];
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }

    #[test]
    fn parameters_are_held_to_their_specs() {
        let spec = |n: &str| PARAMETERS.iter().find(|s| s.name == n).unwrap();
        assert!(spec("gravity").check(&ParameterValue::Double(-5.0)).is_ok());
        let err = spec("gravity")
            .check(&ParameterValue::Double(3.0))
            .unwrap_err();
        assert_eq!(err, "gravity must satisfy -12 < gravity < 0, got 3");
        assert!(spec("gravity").check(&ParameterValue::Integer(3)).is_err());
        assert!(spec("mode")
            .check(&ParameterValue::String("real_time".into()))
            .is_ok());
        assert!(spec("mode")
            .check(&ParameterValue::String("warp".into()))
            .is_err());
        assert!(spec("seed").check(&ParameterValue::Integer(-1)).is_err());
        assert!(spec("physics_profile")
            .check(&ParameterValue::String("rapier".into()))
            .is_ok());
        assert!(spec("physics_profile")
            .check(&ParameterValue::String("exact".into()))
            .is_err());
    }
}
