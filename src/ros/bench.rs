//! `lander bench topics`: lock-step over DDS against the same policy in-process.
use std::time::Instant;

use ros2_client::NodeOptions;
use serde::Serialize;

use super::client::{ClientError, LanderClient, LanderTopics};
use super::collector::{lander_namespace, CollectError, Collector, Fleet, Interface};
use super::context::{DdsError, DiscoveryRange, EnvError, RosEnv};
use super::setup::{new_node, SetupError};
use super::sim_batch::run_process;
use super::sim_node::{SimNodeError, SimNodeOptions};
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::Reinforce;
use crate::learn::report::Finished;
use crate::learn::trainer::Landers;
use crate::local::LocalLanders;
use crate::sim::heuristic::heuristic;
use crate::sim::{Action, LanderConfig, LunarLander};

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Dds(#[from] DdsError),
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Sim(#[from] SimNodeError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error("cannot start a runtime")]
    Runtime(#[source] std::io::Error),
    #[error("the sim node thread panicked")]
    Panicked,
    #[error("steps and landers must be at least 1")]
    NoSteps,
    #[error(transparent)]
    Collect(#[from] CollectError),
    #[error(transparent)]
    Core(#[from] crate::sim::SimError),
}

#[derive(Clone, Debug, Serialize)]
pub struct TopicsFigures {
    pub steps: u64,
    /// Lock-step over DDS (loopback), the sim node and the client in one process.
    pub steps_per_s: f64,
    /// The same policy on the core in-process, measured in the same run.
    pub in_process_steps_per_s: f64,
    pub ratio: f64,
    /// From publishing an answer to receiving the next state.
    pub round_trip_us_median: f64,
    pub round_trip_us_p99: f64,
}

/// A sim process's nodes (`run_process`) on a thread of their own, until stopped.
struct SimThread {
    stop: tokio::sync::oneshot::Sender<()>,
    thread: std::thread::JoinHandle<Result<(), BenchError>>,
}

impl SimThread {
    fn start(
        context: ros2_client::Context,
        options: Vec<SimNodeOptions>,
        namespace: &'static str,
    ) -> Self {
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(BenchError::Runtime)?;
            rt.block_on(run_process(context, options, namespace, async {
                let _ = stopped.await;
            }))
            .map_err(BenchError::from)
        });
        SimThread { stop, thread }
    }

    /// Stops the nodes; what they ended with.
    fn stop(self) -> Result<(), BenchError> {
        let _ = self.stop.send(());
        self.thread.join().map_err(|_| BenchError::Panicked)?
    }
}

/// `lander bench topics --landers N`: the same policy's rollouts over DDS (through the
/// batch endpoint) and in-process.
#[derive(Clone, Debug, Serialize)]
pub struct FleetFigures {
    pub landers: usize,
    pub steps: u64,
    /// Lock-step over DDS (loopback) through the sim process's batch endpoint: the sim
    /// nodes on one thread, the collector (one batched forward pass per round) on another.
    pub steps_per_s: f64,
    /// The same over each lander's own state and thrust topics.
    pub per_lander_steps_per_s: f64,
    /// The same landers and policy on the core in-process, with the same batched forward
    /// pass, measured in the same run.
    pub in_process_steps_per_s: f64,
    /// Through the batch endpoint against in-process.
    pub ratio: f64,
}

/// Steps/s of `landers` flown with `actor` (sampled) for `steps` steps of whole episodes,
/// after a tenth as many to warm up.
async fn rollout<L: Landers>(landers: &mut L, actor: &Actor, steps: u64) -> Result<f64, L::Error> {
    let count = |f: &[Finished]| f.iter().map(|x| x.episode.len() as u64).sum::<u64>();
    let warm_up = (steps / 10).max(1);
    landers
        .fly(actor, true, &mut |f| count(f) >= warm_up)
        .await?;
    let start = Instant::now();
    let done = landers.fly(actor, true, &mut |f| count(f) >= steps).await?;
    Ok(count(&done) as f64 / start.elapsed().as_secs_f64())
}

/// Runs `steps` lock-step steps of an untrained categorical policy on `landers` landers of
/// one sim process over DDS, then in-process. Loopback only; `ROS_DOMAIN_ID` is honoured.
pub fn bench_fleet(steps: u64, landers: usize) -> Result<FleetFigures, BenchError> {
    if steps == 0 || landers == 0 {
        return Err(BenchError::NoSteps);
    }
    let env = RosEnv {
        range: DiscoveryRange::Localhost,
        ..RosEnv::from_env()?
    };
    let (context, sim_context) = (env.context()?, env.context()?);
    let namespace = "/lander_bench";
    let options = (0..landers)
        .map(|i| SimNodeOptions {
            namespace: lander_namespace(namespace, i, landers),
            seed: i as u64,
            publish_clock: i == 0,
            index: i,
            ..Default::default()
        })
        .collect();
    let sim = SimThread::start(sim_context, options, namespace);
    let learner = Reinforce::new(ActorKind::Categorical, Default::default(), 0);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(BenchError::Runtime)?;
    let over_dds = |interface, name| {
        rt.block_on(async {
            let fleet = Fleet::new(namespace, landers);
            let node = (namespace, name);
            let mut collector = Collector::new(&context, node, fleet.groups(), interface)?;
            Ok::<_, BenchError>(rollout(&mut collector, &learner.actor, steps).await?)
        })
    };
    let batched = over_dds(Interface::Batched, "bench_batched");
    let per_lander = over_dds(Interface::PerLander, "bench_per_lander");
    sim.stop()?;
    let (steps_per_s, per_lander_steps_per_s) = (batched?, per_lander?);
    let mut local = LocalLanders::new(LanderConfig::default(), landers, 0)?;
    let in_process_steps_per_s = rt.block_on(rollout(&mut local, &learner.actor, steps))?;
    Ok(FleetFigures {
        landers,
        steps,
        steps_per_s,
        per_lander_steps_per_s,
        in_process_steps_per_s,
        ratio: steps_per_s / in_process_steps_per_s,
    })
}

fn in_process(steps: u64) -> f64 {
    let mut env = LunarLander::new(LanderConfig::default(), 0).expect("default config");
    let start = Instant::now();
    for _ in 0..steps {
        if env.is_done() {
            env.reset(None);
        }
        env.step(heuristic(&env.observation(), false))
            .expect("heuristic actions are valid");
    }
    steps as f64 / start.elapsed().as_secs_f64()
}

/// Runs `steps` lock-step steps of Gymnasium's heuristic against a sim node over DDS. The
/// participant is loopback-only whatever the environment says; `ROS_DOMAIN_ID` is honoured.
pub fn bench_topics(steps: u64) -> Result<TopicsFigures, BenchError> {
    if steps == 0 {
        return Err(BenchError::NoSteps);
    }
    let env = RosEnv {
        range: DiscoveryRange::Localhost,
        ..RosEnv::from_env()?
    };
    // One participant each: RustDDS does not deliver between endpoints of one participant.
    let context = env.context()?;
    let sim_context = env.context()?;
    let options = SimNodeOptions {
        namespace: "/lander_bench".into(),
        ..Default::default()
    };
    let sim = SimThread::start(sim_context, vec![options], "/lander_bench");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(BenchError::Runtime)?;
    let figures = rt.block_on(async {
        let mut node = new_node(
            &context,
            "/lander_bench",
            "bench_client",
            NodeOptions::new(),
        )?;
        let client = LanderClient::new(&mut node, LanderTopics::in_namespace("/lander_bench"))?;
        let warm_up = (steps / 10).max(100);
        let mut round_trips = Vec::with_capacity(steps as usize);
        let (mut answered, mut start) = (0u64, Instant::now());
        let mut sent_at: Option<Instant> = None;
        let mut last_answered = (0, u32::MAX);
        while answered < warm_up + steps {
            let state = client.next_state().await?;
            if let Some(t) = sent_at.take() {
                round_trips.push(t.elapsed());
            }
            if state.is_last() || (state.episode, state.step) == last_answered {
                continue;
            }
            let Action::Discrete(a) = heuristic(&state.observation(), false) else {
                unreachable!("the discrete heuristic")
            };
            client.answer(&state, a as i32, [0.0; 2]);
            sent_at = Some(Instant::now());
            last_answered = (state.episode, state.step);
            answered += 1;
            if answered == warm_up {
                start = Instant::now();
                round_trips.clear();
            }
        }
        let rate = steps as f64 / start.elapsed().as_secs_f64();
        round_trips.sort();
        let pct =
            |p: f64| round_trips[((round_trips.len() - 1) as f64 * p) as usize].as_secs_f64() * 1e6;
        Ok::<_, BenchError>((rate, pct(0.5), pct(0.99)))
    });
    sim.stop()?;
    let (steps_per_s, median, p99) = figures?;
    let in_process_steps_per_s = in_process(steps);
    Ok(TopicsFigures {
        steps,
        steps_per_s,
        in_process_steps_per_s,
        ratio: steps_per_s / in_process_steps_per_s,
        round_trip_us_median: median,
        round_trip_us_p99: p99,
    })
}
