//! The imitation subcommands: `lander expert` (Gymnasium's heuristic as labeller and
//! pilot), `lander record` (topics into a bag), `lander clone` (behaviour cloning from bags)
//! and `lander dagger` (DAgger over the topics).
use std::path::PathBuf;

use anyhow::Result;
use lander::learn::config::LrSchedule;
use lander::learn::imitation::{
    CloneConfig, BETA0, BETA_DECAY, CLONE_LEARNING_RATE, VALIDATION_FRACTION,
};
use lander::learn::run_log::Display;
use lander::ros::bags::recorder::{self, RecordOptions};
use lander::ros::imitation::expert::{self, ExpertOptions};
use lander::ros::imitation::learning::{self, CloneOptions, DaggerOptions};
use lander::spec::Choice;

use super::args::{choice, count, display, float, InterfaceArg, LandersArgs};
use super::{print_report, ros_runtime, stop_signal};

/// How behaviour cloning trains (`lander clone`, and each DAgger iteration).
#[derive(clap::Args, Clone, Debug)]
pub struct CloneTrainArgs {
    /// Passes over the training pairs.
    #[arg(long, default_value_t = CloneConfig::default().epochs, value_parser = count::<usize>())]
    pub epochs: usize,
    /// Pairs per Adam step.
    #[arg(long, default_value_t = CloneConfig::default().minibatch, value_parser = count::<usize>())]
    pub minibatch: usize,
    #[arg(long, default_value_t = CLONE_LEARNING_RATE.default,
          value_parser = float(&CLONE_LEARNING_RATE), help = CLONE_LEARNING_RATE.to_string())]
    pub lr: f64,
    /// linear: down to 5% of --lr at the last Adam step; constant: --lr throughout.
    #[arg(long, value_parser = choice::<LrSchedule>(),
          default_value = CloneConfig::default().lr_schedule.flag_name())]
    pub lr_schedule: LrSchedule,
    #[arg(long, default_value_t = VALIDATION_FRACTION.default,
          value_parser = float(&VALIDATION_FRACTION), help = VALIDATION_FRACTION.to_string())]
    pub validation_fraction: f64,
    /// Seeds the network's initial weights, the validation split and the shuffles.
    #[arg(long, default_value_t = 0)]
    pub seed: i64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl CloneTrainArgs {
    pub fn config(&self) -> CloneConfig {
        CloneConfig {
            epochs: self.epochs,
            minibatch: self.minibatch,
            learning_rate: self.lr,
            lr_schedule: self.lr_schedule,
            validation_fraction: self.validation_fraction,
        }
    }

    pub fn display(&self) -> Display {
        display(self.quiet)
    }
}

#[derive(clap::Args, Clone, Debug)]
pub struct ExpertArgs {
    #[command(flatten)]
    pub landers: LandersArgs,
    #[command(flatten)]
    pub link: InterfaceArg,
    /// Fly the landers (otherwise the expert only answers label requests).
    #[arg(long)]
    pub pilot: bool,
    /// The landers are continuous (what --pilot flies; labels carry both action spaces).
    #[arg(long)]
    pub continuous: bool,
    /// The labelling service (lander_msgs/srv/Label).
    #[arg(long, default_value = "/lander/expert/label")]
    pub label_service: String,
    /// As a pilot, fly the episodes of seeds SEED, SEED+1, ... (Gymnasium's reset(seed)),
    /// one reset each (default: fly on from wherever the landers are).
    #[arg(long)]
    pub seed: Option<u64>,
    /// As a pilot, stop after this many episodes (default: until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    pub episodes: Option<u64>,
    /// As a pilot with --seed, also write each episode (seed, return, length, ending) to
    /// this CSV as it ends.
    #[arg(long)]
    pub episodes_csv: Option<PathBuf>,
}

#[derive(clap::Args, Clone, Debug)]
pub struct RecordArgs {
    #[command(flatten)]
    pub landers: LandersArgs,
    /// The bag to write (a new directory).
    #[arg(long)]
    pub out: PathBuf,
    /// Stop once this many episodes have ended (default: until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    pub episodes: Option<u64>,
    /// The learner's statistics, recorded beside the landers' topics.
    #[arg(long, default_value = "/lander/learner/stats")]
    pub stats_topic: String,
}

#[derive(clap::Args, Clone, Debug)]
pub struct CloneArgs {
    /// Bags of demonstrations (from `lander record` or `lander dagger`).
    #[arg(long, required = true, num_args = 1..)]
    pub demos: Vec<PathBuf>,
    /// Checkpoint to write (POLICY.safetensors and POLICY.json).
    #[arg(long)]
    pub policy: PathBuf,
    /// Clone a continuous (Gaussian) actor from continuous demonstrations.
    #[arg(long)]
    pub continuous: bool,
    /// Learn from the first this many pairs, in recording order (default: all).
    #[arg(long, value_parser = count::<usize>())]
    pub max_pairs: Option<usize>,
    /// CSV log, one row per epoch.
    #[arg(long, default_value = "runs/clone.csv")]
    pub csv: PathBuf,
    /// Also write every epoch's numbers as TensorBoard scalars (x = epoch) into this folder.
    #[arg(long)]
    pub tensorboard: Option<PathBuf>,
    #[command(flatten)]
    pub train: CloneTrainArgs,
}

#[derive(clap::Args, Clone, Debug)]
pub struct DaggerArgs {
    #[command(flatten)]
    pub landers: LandersArgs,
    #[command(flatten)]
    pub link: InterfaceArg,
    /// The landers are continuous (Gaussian actor).
    #[arg(long)]
    pub continuous: bool,
    /// The expert's labelling service.
    #[arg(long, default_value = "/lander/expert/label")]
    pub label_service: String,
    /// Checkpoint of the latest policy; the one after each iteration is also kept as
    /// POLICY-<labels>.
    #[arg(long, default_value = "runs/dagger")]
    pub policy: PathBuf,
    /// The aggregated dataset, written as a bag (a new directory).
    #[arg(long, default_value = "runs/dagger-bag")]
    pub bag: PathBuf,
    /// Labels in the aggregate at the end of each iteration (increasing totals).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,2000,5000,10000,20000"
    )]
    pub labels: Vec<usize>,
    #[arg(long, default_value_t = BETA0.default, value_parser = float(&BETA0), help = BETA0.to_string())]
    beta0: f64,
    #[arg(long, default_value_t = BETA_DECAY.default, value_parser = float(&BETA_DECAY),
          help = BETA_DECAY.to_string())]
    pub beta_decay: f64,
    /// Greedy episodes after each iteration, on seeds --eval-seed, --eval-seed + 1, ...
    #[arg(long, default_value_t = 10)]
    pub eval_episodes: u64,
    #[arg(long, default_value_t = 20_000)]
    pub eval_seed: u64,
    /// Bags whose pairs start the aggregate (a previous run's bag, to resume it).
    #[arg(long, num_args = 1..)]
    pub demos: Vec<PathBuf>,
    /// CSV log, one row per iteration.
    #[arg(long, default_value = "runs/dagger.csv")]
    pub csv: PathBuf,
    /// Also write every iteration's numbers as TensorBoard scalars (x = iteration) into this
    /// folder.
    #[arg(long)]
    pub tensorboard: Option<PathBuf>,
    #[command(flatten)]
    pub train: CloneTrainArgs,
}

pub fn expert(a: ExpertArgs) -> Result<()> {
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
    let (runtime, context) = ros_runtime(a.landers.enclave.enclave.as_deref())?;
    let report = runtime.block_on(expert::run(&context, &options, stop_signal()))?;
    if options.pilot {
        print_report("expert pilot", &report)?;
    }
    Ok(())
}

pub fn record(a: RecordArgs) -> Result<()> {
    let options = RecordOptions {
        node_name: a.landers.node_name("recorder"),
        fleet: a.landers.fleet(),
        out: a.out,
        episodes: a.episodes,
        stats_topic: a.stats_topic,
        patience: std::time::Duration::from_secs(10),
    };
    let (runtime, context) = ros_runtime(a.landers.enclave.enclave.as_deref())?;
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

pub fn clone(a: CloneArgs) -> Result<()> {
    tch::set_num_threads(1);
    let report = learning::clone(&CloneOptions {
        demos: a.demos,
        policy: a.policy,
        continuous: a.continuous,
        max_pairs: a.max_pairs,
        clone: a.train.config(),
        seed: a.train.seed,
        csv: Some(a.csv),
        tensorboard: a.tensorboard,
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

pub fn dagger(a: DaggerArgs) -> Result<()> {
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
        tensorboard: a.tensorboard,
        display: a.train.display(),
    };
    // Bad options are refused before DDS starts.
    options.validate()?;
    tch::set_num_threads(1);
    let (runtime, context) = ros_runtime(a.landers.enclave.enclave.as_deref())?;
    let report = runtime.block_on(learning::dagger(&context, &options, stop_signal()))?;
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
