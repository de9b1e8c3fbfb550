//! The simulator's subcommands: `lander sim` (the node), `lander replay` (recorded Gymnasium
//! episodes step by step) and `lander fidelity` (the heuristic and random policies beside
//! Gymnasium's figures).
use std::path::PathBuf;

use anyhow::{Context, Result};
use lander::ros::learner::fleet::lander_namespace;
use lander::ros::sim::batch::run_process;
use lander::ros::sim::options::{SimNodeOptions, COMMAND_TIMEOUT, IMAGE_HZ, MARKERS_HZ, RATE};
use lander::ros::sim::session::Mode;
use lander::sim::fidelity::{self, VARIANTS};
use lander::sim::scenario::RecordedEpisode;
use lander::sim::PhysicsProfile;
use lander::spec::Choice;

use super::args::{choice, count, float, EnclaveArg, LanderArgs};
use super::{ros_runtime, stop_signal};

#[derive(clap::Args, Clone, Debug)]
pub struct ReplayArgs {
    /// JSONL files, one recorded episode per line.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[arg(long, value_parser = choice::<PhysicsProfile>(), default_value = PhysicsProfile::Box2d.flag_name())]
    pub profile: PhysicsProfile,
}

#[derive(clap::Args, Clone, Debug)]
pub struct FidelityArgs {
    #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
    pub episodes: u64,
    #[arg(long, value_parser = choice::<PhysicsProfile>(), default_value = PhysicsProfile::Box2d.flag_name())]
    pub profile: PhysicsProfile,
    /// First print every episode as a JSON line (variant, seed, return, length, outcome).
    #[arg(long)]
    pub per_episode: bool,
}

#[derive(clap::Args, Clone, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    pub lander: LanderArgs,
    /// lock-step: steps when the command answering the last state arrives; real-time:
    /// steps at --rate with the newest command.
    #[arg(long, value_parser = choice::<Mode>(), default_value = Mode::LockStep.flag_name())]
    pub mode: Mode,
    /// Seed of the first episode (Gymnasium's reset(seed)).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value = "/lander")]
    pub namespace: String,
    #[arg(long, default_value = "sim")]
    pub node_name: String,
    /// Topic names; relative ones resolve in the namespace.
    #[arg(long, default_value = "state")]
    pub state_topic: String,
    #[arg(long, default_value = "thrust")]
    pub command_topic: String,
    #[arg(long, default_value = "sim_status")]
    pub status_topic: String,
    #[arg(long, default_value = "reset")]
    pub reset_service: String,
    /// visualization_msgs/MarkerArray for RViz and Foxglove (frame "map", metres).
    #[arg(long, default_value = "markers")]
    pub markers_topic: String,
    /// No markers.
    #[arg(long)]
    pub no_markers: bool,
    /// sensor_msgs/CompressedImage (PNG, 600 x 400: Gymnasium's rgb_array picture) for
    /// rqt_image_view and Foxglove, drawn only while someone subscribes.
    #[arg(long, default_value = "image/compressed")]
    pub image_topic: String,
    /// No images (the render service still answers).
    #[arg(long)]
    pub no_image: bool,
    #[arg(long, default_value_t = IMAGE_HZ.default, value_parser = float(&IMAGE_HZ),
          help = IMAGE_HZ.to_string())]
    pub image_hz: f64,
    /// lander_msgs/srv/Render: the picture of the current state (or of the episode's last,
    /// just after it ended); what lander_gym's render() returns.
    #[arg(long, default_value = "render")]
    pub render_service: String,
    /// No /clock: another sim process on the graph publishes it (one clock per graph).
    #[arg(long)]
    pub no_clock: bool,
    #[arg(long, default_value_t = MARKERS_HZ.default, value_parser = float(&MARKERS_HZ),
          help = MARKERS_HZ.to_string())]
    pub markers_hz: f64,
    #[arg(long, default_value_t = RATE.default, value_parser = float(&RATE), help = RATE.to_string())]
    pub rate: f64,
    #[arg(long, default_value_t = COMMAND_TIMEOUT.default, value_parser = float(&COMMAND_TIMEOUT),
          help = COMMAND_TIMEOUT.to_string())]
    pub command_timeout: f64,
    /// Host this many landers, in NAMESPACE_0 .. NAMESPACE_{N-1} (seeds SEED, SEED+1, ...).
    #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
    pub landers: usize,
    /// Real-time: take every publisher's commands (by default the first to command an
    /// episode owns the lander until it is silent for --command-timeout).
    #[arg(long)]
    pub any_commander: bool,
    #[command(flatten)]
    pub enclave: EnclaveArg,
}

pub fn run(args: SimArgs) -> Result<()> {
    let options = |i: usize| SimNodeOptions {
        namespace: lander_namespace(&args.namespace, i, args.landers),
        node_name: args.node_name.clone(),
        state_topic: args.state_topic.clone(),
        command_topic: args.command_topic.clone(),
        status_topic: args.status_topic.clone(),
        reset_service: args.reset_service.clone(),
        mode: args.mode,
        lander: args.lander.config(),
        seed: args.seed + i as u64,
        rate_hz: args.rate,
        command_timeout: std::time::Duration::from_secs_f64(args.command_timeout),
        publish_clock: i == 0 && !args.no_clock,
        markers_topic: (!args.no_markers).then(|| args.markers_topic.clone()),
        markers_hz: args.markers_hz,
        image_topic: (!args.no_image).then(|| args.image_topic.clone()),
        image_hz: args.image_hz,
        render_service: args.render_service.clone(),
        index: i,
        any_commander: args.any_commander,
        ..Default::default()
    };
    // Bad options are refused before DDS starts.
    options(0).validate()?;
    let (runtime, context) = ros_runtime(args.enclave.enclave.as_deref())?;
    let options = (0..args.landers).map(options).collect();
    runtime.block_on(run_process(
        context,
        options,
        &args.namespace,
        stop_signal(),
    ))?;
    Ok(())
}

pub fn replay(ReplayArgs { files, profile }: ReplayArgs) -> Result<()> {
    let (mut episodes, mut same, mut max_err) = (0, 0, 0.0f64);
    for file in &files {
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
            out!("{}", serde_json::to_string(&report)?);
        }
    }
    out!(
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

pub fn fidelity(
    FidelityArgs {
        episodes,
        profile,
        per_episode,
    }: FidelityArgs,
) -> Result<()> {
    let runs: Vec<_> = VARIANTS
        .iter()
        .map(|v| (v, fidelity::run_episodes(v, episodes, profile)))
        .collect();
    if per_episode {
        for record in runs.iter().flat_map(|(_, records)| records) {
            out!("{}", serde_json::to_string(record)?);
        }
    }
    out!(
        "{:<27} {:>15} {:>13} {:>8} {:>13} {:>13}",
        "policy (seeds 0..N)",
        "mean return",
        "std",
        ">=200",
        "landed",
        "mean length"
    );
    out!(
        "{:<27} {:>15} {:>13} {:>8} {:>13} {:>13}",
        "",
        "ours / gym",
        "ours / gym",
        "ours",
        "ours / gym",
        "ours / gym"
    );
    let mut rows = Vec::new();
    for (variant, records) in &runs {
        let s = fidelity::summarize(variant, records);
        out!(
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
    out!(
        "{}",
        serde_json::json!({ "episodes": episodes, "profile": profile.name(), "rows": rows })
    );
    Ok(())
}
