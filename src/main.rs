//! The `lander` command: one binary, one subcommand per job.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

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
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: Bench,
    },
}

#[derive(Subcommand)]
enum Bench {
    /// In-process steps/s of the simulator core on one thread (random actions, auto reset).
    Sim {
        /// Steps per profile.
        #[arg(long, default_value_t = 200_000)]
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

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Replay { files, profile } => replay(&files, profile),
        Command::Fidelity { episodes, profile } => fidelity_table(episodes, profile),
        Command::Bench {
            what: Bench::Sim { steps },
        } => bench_sim(steps),
    }
}
