//! A run's log rows as TensorBoard scalars: every number a CSV row has, under CleanRL's tag
//! names where one exists (`charts/episodic_return`, `losses/approx_kl`, ...), with the
//! row's step (env steps, a clone's epoch, a DAgger iteration) as x. The event file is
//! written by `syntaxdot-summary` and flushed after every scalar, so TensorBoard follows a
//! run live.
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;
use syntaxdot_summary::SummaryWriter;

#[derive(Debug, thiserror::Error)]
pub enum TensorBoardError {
    #[error("cannot write TensorBoard events into {}", dir.display())]
    Io {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A programming error: rows are structs of named fields.
    #[error("a log row is not a struct of named fields ({0})")]
    NotARecord(String),
}

/// The fields that are a row's x, in the order they are looked for.
const STEP_FIELDS: [&str; 3] = ["env_steps", "epoch", "iteration"];

/// CleanRL's names (and the same scheme for ours) of the CSV's columns; a validation's
/// (`eval_...`) go under `eval/` as CleanRL's evaluations do.
fn tag(field: &str) -> String {
    if let Some(validation) = field.strip_prefix("eval_") {
        return tag(validation).replacen("charts/", "eval/", 1);
    }
    match field {
        "mean_return" => "charts/episodic_return".into(),
        "landed" => "charts/landed_fraction".into(),
        "learning_rate" => "charts/learning_rate".into(),
        "loss" => "losses/policy_loss".into(),
        "kl" => "losses/approx_kl".into(),
        "entropy" => "losses/entropy".into(),
        "max_weight" => "losses/max_importance_weight".into(),
        "epochs" => "losses/gradient_steps".into(),
        f if f.ends_with("_nll") => format!("losses/{f}"),
        f => format!("charts/{f}"),
    }
}

/// One event file of a run in a TensorBoard log folder.
pub struct TensorBoardLog {
    dir: PathBuf,
    writer: SummaryWriter<BufWriter<File>>,
}

impl TensorBoardLog {
    /// A new event file in `dir` (created if need be), named as TensorBoard's own writers
    /// name theirs (`events.out.tfevents.<time>.<host>`): a resumed run adds a file beside
    /// the first, and TensorBoard reads both as one run.
    pub fn create(dir: &Path) -> Result<Self, TensorBoardError> {
        let io = |source| TensorBoardError::Io {
            dir: dir.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let writer = SummaryWriter::from_prefix(dir.join("events")).map_err(io)?;
        Ok(TensorBoardLog {
            dir: dir.to_path_buf(),
            writer,
        })
    }

    /// Writes every number of `row` at the row's step; with env steps and wall seconds,
    /// also `charts/SPS` (env steps per second since the start, as CleanRL computes it).
    pub fn write<R: Serialize>(&mut self, row: &R) -> Result<(), TensorBoardError> {
        let value =
            serde_json::to_value(row).map_err(|e| TensorBoardError::NotARecord(e.to_string()))?;
        let serde_json::Value::Object(fields) = value else {
            return Err(TensorBoardError::NotARecord(value.to_string()));
        };
        let number = |name: &str| fields.get(name).and_then(serde_json::Value::as_f64);
        let step = STEP_FIELDS.iter().find_map(|f| number(f)).unwrap_or(0.0) as i64;
        let mut scalars: Vec<(String, f64)> = fields
            .iter()
            .filter(|(name, _)| !STEP_FIELDS.contains(&name.as_str()))
            .filter_map(|(name, v)| Some((tag(name), v.as_f64()?)))
            .collect();
        if let (Some(steps), Some(seconds)) = (number("env_steps"), number("wall_seconds")) {
            if seconds > 0.0 {
                scalars.push(("charts/SPS".into(), steps / seconds));
            }
        }
        for (tag, value) in scalars {
            self.writer
                .write_scalar(tag, step, value as f32)
                .map_err(|source| TensorBoardError::Io {
                    dir: self.dir.clone(),
                    source,
                })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_get_cleanrl_tags() {
        assert_eq!(tag("mean_return"), "charts/episodic_return");
        assert_eq!(tag("kl"), "losses/approx_kl");
        assert_eq!(tag("eval_mean_return"), "eval/episodic_return");
        assert_eq!(tag("eval_landed_low"), "eval/landed_low");
        assert_eq!(tag("train_nll"), "losses/train_nll");
        assert_eq!(tag("episodes_dropped"), "charts/episodes_dropped");
    }

    #[test]
    fn a_row_that_is_not_a_record_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let mut log = TensorBoardLog::create(&dir.path().join("tb")).unwrap();
        assert!(matches!(
            log.write(&3.5),
            Err(TensorBoardError::NotARecord(_))
        ));
        let files: Vec<_> = std::fs::read_dir(dir.path().join("tb")).unwrap().collect();
        assert_eq!(files.len(), 1);
    }
}
