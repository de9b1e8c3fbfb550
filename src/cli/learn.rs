//! The learner's subcommands: `lander learn` (REINFORCE over the topics, then the greedy
//! policy served), `lander control` (a saved policy as the controller) and `lander eval`
//! (seeded episodes of a saved policy). [`TrainArgs`] is also `lander bench learn`'s.
use std::path::PathBuf;

use anyhow::Result;
use lander::learn::budget::{
    default_go_on_from, default_max_steps, default_restart_rate, Extension, GoOnFrom, RESTART_RATE,
};
use lander::learn::checkpoint;
use lander::learn::config::{
    Baseline, ClipAround, LrSchedule, ReinforceConfig, CLIP_RATIO, ENTROPY_COEF, ENTROPY_UNTIL,
    GAE_LAMBDA, GAMMA, INIT_TEMPERATURE, LEARNING_RATE, MAX_GRAD_NORM, MAX_WEIGHT, TARGET_KL,
};
use lander::learn::policy::{ActorKind, LOG_STD_INIT};
use lander::learn::report::{EpisodeRow, EvalReport};
use lander::learn::run_log::{CsvLog, Display};
use lander::learn::serve::Serve;
use lander::learn::validation::EvalSchedule;
use lander::ros::learner::node::{self, InitFrom, LearnOptions};
use lander::spec::Choice;

use super::args::{choice, count, display, float, limit, InterfaceArg, LandersArgs, Limit};
use super::{print_report, ros_runtime, stop_signal};

/// What a training run learns with, over topics or in-process.
#[derive(clap::Args, Clone, Debug)]
pub struct TrainArgs {
    /// The landers are continuous (Gaussian actor) rather than discrete (categorical).
    #[arg(long)]
    pub continuous: bool,
    /// Environment steps to learn from.
    #[arg(long, default_value_t = 800_000, value_parser = count::<u64>())]
    pub total_steps: u64,
    /// Past --total-steps, training goes on while the best validated policy is below the
    /// landing bar (greedy mean >= 200 and >= 90% landed, on a confirmation with a
    /// margin, see --confirm-episodes), one
    /// evaluation period at a time, up to this many steps (default: 1.875 x --total-steps,
    /// 1.5M for 800k; --total-steps: exactly that). Needs --eval-every > 0.
    #[arg(long, value_parser = count::<u64>())]
    pub max_steps: Option<u64>,
    /// Past --total-steps, below the bar: the learning rate's and the entropy bonus's
    /// schedules start again over the steps left to --max-steps, the rate's from
    /// --restart-rate (false: the run goes on at the schedules' end, 5% of the rate and no
    /// bonus, and learns little more).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub restart_schedules: bool,
    #[arg(long, value_parser = float(&RESTART_RATE), help = RESTART_RATE.to_string())]
    pub restart_rate: Option<f64>,
    /// Past --total-steps, below the bar: training goes on from the last update's policy
    /// (last) or from the best validated one, its weights and Adam's moments (best)
    /// [default: last for the discrete lander, best for the continuous]
    #[arg(long, value_parser = choice::<GoOnFrom>())]
    pub go_on_from: Option<GoOnFrom>,
    /// Whole episodes are collected until a batch holds at least this many steps.
    #[arg(long, default_value_t = ReinforceConfig::default().steps_per_batch,
          value_parser = count::<usize>())]
    pub steps_per_batch: usize,
    #[arg(long, value_parser = float(&LEARNING_RATE), help = LEARNING_RATE.to_string())]
    pub lr: Option<f64>,
    /// linear: down to 5% of --lr at --total-steps; constant: --lr throughout.
    #[arg(long, value_parser = choice::<LrSchedule>(),
          default_value = ReinforceConfig::default().lr_schedule.flag_name())]
    pub lr_schedule: LrSchedule,
    /// Weigh each action by π_θ/π_b, the current policy's probability of it over the acting
    /// policy's (1 when on-policy); false gives the plain REINFORCE loss.
    #[arg(long, action = clap::ArgAction::Set, default_value_t = ReinforceConfig::default().importance_weights)]
    pub importance_weights: bool,
    /// Continuous: the Gaussian's mean through tanh, inside the throttles' range [-1, 1]
    /// [default: true]
    #[arg(long, action = clap::ArgAction::Set)]
    pub bounded_mean: Option<bool>,
    #[arg(long, default_value_t = ReinforceConfig::default().log_std_init, allow_negative_numbers = true,
          value_parser = float(&LOG_STD_INIT), help = LOG_STD_INIT.to_string())]
    pub log_std_init: f64,
    /// Continuous: the Gaussian's log standard deviation an output of the network per
    /// state (false: one learnable number per throttle); kept in the checkpoint [default:
    /// true]
    #[arg(long, action = clap::ArgAction::Set)]
    pub state_dependent_std: Option<bool>,
    /// The learned value also sees how many steps into its episode each state is (the time
    /// limit ends every episode at 1000 steps), with --baseline value; the time limit then
    /// ends an episode as any ending does, not bootstrapped
    #[arg(long, action = clap::ArgAction::Set, default_value_t = ReinforceConfig::default().time_aware_critic)]
    pub time_aware_critic: bool,
    #[arg(long, value_parser = float(&GAMMA), help = GAMMA.to_string())]
    pub gamma: Option<f64>,
    /// Passes over the batch, each in --minibatches gradient steps (off-policy reuse of the
    /// batch; 1 with --minibatches 1: the tutorial's one step).
    #[arg(long, default_value_t = ReinforceConfig::default().epochs, value_parser = count::<usize>())]
    pub epochs: usize,
    /// Gradient steps per epoch: the batch, shuffled, in this many minibatches (1: the whole
    /// batch at once).
    #[arg(long, default_value_t = ReinforceConfig::default().minibatches,
          value_parser = count::<usize>())]
    pub minibatches: usize,
    /// Batches each update learns from: this one and the ones before it (1: this one).
    #[arg(long, default_value_t = ReinforceConfig::default().reuse_batches,
          value_parser = count::<usize>())]
    pub reuse_batches: usize,
    /// Truncate each importance weight at this value, >= 1, with --clip-ratio none (none: no
    /// truncation).
    #[arg(long, value_parser = limit(&MAX_WEIGHT),
          default_value_t = Limit(ReinforceConfig::default().max_weight))]
    pub max_weight: Limit,
    /// Stop a batch's epochs once the mean KL divergence from the policy the update started
    /// from passes this, > 0 (none: all epochs run).
    #[arg(long, value_parser = limit(&TARGET_KL),
          default_value_t = Limit(ReinforceConfig::default().target_kl))]
    pub target_kl: Limit,
    /// Scale each gradient step down to this joint L2 norm of the actor's and critic's
    /// gradients, > 0, as PPO implementations do (none: never).
    #[arg(long, value_parser = limit(&MAX_GRAD_NORM),
          default_value_t = Limit(ReinforceConfig::default().max_grad_norm))]
    pub max_grad_norm: Limit,
    #[arg(long, value_parser = float(&ENTROPY_COEF), help = ENTROPY_COEF.to_string())]
    pub entropy_coef: Option<f64>,
    /// PPO's clipped surrogate: the importance ratio's gain is cut at 1 ± this, in (0, 1)
    /// (none: the weighted loss, truncated at --max-weight).
    #[arg(long, value_parser = limit(&CLIP_RATIO),
          default_value_t = Limit(ReinforceConfig::default().clip_ratio))]
    pub clip_ratio: Limit,
    /// The policy the clip keeps each step near: update-start (the policy the update
    /// started from, each sample weighted by its probability over the acting policy's: the
    /// decoupled objective) or acting (the policy that took the action, PPO as first
    /// written).
    #[arg(long, value_parser = choice::<ClipAround>(),
          default_value = ReinforceConfig::default().clip_around.flag_name())]
    pub clip_around: ClipAround,
    /// Generalised advantage estimation's λ, in [0, 1], with --baseline value (none: the
    /// reward-to-go minus V). Default with the value baseline: 0.95 for the discrete
    /// lander, 0.98 for the continuous one.
    #[arg(long, value_parser = limit(&GAE_LAMBDA))]
    pub gae_lambda: Option<Limit>,
    #[arg(long, default_value_t = ReinforceConfig::default().entropy_until,
          value_parser = float(&ENTROPY_UNTIL), help = ENTROPY_UNTIL.to_string())]
    pub entropy_until: f64,
    /// What the advantage is measured against: mean (the batch's mean return, the
    /// tutorial's) or value (a learned state value V(s)).
    #[arg(long, value_parser = choice::<Baseline>(),
          default_value = ReinforceConfig::default().baseline.flag_name())]
    pub baseline: Baseline,
    /// An episode the time limit (1000 steps) cut off is worth, past its last step, the
    /// learned value of where it was cut, as if the lander flew on (with --baseline value);
    /// false: nothing, as if the episode had ended there [default: true with the value
    /// baseline and a critic that does not know the time, false otherwise]
    #[arg(long, action = clap::ArgAction::Set)]
    pub bootstrap_truncated: Option<bool>,
    /// Greedy evaluation on the validation seeds every this many updates, and after the
    /// last (0: none); the best one is kept as POLICY-best.
    #[arg(long, default_value_t = 10)]
    pub eval_every: u64,
    /// Validation episodes per evaluation, seeds --eval-seed, --eval-seed + 1, ..., spread
    /// over the landers: 32 (two of each of 16 landers) tell a policy landing 90% from one
    /// landing 70%, which 10 do not.
    #[arg(long, default_value_t = 32, value_parser = count::<u64>())]
    pub eval_episodes: u64,
    /// A validation that passes the landing bar and would be the best so far is flown again
    /// on this many fresh seeds (--eval-seed + 10000 on, no two confirmations sharing one),
    /// and that confirmation is its evaluation: the policy counts as landing (the run
    /// stops, it is served first) when the confirmation meets the bar at the lower end of
    /// its one-sided 90% confidence bound (on 64 episodes: >= 61 landed, and the mean
    /// return 1.28 standard errors above 200).
    /// The run's validation seeds flatter the best of many policies flown on them (0: no
    /// confirmation; a validation counts as it is, against the 90% bar; at most 10000).
    #[arg(long, default_value_t = 64,
          value_parser = clap::value_parser!(u64).range(0..=10_000))]
    pub confirm_episodes: u64,
    /// First validation seed (10000.. stays for reporting).
    #[arg(long, default_value_t = 20_000)]
    pub eval_seed: u64,
    /// Write a checkpoint every this many updates (and at the end).
    #[arg(long, default_value_t = 10, value_parser = count::<u64>())]
    pub checkpoint_every: u64,
    /// Fly the next batch while each update runs on a thread of its own, so the landers
    /// never wait for an update: each batch but the first then comes from the policy one
    /// update old, and the importance weights (with the clip) correct for it. false: the
    /// landers wait, and every batch is flown by the policy it updates.
    #[arg(long, action = clap::ArgAction::Set, default_value_t = true)]
    pub overlap_updates: bool,
    /// Intra-op threads of libtorch (1 avoids libgomp's spin-waiting).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(i32).range(1..))]
    pub torch_threads: i32,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl TrainArgs {
    pub fn reinforce(&self) -> ReinforceConfig {
        let defaults = ReinforceConfig::defaults_for(ActorKind::for_continuous(self.continuous));
        ReinforceConfig {
            gamma: self.gamma.unwrap_or(defaults.gamma),
            learning_rate: self.lr.unwrap_or(defaults.learning_rate),
            lr_schedule: self.lr_schedule,
            steps_per_batch: self.steps_per_batch,
            importance_weights: self.importance_weights,
            bounded_mean: self.bounded_mean.unwrap_or(defaults.bounded_mean),
            log_std_init: self.log_std_init,
            state_dependent_std: self
                .state_dependent_std
                .unwrap_or(defaults.state_dependent_std),
            time_aware_critic: self.time_aware_critic,
            epochs: self.epochs,
            minibatches: self.minibatches,
            reuse_batches: self.reuse_batches,
            max_weight: self.max_weight.0,
            target_kl: self.target_kl.0,
            max_grad_norm: self.max_grad_norm.0,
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
            // A critic that does not know the time bootstraps where the limit cut off.
            bootstrap_truncated: self
                .bootstrap_truncated
                .unwrap_or(self.baseline == Baseline::Value && !self.time_aware_critic),
        }
    }

    /// What a run below the bar at --total-steps does: its cap, where its schedules start
    /// again (as a fraction of the rate; None: they do not), and the policy it goes on from.
    pub fn extension(&self) -> Extension {
        let kind = ActorKind::for_continuous(self.continuous);
        Extension {
            max_steps: self
                .max_steps
                .unwrap_or_else(|| default_max_steps(self.total_steps)),
            restart: self.restart_schedules.then(|| {
                self.restart_rate
                    .unwrap_or_else(|| default_restart_rate(kind))
            }),
            go_on_from: self.go_on_from.unwrap_or_else(|| default_go_on_from(kind)),
        }
    }

    pub fn eval(&self) -> EvalSchedule {
        EvalSchedule::new(
            self.eval_every,
            self.eval_seed,
            self.eval_episodes,
            self.confirm_episodes,
        )
    }

    pub fn display(&self) -> Display {
        display(self.quiet)
    }
}

#[derive(clap::Args, Clone, Debug)]
pub struct LearnArgs {
    #[command(flatten)]
    pub landers: LandersArgs,
    #[command(flatten)]
    pub link: InterfaceArg,
    #[command(flatten)]
    pub train: TrainArgs,
    /// Seeds the network's initial weights and the action sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: i64,
    /// Checkpoint path: writes POLICY.safetensors and POLICY.json (and POLICY-best.*).
    #[arg(long, default_value = "runs/policy")]
    pub policy: PathBuf,
    /// Continue the run saved at --policy.
    #[arg(long)]
    pub resume: bool,
    /// Start from this policy's actor (a cloned or DAgger policy, or any checkpoint), with a
    /// fresh critic and optimizer.
    #[arg(long, conflicts_with = "resume")]
    pub init_from: Option<PathBuf>,
    #[arg(long, requires = "init_from", default_value_t = INIT_TEMPERATURE.default,
          value_parser = float(&INIT_TEMPERATURE), help = INIT_TEMPERATURE.to_string())]
    pub init_temperature: f64,
    /// CSV log, one row per update (the README lists the columns).
    #[arg(long, default_value = "runs/progress.csv")]
    pub csv: PathBuf,
    /// Also write every update's numbers as TensorBoard scalars (CleanRL's tags:
    /// charts/episodic_return, losses/approx_kl, ...; x = env steps) into this folder.
    #[arg(long)]
    pub tensorboard: Option<PathBuf>,
    #[arg(long, default_value = "/lander/learner/stats")]
    pub stats_topic: String,
    /// After training, serve the greedy policy for this many episodes, print the result
    /// and exit (default: serve until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    pub serve_episodes: Option<u64>,
    /// Which policy to serve: best (the best greedy evaluation's) or latest.
    #[arg(long, value_parser = choice::<Serve>(), default_value = Serve::Best.flag_name())]
    pub serve: Serve,
}

#[derive(clap::Args, Clone, Debug)]
pub struct ControlArgs {
    #[arg(long)]
    pub policy: PathBuf,
    #[command(flatten)]
    pub landers: LandersArgs,
    #[command(flatten)]
    pub link: InterfaceArg,
    /// Stop after this many episodes (default: until Ctrl-C).
    #[arg(long, value_parser = count::<u64>())]
    pub episodes: Option<u64>,
}

#[derive(clap::Args, Clone, Debug)]
pub struct EvalArgs {
    #[arg(long)]
    pub policy: PathBuf,
    #[arg(long, default_value_t = 100, value_parser = count::<u64>())]
    pub episodes: u64,
    /// Episodes use seeds SEED, SEED+1, ... (Gymnasium's reset(seed)).
    #[arg(long, default_value_t = 10_000)]
    pub seed: u64,
    /// Sample from the policy instead of acting greedily.
    #[arg(long)]
    pub sample: bool,
    /// Also write each episode (seed, return, length, ending) to this CSV, to hold
    /// beside another simulator's episodes of the same seeds.
    #[arg(long)]
    pub episodes_csv: Option<PathBuf>,
    /// Episodes run on all these landers at once.
    #[command(flatten)]
    pub landers: LandersArgs,
    #[command(flatten)]
    pub link: InterfaceArg,
}

pub fn learn(a: LearnArgs) -> Result<()> {
    let t = &a.train;
    let options = LearnOptions {
        reinforce: t.reinforce(),
        total_steps: t.total_steps,
        extension: t.extension(),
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
        tensorboard: a.tensorboard,
        stats_topic: a.stats_topic,
        serve_episodes: a.serve_episodes,
        serve: a.serve,
        display: t.display(),
    };
    // Bad options are refused before DDS starts.
    options.validate()?;
    let (runtime, context) = ros_runtime(a.landers.enclave.enclave.as_deref())?;
    let report = runtime.block_on(async {
        tch::set_num_threads(a.train.torch_threads);
        node::learn(&context, &options, stop_signal()).await
    })?;
    let Some(report) = report else {
        return Ok(());
    };
    out!("trained {} env steps: {}", report.env_steps, report.verdict);
    out!("landers: {}", report.link);
    if let Some(best) = &report.best_validation {
        out!("best validation: {}", best.summary());
    }
    match &report.served {
        Some(served) => print_report(
            &format!("served policy ({}, greedy)", a.serve.name()),
            served,
        ),
        None => Ok(()),
    }
}

pub fn control(
    ControlArgs {
        policy,
        landers,
        link,
        episodes,
    }: ControlArgs,
) -> Result<()> {
    tch::set_num_threads(1);
    let loaded = checkpoint::load(&policy)?;
    let (runtime, context) = ros_runtime(landers.enclave.enclave.as_deref())?;
    let report = runtime.block_on(node::control(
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

pub fn eval(
    EvalArgs {
        policy,
        episodes,
        seed,
        sample,
        episodes_csv,
        landers,
        link,
    }: EvalArgs,
) -> Result<()> {
    tch::set_num_threads(1);
    let (learner, _) = checkpoint::load(&policy)?;
    // A path that cannot be written fails before any episode flies.
    let mut rows = episodes_csv
        .as_deref()
        .map(|p| CsvLog::open(p, false))
        .transpose()?;
    let (runtime, context) = ros_runtime(landers.enclave.enclave.as_deref())?;
    let done = runtime.block_on(node::eval(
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
