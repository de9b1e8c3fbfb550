//! Policy checkpoints: one file, `NAME.safetensors`, with the actor's tensors (names in
//! `policy.rs`) and Adam's moments of each (`adam.m.NAME`, `adam.v.NAME`), and in the
//! header's `__metadata__`, under `lander`, the sidecar: format, actor kind,
//! hyperparameters, progress, tensor shapes (loadable with Python's `safetensors` package).
//! It is written to a temporary file, fsync'd, renamed over the old one and the directory
//! fsync'd: a crash at any moment leaves the old checkpoint or the new one, never new tensors
//! with an old sidecar. Older checkpoints load too: two files (the sidecar in `NAME.json`
//! beside the tensors), and without moments (fresh ones).
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tch::Tensor;

use super::adam::moment_names;
use super::config::ReinforceConfig;
use super::policy::{ActorKind, HIDDEN, OBS_DIM};
use super::reinforce::{Reinforce, UpdateStats};
use super::report::EvalReport;

pub const FORMAT: &str = "lander-policy/1";
/// The key of the sidecar in the safetensors header's `__metadata__`.
const METADATA_KEY: &str = "lander";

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

/// `dir/name.safetensors` and the older checkpoints' sidecar `dir/name.json`, for a path given
/// with either extension or none.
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

/// Writes `bytes` to `path` so that a crash at any moment leaves the old file or the new one:
/// a temporary file, fsync'd, renamed over `path`, and the directory fsync'd (the rename).
fn write_durably(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => dir,
        None => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let tmp = path.with_extension("safetensors.tmp");
    let mut file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
    file.write_all(bytes).map_err(io(&tmp))?;
    file.sync_all().map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io(dir))
}

/// A safetensors file of f32 tensors with the sidecar in its metadata.
fn encode(named: &[(String, Tensor)], sidecar: &str) -> Vec<u8> {
    let data: Vec<(&str, Vec<usize>, Vec<u8>)> = named
        .iter()
        .map(|(name, t)| {
            let values = Vec::<f32>::try_from(t.flatten(0, -1)).expect("f32 tensors");
            let shape = t.size().iter().map(|&d| d as usize).collect();
            (
                name.as_str(),
                shape,
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            )
        })
        .collect();
    let views = data.iter().map(|(name, shape, bytes)| {
        let view =
            safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), bytes)
                .expect("the shape matches the data");
        (*name, view)
    });
    let metadata = HashMap::from([(METADATA_KEY.to_string(), sidecar.to_string())]);
    safetensors::tensor::serialize(views, &Some(metadata)).expect("f32 tensors serialise")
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
    let text = serde_json::to_string(&sidecar).expect("sidecar serialises");
    write_durably(&tensors_path, &encode(&named, &text))?;
    // An older checkpoint's sidecar is stale now (and no longer read: the file's own wins).
    match std::fs::remove_file(&sidecar_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(&sidecar_path)(e)),
        _ => Ok(()),
    }
}

/// The sidecar of the checkpoint at `path` (either file name, or none), if there is one.
pub fn sidecar_if_any(path: &Path) -> Result<Option<Sidecar>, CheckpointError> {
    let (tensors, _) = paths(path);
    if !tensors.exists() {
        return Ok(None);
    }
    let file = std::fs::read(&tensors).map_err(io(&tensors))?;
    read_sidecar(path, &file).map(Some)
}

/// The sidecar in the checkpoint file's metadata, or for an older checkpoint in `NAME.json`.
fn read_sidecar(path: &Path, file: &[u8]) -> Result<Sidecar, CheckpointError> {
    let (tensors_path, sidecar_path) = paths(path);
    let (_, metadata) =
        safetensors::SafeTensors::read_metadata(file).map_err(|e| CheckpointError::Corrupt {
            path: tensors_path.clone(),
            reason: e.to_string(),
        })?;
    match metadata
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
    {
        Some(text) => parse_sidecar(&tensors_path, text),
        None => {
            let text = std::fs::read_to_string(&sidecar_path).map_err(io(&sidecar_path))?;
            parse_sidecar(&sidecar_path, &text)
        }
    }
}

fn parse_sidecar(path: &Path, text: &str) -> Result<Sidecar, CheckpointError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| CheckpointError::BadSidecar {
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
    let (tensors_path, _) = paths(path);
    let file = std::fs::read(&tensors_path).map_err(io(&tensors_path))?;
    let sidecar = read_sidecar(path, &file)?;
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
            path: tensors_path,
            reason: format!(
                "a {:?} actor has tensors {actor:?} (and their Adam moments), the sidecar lists {:?}",
                sidecar.actor, sidecar.tensors
            ),
        });
    }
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
        use crate::learn::episode::{Actions, Episode};
        let mut learner = Reinforce::new(kind, ReinforceConfig::default(), 7);
        let ep = Episode {
            observations: vec![[0.1; 8], [0.2; 8], [0.3; 8]],
            actions: match kind {
                ActorKind::Categorical => Actions::Discrete(vec![0, 2, 3]),
                ActorKind::Gaussian => Actions::Continuous(vec![[0.5, -0.5]; 3]),
            },
            log_probs: vec![-1.0; 3],
            rewards: vec![1.0, -2.0, 3.0],
            cut_at: None,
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
            assert!(!dir.join("p.json").exists() && !dir.join("p.safetensors.tmp").exists());
        }
    }

    /// A checkpoint loads with the Gaussian head it was trained with (its config says so),
    /// so the served action is the one trained; older checkpoints, without the fields, with
    /// the tutorial's: an unbounded mean and one log-std per throttle from −0.5.
    #[test]
    fn the_gaussian_head_survives_a_round_trip() {
        let tmp = tempfile::tempdir().unwrap();
        let config = ReinforceConfig {
            bounded_mean: true,
            state_dependent_std: true,
            log_std_init: -1.25,
            ..ReinforceConfig::defaults_for(ActorKind::Gaussian)
        };
        let learner = Reinforce::new(ActorKind::Gaussian, config, 3);
        save(&learner, 3, &Progress::default(), &tmp.path().join("b")).unwrap();
        let (loaded, sidecar) = load(&tmp.path().join("b.safetensors")).unwrap();
        assert_eq!(loaded.actor.gaussian_head(), sidecar.config.gaussian_head());
        assert!(
            loaded.actor.gaussian_head().bounded_mean && loaded.actor.gaussian_head().state_std
        );
        let obs = Tensor::from_slice(&[0.3f32; 16]).view([2, 8]);
        let ((m0, s0), (m1, s1)) = (
            learner.actor.mean_and_log_std(&obs),
            loaded.actor.mean_and_log_std(&obs),
        );
        assert!(m0.allclose(&m1, 0.0, 0.0, false) && s0.allclose(&s1, 0.0, 0.0, false));
        let mut older = serde_json::to_value(&sidecar.config).unwrap();
        for field in ["bounded_mean", "state_dependent_std", "log_std_init"] {
            older.as_object_mut().unwrap().remove(field);
        }
        let older: ReinforceConfig = serde_json::from_value(older).unwrap();
        assert_eq!(
            older.gaussian_head(),
            crate::learn::policy::GaussianHead::default()
        );
    }

    /// A time-aware critic comes back time-aware (its first layer reads the time: a
    /// critic of the state alone would not load its tensors), and values as it did; an
    /// older checkpoint, without the field, loads the critic of the state alone.
    #[test]
    fn a_time_aware_critic_survives_a_round_trip() {
        let tmp = tempfile::tempdir().unwrap();
        let config = ReinforceConfig {
            time_aware_critic: true,
            bootstrap_truncated: false,
            ..ReinforceConfig::default()
        };
        let learner = Reinforce::new(ActorKind::Categorical, config, 5);
        save(&learner, 5, &Progress::default(), &tmp.path().join("t")).unwrap();
        let (loaded, sidecar) = load(&tmp.path().join("t.safetensors")).unwrap();
        assert!(sidecar.config.time_aware_critic);
        assert_eq!(
            sidecar.tensors["critic.l0.weight"],
            vec![HIDDEN, OBS_DIM + 1]
        );
        let obs = Tensor::from_slice(&[0.3f32; 16]).view([2, 8]);
        let elapsed = Tensor::from_slice(&[3.0f32, 700.0]);
        let value = |l: &Reinforce| l.critic.as_ref().unwrap().scaled_value(&obs, &elapsed);
        assert!(value(&learner).allclose(&value(&loaded), 0.0, 0.0, false));
        let mut older = serde_json::to_value(&sidecar.config).unwrap();
        older.as_object_mut().unwrap().remove("time_aware_critic");
        let older: ReinforceConfig = serde_json::from_value(older).unwrap();
        assert!(!older.time_aware_critic);
    }

    /// The actor's tensors and Adam's moments, as `save` writes them.
    fn named(learner: &Reinforce) -> Vec<(String, Tensor)> {
        let mut named: Vec<(String, Tensor)> = learner.vs.variables().into_iter().collect();
        named.extend(learner.optimizer.moments());
        named.sort_by(|a, b| a.0.cmp(&b.0));
        named
    }

    /// The sidecar in a saved checkpoint's metadata.
    fn sidecar_text(tensors: &Path) -> String {
        let file = std::fs::read(tensors).unwrap();
        let (_, metadata) = safetensors::SafeTensors::read_metadata(&file).unwrap();
        metadata.metadata().as_ref().unwrap()[METADATA_KEY].clone()
    }

    /// A checkpoint as they were before the sidecar moved into the file: the tensors
    /// without metadata, the sidecar in `NAME.json`.
    fn write_two_files(named: &[(String, Tensor)], sidecar: &str, name: &Path) {
        let (tensors, json) = paths(name);
        Tensor::write_safetensors(named, &tensors).unwrap();
        std::fs::write(json, sidecar).unwrap();
    }

    #[test]
    fn a_checkpoint_is_one_file_with_its_sidecar_inside() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let learner = trained(ActorKind::Categorical, 1);
        save(&learner, 7, &Progress::default(), &dir.join("p")).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, ["p.safetensors"]);
        let sidecar: Sidecar =
            serde_json::from_str(&sidecar_text(&dir.join("p.safetensors"))).unwrap();
        assert_eq!(sidecar.format, FORMAT);
        assert_eq!(sidecar_if_any(&dir.join("p")).unwrap(), Some(sidecar));
        assert_eq!(sidecar_if_any(&dir.join("other")).unwrap(), None);
    }

    /// Regression (issue 13): the tensors and the sidecar were two files renamed one after
    /// the other, so a crash between the renames paired new tensors with an old sidecar.
    #[test]
    fn older_two_file_checkpoints_load_and_saving_over_one_leaves_one_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let learner = trained(ActorKind::Gaussian, 2);
        let progress = Progress {
            updates: 2,
            ..Progress::default()
        };
        save(&learner, 7, &progress, &dir.join("new")).unwrap();
        let text = sidecar_text(&dir.join("new.safetensors"));
        write_two_files(&named(&learner), &text, &dir.join("old"));
        let (loaded, sidecar) = load(&dir.join("old")).unwrap();
        assert_eq!(sidecar.actor, ActorKind::Gaussian);
        assert_eq!(loaded.optimizer.steps, 2);
        let obs = Tensor::from_slice(&[0.3f32; 8]).view([1, 8]);
        assert!(learner
            .actor
            .head(&obs)
            .allclose(&loaded.actor.head(&obs), 0.0, 0.0, false));
        save(&loaded, 7, &progress, &dir.join("old")).unwrap();
        assert!(!dir.join("old.json").exists(), "the stale sidecar is gone");
        load(&dir.join("old")).unwrap();
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let learner = Reinforce::new(ActorKind::Categorical, ReinforceConfig::default(), 1);
        save(&learner, 1, &Progress::default(), &dir.join("p")).unwrap();
        let (tensors, _) = paths(&dir.join("p"));

        // Truncated.
        let bytes = std::fs::read(&tensors).unwrap();
        std::fs::write(&tensors, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(
            load(&tensors),
            Err(CheckpointError::Corrupt { .. })
        ));

        // A Gaussian sidecar over categorical tensors; not JSON; a future format: in the
        // file's metadata and in an older checkpoint's NAME.json alike.
        std::fs::write(&tensors, &bytes).unwrap();
        let good = sidecar_text(&tensors);
        let cases = [
            good.replace("\"categorical\"", "\"gaussian\""),
            "{ not json".to_string(),
            good.replace(FORMAT, "lander-policy/9"),
        ];
        for two_files in [false, true] {
            for (i, text) in cases.iter().enumerate() {
                let name = dir.join(format!("bad-{two_files}-{i}"));
                if two_files {
                    write_two_files(&named(&learner), text, &name);
                } else {
                    std::fs::write(paths(&name).0, encode(&named(&learner), text)).unwrap();
                }
                let err = load(&name).err().expect("refused");
                let expected = match i {
                    0 => matches!(err, CheckpointError::Mismatch { .. }),
                    1 => matches!(err, CheckpointError::BadSidecar { .. }),
                    _ => matches!(err, CheckpointError::Format { .. }),
                };
                assert!(expected, "case {i}, two files {two_files}: {err}");
            }
        }
        // Missing; tensors without a sidecar anywhere.
        assert!(matches!(
            load(&dir.join("nope")),
            Err(CheckpointError::Io { .. })
        ));
        Tensor::write_safetensors(&named(&learner), dir.join("bare.safetensors")).unwrap();
        assert!(matches!(
            load(&dir.join("bare")),
            Err(CheckpointError::Io { .. })
        ));

        // NaN weights, NaN moments.
        let nan = Tensor::from_slice(&[f32::NAN; 64]);
        for poisoned in ["actor.l0.bias", "adam.v.actor.l0.bias"] {
            let mut named = named(&learner);
            for (n, t) in named.iter_mut() {
                if n == poisoned {
                    *t = nan.shallow_clone();
                }
            }
            std::fs::write(&tensors, encode(&named, &good)).unwrap();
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
        // What checkpoints held before the moments were saved: the actor alone, two files.
        let actor: Vec<(String, Tensor)> = learner.vs.variables().into_iter().collect();
        let mut json: serde_json::Value =
            serde_json::from_str(&sidecar_text(&dir.join("p.safetensors"))).unwrap();
        json["tensors"]
            .as_object_mut()
            .unwrap()
            .retain(|name, _| !name.starts_with("adam."));
        write_two_files(&actor, &json.to_string(), &dir.join("p"));
        let (loaded, _) = load(&dir.join("p")).unwrap();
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
