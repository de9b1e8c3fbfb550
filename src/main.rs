//! The `lander` command: one binary, one subcommand per job.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::builder::{PossibleValuesParser, RangedU64ValueParser, TypedValueParser};
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use lander::learn::config::{
    Baseline, ClipAround, LrSchedule, ReinforceConfig, CLIP_RATIO, ENTROPY_COEF, ENTROPY_UNTIL,
    GAE_LAMBDA, GAMMA, INIT_TEMPERATURE, LEARNING_RATE, MAX_WEIGHT, TARGET_KL,
};
use lander::learn::imitation::{
    CloneConfig, BETA0, BETA_DECAY, CLONE_LEARNING_RATE, VALIDATION_FRACTION,
};
use lander::learn::policy::ActorKind;
use lander::learn::report::{EpisodeRow, EvalReport};
use lander::learn::run_log::{CsvLog, Display};
use lander::learn::trainer::{EvalSchedule, Serve};
use lander::plot;
use lander::ros::collector::{Fleet, Interface};
use lander::ros::context::RosEnv;
use lander::ros::expert_node::{self, ExpertOptions};
use lander::ros::imitation::{self, CloneOptions, DaggerOptions};
use lander::ros::learner_node::{self, InitFrom, LearnOptions};
use lander::ros::recorder::{self, RecordOptions};
use lander::ros::ros_args::{self, Flags, Mapping, RosArgs};
use lander::ros::sim_node::{SimNodeOptions, COMMAND_TIMEOUT, MARKERS_HZ, RATE};
use lander::ros::sim_session::Mode;
use lander::sim::config::{GRAVITY, TURBULENCE_POWER, WIND_POWER};
use lander::sim::fidelity::{self, VARIANTS};
use lander::sim::rng::NumpyRng;
use lander::sim::scenario::RecordedEpisode;
use lander::sim::{Action, LanderConfig, LunarLander, PhysicsProfile};
use lander::spec::{Choice, FloatSpec};

/// Prints a line of the command's output. A reader that went away (`lander eval | head -1`)
/// ends the command quietly instead of a panic about a broken pipe.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            panic!("writing to stdout failed: {e}");
        }
    }};
}

/// A flag that takes a number in `spec`'s range.
fn float(spec: &'static FloatSpec) -> impl TypedValueParser<Value = f64> {
    move |s: &str| spec.parse(s)
}

/// A flag that is a number in `spec`'s range, or `none`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Limit(Option<f64>);

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(x) => write!(f, "{x}"),
            None => f.write_str("none"),
        }
    }
}

fn limit(spec: &'static FloatSpec) -> impl TypedValueParser<Value = Limit> {
    move |s: &str| match s {
        "none" => Ok(Limit(None)),
        _ => spec.parse(s).map(|x| Limit(Some(x))),
    }
}

/// A flag that takes one of `T`'s names.
fn choice<T: Choice + Clone + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|c| c.flag_name()))
        .try_map(|s| T::from_name(&s).ok_or("not one of the possible values"))
}

/// How a run shows its progress, from `--quiet`.
fn display(quiet: bool) -> Display {
    if quiet {
        Display::Quiet
    } else {
        Display::Progress
    }
}

/// A count of at least one.
fn count<T: TryFrom<u64> + Clone + Send + Sync + 'static>() -> RangedU64ValueParser<T> {
    RangedU64ValueParser::new().range(1..)
}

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
        #[arg(long, value_parser = choice::<PhysicsProfile>(), default_value = PhysicsProfile::Box2d.flag_name())]
        profile: PhysicsProfile,
    },
    /// Run Gymnasium's heuristic and a random policy on seeds 0..N beside Gymnasium's figures.
    Fidelity {
        #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
        episodes: u64,
        #[arg(long, value_parser = choice::<PhysicsProfile>(), default_value = PhysicsProfile::Box2d.flag_name())]
        profile: PhysicsProfile,
        /// First print every episode as a JSON line (variant, seed, return, length, outcome).
        #[arg(long)]
        per_episode: bool,
    },
    /// Run the simulator as a ROS 2 node (default: /lander/sim, lock-step).
    Sim(SimArgs),
    /// Learn to land with REINFORCE over the sim node's topics, then serve the greedy policy.
    Learn(LearnArgs),
    /// Serve a saved policy (greedy) as the controller of running sim nodes.
    Control {
        #[arg(long)]
        policy: PathBuf,
        #[command(flatten)]
        landers: LandersArgs,
        #[command(flatten)]
        link: InterfaceArg,
        /// Stop after this many episodes (default: until Ctrl-C).
        #[arg(long, value_parser = count::<u64>())]
        episodes: Option<u64>,
    },
    /// Run seeded episodes through a sim node with a saved policy and report the outcomes.
    Eval {
        #[arg(long)]
        policy: PathBuf,
        #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
        episodes: u64,
        /// Episodes use seeds SEED, SEED+1, ... (Gymnasium's reset(seed)).
        #[arg(long, default_value_t = 10_000)]
        seed: u64,
        /// Sample from the policy instead of acting greedily.
        #[arg(long)]
        sample: bool,
        /// Also write each episode (seed, return, length, ending) to this CSV, to hold
        /// beside another simulator's episodes of the same seeds.
        #[arg(long)]
        episodes_csv: Option<PathBuf>,
        /// Episodes run on all these landers at once.
        #[command(flatten)]
        landers: LandersArgs,
        #[command(flatten)]
        link: InterfaceArg,
    },
    /// Gymnasium's heuristic controller as a node: labels states on its service, and with
    /// --pilot flies the landers (a demonstrator).
    Expert(ExpertArgs),
    /// Record the landers' topics (state, thrust, sim_status) into a rosbag2 bag (MCAP).
    Record(RecordArgs),
    /// Behaviour cloning: train a policy on the (state, expert action) pairs of bags.
    Clone(CloneArgs),
    /// DAgger over topics: fly the policy mixed with the expert, have `lander expert` label
    /// every visited state, aggregate, retrain, repeat.
    Dagger(DaggerArgs),
    /// Draw episodes as Gymnasium's rgb_array render does, into an animated GIF (50 fps).
    Render {
        /// A saved policy, flown greedily.
        #[arg(long, required_unless_present_any = ["heuristic", "bag"],
              conflicts_with_all = ["heuristic", "bag"])]
        policy: Option<PathBuf>,
        /// Gymnasium's heuristic flies instead of a policy.
        #[arg(long, conflicts_with = "bag")]
        heuristic: bool,
        /// Render a recorded run instead: the markers a bag holds for --namespace.
        #[arg(long)]
        bag: Option<PathBuf>,
        /// With --bag: which lander's markers (NAMESPACE/markers).
        #[arg(long, default_value = "/lander", requires = "bag")]
        namespace: String,
        /// Episodes use seeds SEED, SEED+1, ... (Gymnasium's reset(seed)).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 1, value_parser = count::<u64>())]
        episodes: u64,
        #[command(flatten)]
        lander: LanderArgs,
        /// The animation: a .gif.
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw learning curves from run CSVs (one line per file) as SVG or PNG.
    Plot {
        /// CSV files with a header row (`lander learn`'s --csv, `lander dagger`'s, ...).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The figure: .svg or .png.
        #[arg(long)]
        out: PathBuf,
        /// Column for the x axis.
        #[arg(long, default_value = "env_steps")]
        x: String,
        /// Column for the y axis.
        #[arg(long, default_value = "mean_return")]
        y: String,
        /// Trailing mean over this many rows (1: none).
        #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
        smooth: usize,
        /// Title (default: Y against X).
        #[arg(long)]
        title: Option<String>,
        /// A logarithmic x axis.
        #[arg(long)]
        log_x: bool,
    },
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
    #[arg(long, default_value_t = GRAVITY.default, allow_negative_numbers = true,
          value_parser = float(&GRAVITY), help = GRAVITY.to_string())]
    gravity: f64,
    /// Wind and turbulence, as Gymnasium's enable_wind.
    #[arg(long)]
    enable_wind: bool,
    #[arg(long, default_value_t = WIND_POWER.default, value_parser = float(&WIND_POWER),
          help = WIND_POWER.to_string())]
    wind_power: f64,
    #[arg(long, default_value_t = TURBULENCE_POWER.default,
          value_parser = float(&TURBULENCE_POWER), help = TURBULENCE_POWER.to_string())]
    turbulence_power: f64,
    /// Which solver steps the world: box2d (Box2D 2.3's own step, by hand) or rapier.
    /// (`--physics-profile` is the same: the sim node's parameter is `physics_profile`.)
    #[arg(long, alias = "physics-profile", value_parser = choice::<PhysicsProfile>(),
          default_value = PhysicsProfile::Box2d.flag_name())]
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

/// Which landers a learner or controller drives.
#[derive(clap::Args, Clone, Debug)]
struct LandersArgs {
    /// Namespace of the sim node; with several landers, NAMESPACE_0 .. NAMESPACE_{N-1}.
    /// Repeat it to drive several sim processes (`lander sim --namespace` of each), each
    /// with --landers landers.
    #[arg(long, default_values_t = ["/lander".to_string()])]
    namespace: Vec<String>,
    /// How many landers to drive at once in each namespace (one batched forward pass per
    /// step for all of them).
    #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
    landers: usize,
    /// This node's name, in the first NAMESPACE (default: the subcommand's own, e.g.
    /// learner).
    #[arg(long)]
    node_name: Option<String>,
}

/// How a learner or controller exchanges states and commands with the sims.
#[derive(clap::Args, Clone, Debug)]
struct InterfaceArg {
    /// batched: one message of states and one of commands per round, through the sim
    /// process's NAMESPACE/batch topics; per-lander: each lander's own state and thrust
    /// topics; auto: batched if a sim offers it (discovered within 1.5 s).
    #[arg(long, value_parser = choice::<Interface>(), default_value = Interface::default().flag_name())]
    interface: Interface,
}

impl LandersArgs {
    fn fleet(&self) -> Fleet {
        Fleet {
            namespaces: self.namespace.clone(),
            landers: self.landers,
        }
    }

    fn node_name(&self, default: &str) -> String {
        self.node_name
            .clone()
            .unwrap_or_else(|| default.to_string())
    }
}

/// What a training run learns with, over topics or in-process.
#[derive(clap::Args, Clone, Debug)]
struct TrainArgs {
    /// The landers are continuous (Gaussian actor) rather than discrete (categorical).
    #[arg(long)]
    continuous: bool,
    /// Environment steps to learn from.
    #[arg(long, default_value_t = 800_000, value_parser = count::<u64>())]
    total_steps: u64,
    /// Whole episodes are collected until a batch holds at least this many steps.
    #[arg(long, default_value_t = ReinforceConfig::default().steps_per_batch,
          value_parser = count::<usize>())]
    steps_per_batch: usize,
    #[arg(long, value_parser = float(&LEARNING_RATE), help = LEARNING_RATE.to_string())]
    lr: Option<f64>,
    /// linear: down to 5% of --lr at --total-steps; constant: --lr throughout.
    #[arg(long, value_parser = choice::<LrSchedule>(),
          default_value = ReinforceConfig::default().lr_schedule.flag_name())]
    lr_schedule: LrSchedule,
    /// Weigh each action by π_θ/π_b, the current policy's probability of it over the acting
    /// policy's (1 when on-policy); false gives the plain REINFORCE loss.
    #[arg(long, action = clap::ArgAction::Set, default_value_t = ReinforceConfig::default().importance_weights)]
    importance_weights: bool,
    #[arg(long, default_value_t = ReinforceConfig::default().gamma,
          value_parser = float(&GAMMA), help = GAMMA.to_string())]
    gamma: f64,
    /// Passes over the batch, each in --minibatches gradient steps (off-policy reuse of the
    /// batch; 1 with --minibatches 1: the tutorial's one step).
    #[arg(long, default_value_t = ReinforceConfig::default().epochs, value_parser = count::<usize>())]
    epochs: usize,
    /// Gradient steps per epoch: the batch, shuffled, in this many minibatches (1: the whole
    /// batch at once).
    #[arg(long, default_value_t = ReinforceConfig::default().minibatches,
          value_parser = count::<usize>())]
    minibatches: usize,
    /// Batches each update learns from: this one and the ones before it (1: this one).
    #[arg(long, default_value_t = ReinforceConfig::default().reuse_batches,
          value_parser = count::<usize>())]
    reuse_batches: usize,
    /// Truncate each importance weight at this value, >= 1, with --clip-ratio none (none: no
    /// truncation).
    #[arg(long, value_parser = limit(&MAX_WEIGHT),
          default_value_t = Limit(ReinforceConfig::default().max_weight))]
    max_weight: Limit,
    /// Stop a batch's epochs once the mean KL divergence from the policy the update started
    /// from passes this, > 0 (none: all epochs run).
    #[arg(long, value_parser = limit(&TARGET_KL),
          default_value_t = Limit(ReinforceConfig::default().target_kl))]
    target_kl: Limit,
    #[arg(long, value_parser = float(&ENTROPY_COEF), help = ENTROPY_COEF.to_string())]
    entropy_coef: Option<f64>,
    /// PPO's clipped surrogate: the importance ratio's gain is cut at 1 ± this, in (0, 1)
    /// (none: the weighted loss, truncated at --max-weight).
    #[arg(long, value_parser = limit(&CLIP_RATIO),
          default_value_t = Limit(ReinforceConfig::default().clip_ratio))]
    clip_ratio: Limit,
    /// The policy the clip keeps each step near: update-start (the policy the update
    /// started from, each sample weighted by its probability over the acting policy's: the
    /// decoupled objective) or acting (the policy that took the action, PPO as first
    /// written).
    #[arg(long, value_parser = choice::<ClipAround>(),
          default_value = ReinforceConfig::default().clip_around.flag_name())]
    clip_around: ClipAround,
    /// Generalised advantage estimation's λ, in [0, 1], with --baseline value (none: the
    /// reward-to-go minus V; the default for the discrete lander, 0.95 for the continuous
    /// one with the value baseline).
    #[arg(long, value_parser = limit(&GAE_LAMBDA))]
    gae_lambda: Option<Limit>,
    #[arg(long, default_value_t = ReinforceConfig::default().entropy_until,
          value_parser = float(&ENTROPY_UNTIL), help = ENTROPY_UNTIL.to_string())]
    entropy_until: f64,
    /// What the advantage is measured against: mean (the batch's mean return, the
    /// tutorial's) or value (a learned state value V(s)).
    #[arg(long, value_parser = choice::<Baseline>(),
          default_value = ReinforceConfig::default().baseline.flag_name())]
    baseline: Baseline,
    /// Greedy evaluation on the validation seeds every this many updates, and after the
    /// last (0: none); the best one is kept as POLICY-best.
    #[arg(long, default_value_t = 10)]
    eval_every: u64,
    /// Validation episodes per evaluation, seeds --eval-seed, --eval-seed + 1, ...
    #[arg(long, default_value_t = 10, value_parser = count::<u64>())]
    eval_episodes: u64,
    /// First validation seed (10000.. stays for reporting).
    #[arg(long, default_value_t = 20_000)]
    eval_seed: u64,
    /// Write a checkpoint every this many updates (and at the end).
    #[arg(long, default_value_t = 10, value_parser = count::<u64>())]
    checkpoint_every: u64,
    /// Fly the next batch while each update runs on a thread of its own, so the landers
    /// never wait for an update: each batch but the first then comes from the policy one
    /// update old, and the importance weights (with the clip) correct for it. false: the
    /// landers wait, and every batch is flown by the policy it updates.
    #[arg(long, action = clap::ArgAction::Set, default_value_t = true)]
    overlap_updates: bool,
    /// Intra-op threads of libtorch (1 avoids libgomp's spin-waiting).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(i32).range(1..))]
    torch_threads: i32,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl TrainArgs {
    fn reinforce(&self) -> ReinforceConfig {
        let defaults = ReinforceConfig::defaults_for(ActorKind::for_continuous(self.continuous));
        ReinforceConfig {
            gamma: self.gamma,
            learning_rate: self.lr.unwrap_or(defaults.learning_rate),
            lr_schedule: self.lr_schedule,
            steps_per_batch: self.steps_per_batch,
            importance_weights: self.importance_weights,
            epochs: self.epochs,
            minibatches: self.minibatches,
            reuse_batches: self.reuse_batches,
            max_weight: self.max_weight.0,
            target_kl: self.target_kl.0,
            baseline: self.baseline,
            entropy_coef: self.entropy_coef.unwrap_or(defaults.entropy_coef),
            entropy_until: self.entropy_until,
            clip_ratio: self.clip_ratio.0,
            clip_around: self.clip_around,
            // The default λ goes with the value baseline it needs.
            gae_lambda: match self.gae_lambda {
                Some(Limit(lambda)) => lambda,
                None if self.baseline == Baseline::Value => defaults.gae_lambda,
                None => None,
            },
        }
    }

    fn eval(&self) -> EvalSchedule {
        EvalSchedule::new(self.eval_every, self.eval_seed, self.eval_episodes)
    }

    fn display(&self) -> Display {
        display(self.quiet)
    }
}

#[derive(clap::Args, Clone, Debug)]
struct LearnArgs {
    #[command(flatten)]
    landers: LandersArgs,
    #[command(flatten)]
    link: InterfaceArg,
    #[command(flatten)]
    train: TrainArgs,
    /// Seeds the network's initial weights and the action sampling.
    #[arg(long, default_value_t = 0)]
    seed: i64,
    /// Checkpoint path: writes POLICY.safetensors and POLICY.json (and POLICY-best.*).
    #[arg(long, default_value = "runs/policy")]
    policy: PathBuf,
    /// Continue the run saved at --policy.
    #[arg(long)]
    resume: bool,
    /// Start from this policy's actor (a cloned or DAgger policy, or any checkpoint), with a
    /// fresh critic and optimizer.
    #[arg(long, conflicts_with = "resume")]
    init_from: Option<PathBuf>,
    #[arg(long, requires = "init_from", default_value_t = INIT_TEMPERATURE.default,
          value_parser = float(&INIT_TEMPERATURE), help = INIT_TEMPERATURE.to_string())]
    init_temperature: f64,
    /// CSV log, one row per update (the README lists the columns).
    #[arg(long, default_value = "runs/progress.csv")]
    csv: PathBuf,
    #[arg(long, default_value = "/lander/learner/stats")]
    stats_topic: String,
    /// After training, serve the greedy policy for this many episodes, print the result
    /// and exit (default: serve until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    serve_episodes: Option<u64>,
    /// Which policy to serve: best (the best greedy evaluation's) or latest.
    #[arg(long, value_parser = choice::<Serve>(), default_value = Serve::Best.flag_name())]
    serve: Serve,
}

/// How behaviour cloning trains (`lander clone`, and each DAgger iteration).
#[derive(clap::Args, Clone, Debug)]
struct CloneTrainArgs {
    /// Passes over the training pairs.
    #[arg(long, default_value_t = CloneConfig::default().epochs, value_parser = count::<usize>())]
    epochs: usize,
    /// Pairs per Adam step.
    #[arg(long, default_value_t = CloneConfig::default().minibatch, value_parser = count::<usize>())]
    minibatch: usize,
    #[arg(long, default_value_t = CLONE_LEARNING_RATE.default,
          value_parser = float(&CLONE_LEARNING_RATE), help = CLONE_LEARNING_RATE.to_string())]
    lr: f64,
    /// linear: down to 5% of --lr at the last Adam step; constant: --lr throughout.
    #[arg(long, value_parser = choice::<LrSchedule>(),
          default_value = CloneConfig::default().lr_schedule.flag_name())]
    lr_schedule: LrSchedule,
    #[arg(long, default_value_t = VALIDATION_FRACTION.default,
          value_parser = float(&VALIDATION_FRACTION), help = VALIDATION_FRACTION.to_string())]
    validation_fraction: f64,
    /// Seeds the network's initial weights, the validation split and the shuffles.
    #[arg(long, default_value_t = 0)]
    seed: i64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl CloneTrainArgs {
    fn config(&self) -> CloneConfig {
        CloneConfig {
            epochs: self.epochs,
            minibatch: self.minibatch,
            learning_rate: self.lr,
            lr_schedule: self.lr_schedule,
            validation_fraction: self.validation_fraction,
        }
    }

    fn display(&self) -> Display {
        display(self.quiet)
    }
}

#[derive(clap::Args, Clone, Debug)]
struct ExpertArgs {
    #[command(flatten)]
    landers: LandersArgs,
    #[command(flatten)]
    link: InterfaceArg,
    /// Fly the landers (otherwise the expert only answers label requests).
    #[arg(long)]
    pilot: bool,
    /// The landers are continuous (what --pilot flies; labels carry both action spaces).
    #[arg(long)]
    continuous: bool,
    /// The labelling service (lander_msgs/srv/Label).
    #[arg(long, default_value = "/lander/expert/label")]
    label_service: String,
    /// As a pilot, fly the episodes of seeds SEED, SEED+1, ... (Gymnasium's reset(seed)),
    /// one reset each (default: fly on from wherever the landers are).
    #[arg(long)]
    seed: Option<u64>,
    /// As a pilot, stop after this many episodes (default: until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    episodes: Option<u64>,
    /// As a pilot with --seed, also write each episode (seed, return, length, ending) to
    /// this CSV as it ends.
    #[arg(long)]
    episodes_csv: Option<PathBuf>,
}

#[derive(clap::Args, Clone, Debug)]
struct RecordArgs {
    #[command(flatten)]
    landers: LandersArgs,
    /// The bag to write (a new directory).
    #[arg(long)]
    out: PathBuf,
    /// Stop once this many episodes have ended (default: until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    episodes: Option<u64>,
    /// The learner's statistics, recorded beside the landers' topics.
    #[arg(long, default_value = "/lander/learner/stats")]
    stats_topic: String,
}

#[derive(clap::Args, Clone, Debug)]
struct CloneArgs {
    /// Bags of demonstrations (from `lander record` or `lander dagger`).
    #[arg(long, required = true, num_args = 1..)]
    demos: Vec<PathBuf>,
    /// Checkpoint to write (POLICY.safetensors and POLICY.json).
    #[arg(long)]
    policy: PathBuf,
    /// Clone a continuous (Gaussian) actor from continuous demonstrations.
    #[arg(long)]
    continuous: bool,
    /// Learn from the first this many pairs, in recording order (default: all).
    #[arg(long, value_parser = count::<usize>())]
    max_pairs: Option<usize>,
    /// CSV log, one row per epoch.
    #[arg(long, default_value = "runs/clone.csv")]
    csv: PathBuf,
    #[command(flatten)]
    train: CloneTrainArgs,
}

#[derive(clap::Args, Clone, Debug)]
struct DaggerArgs {
    #[command(flatten)]
    landers: LandersArgs,
    #[command(flatten)]
    link: InterfaceArg,
    /// The landers are continuous (Gaussian actor).
    #[arg(long)]
    continuous: bool,
    /// The expert's labelling service.
    #[arg(long, default_value = "/lander/expert/label")]
    label_service: String,
    /// Checkpoint of the latest policy; the one after each iteration is also kept as
    /// POLICY-<labels>.
    #[arg(long, default_value = "runs/dagger")]
    policy: PathBuf,
    /// The aggregated dataset, written as a bag (a new directory).
    #[arg(long, default_value = "runs/dagger-bag")]
    bag: PathBuf,
    /// Labels in the aggregate at the end of each iteration (increasing totals).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,2000,5000,10000,20000"
    )]
    labels: Vec<usize>,
    #[arg(long, default_value_t = BETA0.default, value_parser = float(&BETA0), help = BETA0.to_string())]
    beta0: f64,
    #[arg(long, default_value_t = BETA_DECAY.default, value_parser = float(&BETA_DECAY),
          help = BETA_DECAY.to_string())]
    beta_decay: f64,
    /// Greedy episodes after each iteration, on seeds --eval-seed, --eval-seed + 1, ...
    #[arg(long, default_value_t = 10)]
    eval_episodes: u64,
    #[arg(long, default_value_t = 20_000)]
    eval_seed: u64,
    /// Bags whose pairs start the aggregate (a previous run's bag, to resume it).
    #[arg(long, num_args = 1..)]
    demos: Vec<PathBuf>,
    /// CSV log, one row per iteration.
    #[arg(long, default_value = "runs/dagger.csv")]
    csv: PathBuf,
    #[command(flatten)]
    train: CloneTrainArgs,
}

#[derive(clap::Args, Clone, Debug)]
struct SimArgs {
    #[command(flatten)]
    lander: LanderArgs,
    /// lock-step: steps when the command answering the last state arrives; real-time:
    /// steps at --rate with the newest command.
    #[arg(long, value_parser = choice::<Mode>(), default_value = Mode::LockStep.flag_name())]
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
    /// visualization_msgs/MarkerArray for RViz and Foxglove (frame "map", metres).
    #[arg(long, default_value = "markers")]
    markers_topic: String,
    /// No markers.
    #[arg(long)]
    no_markers: bool,
    /// No /clock: another sim process on the graph publishes it (one clock per graph).
    #[arg(long)]
    no_clock: bool,
    #[arg(long, default_value_t = MARKERS_HZ.default, value_parser = float(&MARKERS_HZ),
          help = MARKERS_HZ.to_string())]
    markers_hz: f64,
    #[arg(long, default_value_t = RATE.default, value_parser = float(&RATE), help = RATE.to_string())]
    rate: f64,
    #[arg(long, default_value_t = COMMAND_TIMEOUT.default, value_parser = float(&COMMAND_TIMEOUT),
          help = COMMAND_TIMEOUT.to_string())]
    command_timeout: f64,
    /// Host this many landers, in NAMESPACE_0 .. NAMESPACE_{N-1} (seeds SEED, SEED+1, ...).
    #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
    landers: usize,
    /// Real-time: take every publisher's commands (by default the first to command an
    /// episode owns the lander until it is silent for --command-timeout).
    #[arg(long)]
    any_commander: bool,
}

#[derive(Subcommand)]
enum Bench {
    /// In-process steps/s of the simulator core on one thread (random actions, auto reset).
    Sim {
        /// Steps per profile.
        #[arg(long, default_value_t = 200_000, value_parser = count::<u64>())]
        steps: u64,
    },
    /// Lock-step steps/s over DDS (sim node and a Rust client in this process, loopback
    /// only) beside the in-process figure of the same policy.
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
struct BenchLearnArgs {
    #[command(flatten)]
    train: TrainArgs,
    /// Training seeds, one run each.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    seeds: Vec<i64>,
    /// In-process landers stepping together (as `lander sim --landers`).
    #[arg(long, default_value_t = 16, value_parser = count::<usize>())]
    landers: usize,
    /// Checkpoints and CSVs go here, SEED/policy and SEED/progress.csv.
    #[arg(long, default_value = "runs/bench-learn")]
    out: PathBuf,
    /// Report episodes on seeds --report-seed, --report-seed + 1, ...
    #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
    report_episodes: u64,
    #[arg(long, default_value_t = 10_000)]
    report_seed: u64,
    #[arg(long, value_parser = choice::<Serve>(), default_value = Serve::Best.flag_name())]
    serve: Serve,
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

fn fidelity_table(episodes: u64, profile: PhysicsProfile, per_episode: bool) -> Result<()> {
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

fn sim(args: SimArgs) -> Result<()> {
    let options = |i: usize| SimNodeOptions {
        namespace: lander::ros::collector::lander_namespace(&args.namespace, i, args.landers),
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
        index: i,
        any_commander: args.any_commander,
        ..Default::default()
    };
    // Bad options are refused before DDS starts.
    options(0).validate()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let context = RosEnv::from_env()?.context()?;
    let options = (0..args.landers).map(options).collect();
    runtime.block_on(lander::ros::sim_batch::run_process(
        context,
        options,
        &args.namespace,
        stop_signal(),
    ))?;
    Ok(())
}

fn print_report(what: &str, r: &EvalReport) -> Result<()> {
    out!(
        "{what}: {} episodes, mean return {:.1} (std {:.1}), landed {:.0}%, crashed {:.0}%, truncated {:.0}%, mean length {:.0}",
        r.episodes,
        r.mean_return,
        r.std_return,
        100.0 * r.landed,
        100.0 * r.crashed,
        100.0 * r.truncated,
        r.mean_length
    );
    out!("{}", serde_json::to_string(r)?);
    Ok(())
}

fn ros_runtime() -> Result<(tokio::runtime::Runtime, ros2_client::Context)> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    Ok((runtime, RosEnv::from_env()?.context()?))
}

fn learn(a: LearnArgs) -> Result<()> {
    let t = &a.train;
    let options = LearnOptions {
        reinforce: t.reinforce(),
        total_steps: t.total_steps,
        seed: a.seed,
        continuous: t.continuous,
        node_name: a.landers.node_name("learner"),
        fleet: a.landers.fleet(),
        interface: a.link.interface,
        policy: a.policy,
        resume: a.resume,
        init_from: a.init_from.map(|path| InitFrom {
            path,
            temperature: a.init_temperature,
        }),
        checkpoint_every: t.checkpoint_every,
        overlap: t.overlap_updates,
        eval: t.eval(),
        csv: Some(a.csv),
        stats_topic: a.stats_topic,
        serve_episodes: a.serve_episodes,
        serve: a.serve,
        display: t.display(),
    };
    // Bad options are refused before DDS starts.
    options.validate()?;
    let (runtime, context) = ros_runtime()?;
    let report = runtime.block_on(async {
        tch::set_num_threads(a.train.torch_threads);
        learner_node::learn(&context, &options, stop_signal()).await
    })?;
    match report {
        Some(report) => print_report(
            &format!("served policy ({}, greedy)", a.serve.name()),
            &report,
        ),
        None => Ok(()),
    }
}

/// A node subcommand's ROS identity: its node name by default, and the names `-r` remaps.
fn ros_mapping(command: &str) -> Option<Mapping<'_>> {
    let (node, remaps): (&str, &[(&str, &str)]) = match command {
        "sim" => (
            "sim",
            &[
                ("state", "--state-topic"),
                ("thrust", "--command-topic"),
                ("sim_status", "--status-topic"),
                ("reset", "--reset-service"),
                ("markers", "--markers-topic"),
            ],
        ),
        "learn" => ("learner", &[("lander/learner/stats", "--stats-topic")]),
        "control" => ("controller", &[]),
        "eval" => ("evaluator", &[]),
        "expert" => ("expert", &[("lander/expert/label", "--label-service")]),
        "dagger" => ("dagger", &[("lander/expert/label", "--label-service")]),
        "record" => ("recorder", &[]),
        _ => return None,
    };
    Some(Mapping {
        command,
        namespace: "/lander",
        node,
        remaps,
    })
}

/// A subcommand's flags, read from clap.
struct ClapFlags<'a>(&'a clap::Command);

impl ClapFlags<'_> {
    fn arg(&self, long: &str) -> Option<&clap::Arg> {
        self.0.get_arguments().find(|a| {
            a.get_long() == Some(long) || a.get_all_aliases().is_some_and(|all| all.contains(&long))
        })
    }
}

impl Flags for ClapFlags<'_> {
    fn kind(&self, long: &str) -> Option<bool> {
        self.arg(long)
            .map(|a| matches!(a.get_action(), clap::ArgAction::SetTrue))
    }

    /// ROS parameters spell choices with underscores (`real_time`), the flags with dashes.
    fn spelling(&self, long: &str, value: String) -> String {
        let choices = self
            .arg(long)
            .map(|a| a.get_possible_values())
            .unwrap_or_default();
        let dashed = value.replace('_', "-");
        if !choices.iter().any(|c| c.matches(&value, false))
            && choices.iter().any(|c| c.matches(&dashed, false))
        {
            dashed
        } else {
            value
        }
    }
}

/// The command line, with a `--ros-args` section (as `ros2 run` and `ros2 launch` pass it)
/// turned into the flags it means, placed right after the subcommand: they are checked even
/// when `--help` follows, and flags given outside `--ros-args` win over them.
fn command_line() -> Result<Cli> {
    let (mut argv, ros) = ros_args::split(std::env::args().collect())?;
    let mut command = Cli::command().mut_subcommands(|s| s.args_override_self(true));
    if ros != RosArgs::default() {
        let name = argv.get(1).cloned().unwrap_or_default();
        let mapping = ros_mapping(&name)
            .with_context(|| format!("--ros-args: `lander {name}` is not a node"))?;
        let sub = command
            .find_subcommand(&name)
            .expect("every mapped name is a subcommand");
        let flags = ros_args::to_flags(&ros, &mapping, &ClapFlags(sub))?;
        argv.splice(2..2, flags);
    }
    let matches = command
        .try_get_matches_from_mut(argv)
        .unwrap_or_else(|e| e.exit());
    Ok(Cli::from_arg_matches(&matches)?)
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
    match command_line()?.command {
        Command::Sim(args) => sim(args),
        Command::Learn(args) => learn(args),
        Command::Control {
            policy,
            landers,
            link,
            episodes,
        } => {
            tch::set_num_threads(1);
            let loaded = lander::learn::checkpoint::load(&policy)?;
            let (runtime, context) = ros_runtime()?;
            let report = runtime.block_on(learner_node::control(
                &context,
                &loaded,
                (
                    &landers.fleet(),
                    &landers.node_name("controller"),
                    link.interface,
                ),
                episodes,
            ))?;
            print_report("controller", &report)
        }
        Command::Eval {
            policy,
            episodes,
            seed,
            sample,
            episodes_csv,
            landers,
            link,
        } => {
            tch::set_num_threads(1);
            let (learner, _) = lander::learn::checkpoint::load(&policy)?;
            // A path that cannot be written fails before any episode flies.
            let mut rows = episodes_csv
                .as_deref()
                .map(|p| CsvLog::open(p, false))
                .transpose()?;
            let (runtime, context) = ros_runtime()?;
            let done = runtime.block_on(learner_node::eval(
                &context,
                &learner,
                (
                    &landers.fleet(),
                    &landers.node_name("evaluator"),
                    link.interface,
                ),
                episodes,
                seed,
                sample,
            ))?;
            if let Some(rows) = rows.as_mut() {
                for (s, f) in (seed..).zip(&done) {
                    rows.write(&EpisodeRow::new(s, f))?;
                }
            }
            let report = EvalReport::from_episodes(&done);
            print_report(
                if sample {
                    "sampled policy"
                } else {
                    "greedy policy"
                },
                &report,
            )
        }
        Command::Expert(a) => expert(a),
        Command::Record(a) => record(a),
        Command::Clone(a) => clone(a),
        Command::Dagger(a) => dagger(a),
        Command::Render {
            bag: Some(bag),
            namespace,
            out,
            ..
        } => {
            let frames = lander::render::render_bag(&bag, &namespace, &out)?;
            out!(
                "wrote {} ({frames} frames from {})",
                out.display(),
                bag.display()
            );
            Ok(())
        }
        Command::Render {
            policy,
            seed,
            episodes,
            lander,
            out,
            ..
        } => render(policy.as_deref(), seed, episodes, &lander.config(), &out),
        Command::Plot {
            files,
            out,
            x,
            y,
            smooth,
            title,
            log_x,
        } => {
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
        Command::Replay { files, profile } => replay(&files, profile),
        Command::Fidelity {
            episodes,
            profile,
            per_episode,
        } => fidelity_table(episodes, profile, per_episode),
        Command::Bench {
            what: Bench::Sim { steps },
        } => bench_sim(steps),
        Command::Bench {
            what:
                Bench::Topics {
                    steps,
                    landers,
                    sims,
                },
        } => match landers {
            None => bench_topics(steps),
            Some(n) => bench_fleet(steps, n, sims),
        },
        Command::Bench {
            what: Bench::Learn(args),
        } => bench_learn(*args),
    }
}

fn render(
    policy: Option<&std::path::Path>,
    seed: u64,
    episodes: u64,
    config: &LanderConfig,
    out: &std::path::Path,
) -> Result<()> {
    use lander::render::{render_episodes, Pilot};
    tch::set_num_threads(1);
    let loaded = policy.map(lander::learn::checkpoint::load).transpose()?;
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

/// Completes on SIGINT (Ctrl-C) or SIGTERM (what `kill`, systemd and `ros2 launch` send):
/// every long-running subcommand ends cleanly on either.
async fn stop_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        },
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

fn expert(a: ExpertArgs) -> Result<()> {
    let options = ExpertOptions {
        node_name: a.landers.node_name("expert"),
        fleet: a.landers.fleet(),
        interface: a.link.interface,
        pilot: a.pilot,
        continuous: a.continuous,
        label_service: a.label_service,
        seed: a.seed,
        episodes: a.episodes,
        episodes_csv: a.episodes_csv,
    };
    let (runtime, context) = ros_runtime()?;
    let report = runtime.block_on(expert_node::run(&context, &options, stop_signal()))?;
    if options.pilot {
        print_report("expert pilot", &report)?;
    }
    Ok(())
}

fn record(a: RecordArgs) -> Result<()> {
    let options = RecordOptions {
        node_name: a.landers.node_name("recorder"),
        fleet: a.landers.fleet(),
        out: a.out,
        episodes: a.episodes,
        stats_topic: a.stats_topic,
        patience: std::time::Duration::from_secs(10),
    };
    let (runtime, context) = ros_runtime()?;
    let report = runtime.block_on(recorder::record(&context, &options, stop_signal()))?;
    out!(
        "recorded {} messages, {} episodes ended, into {}",
        report.messages,
        report.episodes_ended,
        report.bag.display()
    );
    out!("{}", serde_json::to_string(&report)?);
    Ok(())
}

fn clone(a: CloneArgs) -> Result<()> {
    tch::set_num_threads(1);
    let report = imitation::clone(&CloneOptions {
        demos: a.demos,
        policy: a.policy,
        continuous: a.continuous,
        max_pairs: a.max_pairs,
        clone: a.train.config(),
        seed: a.train.seed,
        csv: Some(a.csv),
        display: a.train.display(),
    })?;
    let last = report.epochs.last().expect("at least one epoch");
    out!(
        "cloned {} pairs into {}: train NLL {:.4}, validation NLL {:.4}",
        report.pairs,
        report.policy.display(),
        last.train_nll,
        last.validation_nll
    );
    out!("{}", serde_json::to_string(last)?);
    Ok(())
}

fn dagger(a: DaggerArgs) -> Result<()> {
    let options = DaggerOptions {
        node_name: a.landers.node_name("dagger"),
        fleet: a.landers.fleet(),
        interface: a.link.interface,
        continuous: a.continuous,
        label_service: a.label_service,
        policy: a.policy,
        bag: a.bag,
        label_totals: a.labels,
        beta0: a.beta0,
        beta_decay: a.beta_decay,
        clone: a.train.config(),
        seed: a.train.seed,
        eval_seeds: (a.eval_seed..a.eval_seed + a.eval_episodes).collect(),
        demos: a.demos,
        csv: Some(a.csv),
        display: a.train.display(),
    };
    // Bad options are refused before DDS starts.
    options.validate()?;
    tch::set_num_threads(1);
    let (runtime, context) = ros_runtime()?;
    let report = runtime.block_on(imitation::dagger(&context, &options, stop_signal()))?;
    if report.stopped {
        eprintln!("stopped; the bag holds every label so far");
    }
    out!(
        "DAgger: {} iterations, bag {}",
        report.iterations.len(),
        report.bag.display()
    );
    out!("{}", serde_json::to_string(&report)?);
    Ok(())
}

fn bench_fleet(steps: u64, landers: usize, sims: usize) -> Result<()> {
    tch::set_num_threads(1);
    let f = lander::ros::bench::bench_fleet(steps, landers, sims)?;
    out!(
        "{landers} landers through the batch endpoint: {:.0} steps/s (round trip median {:.0} µs, \
         p99 {:.0} µs); on their own topics: {:.0} steps/s; in-process with the same policy: \
         {:.0} steps/s; ratio {:.3}",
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

fn bench_topics(steps: u64) -> Result<()> {
    let f = lander::ros::bench::bench_topics(steps)?;
    out!(
        "lock-step over DDS: {:.0} steps/s (round trip median {:.0} µs, p99 {:.0} µs); \
         in-process: {:.0} steps/s; ratio {:.4}",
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
    let options = lander::local::BenchOptions {
        reinforce: t.reinforce(),
        lander: config,
        landers: a.landers,
        total_steps: t.total_steps,
        checkpoint_every: t.checkpoint_every,
        overlap: t.overlap_updates,
        eval: t.eval(),
        serve: a.serve,
        report_seeds: (a.report_seed..a.report_seed + a.report_episodes).collect(),
        display: t.display(),
    };
    let mut runs = Vec::new();
    for &seed in &a.seeds {
        let run = lander::local::bench_run(&options, seed, &a.out.join(seed.to_string()))?;
        out!("{}", run.summary());
        runs.push(run);
    }
    out!(
        "{}",
        serde_json::to_string(&lander::local::BenchSummary::new(runs))?
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `-p NAME:=VALUE` and parameter files reach every parameter the sim node declares.
    #[test]
    fn every_sim_parameter_has_a_flag_for_ros_args() {
        let cli = Cli::command();
        let sim = ClapFlags(cli.find_subcommand("sim").unwrap());
        for p in &lander::ros::sim_node::PARAMETERS {
            assert!(sim.kind(&p.name.replace('_', "-")).is_some(), "{}", p.name);
        }
        assert_eq!(sim.spelling("mode", "real_time".into()), "real-time");
        assert_eq!(sim.spelling("gravity", "-9.5".into()), "-9.5");
    }

    /// `--target-kl` had no default on the command line, so `lander learn` ran without the
    /// KL stop that `ReinforceConfig::default()` has (and diverged over topics).
    #[test]
    fn regression_the_command_line_defaults_are_the_library_defaults() {
        let learn = |flags: &[&str]| {
            let args = ["lander", "learn"].iter().chain(flags);
            let Command::Learn(a) = Cli::parse_from(args).command else {
                panic!("learn")
            };
            a.train.reinforce()
        };
        assert_eq!(learn(&[]), ReinforceConfig::default());
        let Command::Bench {
            what: Bench::Learn(b),
        } = Cli::parse_from(["lander", "bench", "learn"]).command
        else {
            panic!("bench learn")
        };
        assert_eq!(b.train.reinforce(), ReinforceConfig::default());
        // The continuous lander's own: its rate, GAE, no entropy bonus.
        let gaussian = ReinforceConfig::defaults_for(ActorKind::Gaussian);
        assert_eq!(learn(&["--continuous"]), gaussian);
        assert_eq!(
            (
                gaussian.learning_rate,
                gaussian.gae_lambda,
                gaussian.entropy_coef
            ),
            (2e-3, Some(0.95), 0.0)
        );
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
