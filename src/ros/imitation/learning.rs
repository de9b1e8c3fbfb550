//! `lander clone` (behaviour cloning from bags) and `lander dagger` (DAgger over topics,
//! labels from `lander expert`'s service). The learning is `learn::imitation`; this module
//! reads and writes bags and moves messages.
use std::cell::Cell;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

use serde::Serialize;
use tch::{Device, Kind, Tensor};

use crate::learn::checkpoint::{self, CheckpointError, Progress};
use crate::learn::config::{Baseline, ReinforceConfig};
use crate::learn::imitation::{
    behaviour_cloning, beta, match_labels, CloneConfig, CloneEpoch, Demos, ImitationError, Key,
    Label, BETA0, BETA_DECAY,
};
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::reinforce::Reinforce;
use crate::learn::report::EvalReport;
use crate::learn::rollout::{act, ActorAction, Decision};
use crate::learn::run_log::{CsvLog, Display, LogError, RunLog};
use crate::learn::tensorboard::{TensorBoardError, TensorBoardLog};
use crate::ros::bags::format::{BagError, BagType};
use crate::ros::bags::reader::read_all;
use crate::ros::bags::writer::BagWriter;
use crate::ros::graph::msgs::{
    label_service_type, wall_clock_nanos, LabelRequest, LabelResponse, LanderState, ThrustCommand,
};
use crate::ros::graph::qos::lock_step_qos;
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::rmw::service::Client;
use crate::ros::graph::setup::{endpoint, name, SetupError};
use crate::ros::learner::client::LanderTopics;
use crate::ros::learner::collector::{CollectError, Collector, Flying};
use crate::ros::learner::fleet::{Fleet, Interface};
use crate::ros::learner::pilot::Pilot;
use crate::spec::OutOfRange;

#[derive(Debug, thiserror::Error)]
pub enum ImitationNodeError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error(transparent)]
    Imitation(#[from] ImitationError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot open the CSV log {0}")]
    Log(#[from] LogError),
    #[error(transparent)]
    TensorBoard(#[from] TensorBoardError),
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Collect(#[from] CollectError),
    #[error(transparent)]
    Option(#[from] OutOfRange),
    #[error("{0}")]
    Options(String),
}

/// A fresh learner for cloning: the actor and Adam only (no critic: nothing trains one),
/// with `lander learn`'s actor for `kind`, so `learn --init-from` can start from the clone.
fn clone_learner(kind: ActorKind, seed: i64) -> Reinforce {
    let config = ReinforceConfig {
        baseline: Baseline::Mean,
        bootstrap_truncated: false,
        gae_lambda: None,
        ..ReinforceConfig::defaults_for(kind)
    };
    Reinforce::new(kind, config, seed)
}

#[derive(Clone, Debug)]
pub struct CloneOptions {
    pub demos: Vec<PathBuf>,
    pub policy: PathBuf,
    pub continuous: bool,
    /// Learn from the first this many pairs (None: all).
    pub max_pairs: Option<usize>,
    pub clone: CloneConfig,
    pub seed: i64,
    pub csv: Option<PathBuf>,
    /// TensorBoard event files go into this folder.
    pub tensorboard: Option<PathBuf>,
    pub display: Display,
}

/// What `lander clone` did.
#[derive(Clone, Debug, Serialize)]
pub struct CloneReport {
    pub pairs: usize,
    pub epochs: Vec<CloneEpoch>,
    pub policy: PathBuf,
}

/// `lander clone`: behaviour cloning from the (state, expert action) pairs of `o.demos`.
pub fn clone(o: &CloneOptions) -> Result<CloneReport, ImitationNodeError> {
    o.clone.validate()?;
    if o.demos.is_empty() {
        return Err(ImitationNodeError::Options(
            "--demos needs at least one bag".into(),
        ));
    }
    let kind = ActorKind::for_continuous(o.continuous);
    let mut demos = read_all(&o.demos, kind)?;
    if let Some(n) = o.max_pairs {
        demos.truncate(n);
    }
    let csv = o
        .csv
        .as_deref()
        .map(|p| CsvLog::open(p, false))
        .transpose()?;
    let tensorboard = o
        .tensorboard
        .as_deref()
        .map(TensorBoardLog::create)
        .transpose()?;
    let mut log = RunLog::new(csv, o.display, o.clone.epochs as u64).with_tensorboard(tensorboard);
    let bar = log.bar();
    let on_epoch = |e: &CloneEpoch| {
        bar.set_position(e.epoch as u64);
        bar.set_message(format!(
            "epoch {}: train NLL {:.4}, validation NLL {:.4}",
            e.epoch, e.train_nll, e.validation_nll
        ));
    };
    let mut learner = clone_learner(kind, o.seed);
    let epochs = behaviour_cloning(&mut learner, &demos, &o.clone, &mut |e| {
        log.row(e);
        on_epoch(e);
    })?;
    log.finish();
    checkpoint::save(&learner, o.seed, &Progress::default(), &o.policy)?;
    Ok(CloneReport {
        pairs: demos.len(),
        epochs,
        policy: o.policy.clone(),
    })
}

#[derive(Clone, Debug)]
pub struct DaggerOptions {
    pub fleet: Fleet,
    pub interface: Interface,
    pub node_name: String,
    pub continuous: bool,
    pub label_service: String,
    pub policy: PathBuf,
    /// The aggregated dataset, written as a bag.
    pub bag: PathBuf,
    /// Labels in the aggregate at the end of each iteration (increasing).
    pub label_totals: Vec<usize>,
    pub beta0: f64,
    pub beta_decay: f64,
    pub clone: CloneConfig,
    pub seed: i64,
    pub eval_seeds: Vec<u64>,
    /// Bags whose pairs start the aggregate (a previous run's, to resume it).
    pub demos: Vec<PathBuf>,
    pub csv: Option<PathBuf>,
    /// TensorBoard event files go into this folder.
    pub tensorboard: Option<PathBuf>,
    pub display: Display,
}

impl DaggerOptions {
    pub fn validate(&self) -> Result<(), ImitationNodeError> {
        self.clone.validate()?;
        BETA0.check(self.beta0)?;
        BETA_DECAY.check(self.beta_decay)?;
        if self.fleet.is_empty() {
            return Err(ImitationNodeError::Options(
                "landers must be at least 1".into(),
            ));
        }
        if self.label_totals.is_empty()
            || self.label_totals[0] == 0
            || self.label_totals.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(ImitationNodeError::Options(format!(
                "--labels must be increasing totals above 0, got {:?}",
                self.label_totals
            )));
        }
        Ok(())
    }
}

/// One DAgger iteration, a CSV row.
#[derive(Clone, Debug, Serialize)]
pub struct DaggerRow {
    pub iteration: usize,
    pub beta: f64,
    /// Labelled states in the aggregate after this iteration.
    pub labels: usize,
    pub new_labels: usize,
    /// Labels that answered no state asked, so far.
    pub labels_dropped: u64,
    /// States the expert left unlabelled (flown by the policy, not learnt from), so far.
    pub unlabelled: u64,
    pub train_nll: f64,
    pub validation_nll: f64,
    pub eval_mean_return: f64,
    pub eval_landed: f64,
    pub wall_seconds: f64,
    pub policy: String,
}

/// The expert's label service, from the DAgger side: asks until it is answered.
struct Labeller {
    client: Client<LabelRequest, LabelResponse>,
    service: String,
    dropped: u64,
    unlabelled: u64,
    bar: indicatif::ProgressBar,
}

/// How long one request waits before it is sent again, and how long the expert may be
/// silent before the run says it is waiting.
const LABEL_RETRY: Duration = Duration::from_millis(200);
const EXPERT_SILENT: Duration = Duration::from_millis(800);

impl Labeller {
    async fn label(&mut self, keys: &[Key], observations: &[[f32; 8]]) -> Vec<Option<Label>> {
        let request = LabelRequest {
            lander: keys.iter().map(|k| k.lander).collect(),
            episode: keys.iter().map(|k| k.episode).collect(),
            step: keys.iter().map(|k| k.step).collect(),
            observations: observations.concat(),
        };
        let asked = Instant::now();
        let mut warned = false;
        let response = loop {
            let next = tokio::time::Instant::now() + LABEL_RETRY;
            let call =
                tokio::time::timeout_at(next, self.client.async_call_service(request.clone()));
            if let Ok(Ok(response)) = call.await {
                break response;
            }
            // Over Zenoh a call no server answers yet fails at once.
            tokio::time::sleep_until(next).await;
            if !warned && asked.elapsed() >= EXPERT_SILENT {
                warned = true;
                self.bar.suspend(|| {
                    eprintln!(
                        "warning: no answer from the expert's label service {} for {:.1} s: waiting for it (is `lander expert` running?)",
                        self.service,
                        asked.elapsed().as_secs_f64()
                    )
                });
            }
        };
        if warned {
            self.bar.suspend(|| {
                eprintln!(
                    "the expert answers again after {:.1} s; DAgger goes on",
                    asked.elapsed().as_secs_f64()
                )
            });
        }
        let answered: Vec<Key> = (0..response
            .step
            .len()
            .min(response.lander.len())
            .min(response.episode.len()))
            .map(|i| Key {
                lander: response.lander[i],
                episode: response.episode[i],
                step: response.step[i],
            })
            .collect();
        let matched = match_labels(keys, &answered, &response.action, &response.throttle);
        self.dropped += matched.dropped as u64;
        self.unlabelled += matched.labels.iter().filter(|l| l.is_none()).count() as u64;
        matched.labels
    }
}

/// DAgger's pilot: the current policy (greedy), the expert's action instead with
/// probability β; every state it sees is labelled by the expert, kept, and written to the
/// bag.
struct Mixed<'a> {
    actor: &'a Actor,
    beta: f64,
    labeller: &'a mut Labeller,
    bag: &'a mut BagWriter,
    topics: &'a [LanderTopics],
    new: Demos,
    /// Labels kept so far, up to `need` (the iteration's budget).
    labelled: Rc<Cell<usize>>,
    need: usize,
    bag_error: Option<BagError>,
}

impl Pilot for Mixed<'_> {
    fn kind(&self) -> ActorKind {
        self.actor.kind
    }

    async fn decide(
        &mut self,
        landers: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let keys: Vec<Key> = landers
            .iter()
            .zip(states)
            .map(|(&lander, s)| Key {
                lander: lander as u32,
                episode: s.episode,
                step: s.step,
            })
            .collect();
        let obs: Vec<[f32; 8]> = states.iter().map(|s| s.observation()).collect();
        let labels = self.labeller.label(&keys, &obs).await;
        let mut decisions = act(self.actor, &obs, false);
        let draws =
            Vec::<f32>::try_from(Tensor::rand([obs.len() as i64], (Kind::Float, Device::Cpu)))
                .expect("float draws");
        for i in 0..states.len() {
            let Some(label) = labels[i] else { continue };
            let keep = self.labelled.get() < self.need;
            if keep {
                self.new.push(obs[i], &label);
                self.labelled.set(self.labelled.get() + 1);
            }
            if keep && self.bag_error.is_none() {
                let topics = &self.topics[landers[i]];
                let time = wall_clock_nanos();
                let command = ThrustCommand {
                    episode: states[i].episode,
                    step: states[i].step,
                    action: label.action as i32,
                    throttle: label.throttle,
                };
                let written = self
                    .bag
                    .write(&topics.state, BagType::State, states[i], time)
                    .and_then(|()| {
                        self.bag.write(
                            &topics.beside("expert_label"),
                            BagType::Command,
                            &command,
                            time,
                        )
                    });
                self.bag_error = written.err();
            }
            if (draws[i] as f64) < self.beta {
                decisions[i] = Decision {
                    action: match self.actor.kind {
                        ActorKind::Categorical => ActorAction::Discrete(label.action),
                        ActorKind::Gaussian => ActorAction::Continuous(label.throttle),
                    },
                    log_prob: 0.0,
                };
            }
        }
        Ok(decisions)
    }
}

/// What a DAgger run did.
#[derive(Clone, Debug, Serialize)]
pub struct DaggerReport {
    pub iterations: Vec<DaggerRow>,
    pub bag: PathBuf,
    pub stopped: bool,
}

/// `lander dagger`: iterations of (fly the mix of policy and expert, label every visited
/// state, aggregate, retrain, evaluate greedily) until each total in `o.label_totals` is
/// reached; the policy after each is saved as `POLICY-<labels>` and as `POLICY`. The bag is
/// closed (complete) even when `stop` ends the run early.
pub async fn dagger(
    context: &Context,
    o: &DaggerOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<DaggerReport, ImitationNodeError> {
    o.validate()?;
    let kind = ActorKind::for_continuous(o.continuous);
    let mut aggregate = read_all(&o.demos, kind)?;
    let csv = o
        .csv
        .as_deref()
        .map(|p| CsvLog::open(p, false))
        .transpose()?;
    let total = *o.label_totals.last().expect("validated");
    let tensorboard = o
        .tensorboard
        .as_deref()
        .map(TensorBoardLog::create)
        .transpose()?;
    let mut log = RunLog::new(csv, o.display, total as u64).with_tensorboard(tensorboard);
    let groups = o.fleet.groups();
    let topics: Vec<LanderTopics> = groups.iter().flat_map(|(_, t)| t.clone()).collect();
    let node = (o.fleet.home(), o.node_name.as_str());
    let mut collector = Collector::new(context, node, groups, o.interface)?;
    collector.set_progress_bar(log.bar());
    let client = endpoint(
        || format!("a client of {}", o.label_service),
        collector
            .node_mut()
            .create_client::<LabelRequest, LabelResponse>(
                &name(&o.label_service)?,
                &label_service_type(),
                lock_step_qos(),
                lock_step_qos(),
            ),
    )?;
    let mut labeller = Labeller {
        client,
        service: o.label_service.clone(),
        dropped: 0,
        unlabelled: 0,
        bar: log.bar(),
    };
    let mut bag = BagWriter::create(&o.bag, kind)?;
    let start = Instant::now();
    let mut rows = Vec::new();
    let mut learner = clone_learner(kind, o.seed);
    let work = async {
        for (iteration, &target) in o.label_totals.iter().enumerate() {
            let b = beta(o.beta0, o.beta_decay, iteration);
            let need = target.saturating_sub(aggregate.len());
            let labelled = Rc::new(Cell::new(0));
            let mut mixed = Mixed {
                actor: &learner.actor,
                beta: b,
                labeller: &mut labeller,
                bag: &mut bag,
                topics: &topics,
                new: Demos::new(kind),
                labelled: labelled.clone(),
                need,
                bag_error: None,
            };
            let bar = log.bar();
            let base = aggregate.len();
            if need > 0 {
                let mut flying = vec![Flying::On; o.fleet.len()];
                collector
                    .run(
                        &mut mixed,
                        &mut flying,
                        &mut |_| {
                            bar.set_position((base + labelled.get()) as u64);
                            labelled.get() >= need
                        },
                        Vec::new(),
                    )
                    .await?;
            }
            if let Some(e) = mixed.bag_error.take() {
                return Err(e.into());
            }
            let new = std::mem::replace(&mut mixed.new, Demos::new(kind));
            let new_labels = new.len();
            aggregate.extend(new);
            // Retrained from scratch on everything so far, as the tutorial's DAgger does.
            learner = clone_learner(kind, o.seed);
            let epochs = behaviour_cloning(&mut learner, &aggregate, &o.clone, &mut |_| {})?;
            let eval = if o.eval_seeds.is_empty() {
                None
            } else {
                let done = collector
                    .evaluate_alone(&learner.actor, &o.eval_seeds)
                    .await?;
                Some(EvalReport::from_episodes(&done))
            };
            let saved = checkpoint::with_suffix(&o.policy, &aggregate.len().to_string());
            for path in [&saved, &o.policy] {
                checkpoint::save_with_eval(
                    &learner,
                    o.seed,
                    &Progress::default(),
                    eval.as_ref(),
                    path,
                )?;
            }
            let last = epochs.last().expect("at least one epoch");
            let row = DaggerRow {
                iteration,
                beta: b,
                labels: aggregate.len(),
                new_labels,
                labels_dropped: labeller.dropped,
                unlabelled: labeller.unlabelled,
                train_nll: last.train_nll,
                validation_nll: last.validation_nll,
                eval_mean_return: eval.as_ref().map_or(f64::NAN, |e| e.mean_return),
                eval_landed: eval.as_ref().map_or(f64::NAN, |e| e.landed),
                wall_seconds: start.elapsed().as_secs_f64(),
                policy: saved.display().to_string(),
            };
            log.row(&row);
            log.note(&format!(
                "iteration {iteration}: β {b:.3}, {} labels, validation NLL {:.4}, greedy {:.1}, landed {:.0}%",
                row.labels,
                row.validation_nll,
                row.eval_mean_return,
                100.0 * row.eval_landed
            ));
            rows.push(row);
        }
        Ok::<_, ImitationNodeError>(())
    };
    let outcome = tokio::select! {
        done = work => done.map(|()| false),
        _ = stop => Ok(true),
    };
    log.finish();
    // What was labelled is kept, whatever ended the run.
    let bag = bag.finish()?;
    Ok(DaggerReport {
        stopped: outcome?,
        iterations: rows,
        bag,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> DaggerOptions {
        DaggerOptions {
            fleet: Fleet::new("/lander", 4),
            interface: Interface::Auto,
            node_name: "dagger".into(),
            continuous: false,
            label_service: "/lander/expert/label".into(),
            policy: "p".into(),
            bag: "b".into(),
            label_totals: vec![1000, 2000],
            beta0: 1.0,
            beta_decay: 0.5,
            clone: CloneConfig::default(),
            seed: 0,
            eval_seeds: vec![20_000],
            demos: Vec::new(),
            csv: None,
            tensorboard: None,
            display: Display::Quiet,
        }
    }

    #[test]
    fn bad_dagger_options_are_refused_before_dds() {
        assert!(options().validate().is_ok());
        let mut bad = vec![options(); 7];
        bad[0].label_totals = vec![];
        bad[1].label_totals = vec![0, 100];
        bad[2].label_totals = vec![2000, 1000];
        bad[3].beta0 = 1.5;
        bad[4].beta_decay = -0.1;
        bad[5].fleet.landers = 0;
        bad[6].clone.epochs = 0;
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }

    #[test]
    fn a_missing_demonstration_bag_is_an_error_naming_it() {
        let o = CloneOptions {
            demos: vec!["/nonexistent/demos".into()],
            policy: "p".into(),
            continuous: false,
            max_pairs: None,
            clone: CloneConfig::default(),
            seed: 0,
            csv: None,
            tensorboard: None,
            display: Display::Quiet,
        };
        let e = clone(&o).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/demos"), "{e}");
    }
}
