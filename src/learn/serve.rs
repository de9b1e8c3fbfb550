//! After training: which policy a run serves ([`Serve`]), loaded from its checkpoint, and
//! what the run says of itself.
use std::path::Path;

use super::budget::Budget;
use super::checkpoint::{self, CheckpointError};
use super::reinforce::Reinforce;
use super::run_log::RunLog;
use super::trainer::{best_path, RunResult};
use crate::spec::Choice;

/// Which policy a run serves after training.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Serve {
    /// The best greedy evaluation's (the latest when no evaluation ran).
    Best,
    Latest,
}

impl Choice for Serve {
    const ALL: &'static [Self] = &[Serve::Best, Serve::Latest];

    fn name(self) -> &'static str {
        match self {
            Serve::Best => "best",
            Serve::Latest => "latest",
        }
    }
}

impl RunResult {
    /// What the run came to after `env_steps`: [`Budget::verdict`], after why training
    /// ended early when the policy diverged.
    pub fn verdict(&self, budget: &Budget, env_steps: u64) -> String {
        let verdict = budget.verdict(env_steps, self.landed_at);
        match self.diverged_at {
            Some(at) => format!(
                "training ended at {at} env steps, on an update whose loss was not finite (the policy diverged; the last checkpoint is kept); {verdict}"
            ),
            None => verdict,
        }
    }

    /// The learner to serve: the latest one, or the best one loaded from beside `policy`.
    pub fn served(
        self,
        serve: Serve,
        policy: &Path,
        log: &RunLog,
    ) -> Result<Reinforce, CheckpointError> {
        match (serve, &self.best) {
            (Serve::Best, Some(best)) => {
                let path = best_path(policy);
                log.note(&format!(
                    "serving the best greedy policy, {}: on its validation seeds {}",
                    path.display(),
                    best.summary()
                ));
                Ok(checkpoint::load(&path)?.0)
            }
            _ => Ok(self.learner),
        }
    }
}
