//! `lander bench topics`: lock-step over DDS against the same policy in-process.
use std::time::{Duration, Instant};

use ros2_client::NodeOptions;
use serde::Serialize;

use crate::learn::landers::Landers;
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::Reinforce;
use crate::learn::report::Finished;
use crate::local::LocalLanders;
use crate::ros::graph::context::{DiscoveryRange, EnvError, RosEnv, StartError};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::setup::{new_node, SetupError};
use crate::ros::learner::client::{ClientError, LanderClient, LanderTopics};
use crate::ros::learner::collector::{CollectError, Collector};
use crate::ros::learner::fleet::{lander_namespace, Fleet, Interface};
use crate::ros::sim::batch::run_process;
use crate::ros::sim::options::{SimNodeError, SimNodeOptions};
use crate::sim::heuristic::heuristic;
use crate::sim::{Action, LanderConfig, LunarLander};

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Start(#[from] StartError),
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
    #[error("steps, landers and sims must be at least 1")]
    NoSteps,
    #[error("--landers {landers} cannot be split evenly over --sims {sims}")]
    UnevenSplit { landers: usize, sims: usize },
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
        env: &RosEnv,
        context: Context,
        options: Vec<SimNodeOptions>,
        namespace: String,
    ) -> Self {
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let env = env.clone();
        let thread = std::thread::spawn(move || {
            let rt = env.runtime().map_err(BenchError::Runtime)?;
            rt.block_on(run_process(context, options, &namespace, async {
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

/// `lander bench topics --landers N [--sims K]`: the same policy's rollouts over DDS
/// (through the batch endpoint) and in-process.
#[derive(Clone, Debug, Serialize)]
pub struct FleetFigures {
    pub landers: usize,
    pub steps: u64,
    /// Lock-step over DDS (loopback) through the sim process's batch endpoint: the sim
    /// nodes on one thread, the collector (one batched forward pass per round) on another.
    pub steps_per_s: f64,
    /// From a command message out to the message of the states it stepped in (half the
    /// landers each: the collector pipelines two groups).
    pub round_trip_us_median: f64,
    pub round_trip_us_p99: f64,
    /// The same over each lander's own state and thrust topics.
    pub per_lander_steps_per_s: f64,
    /// The sim processes of the split below (1: no split flown).
    pub sims: usize,
    /// The same landers split over `sims` sim processes (`landers / sims` each, every one
    /// on a thread and DDS participant of its own, as `lander sim` runs), through their
    /// batch endpoints; None with one.
    pub split_steps_per_s: Option<f64>,
    pub split_round_trip_us_median: Option<f64>,
    pub split_round_trip_us_p99: Option<f64>,
    /// The same landers and policy on the core in-process, with the same batched forward
    /// pass, measured in the same run.
    pub in_process_steps_per_s: f64,
    /// Through the batch endpoint (one sim) against in-process.
    pub ratio: f64,
}

/// Steps/s of `landers` flown with `actor` (sampled) for `steps` steps of whole episodes,
/// after a tenth as many to warm up; `timed` is called between the two.
async fn rollout<L: Landers>(
    landers: &mut L,
    actor: &Actor,
    steps: u64,
    timed: impl FnOnce(&mut L),
) -> Result<f64, L::Error> {
    let count = |f: &[Finished]| f.iter().map(|x| x.episode.len() as u64).sum::<u64>();
    let warm_up = (steps / 10).max(1);
    landers
        .fly(actor, true, &mut |f| count(f) >= warm_up)
        .await?;
    timed(landers);
    let start = Instant::now();
    let done = landers.fly(actor, true, &mut |f| count(f) >= steps).await?;
    Ok(count(&done) as f64 / start.elapsed().as_secs_f64())
}

/// The median and 99th percentile of `round_trips`, in µs (NaN for none).
fn median_and_p99_us(round_trips: &[Duration]) -> (f64, f64) {
    let mut sorted = round_trips.to_vec();
    sorted.sort();
    let quantile = |p: f64| match sorted.len() {
        0 => f64::NAN,
        n => sorted[((n - 1) as f64 * p) as usize].as_secs_f64() * 1e6,
    };
    (quantile(0.5), quantile(0.99))
}

/// `sims` sim processes of `landers` landers each, in namespaces under `/lander_bench`
/// (seeds counted through all of them; one `/clock`), each on a thread of its own.
fn start_sims(
    env: &RosEnv,
    landers: usize,
    sims: usize,
) -> Result<(Fleet, Vec<SimThread>), BenchError> {
    let namespaces: Vec<String> = match sims {
        1 => vec!["/lander_bench".into()],
        _ => (0..sims).map(|k| format!("/lander_bench_{k}")).collect(),
    };
    let mut threads = Vec::with_capacity(sims);
    for (k, namespace) in namespaces.iter().enumerate() {
        let options = (0..landers)
            .map(|i| SimNodeOptions {
                namespace: lander_namespace(namespace, i, landers),
                seed: (k * landers + i) as u64,
                publish_clock: k == 0 && i == 0,
                index: i,
                ..Default::default()
            })
            .collect();
        threads.push(SimThread::start(
            env,
            env.context()?,
            options,
            namespace.clone(),
        ));
    }
    let fleet = Fleet {
        namespaces,
        landers,
    };
    Ok((fleet, threads))
}

/// Stops every sim (all of them, whatever one ended with); the first error.
fn stop_sims(sims: Vec<SimThread>) -> Result<(), BenchError> {
    let ended: Vec<_> = sims.into_iter().map(SimThread::stop).collect();
    ended.into_iter().collect()
}

/// Runs `steps` lock-step steps of an untrained categorical policy on `landers` landers of
/// one sim process over DDS, then (`sims` > 1) on the same landers split over `sims` sim
/// processes, then in-process. Loopback only; `ROS_DOMAIN_ID` is honoured.
pub fn bench_fleet(steps: u64, landers: usize, sims: usize) -> Result<FleetFigures, BenchError> {
    if steps == 0 || landers == 0 || sims == 0 {
        return Err(BenchError::NoSteps);
    }
    if !landers.is_multiple_of(sims) {
        return Err(BenchError::UnevenSplit { landers, sims });
    }
    let env = RosEnv {
        range: DiscoveryRange::Localhost,
        ..RosEnv::from_env()?
    };
    let context = env.context()?;
    let learner = Reinforce::new(ActorKind::Categorical, Default::default(), 0);
    let rt = env.runtime().map_err(BenchError::Runtime)?;
    // Steps/s and round trips of `fleet` flown through `interface`.
    let over_dds = |fleet: &Fleet, interface, name| {
        rt.block_on(async {
            let node = (fleet.home(), name);
            let mut collector = Collector::new(&context, node, fleet.groups(), interface)?;
            let rate = rollout(&mut collector, &learner.actor, steps, |c| {
                c.record_round_trips()
            })
            .await?;
            Ok::<_, BenchError>((rate, median_and_p99_us(collector.round_trips())))
        })
    };
    let (fleet, one) = start_sims(&env, landers, 1)?;
    let batched = over_dds(&fleet, Interface::Batched, "bench_batched");
    let per_lander = over_dds(&fleet, Interface::PerLander, "bench_per_lander");
    stop_sims(one)?;
    let ((steps_per_s, (median, p99)), (per_lander_steps_per_s, _)) = (batched?, per_lander?);
    let split = if sims > 1 {
        let (fleet, threads) = start_sims(&env, landers / sims, sims)?;
        let split = over_dds(&fleet, Interface::Batched, "bench_split");
        stop_sims(threads)?;
        Some(split?)
    } else {
        None
    };
    let (split_steps_per_s, split_median, split_p99) = match split {
        Some((rate, (median, p99))) => (Some(rate), Some(median), Some(p99)),
        None => (None, None, None),
    };
    let mut local = LocalLanders::new(LanderConfig::default(), landers, 0)?;
    let in_process_steps_per_s = rt.block_on(rollout(&mut local, &learner.actor, steps, |_| {}))?;
    Ok(FleetFigures {
        landers,
        steps,
        steps_per_s,
        round_trip_us_median: median,
        round_trip_us_p99: p99,
        per_lander_steps_per_s,
        sims,
        split_steps_per_s,
        split_round_trip_us_median: split_median,
        split_round_trip_us_p99: split_p99,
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
    let sim = SimThread::start(&env, sim_context, vec![options], "/lander_bench".into());
    let rt = env.runtime().map_err(BenchError::Runtime)?;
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
        let (median, p99) = median_and_p99_us(&round_trips);
        Ok::<_, BenchError>((rate, median, p99))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p99_of_round_trips_in_any_order() {
        let trips: Vec<Duration> = (1..=200).rev().map(Duration::from_micros).collect();
        assert_eq!(median_and_p99_us(&trips), (100.0, 198.0));
        let (median, p99) = median_and_p99_us(&[]);
        assert!(median.is_nan() && p99.is_nan());
    }
}
