//! `lander sim`: the simulator as a ROS 2 node.
//!
//! Publishes `<ns>/state` (`lander_msgs/LanderState`) after every step, `/clock`
//! (`rosgraph_msgs/Clock`, sim time) and `<ns>/sim_status` (2 Hz); subscribes
//! `<ns>/thrust` (`lander_msgs/ThrustCommand`); serves `<ns>/reset` (`lander_msgs/Reset`) and
//! the ROS 2 parameter services. No ros2-client spinner runs (see `parameters.rs`).
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::ros2::LogLevel;
use ros2_client::{
    rosout, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, ServiceMapping,
};

use super::context::RosEnv;
use super::msgs::{
    reset_service_type, Clock, LanderState, ResetRequest, ResetResponse, SimStatus, ThrustCommand,
};
use super::parameters::ParameterServices;
use super::qos::{clock_qos, default_qos, lock_step_qos};
use super::sim_session::{Mode, Rejection, SimSession};
use crate::sim::{LanderConfig, PhysicsProfile, FPS};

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
}

#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    #[error(transparent)]
    Env(#[from] super::context::EnvError),
    #[error("invalid name: {0}")]
    Name(String),
    #[error("cannot create the node: {0}")]
    Create(String),
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
}

fn name(s: &str) -> Result<Name, SimNodeError> {
    Name::parse(s).map_err(|e| SimNodeError::Name(format!("{s}: {e:?}")))
}

fn create<T>(r: Result<T, impl std::fmt::Debug>) -> Result<T, SimNodeError> {
    r.map_err(|e| SimNodeError::Create(format!("{e:?}")))
}

/// The node's parameters: every lander option, the mode and the seed.
fn declare_parameters(o: &SimNodeOptions) -> NodeOptions {
    let l = &o.lander;
    NodeOptions::new()
        .enable_rosout(true)
        .declare_parameter("continuous", ParameterValue::Boolean(l.continuous))
        .declare_parameter("gravity", ParameterValue::Double(l.gravity))
        .declare_parameter("enable_wind", ParameterValue::Boolean(l.enable_wind))
        .declare_parameter("wind_power", ParameterValue::Double(l.wind_power))
        .declare_parameter(
            "turbulence_power",
            ParameterValue::Double(l.turbulence_power),
        )
        .declare_parameter(
            "physics_profile",
            ParameterValue::String(l.profile.name().into()),
        )
        .declare_parameter("mode", ParameterValue::String(o.mode.name().into()))
        .declare_parameter("seed", ParameterValue::Integer(o.seed as i64))
        .parameter_validator(Box::new(validate_parameter))
}

fn validate_parameter(name: &str, value: &ParameterValue) -> Result<(), String> {
    use ParameterValue::*;
    match (name, value) {
        ("continuous" | "enable_wind", Boolean(_)) => Ok(()),
        ("gravity", Double(g)) if *g > -12.0 && *g < 0.0 => Ok(()),
        ("gravity", Double(g)) => Err(format!("gravity must satisfy -12 < gravity < 0, got {g}")),
        ("wind_power" | "turbulence_power", Double(p)) if p.is_finite() && *p >= 0.0 => Ok(()),
        ("wind_power" | "turbulence_power", Double(p)) => {
            Err(format!("{name} must be finite and >= 0, got {p}"))
        }
        ("physics_profile", String(s)) if s == "default" || s == "exact" => Ok(()),
        ("mode", String(s)) if Mode::parse(s).is_some() => Ok(()),
        ("seed", Integer(s)) if *s >= 0 => Ok(()),
        ("use_sim_time", Boolean(_)) => Ok(()),
        (
            "continuous" | "enable_wind" | "gravity" | "wind_power" | "turbulence_power"
            | "physics_profile" | "mode" | "seed",
            _,
        ) => Err(format!("{name} cannot be set to {value:?}")),
        _ => Err(format!("{name} is not a parameter of this node")),
    }
}

/// The lander options as the parameters say now (they apply from the next episode on).
fn lander_config(node: &Node) -> LanderConfig {
    let b = |n: &str| matches!(node.get_parameter(n), Some(ParameterValue::Boolean(true)));
    let d = |n: &str, default: f64| match node.get_parameter(n) {
        Some(ParameterValue::Double(x)) => x,
        _ => default,
    };
    let defaults = LanderConfig::default();
    LanderConfig {
        continuous: b("continuous"),
        gravity: d("gravity", defaults.gravity),
        enable_wind: b("enable_wind"),
        wind_power: d("wind_power", defaults.wind_power),
        turbulence_power: d("turbulence_power", defaults.turbulence_power),
        profile: match node.get_parameter("physics_profile") {
            Some(ParameterValue::String(s)) if s == "exact" => PhysicsProfile::Exact,
            _ => PhysicsProfile::Default,
        },
    }
}

fn mode(node: &Node) -> Mode {
    match node.get_parameter("mode") {
        Some(ParameterValue::String(s)) => Mode::parse(&s).unwrap_or_default(),
        _ => Mode::default(),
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

struct Outputs {
    state: Publisher<LanderState>,
    clock: Option<Publisher<Clock>>,
}

impl Outputs {
    fn publish(&self, node: &Node, states: &[LanderState]) {
        for s in states {
            if let Err(e) = self.state.publish(s.clone()) {
                rosout!(*node, LogLevel::Error, "publishing the state failed: {e:?}");
            }
        }
        if let (Some(clock), Some(last)) = (&self.clock, states.last()) {
            let _ = clock.publish(Clock { clock: last.stamp });
        }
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
    context: ros2_client::Context,
    options: SimNodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), SimNodeError> {
    options.lander.validate()?;
    let node_name = NodeName::new(&options.namespace, &options.node_name)
        .map_err(|e| SimNodeError::Name(format!("{e:?}")))?;
    let mut node = create(context.new_node(node_name, declare_parameters(&options)))?;
    let qos = default_qos();
    let state_topic =
        create(node.create_topic(&name(&options.state_topic)?, LanderState::type_name(), &qos))?;
    let command_topic = create(node.create_topic(
        &name(&options.command_topic)?,
        ThrustCommand::type_name(),
        &qos,
    ))?;
    let status_topic =
        create(node.create_topic(&name(&options.status_topic)?, SimStatus::type_name(), &qos))?;
    let clock = if options.publish_clock {
        let topic = create(node.create_topic(&name("/clock")?, Clock::type_name(), &clock_qos()))?;
        Some(create(node.create_publisher::<Clock>(&topic, None))?)
    } else {
        None
    };
    let outputs = Outputs {
        state: create(node.create_publisher::<LanderState>(&state_topic, None))?,
        clock,
    };
    let status = create(node.create_publisher::<SimStatus>(&status_topic, None))?;
    let commands =
        create(node.create_subscription::<ThrustCommand>(&command_topic, Some(lock_step_qos())))?;
    let reset = create(node.create_server::<ResetRequest, ResetResponse>(
        ServiceMapping::Enhanced,
        &name(&options.reset_service)?,
        &reset_service_type(),
        qos.clone(),
        qos.clone(),
    ))?;
    let parameters = create(ParameterServices::new(&mut node))?;

    let mut session = SimSession::new(options.lander, options.seed)?;
    let mut mode = mode(&node);
    rosout!(
        node,
        LogLevel::Info,
        "sim node up: {} mode, {}, domain {}",
        mode.name(),
        if options.lander.continuous {
            "continuous"
        } else {
            "discrete"
        },
        context.domain_id()
    );
    outputs.publish(&node, std::slice::from_ref(session.current()));

    let mut command_stream = Box::pin(commands.async_stream());
    let mut housekeeping = tokio::time::interval(Duration::from_millis(10));
    let mut real_time = tokio::time::interval(Duration::from_secs_f64(1.0 / options.rate_hz));
    real_time.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let timeout_steps = (options.command_timeout.as_secs_f64() * FPS)
        .ceil()
        .max(1.0) as u64;
    let mut last_progress = Instant::now();
    let mut last_status = Instant::now();
    let mut rejected_log: [RateLimited; 5] = std::array::from_fn(|_| RateLimited::new());
    tokio::pin!(shutdown);

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            received = command_stream.next() => {
                let Some(received) = received else { break };
                let (cmd, info) = match received {
                    Ok(m) => m,
                    Err(e) => {
                        if let Some(n) = rejected_log[4].check() {
                            rosout!(node, LogLevel::Warn, "undecodable command ({n} more not logged): {e:?}");
                        }
                        continue;
                    }
                };
                if session.note_publisher(info.publisher_gid().to_bytes16()) {
                    rosout!(node, LogLevel::Warn,
                        "{} publishers now command this lander on {}: their commands interleave",
                        session.status(mode).command_publishers, options.command_topic);
                }
                let verdict = match mode {
                    Mode::LockStep => session.command_lock_step(&cmd).map(|states| {
                        outputs.publish(&node, &states);
                        last_progress = Instant::now();
                    }),
                    Mode::RealTime => session.command_real_time(&cmd),
                };
                if let Err(r) = verdict {
                    let slot = match r {
                        Rejection::Stale => 0,
                        Rejection::Future => 1,
                        Rejection::OtherEpisode => 2,
                        Rejection::InvalidAction => 3,
                    };
                    if let Some(n) = rejected_log[slot].check() {
                        let cur = session.current();
                        rosout!(node, LogLevel::Warn,
                            "command for episode {} step {} (action {}, throttle {:?}) refused: it {}; current is episode {} step {} ({n} more refusals of this kind not logged)",
                            cmd.episode, cmd.step, cmd.action, cmd.throttle, r.describe(), cur.episode, cur.step);
                    }
                }
            }
            _ = real_time.tick(), if mode == Mode::RealTime => {
                let states = session.tick_real_time(timeout_steps);
                outputs.publish(&node, &states);
            }
            _ = housekeeping.tick() => {
                parameters.serve(&node);
                mode = self::mode(&node);
                // The validator keeps each parameter in range, so the set is valid.
                let _ = session.set_next_config(lander_config(&node));
                while let Ok(Some((id, req))) = reset.receive_request() {
                    let state = session.reset(req.use_seed.then_some(req.seed)).clone();
                    outputs.publish(&node, std::slice::from_ref(&state));
                    let _ = reset.send_response(id, ResetResponse { state });
                    last_progress = Instant::now();
                }
                if mode == Mode::LockStep && last_progress.elapsed() >= options.resend_after {
                    outputs.publish(&node, std::slice::from_ref(session.current()));
                    last_progress = Instant::now();
                }
                if last_status.elapsed() >= Duration::from_millis(500) {
                    let _ = status.publish(session.status(mode));
                    last_status = Instant::now();
                }
            }
        }
    }
    rosout!(node, LogLevel::Info, "sim node shutting down");
    Ok(())
}
