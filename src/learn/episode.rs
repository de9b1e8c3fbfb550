//! One complete episode as the learner learns from it: what each action answered, the
//! action, how likely the acting policy made it, and the reward that followed.

/// The actions of one episode, in the actor's terms.
#[derive(Clone, Debug, PartialEq)]
pub enum Actions {
    Discrete(Vec<i64>),
    Continuous(Vec<[f32; 2]>),
}

impl Actions {
    pub fn len(&self) -> usize {
        match self {
            Actions::Discrete(a) => a.len(),
            Actions::Continuous(a) => a.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One complete episode: the observation each action answered, the action, the
/// log-probability the acting policy gave it, and the reward that followed it.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    pub observations: Vec<[f32; 8]>,
    pub actions: Actions,
    pub log_probs: Vec<f32>,
    pub rewards: Vec<f32>,
    /// The observation the time limit cut the episode off at (None: it ended, landed or
    /// crashed). The lander could have flown on from there: its value stands in for the
    /// rewards the limit cut off, where the learner bootstraps truncated episodes.
    pub cut_at: Option<[f32; 8]>,
}

impl Episode {
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    pub fn total_reward(&self) -> f64 {
        self.rewards.iter().map(|&r| r as f64).sum()
    }
}
