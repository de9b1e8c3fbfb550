//! The `lander` command: one binary, one subcommand per job. Each subcommand family's flags
//! and runner live in [`cli`], a file per family; this file only parses and dispatches.
mod cli;

use anyhow::Result;
use clap::{Parser, Subcommand};

use cli::bench::Bench;
use cli::imitation::{CloneArgs, DaggerArgs, ExpertArgs, RecordArgs};
use cli::learn::{ControlArgs, EvalArgs, LearnArgs};
use cli::pictures::{PlotArgs, RenderArgs};
use cli::router::RouterArgs;
use cli::sim::{FidelityArgs, ReplayArgs, SimArgs};

#[derive(Parser)]
#[command(
    name = "lander",
    version,
    about = "A ROS 2 lunar lander that learns to land",
    after_help = "Examples:\n  \
        lander sim --landers 16 &   # the sim node, 16 landers in lock-step\n  \
        lander learn --landers 16   # learn to land over its topics, then serve the policy\n\
        Each subcommand's --help ends with examples of its own."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Replay recorded Gymnasium episodes and compare them step by step.
    #[command(after_help = "Examples:\n  \
        lander replay tests/fixtures/*.jsonl\n  \
        lander replay --profile rapier tests/fixtures/*.jsonl")]
    Replay(ReplayArgs),
    /// Run Gymnasium's heuristic and a random policy on seeds 0..N beside Gymnasium's figures.
    #[command(after_help = "Examples:\n  \
        lander fidelity --episodes 100\n  \
        lander fidelity --profile rapier --per-episode")]
    Fidelity(FidelityArgs),
    /// Run the simulator as a ROS 2 node (default: /lander/sim, lock-step).
    #[command(after_help = "Examples:\n  \
        lander sim --landers 16\n  \
        lander sim --mode real-time --continuous --enable-wind")]
    Sim(SimArgs),
    /// Learn to land with REINFORCE over the sim node's topics, then serve the greedy policy.
    #[command(after_help = "Examples:\n  \
        lander learn --landers 16 --serve-episodes 20\n  \
        lander learn --landers 16 --continuous --policy runs/continuous")]
    Learn(LearnArgs),
    /// Serve a saved policy (greedy) as the controller of running sim nodes.
    #[command(after_help = "Examples:\n  \
        lander control --policy runs/policy-best\n  \
        lander control --policy runs/policy-best --landers 16 --episodes 100")]
    Control(ControlArgs),
    /// Run seeded episodes through a sim node with a saved policy and report the outcomes.
    #[command(after_help = "Examples:\n  \
        lander eval --policy runs/policy-best --landers 16\n  \
        lander eval --policy runs/policy-best --seed 10000 --episodes-csv runs/eval.csv")]
    Eval(EvalArgs),
    /// Gymnasium's heuristic controller as a node: labels states on its service, and with
    /// --pilot flies the landers (a demonstrator).
    #[command(after_help = "Examples:\n  \
        lander expert                              # label states for DAgger\n  \
        lander expert --pilot --seed 0 --episodes 50")]
    Expert(ExpertArgs),
    /// Record the landers' topics (state, thrust, sim_status) into a rosbag2 bag (MCAP).
    #[command(after_help = "Examples:\n  \
        lander record --out runs/demos --episodes 50\n  \
        lander record --landers 16 --out runs/fleet")]
    Record(RecordArgs),
    /// Behaviour cloning: train a policy on the (state, expert action) pairs of bags.
    #[command(after_help = "Examples:\n  \
        lander clone --demos runs/demos --policy runs/cloned\n  \
        lander clone --demos runs/a runs/b --policy runs/cloned --max-pairs 10000")]
    Clone(CloneArgs),
    /// DAgger over topics: fly the policy mixed with the expert, have `lander expert` label
    /// every visited state, aggregate, retrain, repeat.
    #[command(after_help = "Examples:\n  \
        lander dagger --landers 16\n  \
        lander dagger --labels 1000,5000,20000 --policy runs/dagger")]
    Dagger(DaggerArgs),
    /// Draw episodes as Gymnasium's rgb_array render does, into an animated GIF (50 fps).
    #[command(after_help = "Examples:\n  \
        lander render --policy runs/policy-best --seed 10000 --episodes 3 --out landing.gif\n  \
        lander render --heuristic --out heuristic.gif")]
    Render(RenderArgs),
    /// Draw learning curves from run CSVs (one line per file) as SVG or PNG.
    #[command(after_help = "Examples:\n  \
        lander plot runs/progress.csv --out curve.svg\n  \
        lander plot runs/*/progress.csv --y landed --smooth 5 --out landed.png")]
    Plot(PlotArgs),
    /// A Zenoh router (rmw_zenohd's part) for nodes run with RMW_IMPLEMENTATION=rmw_zenoh_cpp.
    #[command(after_help = "Examples:\n  \
        lander router &   # on tcp/[::]:7447, as rmw_zenohd\n  \
        lander router --listen tcp/0.0.0.0:7447 --connect tcp/10.0.0.2:7447")]
    Router(RouterArgs),
    /// Benchmarks: the simulator, lock-step over DDS, the training loop in-process.
    #[command(after_help = "Examples:\n  \
        lander bench sim\n  \
        lander bench learn --seeds 0,1,2")]
    Bench {
        #[command(subcommand)]
        what: Bench,
    },
}

/// Answers the vendor check of MKL, the BLAS and vector maths inside libtorch, which runs
/// its generic kernels on any CPU it does not take for Intel's: on this machine's AMD EPYC
/// its tanh (a fifth of the training loop's CPU) took 6× as long as the AVX-512 kernel it
/// picks from the CPU's features once the check passes, and 800k in-process training steps
/// 25 s against 16.5 s (docs/benchmarks.md). MKL still picks its kernels by the features
/// the CPU reports (AVX-512 here). rustc exports `#[no_mangle]` functions from the binary,
/// so libtorch's call binds here (tests/bench_learn.rs checks it); on Intel's CPUs it
/// changes nothing.
#[no_mangle]
pub extern "C" fn mkl_serv_intel_cpu_true() -> std::ffi::c_int {
    1
}

fn main() -> Result<()> {
    match cli::ros_flags::command_line::<Cli>()?.command {
        Command::Replay(a) => cli::sim::replay(a),
        Command::Fidelity(a) => cli::sim::fidelity(a),
        Command::Sim(a) => cli::sim::run(a),
        Command::Learn(a) => cli::learn::learn(a),
        Command::Control(a) => cli::learn::control(a),
        Command::Eval(a) => cli::learn::eval(a),
        Command::Expert(a) => cli::imitation::expert(a),
        Command::Record(a) => cli::imitation::record(a),
        Command::Clone(a) => cli::imitation::clone(a),
        Command::Dagger(a) => cli::imitation::dagger(a),
        Command::Render(a) => cli::pictures::render(a),
        Command::Plot(a) => cli::pictures::plot(a),
        Command::Router(a) => cli::router::run(a),
        Command::Bench { what } => cli::bench::run(what),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;
    use lander::learn::budget::GoOnFrom;
    use lander::learn::config::{ClipAround, ReinforceConfig};
    use lander::learn::policy::ActorKind;

    use super::*;
    use crate::cli::ros_flags::ClapFlags;
    use lander::ros::graph::ros_args::Flags;

    /// `-p NAME:=VALUE` and parameter files reach every parameter the sim node declares.
    #[test]
    fn every_sim_parameter_has_a_flag_for_ros_args() {
        let cli = Cli::command();
        let sim = ClapFlags(cli.find_subcommand("sim").unwrap());
        for p in &lander::ros::sim::node::PARAMETERS {
            assert!(sim.kind(&p.name.replace('_', "-")).is_some(), "{}", p.name);
        }
        assert_eq!(sim.spelling("mode", "real_time".into()), "real-time");
        assert_eq!(sim.spelling("gravity", "-9.5".into()), "-9.5");
    }

    /// `lander learn FLAGS...` as parsed.
    fn learn_args(flags: &[&str]) -> LearnArgs {
        let args = ["lander", "learn"].iter().chain(flags);
        let Command::Learn(a) = Cli::parse_from(args).command else {
            panic!("learn")
        };
        a
    }

    /// The schedules start again past --total-steps, the continuous lander's rate at a
    /// quarter of its start, unless a flag says otherwise.
    #[test]
    fn the_schedules_restart_by_default_the_continuous_rate_at_a_quarter() {
        let restart = |flags: &[&str]| learn_args(flags).train.extension().restart;
        assert_eq!(restart(&[]), Some(1.0));
        assert_eq!(restart(&["--continuous"]), Some(0.25));
        assert_eq!(
            restart(&["--continuous", "--restart-rate", "0.5"]),
            Some(0.5)
        );
        assert_eq!(restart(&["--restart-schedules", "false"]), None);
    }

    /// Below the bar at --total-steps, the continuous lander goes on from its best policy,
    /// the discrete one from its last, unless a flag says otherwise.
    #[test]
    fn the_continuous_lander_goes_on_from_its_best_policy_by_default() {
        let from = |flags: &[&str]| learn_args(flags).train.extension().go_on_from;
        assert_eq!(from(&[]), GoOnFrom::Last);
        assert_eq!(from(&["--continuous"]), GoOnFrom::Best);
        assert_eq!(from(&["--go-on-from", "best"]), GoOnFrom::Best);
        assert_eq!(
            from(&["--continuous", "--go-on-from", "last"]),
            GoOnFrom::Last
        );
    }

    /// `--target-kl` had no default on the command line, so `lander learn` ran without the
    /// KL stop that `ReinforceConfig::default()` has (and diverged over topics).
    #[test]
    fn regression_the_command_line_defaults_are_the_library_defaults() {
        let learn = |flags: &[&str]| learn_args(flags).train.reinforce();
        assert_eq!(learn(&[]), ReinforceConfig::default());
        let Command::Bench {
            what: Bench::Learn(b),
        } = Cli::parse_from(["lander", "bench", "learn"]).command
        else {
            panic!("bench learn")
        };
        assert_eq!(b.train.reinforce(), ReinforceConfig::default());
        // The continuous lander's own: its rate, horizon, GAE, no entropy bonus, its head.
        let gaussian = ReinforceConfig::defaults_for(ActorKind::Gaussian);
        assert_eq!(learn(&["--continuous"]), gaussian);
        assert_eq!(
            (
                gaussian.learning_rate,
                gaussian.gamma,
                gaussian.gae_lambda,
                gaussian.entropy_coef
            ),
            (2e-3, 0.995, Some(0.98), 0.0)
        );
        assert!(
            gaussian.bounded_mean && gaussian.state_dependent_std && gaussian.bootstrap_truncated
        );
        assert!(!gaussian.time_aware_critic);
        // The discrete lander's advantages are GAE's at PPO's λ; without the value baseline,
        // which GAE needs, none.
        assert_eq!(learn(&[]).gae_lambda, Some(0.95));
        assert_eq!(learn(&["--baseline", "mean"]).gae_lambda, None);
        // A critic that knows the time does not bootstrap; the mean baseline has none.
        let c = learn(&["--time-aware-critic", "true"]);
        assert!(c.time_aware_critic && !c.bootstrap_truncated && c.validate().is_ok());
        let c = learn(&["--continuous", "--time-aware-critic", "true"]);
        assert!(c.time_aware_critic && !c.bootstrap_truncated && c.validate().is_ok());
        let c = learn(&["--baseline", "mean"]);
        assert!(!c.time_aware_critic && !c.bootstrap_truncated && c.validate().is_ok());
        let c = learn(&[
            "--continuous",
            "--gamma",
            "0.99",
            "--state-dependent-std",
            "false",
        ]);
        assert_eq!((c.gamma, c.state_dependent_std), (0.99, false));
        // Flags given win; the mean baseline, which GAE cannot use, drops the default λ.
        let c = learn(&["--continuous", "--lr", "0.005", "--gae-lambda", "none"]);
        assert_eq!((c.learning_rate, c.gae_lambda), (0.005, None));
        let c = learn(&["--continuous", "--baseline", "mean"]);
        assert_eq!(c.gae_lambda, None);
        assert!(c.validate().is_ok());
        let c = learn(&[
            "--target-kl",
            "0.02",
            "--max-weight",
            "2",
            "--clip-ratio",
            "none",
            "--gae-lambda",
            "0.95",
            "--clip-around",
            "acting",
        ]);
        assert_eq!((c.target_kl, c.max_weight), (Some(0.02), Some(2.0)));
        assert_eq!((c.clip_ratio, c.gae_lambda), (None, Some(0.95)));
        assert_eq!(c.clip_around, ClipAround::Acting);
    }
}
