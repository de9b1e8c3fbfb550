//! What a training run reports, by name, after every update: a CSV row, a `LearnerStats`
//! message and the progress bar (or a plain line every ten updates off a terminal). A write
//! that fails is reported once, on stderr, and training goes on.
use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use indicatif::{ProgressBar, ProgressStyle};
use ros2_client::{Node, Publisher};
use serde::{Deserialize, Serialize};

use super::msgs::{LearnerStats, Time};
use super::qos::default_qos;
use super::setup::{endpoint, name, SetupError};
use crate::learn::checkpoint::Progress;
use crate::learn::reinforce::UpdateStats;

#[derive(Debug, thiserror::Error)]
#[error("{}", path.display())]
pub struct LogError {
    path: PathBuf,
    #[source]
    source: csv::Error,
}

/// One CSV row: the run's progress after an update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgressRow {
    pub env_steps: u64,
    pub wall_seconds: f64,
    /// Mean undiscounted return of the batch's episodes.
    pub mean_return: f64,
    pub episodes: u64,
    pub loss: f64,
    /// The rate this update used (the schedule's).
    pub learning_rate: f64,
    /// Largest importance weight in the batch.
    pub max_weight: f64,
}

/// The CSV log: one row per update, flushed at once so a run can be followed live.
pub struct CsvLog {
    path: PathBuf,
    /// None once a write failed: the log stops there.
    writer: Option<csv::Writer<File>>,
}

impl CsvLog {
    /// Creates `path` (and its folder), or appends to it when `append` and it exists.
    pub fn open(path: &Path, append: bool) -> Result<Self, LogError> {
        let err = |e: std::io::Error| LogError {
            path: path.to_path_buf(),
            source: e.into(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(err)?;
        }
        let fresh = !append || !path.exists();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(!fresh)
            .write(true)
            .truncate(fresh)
            .open(path)
            .map_err(err)?;
        Ok(CsvLog {
            path: path.to_path_buf(),
            writer: Some(
                csv::WriterBuilder::new()
                    .has_headers(fresh)
                    .from_writer(file),
            ),
        })
    }

    /// Writes one row. The first failure is returned and ends the log; later rows are
    /// not attempted.
    pub fn write(&mut self, row: &ProgressRow) -> Result<(), LogError> {
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let written = writer
            .serialize(row)
            .and_then(|()| writer.flush().map_err(csv::Error::from));
        written.map_err(|source| {
            self.writer = None;
            LogError {
                path: self.path.clone(),
                source,
            }
        })
    }

    pub fn stopped(&self) -> bool {
        self.writer.is_none()
    }
}

fn wall_time() -> Time {
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_nanos(now.as_nanos() as u64)
}

/// How a run shows its progress on the terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Display {
    /// A bar on a terminal, else a plain line every ten updates.
    Progress,
    Quiet,
}

pub struct TrainingLog {
    csv: Option<CsvLog>,
    stats: Publisher<LearnerStats>,
    stats_failed: bool,
    bar: ProgressBar,
    display: Display,
}

impl TrainingLog {
    pub fn new(
        node: &mut Node,
        stats_topic: &str,
        csv: Option<CsvLog>,
        display: Display,
        total_steps: u64,
    ) -> Result<Self, SetupError> {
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
        let bar = match display {
            // Hidden by indicatif itself when stderr is not a terminal.
            Display::Progress => ProgressBar::new(total_steps).with_style(
                ProgressStyle::with_template("[{bar:30}] {msg}")
                    .expect("the template is valid")
                    .progress_chars("#>-"),
            ),
            Display::Quiet => ProgressBar::hidden(),
        };
        Ok(TrainingLog {
            csv,
            stats,
            stats_failed: false,
            bar,
            display,
        })
    }

    /// The bar, for others that print while it shows (warnings go above it).
    pub fn bar(&self) -> ProgressBar {
        self.bar.clone()
    }

    fn warn(&self, message: String) {
        self.bar.suspend(|| eprintln!("warning: {message}"));
    }

    fn publish(&mut self, stats: LearnerStats) {
        if let Err(e) = self.stats.publish(stats) {
            if !std::mem::replace(&mut self.stats_failed, true) {
                self.warn(format!(
                    "publishing the learner statistics failed ({e}); later failures are not reported"
                ));
            }
        }
    }

    /// After an update: the CSV row, the statistics message, the progress line.
    pub fn update(
        &mut self,
        progress: &Progress,
        update: &UpdateStats,
        learning_rate: f64,
        steps_per_s: f64,
        episodes_dropped: u64,
        total_steps: u64,
    ) {
        let row = ProgressRow {
            env_steps: progress.env_steps,
            wall_seconds: progress.wall_seconds,
            mean_return: update.mean_return,
            episodes: progress.episodes,
            loss: update.loss,
            learning_rate,
            max_weight: update.max_weight,
        };
        if let Some(Err(e)) = self.csv.as_mut().map(|csv| csv.write(&row)) {
            self.warn(format!(
                "cannot write the CSV log {e} ({}); training goes on without it",
                std::error::Error::source(&e).map_or(String::new(), |s| s.to_string())
            ));
        }
        self.publish(LearnerStats {
            stamp: wall_time(),
            phase: "training".into(),
            env_steps: progress.env_steps,
            updates: progress.updates,
            episodes: progress.episodes,
            episodes_dropped,
            mean_return: update.mean_return,
            loss: update.loss,
            steps_per_s,
        });
        let summary = format!(
            "{:>8}/{total_steps} steps, {steps_per_s:>6.0} steps/s, mean return {:>7.1}, episodes {:>6}, lr {learning_rate:.2e}, max w {:.1}",
            progress.env_steps, update.mean_return, progress.episodes, update.max_weight
        );
        self.bar.set_position(progress.env_steps.min(total_steps));
        if !self.bar.is_hidden() {
            self.bar.set_message(summary);
        } else if self.display == Display::Progress && progress.updates.is_multiple_of(10) {
            eprintln!("{summary}");
        }
    }

    /// While serving: the served episodes so far, as a statistics message.
    pub fn serving(
        &mut self,
        progress: &Progress,
        episodes: u64,
        mean_return: f64,
        episodes_dropped: u64,
    ) {
        self.publish(LearnerStats {
            stamp: wall_time(),
            phase: "serving".into(),
            env_steps: progress.env_steps,
            updates: progress.updates,
            episodes,
            episodes_dropped,
            mean_return,
            loss: 0.0,
            steps_per_s: 0.0,
        });
    }

    /// Clears the bar at the end of training.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(env_steps: u64) -> ProgressRow {
        ProgressRow {
            env_steps,
            wall_seconds: 1.5,
            mean_return: -120.25,
            episodes: 7,
            loss: 0.125,
            learning_rate: 5e-3,
            max_weight: 1.0,
        }
    }

    #[test]
    fn rows_read_back_by_name_and_a_resumed_log_appends_without_a_second_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs/progress.csv");
        CsvLog::open(&path, false)
            .unwrap()
            .write(&row(100))
            .unwrap();
        let mut resumed = CsvLog::open(&path, true).unwrap();
        resumed.write(&row(200)).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text.lines().next().unwrap(),
            "env_steps,wall_seconds,mean_return,episodes,loss,learning_rate,max_weight"
        );
        let rows: Vec<ProgressRow> = csv::Reader::from_path(&path)
            .unwrap()
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(rows, vec![row(100), row(200)]);
    }

    /// `let _ =` on a row used to lose the log silently on a full disk.
    #[test]
    fn regression_a_full_disk_is_reported_once_and_stops_the_log() {
        let mut log = CsvLog::open(Path::new("/dev/full"), false).unwrap();
        let err = log.write(&row(1)).unwrap_err();
        assert!(err.to_string().contains("/dev/full"), "{err}");
        assert!(log.stopped());
        assert!(log.write(&row(2)).is_ok(), "reported once only");
    }
}
