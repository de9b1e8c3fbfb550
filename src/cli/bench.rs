//! `lander bench`: the simulator core's steps/s, lock-step over DDS against in-process, and
//! the training loop on in-process landers, seed by seed.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Subcommand;
use lander::learn::serve::Serve;
use lander::local::{bench_run, BenchOptions, BenchSummary};
use lander::sim::rng::NumpyRng;
use lander::sim::{Action, LanderConfig, LunarLander, PhysicsProfile};
use lander::spec::Choice;

use super::args::{choice, count};
use super::learn::TrainArgs;

#[derive(Subcommand)]
pub enum Bench {
    /// In-process steps/s of the simulator core on one thread (random actions, auto reset).
    Sim {
        /// Steps per profile.
        #[arg(long, default_value_t = 200_000, value_parser = count::<u64>())]
        steps: u64,
    },
    /// Lock-step steps/s over the middleware (DDS, or Zenoh with RMW_IMPLEMENTATION=rmw_zenoh_cpp
    /// and a router; sim node and a Rust client in this process, loopback only) beside the
    /// in-process figure of the same policy.
    Topics {
        #[arg(long, default_value_t = 20_000, value_parser = count::<u64>())]
        steps: u64,
        /// Fly this many landers of one sim process through its batch endpoint with an
        /// untrained policy (one batched forward pass per round), beside the same landers
        /// and policy in-process; without it, one lander with Gymnasium's heuristic.
        #[arg(long, value_parser = count::<usize>())]
        landers: Option<usize>,
        /// With --landers: then fly the same landers split over this many sim processes
        /// (each on a thread and DDS participant of its own), printed beside one sim.
        #[arg(long, default_value_t = 1, requires = "landers", value_parser = count::<usize>())]
        sims: usize,
    },
    /// The training loop on in-process landers (no ROS), per seed: the batch curve, the
    /// served policy's greedy and sampled evaluation on the report seeds, the wall time.
    Learn(Box<BenchLearnArgs>),
}

#[derive(clap::Args, Clone, Debug)]
pub struct BenchLearnArgs {
    #[command(flatten)]
    pub train: TrainArgs,
    /// Training seeds, one run each.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    pub seeds: Vec<i64>,
    /// In-process landers stepping together (as `lander sim --landers`).
    #[arg(long, default_value_t = 16, value_parser = count::<usize>())]
    pub landers: usize,
    /// Checkpoints and CSVs go here, SEED/policy and SEED/progress.csv.
    #[arg(long, default_value = "runs/bench-learn")]
    pub out: PathBuf,
    /// Report episodes on seeds --report-seed, --report-seed + 1, ...
    #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
    pub report_episodes: u64,
    #[arg(long, default_value_t = 10_000)]
    pub report_seed: u64,
    #[arg(long, value_parser = choice::<Serve>(), default_value = Serve::Best.flag_name())]
    pub serve: Serve,
}

/// Runs the benchmark `what` names.
pub fn run(what: Bench) -> Result<()> {
    match what {
        Bench::Sim { steps } => bench_sim(steps),
        Bench::Topics {
            steps,
            landers,
            sims,
        } => match landers {
            None => bench_topics(steps),
            Some(n) => bench_fleet(steps, n, sims),
        },
        Bench::Learn(args) => bench_learn(*args),
    }
}

/// Steps/s and episodes of `landers` landers of `profile` stepped together for about `steps`
/// steps (one lander: its own `step`), uniform random actions, auto reset.
fn random_rollout(profile: PhysicsProfile, landers: u64, steps: u64) -> Result<(f64, u64)> {
    let config = LanderConfig {
        profile,
        ..Default::default()
    };
    let mut envs = (0..landers)
        .map(|i| LunarLander::new(config, i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rng = NumpyRng::from_seed(12345);
    let (mut episodes, start) = (0u64, Instant::now());
    for _ in 0..steps / landers {
        for env in envs.iter_mut().filter(|e| e.is_done()) {
            env.reset(None);
            episodes += 1;
        }
        let actions: Vec<Action> = (0..landers)
            .map(|_| Action::Discrete(rng.integers(0, 4)))
            .collect();
        for step in LunarLander::step_many(envs.iter_mut().zip(actions)) {
            step?;
        }
    }
    let rate = (steps / landers * landers) as f64 / start.elapsed().as_secs_f64();
    Ok((rate, episodes))
}

fn bench_sim(steps: u64) -> Result<()> {
    let mut figures = serde_json::Map::new();
    for &profile in PhysicsProfile::ALL {
        let (rate, episodes) = random_rollout(profile, 1, steps)?;
        out!(
            "profile {:<8} {:>10.0} steps/s ({steps} steps, {episodes} episodes, resets included)",
            profile.name(),
            rate
        );
        let key = match profile {
            PhysicsProfile::Box2d => "steps_per_s".to_string(),
            other => format!("steps_per_s_{}", other.name()),
        };
        figures.insert(key, rate.round().into());
    }
    // The sim node's default batch: its landers stepped together.
    let landers = 16;
    let (rate, episodes) = random_rollout(PhysicsProfile::Box2d, landers, steps)?;
    out!(
        "profile {:<8} {:>10.0} steps/s ({landers} landers stepped together, {episodes} episodes, resets included)",
        PhysicsProfile::Box2d.name(),
        rate
    );
    figures.insert("steps_per_s_batch".to_string(), rate.round().into());
    out!("{}", serde_json::Value::Object(figures));
    Ok(())
}

fn bench_fleet(steps: u64, landers: usize, sims: usize) -> Result<()> {
    tch::set_num_threads(1);
    let f = lander::ros::bench::bench_fleet(steps, landers, sims)?;
    out!(
        "{landers} landers through the batch endpoint over {}: {:.0} steps/s (round trip median {:.0} µs, \
         p99 {:.0} µs); on their own topics: {:.0} steps/s; in-process with the same policy: \
         {:.0} steps/s; ratio {:.3}",
        middleware()?,
        f.steps_per_s,
        f.round_trip_us_median,
        f.round_trip_us_p99,
        f.per_lander_steps_per_s,
        f.in_process_steps_per_s,
        f.ratio
    );
    if let (Some(split), Some(median), Some(p99)) = (
        f.split_steps_per_s,
        f.split_round_trip_us_median,
        f.split_round_trip_us_p99,
    ) {
        out!(
            "the same {landers} landers in {sims} sim processes of {}: {split:.0} steps/s \
             (round trip median {median:.0} µs, p99 {p99:.0} µs), {:.2}x one sim's",
            landers / sims,
            split / f.steps_per_s
        );
    }
    out!("{}", serde_json::to_string(&f)?);
    Ok(())
}

/// The middleware the topics benchmarks ran on.
fn middleware() -> Result<lander::ros::graph::rmw::middleware::Middleware> {
    Ok(lander::ros::graph::context::RosEnv::from_env()?.middleware)
}

fn bench_topics(steps: u64) -> Result<()> {
    let f = lander::ros::bench::bench_topics(steps)?;
    out!(
        "lock-step over {}: {:.0} steps/s (round trip median {:.0} µs, p99 {:.0} µs); \
         in-process: {:.0} steps/s; ratio {:.4}",
        middleware()?,
        f.steps_per_s,
        f.round_trip_us_median,
        f.round_trip_us_p99,
        f.in_process_steps_per_s,
        f.ratio
    );
    out!("{}", serde_json::to_string(&f)?);
    Ok(())
}

fn bench_learn(a: BenchLearnArgs) -> Result<()> {
    let t = &a.train;
    tch::set_num_threads(t.torch_threads);
    let config = LanderConfig {
        continuous: t.continuous,
        ..Default::default()
    };
    let options = BenchOptions {
        reinforce: t.reinforce(),
        lander: config,
        landers: a.landers,
        total_steps: t.total_steps,
        extension: t.extension(),
        checkpoint_every: t.checkpoint_every,
        overlap: t.overlap_updates,
        eval: t.eval(),
        serve: a.serve,
        report_seeds: (a.report_seed..a.report_seed + a.report_episodes).collect(),
        display: t.display(),
    };
    let mut runs = Vec::new();
    for &seed in &a.seeds {
        let run = bench_run(&options, seed, &a.out.join(seed.to_string()))?;
        out!("{}", run.summary());
        runs.push(run);
    }
    out!("{}", serde_json::to_string(&BenchSummary::new(runs))?);
    Ok(())
}
