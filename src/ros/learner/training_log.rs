//! A training run's records on ROS: every update's `LearnerStats` on the statistics topic,
//! beside the console and CSV of [`RunLog`]. A failed publish is reported once.

use crate::learn::checkpoint::Progress;
use crate::learn::report::EvalReport;
use crate::learn::run_log::RunLog;
use crate::learn::update_record::{TrainingLog, UpdateRecord};
use crate::ros::graph::msgs::{wall_clock_nanos, LearnerStats, Time};
use crate::ros::graph::qos::default_qos;
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::pubsub::Publisher;
use crate::ros::graph::setup::{endpoint, name, SetupError};

fn wall_time() -> Time {
    Time::from_nanos(wall_clock_nanos())
}

pub struct StatsLog {
    pub run: RunLog,
    stats: Publisher<LearnerStats>,
    failed: bool,
}

impl StatsLog {
    /// Publishes on `stats_topic` from `node`.
    pub fn new(node: &mut Node, stats_topic: &str, run: RunLog) -> Result<Self, SetupError> {
        let topic = endpoint(
            || format!("the topic {stats_topic}"),
            node.create_topic(
                &name(stats_topic)?,
                LearnerStats::type_name(),
                &default_qos(),
            ),
        )?;
        let stats = endpoint(
            || format!("a writer of {stats_topic}"),
            node.create_publisher(&topic, None),
        )?;
        Ok(StatsLog {
            run,
            stats,
            failed: false,
        })
    }

    fn publish(&mut self, stats: LearnerStats) {
        if let Err(e) = self.stats.publish(stats) {
            if !std::mem::replace(&mut self.failed, true) {
                self.run.warn(&format!(
                    "publishing the learner statistics failed ({e}); later failures are not reported"
                ));
            }
        }
    }

    /// While serving: the served episodes so far.
    pub fn serving(&mut self, progress: &Progress, served: &EvalReport, episodes_dropped: u64) {
        self.publish(LearnerStats {
            stamp: wall_time(),
            phase: "serving".into(),
            env_steps: progress.env_steps,
            updates: progress.updates,
            episodes: served.episodes as u64,
            episodes_dropped,
            mean_return: served.mean_return,
            landed_fraction: served.landed,
            eval_mean_return: f64::NAN,
            eval_landed_fraction: f64::NAN,
            eval_landed_low: f64::NAN,
            eval_landed_high: f64::NAN,
            best_eval_mean_return: f64::NAN,
            best_eval_landed_fraction: f64::NAN,
            landed_at_steps: 0,
            ..Default::default()
        });
    }
}

impl TrainingLog for StatsLog {
    fn update(&mut self, r: &UpdateRecord, total_steps: u64) {
        self.run.update(r, total_steps);
        let p = &r.progress;
        let interval = r
            .eval
            .as_ref()
            .map_or((f64::NAN, f64::NAN), EvalReport::landed_interval);
        self.publish(LearnerStats {
            stamp: wall_time(),
            phase: "training".into(),
            env_steps: p.env_steps,
            updates: p.updates,
            episodes: p.episodes,
            episodes_dropped: r.episodes_dropped,
            mean_return: r.update.mean_return,
            loss: r.update.loss,
            steps_per_s: r.steps_per_s,
            landed_fraction: r.landed,
            learning_rate: r.learning_rate,
            max_weight: r.update.max_weight,
            kl: r.update.kl,
            epochs: r.update.epochs as u32,
            entropy: r.update.entropy,
            entropy_coef: r.update.entropy_coef,
            eval_episodes: r.eval.as_ref().map_or(0, |e| e.episodes as u32),
            eval_mean_return: r.eval.as_ref().map_or(f64::NAN, |e| e.mean_return),
            eval_landed_fraction: r.eval.as_ref().map_or(f64::NAN, |e| e.landed),
            eval_landed_low: interval.0,
            eval_landed_high: interval.1,
            best_eval_mean_return: r.best.as_ref().map_or(f64::NAN, |b| b.mean_return),
            best_eval_landed_fraction: r.best.as_ref().map_or(f64::NAN, |b| b.landed),
            landed_at_steps: r.landed_at.unwrap_or(0),
        });
    }
}
