//! The `lander` command: one binary, one subcommand per job.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use lander::ros::sim_node::{self, SimNodeOptions};
use lander::ros::sim_session::Mode;
use lander::sim::fidelity::{self, VARIANTS};
use lander::sim::rng::NumpyRng;
use lander::sim::scenario::RecordedEpisode;
use lander::sim::{Action, LanderConfig, LunarLander, PhysicsProfile};

#[derive(Parser)]
#[command(
    name = "lander",
    version,
    about = "A ROS 2 lunar lander that learns to land"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay recorded Gymnasium episodes and compare them step by step.
    Replay {
        /// JSONL files, one recorded episode per line.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[arg(long, value_enum, default_value_t = PhysicsProfile::Default)]
        profile: PhysicsProfile,
    },
    /// Run Gymnasium's heuristic and a random policy on seeds 0..N beside Gymnasium's figures.
    Fidelity {
        #[arg(long, default_value_t = 100)]
        episodes: u64,
        #[arg(long, value_enum, default_value_t = PhysicsProfile::Default)]
        profile: PhysicsProfile,
    },
    /// Run the simulator as a ROS 2 node (default: /lander/sim, lock-step).
    Sim(SimArgs),
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: Bench,
    },
}

/// The lander's options, shared by every command that builds a lander.
#[derive(clap::Args, Clone, Debug)]
struct LanderArgs {
    /// Two continuous throttles instead of four discrete actions.
    #[arg(long)]
    continuous: bool,
    /// Gravity in m/s², -12 < g < 0.
    #[arg(long, default_value_t = -10.0, allow_negative_numbers = true)]
    gravity: f64,
    #[arg(long)]
    enable_wind: bool,
    #[arg(long, default_value_t = 15.0)]
    wind_power: f64,
    #[arg(long, default_value_t = 1.5)]
    turbulence_power: f64,
    #[arg(long, value_enum, default_value_t = PhysicsProfile::Default)]
    profile: PhysicsProfile,
}

impl LanderArgs {
    fn config(&self) -> LanderConfig {
        LanderConfig {
            continuous: self.continuous,
            gravity: self.gravity,
            enable_wind: self.enable_wind,
            wind_power: self.wind_power,
            turbulence_power: self.turbulence_power,
            profile: self.profile,
        }
    }
}

#[derive(clap::Args, Clone, Debug)]
struct SimArgs {
    #[command(flatten)]
    lander: LanderArgs,
    #[arg(long, value_enum, default_value_t = Mode::LockStep)]
    mode: Mode,
    /// Seed of the first episode (Gymnasium's reset(seed)).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[arg(long, default_value = "/lander")]
    namespace: String,
    #[arg(long, default_value = "sim")]
    node_name: String,
    /// Topic names; relative ones resolve in the namespace.
    #[arg(long, default_value = "state")]
    state_topic: String,
    #[arg(long, default_value = "thrust")]
    command_topic: String,
    #[arg(long, default_value = "sim_status")]
    status_topic: String,
    #[arg(long, default_value = "reset")]
    reset_service: String,
    /// Real-time steps per second.
    #[arg(long, default_value_t = 50.0)]
    rate: f64,
    /// Real-time: seconds a command is held before falling back to no-op.
    #[arg(long, default_value_t = 0.5)]
    command_timeout: f64,
}

#[derive(Subcommand)]
enum Bench {
    /// In-process steps/s of the simulator core on one thread (random actions, auto reset).
    Sim {
        /// Steps per profile.
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
    },
    /// Lock-step steps/s over DDS (sim node and a Rust client in this process, loopback
    /// only) beside the in-process figure of the same policy.
    Topics {
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
    },
}

fn replay(files: &[PathBuf], profile: PhysicsProfile) -> Result<()> {
    let (mut episodes, mut same, mut max_err) = (0, 0, 0.0f64);
    for file in files {
        let text =
            std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
        let recorded = RecordedEpisode::parse_jsonl(&text)
            .with_context(|| format!("parsing {}", file.display()))?;
        for ep in &recorded {
            let report = fidelity::replay(ep, profile)
                .with_context(|| format!("replaying seed {} of {}", ep.seed, file.display()))?;
            episodes += 1;
            same += (report.outcome == report.gym_outcome) as usize;
            max_err = max_err.max(report.free_flight_max_err);
            println!("{}", serde_json::to_string(&report)?);
        }
    }
    println!(
        "{}",
        serde_json::json!({
            "episodes": episodes,
            "same_outcome": same,
            "max_free_flight_err": max_err,
            "profile": profile.name(),
        })
    );
    Ok(())
}

fn fidelity_table(episodes: u64, profile: PhysicsProfile) -> Result<()> {
    println!(
        "{:<27} {:>15} {:>13} {:>8} {:>13} {:>13}",
        "policy (seeds 0..N)", "mean return", "std", ">=200", "landed", "mean length"
    );
    println!(
        "{:<27} {:>15} {:>13} {:>8} {:>13} {:>13}",
        "", "ours / gym", "ours / gym", "ours", "ours / gym", "ours / gym"
    );
    let mut rows = Vec::new();
    for variant in &VARIANTS {
        let s = fidelity::run_variant(variant, episodes, profile);
        println!(
            "{:<27} {:>7.1} /{:>6.1} {:>6.1} /{:>5.1} {:>7.0}% {:>5.0}% /{:>4.0}% {:>6.0} /{:>5.0}",
            s.name,
            s.mean_return,
            s.gym.mean_return,
            s.std_return,
            s.gym.std_return,
            100.0 * s.return_ge_200,
            100.0 * s.landed,
            100.0 * s.gym.landed,
            s.mean_length,
            s.gym.mean_length
        );
        rows.push(s);
    }
    println!(
        "{}",
        serde_json::json!({ "episodes": episodes, "profile": profile.name(), "rows": rows })
    );
    Ok(())
}

fn bench_sim(steps: u64) -> Result<()> {
    let mut figures = serde_json::Map::new();
    for profile in [PhysicsProfile::Default, PhysicsProfile::Exact] {
        let config = LanderConfig {
            profile,
            ..Default::default()
        };
        let mut env = LunarLander::new(config, 0)?;
        let mut rng = NumpyRng::from_seed(12345);
        let (mut episodes, start) = (0u64, Instant::now());
        for _ in 0..steps {
            if env.is_done() {
                env.reset(None);
                episodes += 1;
            }
            env.step(Action::Discrete(rng.integers(0, 4)))?;
        }
        let rate = steps as f64 / start.elapsed().as_secs_f64();
        println!(
            "profile {:<8} {:>10.0} steps/s ({steps} steps, {episodes} episodes, resets included)",
            profile.name(),
            rate
        );
        let key = match profile {
            PhysicsProfile::Default => "steps_per_s".to_string(),
            other => format!("steps_per_s_{}", other.name()),
        };
        figures.insert(key, rate.round().into());
    }
    println!("{}", serde_json::Value::Object(figures));
    Ok(())
}

fn sim(args: SimArgs) -> Result<()> {
    anyhow::ensure!(
        args.rate.is_finite() && args.rate > 0.0,
        "--rate must be a positive number of steps per second"
    );
    anyhow::ensure!(
        args.command_timeout.is_finite() && args.command_timeout > 0.0,
        "--command-timeout must be a positive number of seconds"
    );
    let options = SimNodeOptions {
        namespace: args.namespace,
        node_name: args.node_name,
        state_topic: args.state_topic,
        command_topic: args.command_topic,
        status_topic: args.status_topic,
        reset_service: args.reset_service,
        mode: args.mode,
        lander: args.lander.config(),
        seed: args.seed,
        rate_hz: args.rate,
        command_timeout: std::time::Duration::from_secs_f64(args.command_timeout),
        resend_after: std::time::Duration::from_millis(200),
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(sim_node::run(options, async {
        let _ = tokio::signal::ctrl_c().await;
    }))?;
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Sim(args) => sim(args),
        Command::Replay { files, profile } => replay(&files, profile),
        Command::Fidelity { episodes, profile } => fidelity_table(episodes, profile),
        Command::Bench {
            what: Bench::Sim { steps },
        } => bench_sim(steps),
        Command::Bench {
            what: Bench::Topics { steps },
        } => bench_topics(steps),
    }
}

fn bench_topics(steps: u64) -> Result<()> {
    let f = lander::ros::bench::bench_topics(steps)?;
    println!(
        "lock-step over DDS: {:.0} steps/s (round trip median {:.0} µs, p99 {:.0} µs); \
         in-process: {:.0} steps/s; ratio {:.4}",
        f.steps_per_s,
        f.round_trip_us_median,
        f.round_trip_us_p99,
        f.in_process_steps_per_s,
        f.ratio
    );
    println!("{}", serde_json::to_string(&f)?);
    Ok(())
}
