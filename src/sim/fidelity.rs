//! How closely the simulator behaves like Gymnasium: replays of recorded episodes, and
//! policy statistics over seeds beside Gymnasium's own figures.
use crate::spec::Choice;
use serde::Serialize;

use super::action::Action;
use super::config::{LanderConfig, PhysicsProfile};
use super::env::{LunarLander, Outcome};
use super::heuristic::heuristic;
use super::rng::NumpyRng;
use super::scenario::RecordedEpisode;
use super::SimError;

/// One replayed episode, compared with its recording.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayReport {
    pub seed: u64,
    pub continuous: bool,
    pub policy: String,
    pub profile: &'static str,
    /// Agent steps before Gymnasium first reports a leg contact or the episode ends.
    pub free_flight_steps: usize,
    /// Max over free-flight steps and the 8 components of |ours − Gymnasium|.
    pub free_flight_max_err: f64,
    pub outcome: Outcome,
    pub gym_outcome: Outcome,
    #[serde(rename = "return")]
    pub ret: f64,
    pub gym_return: f64,
    pub length: usize,
    pub gym_length: usize,
}

fn recorded_outcome(ep: &RecordedEpisode) -> Outcome {
    match ep.steps.last() {
        Some(s) if s.terminated && s.reward > 0.0 => Outcome::Landed,
        Some(s) if s.terminated => Outcome::Crashed,
        _ => Outcome::Truncated,
    }
}

/// Replays the recorded actions from the recorded start (terrain, force, dispersion). If our
/// episode outlives the recording, the recording's policy carries on (the heuristic closed
/// loop; a random policy idles).
pub fn replay(ep: &RecordedEpisode, profile: PhysicsProfile) -> Result<ReplayReport, SimError> {
    let config = LanderConfig {
        continuous: ep.continuous,
        enable_wind: ep.wind.is_some(),
        profile,
        ..Default::default()
    };
    let mut env = LunarLander::from_scenario(config, &ep.scenario())?;
    let free_flight_steps = ep
        .steps
        .iter()
        .position(|s| s.obs[6] != 0.0 || s.obs[7] != 0.0 || s.terminated || s.truncated)
        .unwrap_or(ep.steps.len());
    let mut max_err: f64 = 0.0;
    let mut ret = 0.0;
    let mut outcome = Outcome::Truncated;
    let mut length = 0;
    while !env.is_done() {
        let action = match ep.steps.get(length) {
            Some(s) => s.action,
            None if ep.policy == "heuristic" => heuristic(&env.observation(), ep.continuous),
            None if ep.continuous => Action::NOOP_CONTINUOUS,
            None => Action::NOOP_DISCRETE,
        };
        let step = env.step(action)?;
        if length < free_flight_steps {
            for (ours, gym) in step.observation.iter().zip(&ep.steps[length].obs) {
                max_err = max_err.max((*ours as f64 - gym).abs());
            }
        }
        ret += step.reward;
        length += 1;
        if let Some(o) = step.outcome {
            outcome = o;
        }
    }
    Ok(ReplayReport {
        seed: ep.seed,
        continuous: ep.continuous,
        policy: ep.policy.clone(),
        profile: profile.name(),
        free_flight_steps,
        free_flight_max_err: max_err,
        outcome,
        gym_outcome: recorded_outcome(ep),
        ret,
        gym_return: ep.steps.iter().map(|s| s.reward).sum(),
        length,
        gym_length: ep.steps.len(),
    })
}

/// The policies of the fidelity table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    Heuristic,
    RandomUniform,
}

/// A row of the fidelity table: a policy on one environment variant.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Variant {
    pub name: &'static str,
    pub policy: Policy,
    pub continuous: bool,
    pub wind: bool,
    /// Gymnasium's figures on seeds 0..99 (spec): mean return, std, landed fraction, mean length.
    pub gym: GymFigures,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct GymFigures {
    pub mean_return: f64,
    pub std_return: f64,
    pub landed: f64,
    pub mean_length: f64,
}

pub const VARIANTS: [Variant; 5] = [
    Variant {
        name: "heuristic_discrete",
        policy: Policy::Heuristic,
        continuous: false,
        wind: false,
        gym: GymFigures {
            mean_return: 252.8,
            std_return: 78.5,
            landed: 0.95,
            mean_length: 253.0,
        },
    },
    Variant {
        name: "heuristic_continuous",
        policy: Policy::Heuristic,
        continuous: true,
        wind: false,
        gym: GymFigures {
            mean_return: 280.3,
            std_return: 48.4,
            landed: 0.99,
            mean_length: 207.0,
        },
    },
    Variant {
        name: "heuristic_discrete_wind",
        policy: Policy::Heuristic,
        continuous: false,
        wind: true,
        gym: GymFigures {
            mean_return: 94.3,
            std_return: 167.5,
            landed: 0.47,
            mean_length: 213.0,
        },
    },
    Variant {
        name: "heuristic_continuous_wind",
        policy: Policy::Heuristic,
        continuous: true,
        wind: true,
        gym: GymFigures {
            mean_return: 205.0,
            std_return: 142.9,
            landed: 0.86,
            mean_length: 344.0,
        },
    },
    Variant {
        name: "random_discrete",
        policy: Policy::RandomUniform,
        continuous: false,
        wind: false,
        gym: GymFigures {
            mean_return: -191.0,
            std_return: 106.9,
            landed: 0.0,
            mean_length: 90.0,
        },
    },
];

/// Our figures for one variant.
#[derive(Clone, Debug, Serialize)]
pub struct VariantStats {
    pub name: &'static str,
    pub episodes: usize,
    pub mean_return: f64,
    pub std_return: f64,
    pub return_ge_200: f64,
    pub landed: f64,
    pub crashed: f64,
    pub truncated: f64,
    pub mean_length: f64,
    pub gym: GymFigures,
}

/// One episode of a variant: what `lander fidelity --per-episode` prints, and what
/// `launch_scripts/compare-gymnasium.sh` matches against Gymnasium's own episode.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeRecord {
    pub variant: &'static str,
    pub seed: u64,
    #[serde(rename = "return")]
    pub ret: f64,
    pub length: u32,
    pub outcome: Outcome,
}

/// Runs `variant` on seeds `0..episodes` with `reset(seed)` each, like the spec's table.
pub fn run_episodes(
    variant: &Variant,
    episodes: u64,
    profile: PhysicsProfile,
) -> Vec<EpisodeRecord> {
    let config = LanderConfig {
        continuous: variant.continuous,
        enable_wind: variant.wind,
        profile,
        ..Default::default()
    };
    (0..episodes)
        .map(|seed| {
            let mut env = LunarLander::new(config, seed).expect("the default config is valid");
            // The random policy draws from its own stream, like Gymnasium's
            // action_space.sample() after action_space.seed(seed).
            let mut action_rng = NumpyRng::from_seed(seed);
            let (mut ret, mut outcome) = (0.0, Outcome::Truncated);
            while !env.is_done() {
                let action = match variant.policy {
                    Policy::Heuristic => heuristic(&env.observation(), variant.continuous),
                    Policy::RandomUniform => Action::Discrete(action_rng.integers(0, 4)),
                };
                let step = env.step(action).expect("policy actions are valid");
                ret += step.reward;
                if let Some(o) = step.outcome {
                    outcome = o;
                }
            }
            EpisodeRecord {
                variant: variant.name,
                seed,
                ret,
                length: env.steps(),
                outcome,
            }
        })
        .collect()
}

/// The table's row for `records` of `variant`.
pub fn summarize(variant: &Variant, records: &[EpisodeRecord]) -> VariantStats {
    let returns: Vec<f64> = records.iter().map(|r| r.ret).collect();
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let std = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
    let frac = |o: Outcome| records.iter().filter(|r| r.outcome == o).count() as f64 / n;
    VariantStats {
        name: variant.name,
        episodes: records.len(),
        mean_return: mean,
        std_return: std,
        return_ge_200: returns.iter().filter(|&&r| r >= 200.0).count() as f64 / n,
        landed: frac(Outcome::Landed),
        crashed: frac(Outcome::Crashed),
        truncated: frac(Outcome::Truncated),
        mean_length: records.iter().map(|r| r.length as f64).sum::<f64>() / n,
        gym: variant.gym,
    }
}

pub fn run_variant(variant: &Variant, episodes: u64, profile: PhysicsProfile) -> VariantStats {
    summarize(variant, &run_episodes(variant, episodes, profile))
}
