//! The picture subcommands: `lander render` (episodes as Gymnasium draws them, into a GIF)
//! and `lander plot` (learning curves from run CSVs).
use std::path::{Path, PathBuf};

use anyhow::Result;
use lander::learn::checkpoint;
use lander::learn::policy::ActorKind;
use lander::plot;
use lander::render::{render_bag, render_episodes, Pilot};
use lander::sim::{LanderConfig, LunarLander};

use super::args::{count, LanderArgs};

#[derive(clap::Args, Clone, Debug)]
pub struct RenderArgs {
    /// A saved policy, flown greedily.
    #[arg(long, required_unless_present_any = ["heuristic", "bag"],
          conflicts_with_all = ["heuristic", "bag"])]
    pub policy: Option<PathBuf>,
    /// Gymnasium's heuristic flies instead of a policy.
    #[arg(long, conflicts_with = "bag")]
    pub heuristic: bool,
    /// Render a recorded run instead: the markers a bag holds for --namespace.
    #[arg(long)]
    pub bag: Option<PathBuf>,
    /// With --bag: which lander's markers (NAMESPACE/markers).
    #[arg(long, default_value = "/lander", requires = "bag")]
    pub namespace: String,
    /// Episodes use seeds SEED, SEED+1, ... (Gymnasium's reset(seed)).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value_t = 1, value_parser = count::<u64>())]
    pub episodes: u64,
    #[command(flatten)]
    pub lander: LanderArgs,
    /// The animation: a .gif.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Clone, Debug)]
pub struct PlotArgs {
    /// CSV files with a header row (`lander learn`'s --csv, `lander dagger`'s, ...).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The figure: .svg or .png.
    #[arg(long)]
    pub out: PathBuf,
    /// Column for the x axis.
    #[arg(long, default_value = "env_steps")]
    pub x: String,
    /// Column for the y axis.
    #[arg(long, default_value = "mean_return")]
    pub y: String,
    /// Trailing mean over this many rows (1: none).
    #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
    pub smooth: usize,
    /// Title (default: Y against X).
    #[arg(long)]
    pub title: Option<String>,
    /// A logarithmic x axis.
    #[arg(long)]
    pub log_x: bool,
}

pub fn render(args: RenderArgs) -> Result<()> {
    let RenderArgs {
        policy,
        heuristic: _,
        bag,
        namespace,
        seed,
        episodes,
        lander,
        out,
    } = args;
    match bag {
        Some(bag) => {
            let frames = render_bag(&bag, &namespace, &out)?;
            out!(
                "wrote {} ({frames} frames from {})",
                out.display(),
                bag.display()
            );
            Ok(())
        }
        None => render_policy(policy.as_deref(), seed, episodes, &lander.config(), &out),
    }
}

fn render_policy(
    policy: Option<&Path>,
    seed: u64,
    episodes: u64,
    config: &LanderConfig,
    out: &Path,
) -> Result<()> {
    tch::set_num_threads(1);
    let loaded = policy.map(checkpoint::load).transpose()?;
    if let (Some(path), Some((learner, _))) = (policy, &loaded) {
        let continuous = learner.actor.kind == ActorKind::Gaussian;
        if continuous != config.continuous {
            anyhow::bail!(
                "{} holds a {} policy: {}",
                path.display(),
                if continuous {
                    "continuous (Gaussian)"
                } else {
                    "discrete (categorical)"
                },
                if continuous {
                    "add --continuous"
                } else {
                    "drop --continuous"
                }
            );
        }
    }
    let pilot = match &loaded {
        Some((learner, _)) => Pilot::Policy(&learner.actor),
        None => Pilot::Heuristic,
    };
    let mut env = LunarLander::new(*config, seed)?;
    let seeds: Vec<u64> = (seed..seed + episodes).collect();
    let rendered = render_episodes(&mut env, &pilot, &seeds, out)?;
    for r in &rendered {
        out!(
            "seed {}: {} steps, return {:.1}, {:?} ({} frames)",
            r.seed,
            r.steps,
            r.total_reward,
            r.outcome,
            r.frames
        );
    }
    out!("wrote {}", out.display());
    out!("{}", serde_json::to_string(&rendered)?);
    Ok(())
}

pub fn plot(
    PlotArgs {
        files,
        out,
        x,
        y,
        smooth,
        title,
        log_x,
    }: PlotArgs,
) -> Result<()> {
    let words = |c: &str| c.replace('_', " ");
    let series = files
        .iter()
        .map(|f| {
            let mut s = plot::read_series(f, &x, &y)?;
            s.points = plot::smooth(&s.points, smooth);
            Ok(s)
        })
        .collect::<Result<Vec<_>, plot::PlotError>>()?;
    let figure = plot::Figure {
        title: title.unwrap_or_else(|| format!("{} against {}", words(&y), words(&x))),
        x_label: words(&x),
        y_label: words(&y),
        series,
        log_x,
    };
    plot::draw(&figure, &out)?;
    out!("wrote {}", out.display());
    Ok(())
}
