//! Which landers a node drives ([`Fleet`]: namespaces and landers in each), their
//! namespaces and topics as `lander sim --landers N` names them, and how states and
//! commands travel ([`Interface`]).
use crate::ros::learner::client::LanderTopics;
use crate::spec::Choice;

/// How the collector exchanges states and commands with the sims.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interface {
    /// The batch endpoint if a sim process offers one in the namespace, else each lander's
    /// own topics (what waits for the sims to show: [`super::discovery`]).
    #[default]
    Auto,
    /// `<namespace>/batch/states` and `<namespace>/batch/thrust`: two messages per round.
    Batched,
    /// Each lander's `state` and `thrust` topics: two messages per lander and step.
    PerLander,
}

impl Choice for Interface {
    const ALL: &'static [Self] = &[Interface::Auto, Interface::Batched, Interface::PerLander];

    fn name(self) -> &'static str {
        match self {
            Interface::Auto => "auto",
            Interface::Batched => "batched",
            Interface::PerLander => "per-lander",
        }
    }
}

/// Which landers a node drives: `landers` in each of `namespaces`, one `lander sim
/// --landers N` process each (a user with more cores, or hosts, adds sims).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fleet {
    pub namespaces: Vec<String>,
    /// Landers per namespace.
    pub landers: usize,
}

impl Fleet {
    pub fn new(namespace: &str, landers: usize) -> Self {
        Fleet {
            namespaces: vec![namespace.to_string()],
            landers,
        }
    }

    /// Each namespace with its landers' topics, in order: the collector's lander indices
    /// count through the first namespace's landers, then the next one's, ...
    pub fn groups(&self) -> Vec<(String, Vec<LanderTopics>)> {
        self.namespaces
            .iter()
            .map(|ns| (ns.clone(), lander_topics(ns, self.landers)))
            .collect()
    }

    /// All the landers.
    pub fn len(&self) -> usize {
        self.namespaces.len() * self.landers
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The namespace the driving node lives in (the first).
    pub fn home(&self) -> &str {
        &self.namespaces[0]
    }
}

/// Lander `index` of `landers` in `namespace`: `namespace` itself for one,
/// `namespace_index` for several (what `lander sim --landers N` creates).
pub fn lander_namespace(namespace: &str, index: usize, landers: usize) -> String {
    if landers == 1 {
        namespace.to_string()
    } else {
        format!("{}_{index}", namespace.trim_end_matches('/'))
    }
}

/// The landers to drive: `namespace` for one, `namespace_0 .. namespace_{n-1}` for several
/// (what `lander sim --landers n` creates).
pub fn lander_topics(namespace: &str, landers: usize) -> Vec<LanderTopics> {
    (0..landers)
        .map(|i| LanderTopics::in_namespace(&lander_namespace(namespace, i, landers)))
        .collect()
}
