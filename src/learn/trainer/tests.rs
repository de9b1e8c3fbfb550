//! The trainer's tests: a whole run on scripted landers.
use super::*;
use crate::learn::budget::Extension;
use crate::learn::config::ReinforceConfig;
use crate::learn::episode::Actions;
use crate::learn::policy::{Actor, ActorKind};
use crate::learn::report::Ending;

/// Ten-step episodes to learn from; evaluations whose returns follow a script.
struct Scripted {
    eval_returns: Vec<f32>,
    evals: usize,
    /// What the actor of each `fly` said for one observation: which policy flew.
    flown_by: Vec<f64>,
    /// The same of each `evaluate`.
    evaluated_by: Vec<f64>,
    /// The seeds of each `evaluate`.
    evaluated_on: Vec<Vec<u64>>,
    /// "fly" and "evaluate", in the order they were called.
    calls: Vec<&'static str>,
    /// Calls of `fly` so far, for a stop to watch.
    flights: std::rc::Rc<std::cell::Cell<usize>>,
    /// From this flight on (the first is 1), every reward is NaN: the loss cannot be finite.
    nan_from: Option<usize>,
}

impl Scripted {
    fn new(eval_returns: Vec<f32>) -> Self {
        Scripted {
            eval_returns,
            evals: 0,
            flown_by: Vec::new(),
            evaluated_by: Vec::new(),
            evaluated_on: Vec::new(),
            calls: Vec::new(),
            flights: Default::default(),
            nan_from: None,
        }
    }
}

fn fingerprint(actor: &Actor) -> f64 {
    actor
        .head(&tch::Tensor::from_slice(&[0.1f32; 8]).view([1, 8]))
        .double_value(&[0, 0])
}

fn finished(reward: f32, ending: Ending) -> Finished {
    Finished {
        episode: Episode {
            observations: vec![[0.1; 8]; 10],
            actions: Actions::Discrete(vec![2; 10]),
            log_probs: vec![-1.4; 10],
            rewards: (0..10).map(|i| reward + i as f32).collect(),
            cut_at: None,
        },
        ending,
        lander: 0,
    }
}

#[derive(Debug, thiserror::Error)]
#[error("never")]
struct Never;

impl Landers for Scripted {
    type Error = Never;

    async fn fly(
        &mut self,
        actor: &Actor,
        _: bool,
        enough: &mut dyn FnMut(&[Finished]) -> bool,
    ) -> Result<Vec<Finished>, Never> {
        self.flown_by.push(fingerprint(actor));
        self.calls.push("fly");
        self.flights.set(self.flights.get() + 1);
        let mut done = vec![];
        let reward = match self.nan_from {
            Some(k) if self.flights.get() >= k => f32::NAN,
            _ => -1.0,
        };
        while !enough(&done) {
            done.push(finished(reward, Ending::Crashed));
        }
        Ok(done)
    }

    async fn evaluate(&mut self, actor: &Actor, seeds: &[u64]) -> Result<Vec<Finished>, Never> {
        self.evaluated_by.push(fingerprint(actor));
        self.evaluated_on.push(seeds.to_vec());
        self.calls.push("evaluate");
        let r = self.eval_returns[self.evals] / 10.0 - 4.5;
        self.evals += 1;
        Ok(seeds.iter().map(|_| finished(r, Ending::Landed)).collect())
    }

    fn dropped(&self) -> u64 {
        0
    }
}

/// A run of `total_steps` from seed 1, its checkpoints in `dir`.
fn options(dir: &Path, total_steps: u64, eval: EvalSchedule, overlap: bool) -> RunOptions {
    RunOptions {
        budget: Budget::fixed(total_steps),
        seed: 1,
        policy: dir.join("p"),
        checkpoint_every: 100,
        eval,
        best: None,
        overlap,
    }
}

/// A learner that updates after every ten-step episode.
fn ten_step_learner() -> Reinforce {
    let config = ReinforceConfig {
        steps_per_batch: 10,
        ..Default::default()
    };
    Reinforce::new(ActorKind::Categorical, config, 1)
}

fn block_on<F: std::future::Future>(f: F) -> F::Output {
    tokio::runtime::Builder::new_current_thread()
        .build()
        .unwrap()
        .block_on(f)
}

/// A whole run, never stopped.
fn run_through(
    learner: Reinforce,
    progress: &mut Progress,
    landers: &mut Scripted,
    log: &mut impl TrainingLog,
    o: &RunOptions,
) -> RunResult {
    block_on(train(
        learner,
        progress,
        landers,
        log,
        o,
        std::future::pending(),
    ))
    .unwrap()
}

/// A whole run of the ten-step learner on landers whose evaluations follow `script`.
fn run_script(o: &RunOptions, script: &[f32]) -> (Progress, Kept, Scripted, RunResult) {
    let (mut progress, mut log) = (Progress::default(), Kept(vec![]));
    let mut landers = Scripted::new(script.to_vec());
    let result = run_through(ten_step_learner(), &mut progress, &mut landers, &mut log, o);
    (progress, log, landers, result)
}

struct Kept(Vec<UpdateRecord>);

impl TrainingLog for Kept {
    fn update(&mut self, record: &UpdateRecord, _: u64) {
        self.0.push(record.clone());
    }
}

/// In both modes the best policy saved is the one evaluated.
#[test]
fn the_best_greedy_evaluation_is_kept_as_its_own_checkpoint() {
    for overlap in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let learner = ten_step_learner();
        // Evaluations after updates 1, 2, 3 and 4 (the last): 10, 50, 30, 20 per episode.
        let mut landers = Scripted::new(vec![10.0, 50.0, 30.0, 20.0]);
        let mut log = Kept(vec![]);
        let o = RunOptions {
            checkpoint_every: 10,
            ..options(dir.path(), 40, EvalSchedule::new(1, 20_000, 2, 0), overlap)
        };
        let mut progress = Progress::default();
        let result = run_through(learner, &mut progress, &mut landers, &mut log, &o);
        assert!(!result.stopped);
        let logged: Vec<(u64, f64)> = log
            .0
            .iter()
            .map(|r| (r.progress.updates, r.eval.as_ref().unwrap().mean_return))
            .collect();
        assert_eq!(logged, vec![(1, 10.0), (2, 50.0), (3, 30.0), (4, 20.0)]);
        assert_eq!(result.best.as_ref().unwrap().mean_return, 50.0);
        assert_eq!(log.0[3].best.as_ref().unwrap().mean_return, 50.0);
        let (best_learner, best) = checkpoint::load(&best_path(&o.policy)).unwrap();
        assert_eq!(best.progress.updates, 2, "saved after the second update");
        assert_eq!(best.eval.unwrap().mean_return, 50.0);
        assert_eq!(
            fingerprint(&best_learner.actor),
            landers.evaluated_by[1],
            "overlap {overlap}: the policy saved is the one evaluated"
        );
        let (_, latest) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(latest.progress.updates, 4);
        assert!(latest.eval.is_none());
        // Every batch crashed: the landed fraction says so beside the mean return.
        assert!(log.0.iter().all(|r| r.landed == 0.0));
        let calls = if overlap {
            // Every update but the last runs while the next batch flies; each
            // evaluation follows its update.
            vec![
                "fly", "fly", "evaluate", "fly", "evaluate", "fly", "evaluate", "evaluate",
            ]
        } else {
            vec![
                "fly", "evaluate", "fly", "evaluate", "fly", "evaluate", "fly", "evaluate",
            ]
        };
        assert_eq!(landers.calls, calls, "overlap {overlap}");
    }
}

/// Train until it lands: past total_steps the run goes on, an evaluation period at a
/// time, while the best validation is below the bar; it stops at the first that passes,
/// and never goes past the cap.
#[test]
fn past_the_budget_the_run_goes_on_until_a_validation_passes_or_the_cap() {
    use crate::learn::budget::LandingBar;
    for (script, updates, landed_at) in [
        (vec![50.0, 150.0, 180.0, 250.0], 8, Some(80)),
        (vec![50.0, 150.0, 160.0, 170.0, 180.0], 10, None),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let o = RunOptions {
            budget: Budget::new(40, Extension::up_to(100), Some(LandingBar::DEFAULT)).unwrap(),
            ..options(dir.path(), 40, EvalSchedule::new(2, 20_000, 2, 0), true)
        };
        let (progress, log, landers, result) = run_script(&o, &script);
        assert_eq!(progress.updates, updates, "{script:?}");
        assert_eq!(
            landers.evals,
            script.len(),
            "every second update, {script:?}"
        );
        assert_eq!(result.landed_at, landed_at);
        assert_eq!(log.0.last().unwrap().landed_at, landed_at);
        // A batch flown during the last update is not learnt from.
        assert_eq!(progress.env_steps, 10 * updates);
        // The best policy at the budget is kept beside: the one of update 4 (150).
        let (_, at_budget) = checkpoint::load(&best_at_budget_path(&o.policy)).unwrap();
        assert_eq!(at_budget.eval.unwrap().mean_return, 150.0);
    }
    // A fixed budget stops at total_steps below the bar, as before the rule.
    let dir = tempfile::tempdir().unwrap();
    let o = options(dir.path(), 40, EvalSchedule::new(2, 20_000, 2, 0), true);
    let mut progress = Progress::default();
    let mut landers = Scripted::new(vec![50.0, 150.0]);
    let result = run_through(
        ten_step_learner(),
        &mut progress,
        &mut landers,
        &mut Kept(vec![]),
        &o,
    );
    assert_eq!((progress.updates, result.landed_at), (4, None));
}

/// Below the bar at the budget, `GoOnFrom::Best` goes on from the best validated policy
/// (update 2's, 150) rather than the one the run drifted to (update 4's, 50); the batch
/// flown meanwhile by the drifted policy is not learnt from.
#[test]
fn past_the_budget_a_run_can_go_on_from_its_best_policy() {
    use crate::learn::budget::{GoOnFrom, LandingBar};
    for overlap in [false, true] {
        for from in [GoOnFrom::Last, GoOnFrom::Best] {
            let dir = tempfile::tempdir().unwrap();
            let extension = Extension {
                go_on_from: from,
                ..Extension::up_to(60)
            };
            let budget = Budget::new(40, extension, Some(LandingBar::DEFAULT)).unwrap();
            let o = RunOptions {
                budget,
                ..options(dir.path(), 40, EvalSchedule::new(2, 20_000, 2, 0), overlap)
            };
            let (progress, _, landers, _) = run_script(&o, &[150.0, 50.0, 60.0]);
            assert_eq!(progress.updates, 6);
            let [best, drifted] = [landers.evaluated_by[0], landers.evaluated_by[1]];
            assert_ne!(best, drifted);
            // Flights: updates 1..4, then (overlapped: one flown during update 4) 5 and 6.
            let after_budget = landers.flown_by[if overlap { 5 } else { 4 }];
            match from {
                GoOnFrom::Best => assert_eq!(after_budget, best, "overlap {overlap}"),
                GoOnFrom::Last => assert_eq!(after_budget, drifted, "overlap {overlap}"),
            }
        }
    }
}

/// The winner's curse: a validation that passes on its seeds is flown again on fresh
/// seeds, and that confirmation is the policy's evaluation; only one that meets the
/// confirmation's bar stops the run (one lucky validation used to stop it and be served).
#[test]
fn regression_a_lucky_validation_neither_stops_the_run_nor_is_served_unconfirmed() {
    // Validations at updates 2, 4, 6 and 8; 250 passes and 100 is its confirmation.
    let script = vec![50.0, 150.0, 250.0, 100.0, 260.0, 240.0];
    // 16 confirmation episodes all landed are ≥ 90% at the confirmation's confidence.
    for (confirm, updates, best) in [(16, 8, 240.0), (0, 6, 250.0)] {
        let dir = tempfile::tempdir().unwrap();
        let eval = EvalSchedule::new(2, 20_000, 2, confirm);
        let o = RunOptions {
            budget: Budget::new(40, Extension::up_to(100), eval.bar()).unwrap(),
            ..options(dir.path(), 40, eval, true)
        };
        let (progress, log, landers, result) = run_script(&o, &script);
        assert_eq!(progress.updates, updates, "confirm {confirm}");
        assert_eq!(result.landed_at, Some(10 * updates));
        let best_report = result.best.unwrap();
        assert_eq!(best_report.mean_return, best);
        let evals: Vec<f64> = log
            .0
            .iter()
            .filter_map(|r| r.eval.as_ref().map(|e| e.mean_return))
            .collect();
        if confirm == 0 {
            assert_eq!(evals, vec![50.0, 150.0, 250.0]);
            continue;
        }
        // The unconfirmed pass is judged by its confirmation (100: below 150, the best).
        assert_eq!(evals, vec![50.0, 150.0, 100.0, 240.0]);
        assert_eq!(log.0[5].best.as_ref().unwrap().mean_return, 150.0);
        let validation = vec![20_000, 20_001];
        assert_eq!(
            landers.evaluated_on,
            vec![
                validation.clone(),
                validation.clone(),
                validation.clone(),
                (30_096..30_112).collect(),
                validation,
                (30_128..30_144).collect(),
            ]
        );
        let (_, saved) = checkpoint::load(&best_path(&o.policy)).unwrap();
        assert_eq!(
            saved.eval.unwrap(),
            best_report,
            "the served policy's report"
        );
    }
}

/// SIGINT/SIGTERM (issue 13): the run ends at once, with the last update's policy saved.
/// An update running when the stop comes is let finish and saved.
#[test]
fn a_stop_ends_the_run_with_a_checkpoint_of_the_last_update() {
    for (overlap, saved_updates) in [(false, 3), (true, 4)] {
        let dir = tempfile::tempdir().unwrap();
        let o = options(dir.path(), 1000, EvalSchedule::off(), overlap);
        let mut progress = Progress::default();
        let updates = std::rc::Rc::new(std::cell::Cell::new(0));
        let logged = updates.clone();
        struct Counting(std::rc::Rc<std::cell::Cell<u64>>);
        impl TrainingLog for Counting {
            fn update(&mut self, record: &UpdateRecord, _: u64) {
                self.0.set(record.progress.updates);
            }
        }
        let seen = updates.clone();
        let stop = std::future::poll_fn(move |_| {
            if seen.get() >= 3 {
                std::task::Poll::Ready(())
            } else {
                std::task::Poll::Pending
            }
        });
        let result = block_on(train(
            ten_step_learner(),
            &mut progress,
            &mut Scripted::new(vec![]),
            &mut Counting(updates),
            &o,
            stop,
        ))
        .unwrap();
        assert!(result.stopped);
        let (_, saved) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(
            saved.progress.updates, saved_updates,
            "overlap {overlap}: no checkpoint was due before the stop"
        );
        assert_eq!(saved.progress, progress);
        assert_eq!(logged.get(), saved_updates, "every saved update is logged");
    }
}

/// A stop that comes during an evaluation: the update before it is saved and logged
/// (it was saved but not logged, so the CSV lacked a row the checkpoint counted).
#[test]
fn regression_a_stop_during_an_evaluation_logs_the_update_it_saves() {
    // Without overlap the stop comes between update 2 and its evaluation; with overlap
    // the second batch flies during update 1, so it comes before update 1's evaluation.
    for (overlap, logged, evals) in [(false, vec![1, 2], 1), (true, vec![1], 0)] {
        let dir = tempfile::tempdir().unwrap();
        let o = options(
            dir.path(),
            1000,
            EvalSchedule::new(1, 20_000, 2, 0),
            overlap,
        );
        let mut landers = Scripted::new(vec![10.0; 10]);
        let flights = landers.flights.clone();
        // Ready once the second batch is flown.
        let stop = std::future::poll_fn(move |_| {
            if flights.get() >= 2 {
                std::task::Poll::Ready(())
            } else {
                std::task::Poll::Pending
            }
        });
        let mut progress = Progress::default();
        let mut log = Kept(vec![]);
        let result = block_on(train(
            ten_step_learner(),
            &mut progress,
            &mut landers,
            &mut log,
            &o,
            stop,
        ))
        .unwrap();
        assert!(result.stopped);
        let (_, saved) = checkpoint::load(&o.policy).unwrap();
        let updates: Vec<u64> = log.0.iter().map(|r| r.progress.updates).collect();
        assert_eq!(updates, logged, "overlap {overlap}");
        assert_eq!(Some(&saved.progress.updates), logged.last());
        let last = log.0.last().unwrap();
        assert!(last.eval.is_none(), "the evaluation was cut short");
        assert_eq!(landers.evals, evals, "overlap {overlap}");
    }
}

/// A killed run resumes from its checkpoint and appends to its CSV: an update saved
/// before it is logged would be missing from the CSV for good.
#[test]
fn a_checkpoint_is_never_ahead_of_the_log() {
    struct Checking {
        policy: PathBuf,
        logged: Vec<u64>,
    }
    impl TrainingLog for Checking {
        fn update(&mut self, record: &UpdateRecord, _: u64) {
            let saved = checkpoint::sidecar_if_any(&self.policy)
                .unwrap()
                .map_or(0, |s| s.progress.updates);
            assert!(
                saved < record.progress.updates,
                "update {saved} saved first"
            );
            self.logged.push(record.progress.updates);
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let o = RunOptions {
        checkpoint_every: 1,
        ..options(dir.path(), 40, EvalSchedule::new(1, 20_000, 2, 0), true)
    };
    let mut log = Checking {
        policy: o.policy.clone(),
        logged: vec![],
    };
    let mut progress = Progress::default();
    run_through(
        ten_step_learner(),
        &mut progress,
        &mut Scripted::new(vec![10.0; 4]),
        &mut log,
        &o,
    );
    assert_eq!(log.logged, vec![1, 2, 3, 4]);
    let (_, latest) = checkpoint::load(&o.policy).unwrap();
    assert_eq!(latest.progress.updates, 4);
}

/// With overlap, the landers fly each batch but the first with the policy from before
/// the update that runs meanwhile; without, with the latest one. Either way the run
/// makes the same updates on the same number of steps.
#[test]
fn overlapped_updates_learn_from_batches_one_update_old() {
    let mut flown_by = Vec::new();
    // Copies of one set of weights: tests running in parallel share torch's seed.
    let base = ten_step_learner();
    for overlap in [false, true] {
        let mut learner = ten_step_learner();
        learner.vs.copy(&base.vs).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let o = options(dir.path(), 40, EvalSchedule::off(), overlap);
        let mut progress = Progress::default();
        let mut landers = Scripted::new(vec![]);
        let mut log = Kept(vec![]);
        let result = run_through(learner, &mut progress, &mut landers, &mut log, &o);
        assert_eq!((progress.updates, progress.env_steps), (4, 40));
        assert_eq!(log.0.len(), 4);
        // The served learner is the one after the last update, not the acting copy.
        let last = fingerprint(&result.learner.actor);
        assert!(!landers.flown_by.contains(&last));
        flown_by.push(landers.flown_by);
    }
    let (serial, overlapped) = (&flown_by[0], &flown_by[1]);
    assert_eq!(serial.len(), 4);
    assert!(serial.windows(2).all(|w| w[0] != w[1]), "{serial:?}");
    // θ0, θ0 (during update 1), θ1 (during update 2), θ2 (during update 3); the last
    // update has no batch after it. The first batch is the same in both modes, so θ1 is.
    assert_eq!(
        overlapped,
        &vec![serial[0], serial[0], serial[1], serial[2]]
    );
}

#[test]
fn the_best_policy_sits_beside_the_latest() {
    for p in ["runs/policy", "runs/policy.safetensors", "runs/policy.json"] {
        assert_eq!(best_path(Path::new(p)), Path::new("runs/policy-best"));
    }
    assert_eq!(best_path(Path::new("p")), Path::new("p-best"));
}

/// A policy that diverged (a non-finite loss: continuous seed 19, its rate restarted at
/// half) ended the run with an error: `lander learn` served nothing, and `lander bench
/// learn` lost the results of every seed it had run. The run now ends there, on its last
/// checkpoint, and says why.
#[test]
fn regression_a_diverged_update_ends_the_run_on_its_last_checkpoint() {
    for overlap in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let o = RunOptions {
            checkpoint_every: 1,
            ..options(dir.path(), 100, EvalSchedule::off(), overlap)
        };
        let mut landers = Scripted::new(vec![]);
        landers.nan_from = Some(5);
        let (mut progress, mut log) = (Progress::default(), Kept(vec![]));
        let result = run_through(
            ten_step_learner(),
            &mut progress,
            &mut landers,
            &mut log,
            &o,
        );
        assert_eq!(progress.updates, 4, "the updates before the NaN batch");
        assert_eq!(result.diverged_at, Some(40));
        assert!(!result.stopped);
        let (saved, sidecar) = checkpoint::load(&o.policy).unwrap();
        assert_eq!(sidecar.progress.updates, 4);
        assert_eq!(
            fingerprint(&result.learner.actor),
            fingerprint(&saved.actor)
        );
        let verdict = result.verdict(&o.budget, progress.env_steps);
        assert!(verdict.contains("loss was not finite"), "{verdict}");
        // Before the first checkpoint there is nothing to end on: the error stands.
        let dir = tempfile::tempdir().unwrap();
        let o = options(dir.path(), 100, EvalSchedule::off(), overlap);
        let mut landers = Scripted::new(vec![]);
        landers.nan_from = Some(1);
        let ended = block_on(train(
            ten_step_learner(),
            &mut Progress::default(),
            &mut landers,
            &mut Kept(vec![]),
            &o,
            std::future::pending(),
        ));
        assert!(matches!(
            ended,
            Err(TrainError::Learn(LearnError::NonFiniteLoss(_)))
        ));
    }
}
