//! Policy checkpoints: `NAME.safetensors` (the actor's tensors, names in `policy.rs`, and
//! Adam's moments of each, `adam.m.NAME` and `adam.v.NAME`; loadable with Python's
//! `safetensors` package) beside `NAME.json` (format, actor kind, hyperparameters, progress,
//! tensor shapes). Both are written to a temporary file and renamed, so a crash never leaves
//! a half-written checkpoint. Checkpoints without moments (older ones) load with fresh ones.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tch::Tensor;

use super::adam::moment_names;
use super::config::ReinforceConfig;
use super::policy::{ActorKind, HIDDEN, OBS_DIM};
use super::reinforce::{Reinforce, UpdateStats};
use super::report::EvalReport;

pub const FORMAT: &str = "lander-policy/1";

/// How far a run has come.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub env_steps: u64,
    pub updates: u64,
    pub episodes: u64,
    pub wall_seconds: f64,
    /// Mean return of the last batch.
    pub mean_return: f64,
}

impl Progress {
    /// Counts an update in; `wall_seconds` is the run's time so far.
    pub fn record(&mut self, update: &UpdateStats, wall_seconds: f64) {
        self.env_steps += update.steps as u64;
        self.updates += 1;
        self.episodes += update.episodes as u64;
        self.mean_return = update.mean_return;
        self.wall_seconds = wall_seconds;
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    pub format: String,
    pub actor: ActorKind,
    pub obs_dim: i64,
    pub hidden: [i64; 2],
    pub action_dim: i64,
    pub seed: i64,
    pub config: ReinforceConfig,
    pub progress: Progress,
    /// The greedy evaluation that made this the run's best policy (best checkpoints only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval: Option<EvalReport>,
    pub tensors: BTreeMap<String, Vec<i64>>,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a lander checkpoint sidecar: {reason}")]
    BadSidecar { path: PathBuf, reason: String },
    #[error("{path} holds format {found:?}, this lander reads {FORMAT:?}")]
    Format { path: PathBuf, found: String },
    #[error("{path} does not match its sidecar: {reason}")]
    Mismatch { path: PathBuf, reason: String },
    #[error("{path} is not a readable safetensors file (truncated or corrupt?): {reason}")]
    Corrupt { path: PathBuf, reason: String },
}

/// `dir/name.safetensors` and `dir/name.json` for a path given with either extension or none.
pub fn paths(path: &Path) -> (PathBuf, PathBuf) {
    let stem = match path.extension().and_then(|e| e.to_str()) {
        Some("safetensors" | "json") => path.with_extension(""),
        _ => path.to_path_buf(),
    };
    (
        stem.with_extension("safetensors"),
        stem.with_extension("json"),
    )
}

/// The checkpoint `NAME-suffix` beside `NAME` (either file name, or none).
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let (tensors, _) = paths(path);
    let stem = tensors.with_extension("");
    let name = stem
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    stem.with_file_name(format!("{name}-{suffix}"))
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), CheckpointError>,
) -> Result<(), CheckpointError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    write(&tmp)?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Saves the learner's networks, Adam's moments and the run's progress.
pub fn save(
    learner: &Reinforce,
    seed: i64,
    progress: &Progress,
    path: &Path,
) -> Result<(), CheckpointError> {
    save_with_eval(learner, seed, progress, None, path)
}

/// [`save`], with the greedy evaluation of the policy recorded in the sidecar.
pub fn save_with_eval(
    learner: &Reinforce,
    seed: i64,
    progress: &Progress,
    eval: Option<&EvalReport>,
    path: &Path,
) -> Result<(), CheckpointError> {
    let (tensors_path, sidecar_path) = paths(path);
    let mut named: Vec<(String, Tensor)> = learner.vs.variables().into_iter().collect();
    named.extend(learner.optimizer.moments());
    named.sort_by(|a, b| a.0.cmp(&b.0));
    let sidecar = Sidecar {
        format: FORMAT.into(),
        actor: learner.actor.kind,
        obs_dim: OBS_DIM,
        hidden: [HIDDEN, HIDDEN],
        action_dim: learner.actor.kind.out_dim(),
        seed,
        config: learner.config.clone(),
        progress: progress.clone(),
        eval: eval.cloned(),
        tensors: named.iter().map(|(n, t)| (n.clone(), t.size())).collect(),
    };
    write_atomically(&tensors_path, |tmp| {
        Tensor::write_safetensors(&named, tmp).map_err(|e| CheckpointError::Corrupt {
            path: tmp.to_path_buf(),
            reason: e.to_string(),
        })
    })?;
    write_atomically(&sidecar_path, |tmp| {
        let text = serde_json::to_string_pretty(&sidecar).expect("sidecar serialises");
        std::fs::write(tmp, text).map_err(io(tmp))
    })
}

/// The sidecar of the checkpoint at `path` (either file name, or none), if there is one.
pub fn sidecar_if_any(path: &Path) -> Result<Option<Sidecar>, CheckpointError> {
    let (_, sidecar) = paths(path);
    if !sidecar.exists() {
        return Ok(None);
    }
    read_sidecar(&sidecar).map(Some)
}

fn read_sidecar(path: &Path) -> Result<Sidecar, CheckpointError> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| CheckpointError::BadSidecar {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    if let Some(found) = value.get("format").and_then(|f| f.as_str()) {
        if found != FORMAT {
            return Err(CheckpointError::Format {
                path: path.to_path_buf(),
                found: found.into(),
            });
        }
    }
    serde_json::from_value(value).map_err(|e| CheckpointError::BadSidecar {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Loads a checkpoint into a learner with the saved hyperparameters and Adam's moments.
pub fn load(path: &Path) -> Result<(Reinforce, Sidecar), CheckpointError> {
    let (tensors_path, sidecar_path) = paths(path);
    let sidecar = read_sidecar(&sidecar_path)?;
    let mut learner = Reinforce::new(sidecar.actor, sidecar.config.clone(), sidecar.seed);
    let mismatch = |reason: String| CheckpointError::Mismatch {
        path: tensors_path.clone(),
        reason,
    };
    let actor: BTreeMap<String, Vec<i64>> = learner
        .vs
        .variables()
        .into_iter()
        .map(|(n, t)| (n, t.size()))
        .collect();
    let mut with_moments = actor.clone();
    for (name, shape) in &actor {
        for m in moment_names(name) {
            with_moments.insert(m, shape.clone());
        }
    }
    if sidecar.tensors != actor && sidecar.tensors != with_moments {
        return Err(CheckpointError::Mismatch {
            path: sidecar_path,
            reason: format!(
                "a {:?} actor has tensors {actor:?} (and their Adam moments), the sidecar lists {:?}",
                sidecar.actor, sidecar.tensors
            ),
        });
    }
    let file = std::fs::read(&tensors_path).map_err(io(&tensors_path))?;
    let stored =
        safetensors::SafeTensors::deserialize(&file).map_err(|e| CheckpointError::Corrupt {
            path: tensors_path.clone(),
            reason: e.to_string(),
        })?;
    let read = |name: &str, shape: &[i64]| -> Result<Tensor, CheckpointError> {
        let view = stored
            .tensor(name)
            .map_err(|_| mismatch(format!("tensor {name} is missing")))?;
        let dims: Vec<i64> = view.shape().iter().map(|&d| d as i64).collect();
        if dims != shape || view.dtype() != safetensors::Dtype::F32 {
            return Err(mismatch(format!(
                "tensor {name} is {:?} {dims:?}, expected F32 {shape:?}",
                view.dtype()
            )));
        }
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(mismatch(format!(
                "tensor {name} holds NaN or infinite values"
            )));
        }
        Ok(Tensor::from_slice(&values).view(shape))
    };
    let mut variables = learner.vs.variables();
    for (name, shape) in &actor {
        let value = read(name, shape)?;
        let var = variables.get_mut(name).expect("listed above");
        tch::no_grad(|| var.copy_(&value));
    }
    if sidecar.tensors == with_moments {
        let mut moments = BTreeMap::new();
        for (name, shape) in &with_moments {
            if !actor.contains_key(name) {
                moments.insert(name.clone(), read(name, shape)?);
            }
        }
        learner.optimizer.restore(sidecar.progress.updates, |name| {
            moments.remove(name).expect("read above")
        });
    }
    Ok((learner, sidecar))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A learner after `updates` updates on a made-up episode, so its moments are not zero.
    fn trained(kind: ActorKind, updates: usize) -> Reinforce {
        use crate::learn::reinforce::{Actions, Episode};
        let mut learner = Reinforce::new(kind, ReinforceConfig::default(), 7);
        let ep = Episode {
            observations: vec![[0.1; 8], [0.2; 8], [0.3; 8]],
            actions: match kind {
                ActorKind::Categorical => Actions::Discrete(vec![0, 2, 3]),
                ActorKind::Gaussian => Actions::Continuous(vec![[0.5, -0.5]; 3]),
            },
            log_probs: vec![-1.0; 3],
            rewards: vec![1.0, -2.0, 3.0],
        };
        for _ in 0..updates {
            learner.update(std::slice::from_ref(&ep)).unwrap();
        }
        learner
    }

    #[test]
    fn round_trip_keeps_weights_moments_config_and_progress() {
        for kind in [ActorKind::Categorical, ActorKind::Gaussian] {
            let tmp = tempfile::tempdir().unwrap();
            let dir = tmp.path();
            let learner = trained(kind, 3);
            let progress = Progress {
                env_steps: 1234,
                updates: 3,
                episodes: 12,
                wall_seconds: 1.5,
                mean_return: -80.0,
            };
            save(&learner, 7, &progress, &dir.join("p")).unwrap();
            let (loaded, sidecar) = load(&dir.join("p.safetensors")).unwrap();
            assert_eq!(sidecar.progress, progress);
            assert_eq!(sidecar.actor, kind);
            let obs = Tensor::from_slice(&[0.3f32; 8]).view([1, 8]);
            assert!(learner
                .actor
                .head(&obs)
                .allclose(&loaded.actor.head(&obs), 0.0, 0.0, false));
            assert_eq!(loaded.optimizer.steps, 3);
            let saved = learner.optimizer.moments();
            assert_eq!(saved.len(), 2 * learner.vs.variables().len());
            for ((name, m), (loaded_name, l)) in saved.iter().zip(loaded.optimizer.moments()) {
                assert_eq!(name, &loaded_name);
                assert!(
                    m.abs().sum(tch::Kind::Float).double_value(&[]) > 0.0,
                    "{name}"
                );
                assert!(m.allclose(&l, 0.0, 0.0, false), "{name}");
            }
            assert!(!dir.join("p.json.tmp").exists() && !dir.join("p.safetensors.tmp").exists());
        }
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let learner = Reinforce::new(ActorKind::Categorical, ReinforceConfig::default(), 1);
        save(&learner, 1, &Progress::default(), &dir.join("p")).unwrap();
        let (tensors, sidecar) = paths(&dir.join("p"));

        // Truncated tensors.
        let bytes = std::fs::read(&tensors).unwrap();
        std::fs::write(&tensors, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(
            load(&tensors),
            Err(CheckpointError::Corrupt { .. })
        ));
        std::fs::write(&tensors, &bytes).unwrap();

        // A Gaussian sidecar over categorical tensors.
        let good = std::fs::read_to_string(&sidecar).unwrap();
        std::fs::write(&sidecar, good.replace("\"categorical\"", "\"gaussian\"")).unwrap();
        assert!(matches!(
            load(&tensors),
            Err(CheckpointError::Mismatch { .. })
        ));

        // Not JSON, a future format, a missing file.
        std::fs::write(&sidecar, "{ not json").unwrap();
        assert!(matches!(
            load(&tensors),
            Err(CheckpointError::BadSidecar { .. })
        ));
        std::fs::write(&sidecar, good.replace(FORMAT, "lander-policy/9")).unwrap();
        assert!(matches!(
            load(&tensors),
            Err(CheckpointError::Format { .. })
        ));
        assert!(matches!(
            load(&dir.join("nope")),
            Err(CheckpointError::Io { .. })
        ));

        // NaN weights, NaN moments.
        std::fs::write(&sidecar, &good).unwrap();
        let nan = Tensor::from_slice(&[f32::NAN; 64]);
        for poisoned in ["actor.l0.bias", "adam.v.actor.l0.bias"] {
            let mut named: Vec<(String, Tensor)> = learner.vs.variables().into_iter().collect();
            named.extend(learner.optimizer.moments());
            for (n, t) in named.iter_mut() {
                if n == poisoned {
                    *t = nan.shallow_clone();
                }
            }
            Tensor::write_safetensors(&named, &tensors).unwrap();
            let err = load(&tensors).err().expect("refused");
            assert!(
                matches!(err, CheckpointError::Mismatch { .. }),
                "{poisoned}: {err}"
            );
        }
    }

    #[test]
    fn checkpoints_without_moments_load_with_fresh_ones() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let learner = trained(ActorKind::Categorical, 2);
        save(&learner, 7, &Progress::default(), &dir.join("p")).unwrap();
        let (tensors, sidecar) = paths(&dir.join("p"));
        // What checkpoints held before the moments were saved: the actor alone.
        let actor: Vec<(String, Tensor)> = learner.vs.variables().into_iter().collect();
        Tensor::write_safetensors(&actor, &tensors).unwrap();
        let mut json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
        json["tensors"]
            .as_object_mut()
            .unwrap()
            .retain(|name, _| !name.starts_with("adam."));
        std::fs::write(&sidecar, json.to_string()).unwrap();
        let (loaded, _) = load(&tensors).unwrap();
        assert_eq!(loaded.optimizer.steps, 0);
        for (name, m) in loaded.optimizer.moments() {
            assert_eq!(
                m.abs().sum(tch::Kind::Float).double_value(&[]),
                0.0,
                "{name}"
            );
        }
        let obs = Tensor::from_slice(&[0.3f32; 8]).view([1, 8]);
        assert!(learner
            .actor
            .head(&obs)
            .allclose(&loaded.actor.head(&obs), 0.0, 0.0, false));
    }
}
