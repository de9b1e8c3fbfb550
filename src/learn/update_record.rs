//! What each update of a training run reports ([`UpdateRecord`]) and where it goes
//! ([`TrainingLog`]: the console and CSV of `run_log.rs`, the statistics topic, a test's
//! list).
use super::checkpoint::Progress;
use super::reinforce::UpdateStats;
use super::report::EvalReport;

/// Everything an update reports.
#[derive(Clone, Debug)]
pub struct UpdateRecord {
    pub progress: Progress,
    pub update: UpdateStats,
    /// Fraction of the batch's episodes that landed: a hovering policy earns a mean return
    /// near a landing one's, but lands nothing.
    pub landed: f64,
    pub learning_rate: f64,
    pub steps_per_s: f64,
    pub episodes_dropped: u64,
    /// The greedy evaluation made after this update, if one was.
    pub eval: Option<EvalReport>,
    /// The best greedy evaluation so far.
    pub best: Option<EvalReport>,
    /// The env steps at which the best validated policy first met the landing bar.
    pub landed_at: Option<u64>,
}

/// Where a run's records go (CSV, a ROS topic, a progress bar).
pub trait TrainingLog {
    fn update(&mut self, record: &UpdateRecord, total_steps: u64);
}
