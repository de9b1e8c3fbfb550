//! Explicit episode starts, and the recorded Gymnasium episodes that use them.
use serde::{Deserialize, Serialize};

use super::action::Action;
use super::config::LanderConfig;
use super::terrain::CHUNKS;
use super::wind::Wind;
use super::SimError;

/// Everything an episode's reset draws, given instead of drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Seeds the draws a scenario leaves out (dispersion past the recording).
    #[serde(default)]
    pub seed: Option<u64>,
    pub terrain_smooth_y: [f64; CHUNKS],
    pub initial_force: [f64; 2],
    #[serde(default)]
    pub wind: Option<Wind>,
    /// [d0, d1] per step, already divided by SCALE; entry 0 is the reset step's.
    #[serde(default)]
    pub dispersion: Option<Vec<[f64; 2]>>,
}

impl Scenario {
    pub fn validate(&self, config: &LanderConfig) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::InvalidScenario(what));
        if self.initial_force.iter().any(|f| !f.is_finite()) {
            return bad(format!(
                "initial force {:?} is not finite",
                self.initial_force
            ));
        }
        if let Some(d) = &self.dispersion {
            if let Some(i) = d.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
                return bad(format!("dispersion entry {i} is not finite"));
            }
        }
        if config.enable_wind && self.wind.is_none() {
            return bad("wind is enabled but the scenario has no wind indices".into());
        }
        Ok(())
    }
}

/// One step of a recorded episode: the action and what Gymnasium returned after it.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct RecordedStep {
    pub action: Action,
    pub obs: [f64; 8],
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

/// A line of `tests/fixtures/reference/*.jsonl`, recorded from Gymnasium 1.4.0.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct RecordedEpisode {
    pub seed: u64,
    pub continuous: bool,
    pub policy: String,
    pub wind: Option<Wind>,
    pub terrain_heights_raw: [f64; CHUNKS + 1],
    pub terrain_smooth_y: [f64; CHUNKS],
    pub initial_force: [f64; 2],
    pub dispersion: Vec<[f64; 2]>,
    pub steps: Vec<RecordedStep>,
}

impl RecordedEpisode {
    pub fn parse_jsonl(text: &str) -> Result<Vec<RecordedEpisode>, SimError> {
        text.lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| {
                serde_json::from_str(l)
                    .map_err(|e| SimError::InvalidScenario(format!("line {}: {e}", i + 1)))
            })
            .collect()
    }

    pub fn scenario(&self) -> Scenario {
        Scenario {
            seed: Some(self.seed),
            terrain_smooth_y: self.terrain_smooth_y,
            initial_force: self.initial_force,
            wind: self.wind,
            dispersion: Some(self.dispersion.clone()),
        }
    }
}
