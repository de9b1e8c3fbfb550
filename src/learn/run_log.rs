//! What a training run reports on the console, in its CSV and in TensorBoard, by name, after
//! every update: a CSV row (its numbers as TensorBoard scalars too) and the progress bar (or
//! a plain line every ten updates off a terminal). A write that fails is reported once, on
//! stderr, and training goes on.
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use super::report::EvalReport;
use super::tensorboard::TensorBoardLog;
use super::update_record::{TrainingLog, UpdateRecord};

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
    /// Fraction of the batch's episodes that landed.
    pub landed: f64,
    pub episodes: u64,
    pub loss: f64,
    /// The rate this update used (the schedule's).
    pub learning_rate: f64,
    /// Largest importance weight in the update's last epoch.
    pub max_weight: f64,
    /// Mean KL divergence the update moved the policy by.
    pub kl: f64,
    /// Gradient steps the update took.
    pub epochs: usize,
    /// The policy's mean entropy over the batch's states before the update.
    pub entropy: f64,
    /// The entropy bonus's weight in the update.
    pub entropy_coef: f64,
    /// Greedy evaluation on the validation seeds after this update (empty when none).
    pub eval_mean_return: Option<f64>,
    pub eval_landed: Option<f64>,
    /// The validation's size, and its landed fraction's 95% interval (Wilson's).
    pub eval_episodes: Option<usize>,
    pub eval_landed_low: Option<f64>,
    pub eval_landed_high: Option<f64>,
    /// Episodes thrown away so far because their lander's stream broke (a sim restarted,
    /// states lost), as the statistics topic counts them.
    pub episodes_dropped: u64,
    /// Env steps at which the best validated policy first met the landing bar (empty until
    /// it has): how many steps the run took to land.
    pub landed_at_steps: Option<u64>,
}

impl ProgressRow {
    pub fn new(r: &UpdateRecord) -> Self {
        let interval = r.eval.as_ref().map(EvalReport::landed_interval);
        ProgressRow {
            env_steps: r.progress.env_steps,
            wall_seconds: r.progress.wall_seconds,
            mean_return: r.update.mean_return,
            landed: r.landed,
            episodes: r.progress.episodes,
            loss: r.update.loss,
            learning_rate: r.learning_rate,
            max_weight: r.update.max_weight,
            kl: r.update.kl,
            epochs: r.update.epochs,
            entropy: r.update.entropy,
            entropy_coef: r.update.entropy_coef,
            eval_mean_return: r.eval.as_ref().map(|e| e.mean_return),
            eval_landed: r.eval.as_ref().map(|e| e.landed),
            eval_episodes: r.eval.as_ref().map(|e| e.episodes),
            eval_landed_low: interval.map(|i| i.0),
            eval_landed_high: interval.map(|i| i.1),
            episodes_dropped: r.episodes_dropped,
            landed_at_steps: r.landed_at,
        }
    }
}

/// A CSV log: one row per update (or epoch, or iteration), by name, flushed at once so a
/// run can be followed live.
pub struct CsvLog {
    path: PathBuf,
    /// None once a write failed: the log stops there.
    writer: Option<csv::Writer<File>>,
    /// The header line of the file appended to, until the first row is checked against it:
    /// rows of other columns (another build's log) would corrupt it.
    appending_to: Option<String>,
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
        let appending_to = match append {
            true if path.exists() => first_line(path).map_err(err)?,
            _ => None,
        };
        let fresh = appending_to.is_none();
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
            appending_to,
        })
    }

    /// Writes one row. The first failure is returned and ends the log; later rows are
    /// not attempted.
    pub fn write<R: Serialize>(&mut self, row: &R) -> Result<(), LogError> {
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let written = continues(self.appending_to.take(), row)
            .and_then(|()| writer.serialize(row))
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

/// A file's first line (None when it is empty).
fn first_line(path: &Path) -> std::io::Result<Option<String>> {
    let mut line = String::new();
    BufReader::new(File::open(path)?).read_line(&mut line)?;
    let line = line.trim_end_matches(['\r', '\n']);
    Ok((!line.is_empty()).then(|| line.to_string()))
}

/// Whether rows like `row` may go on after `header`, the first line of the file appended to
/// (None: a new file).
fn continues<R: Serialize>(header: Option<String>, row: &R) -> Result<(), csv::Error> {
    let Some(header) = header else {
        return Ok(());
    };
    let ours = header_of(row)?;
    if header == ours {
        return Ok(());
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("its columns ({header}) are not the ones this build writes ({ours}); it is left as it was: log to a new file"),
    )
    .into())
}

/// The header line the csv crate writes for rows like `row`.
fn header_of<R: Serialize>(row: &R) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.serialize(row)?;
    let bytes = writer
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    let text = String::from_utf8_lossy(&bytes);
    Ok(text.lines().next().unwrap_or_default().to_string())
}

fn cause(e: &dyn std::error::Error) -> String {
    e.source().map_or(String::new(), |s| s.to_string())
}

/// How a run shows its progress on the terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Display {
    /// A bar on a terminal, else a plain line every ten updates.
    Progress,
    Quiet,
}

/// The console, the CSV and the TensorBoard events of a run.
pub struct RunLog {
    csv: Option<CsvLog>,
    tensorboard: Option<TensorBoardLog>,
    bar: ProgressBar,
    display: Display,
}

impl RunLog {
    pub fn new(csv: Option<CsvLog>, display: Display, total_steps: u64) -> Self {
        let bar = match display {
            // Hidden by indicatif itself when stderr is not a terminal.
            Display::Progress => ProgressBar::new(total_steps).with_style(
                ProgressStyle::with_template("[{bar:30}] {msg}")
                    .expect("the template is valid")
                    .progress_chars("#>-"),
            ),
            Display::Quiet => ProgressBar::hidden(),
        };
        RunLog {
            csv,
            tensorboard: None,
            bar,
            display,
        }
    }

    /// Writes every row's numbers into TensorBoard events too.
    pub fn with_tensorboard(mut self, tensorboard: Option<TensorBoardLog>) -> Self {
        self.tensorboard = tensorboard;
        self
    }

    /// The bar, for others that print while it shows (warnings go above it).
    pub fn bar(&self) -> ProgressBar {
        self.bar.clone()
    }

    /// Prints a warning above the bar.
    pub fn warn(&self, message: &str) {
        self.bar.suspend(|| eprintln!("warning: {message}"));
    }

    /// Prints a line above the bar (nothing when quiet).
    pub fn note(&self, message: &str) {
        if self.display == Display::Progress {
            self.bar.suspend(|| eprintln!("{message}"));
        }
    }

    /// Writes a CSV row and its TensorBoard scalars; the first failure of either is
    /// reported, and the run goes on without that log.
    pub fn row<R: Serialize>(&mut self, row: &R) {
        if let Some(Err(e)) = self.csv.as_mut().map(|csv| csv.write(row)) {
            self.warn(&format!(
                "cannot write the CSV log {e} ({}); the run goes on without it",
                cause(&e)
            ));
        }
        if let Some(Err(e)) = self.tensorboard.as_mut().map(|tb| tb.write(row)) {
            self.tensorboard = None;
            self.warn(&format!(
                "{e} ({}); the run goes on without them",
                cause(&e)
            ));
        }
    }

    /// Clears the bar at the end of training.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl TrainingLog for RunLog {
    fn update(&mut self, r: &UpdateRecord, total_steps: u64) {
        self.row(&ProgressRow::new(r));
        let p = &r.progress;
        let mut summary = format!(
            "{:>8}/{total_steps} steps, {:>6.0} steps/s, mean return {:>7.1}, landed {:>3.0}%, lr {:.2e}, max w {:.1}, kl {:.4}, entropy {:.2}",
            p.env_steps,
            r.steps_per_s,
            r.update.mean_return,
            100.0 * r.landed,
            r.learning_rate,
            r.update.max_weight,
            r.update.kl,
            r.update.entropy
        );
        if let Some(e) = &r.eval {
            let (low, high) = e.landed_interval();
            summary += &format!(
                " | greedy {:.1}, landed {:.0}% ({:.0}–{:.0}%, {} episodes)",
                e.mean_return,
                100.0 * e.landed,
                100.0 * low,
                100.0 * high,
                e.episodes
            );
        }
        if let Some(b) = &r.best {
            summary += &format!(" (best {:.1})", b.mean_return);
        }
        self.bar.set_position(p.env_steps.min(total_steps));
        if !self.bar.is_hidden() {
            self.bar.set_message(summary);
        } else if self.display == Display::Progress
            && (p.updates.is_multiple_of(10) || r.eval.is_some())
        {
            eprintln!("{summary}");
        }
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
            landed: 0.25,
            episodes: 7,
            loss: 0.125,
            learning_rate: 5e-3,
            max_weight: 1.0,
            kl: 0.01,
            epochs: 3,
            entropy: 1.25,
            entropy_coef: 0.02,
            eval_mean_return: (env_steps == 200).then_some(150.5),
            eval_landed: (env_steps == 200).then_some(0.5),
            eval_episodes: (env_steps == 200).then_some(50),
            eval_landed_low: (env_steps == 200).then_some(0.25),
            eval_landed_high: (env_steps == 200).then_some(0.75),
            episodes_dropped: 2,
            landed_at_steps: (env_steps == 200).then_some(200),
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
            "env_steps,wall_seconds,mean_return,landed,episodes,loss,learning_rate,max_weight,kl,epochs,entropy,entropy_coef,eval_mean_return,eval_landed,eval_episodes,eval_landed_low,eval_landed_high,episodes_dropped,landed_at_steps"
        );
        let rows: Vec<ProgressRow> = csv::Reader::from_path(&path)
            .unwrap()
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(rows, vec![row(100), row(200)]);
    }

    /// A resumed run appended this build's rows under another build's header (the CSV
    /// gained `episodes_dropped`), misaligning every column after it.
    #[test]
    fn regression_a_resumed_log_of_other_columns_is_refused_and_left_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("progress.csv");
        let before = "env_steps,wall_seconds,mean_return\n100,1.5,-120.25\n";
        std::fs::write(&path, before).unwrap();
        let mut resumed = CsvLog::open(&path, true).unwrap();
        let err = resumed.write(&row(200)).unwrap_err();
        let cause = std::error::Error::source(&err).unwrap().to_string();
        assert!(err.to_string().contains("progress.csv"), "{err}");
        assert!(
            cause.contains("env_steps,wall_seconds,mean_return)"),
            "{cause}"
        );
        assert!(cause.contains("episodes_dropped"), "{cause}");
        assert!(resumed.stopped());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
        // An empty file is a new log: it gets the header.
        std::fs::write(&path, "").unwrap();
        CsvLog::open(&path, true).unwrap().write(&row(100)).unwrap();
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("env_steps,"));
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
