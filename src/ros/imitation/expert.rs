//! `lander expert`: Gymnasium's heuristic controller (the sim core's `heuristic`) as a ROS 2
//! node that sees the landers only through their topics. One node, `/lander/expert`, in two
//! roles:
//! - labeller, always: the service `/lander/expert/label` (`lander_msgs/srv/Label`) answers
//!   "what would you do here" for a batch of observations keyed by (lander, episode, step),
//!   in both action spaces at once;
//! - pilot, with `--pilot`: it flies the landers, as a demonstrator with a joystick would.
use std::path::PathBuf;

use crate::learn::policy::ActorKind;
use crate::learn::report::{EpisodeRow, EvalReport, EvalTally, Finished};
use crate::learn::rollout::{ActorAction, Decision};
use crate::learn::run_log::{CsvLog, LogError};
use crate::ros::graph::msgs::{label_service_type, LabelRequest, LabelResponse, LanderState};
use crate::ros::graph::qos::{default_qos, lock_step_qos};
use crate::ros::graph::rmw::context::Context;
use crate::ros::graph::setup::{endpoint, name, SetupError};
use crate::ros::learner::client::ClientError;
use crate::ros::learner::collector::{CollectError, Collector, Flying};
use crate::ros::learner::fleet::{Fleet, Interface};
use crate::ros::learner::pilot::Pilot;
use crate::sim::action::Action;
use crate::sim::heuristic::heuristic;

#[derive(Debug, thiserror::Error)]
pub enum ExpertError {
    #[error(transparent)]
    Setup(#[from] SetupError),
    #[error(transparent)]
    Collect(#[from] CollectError),
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error("{0}")]
    Options(String),
    #[error("cannot write the episodes CSV {0}")]
    Log(#[from] LogError),
}

#[derive(Clone, Debug)]
pub struct ExpertOptions {
    pub fleet: Fleet,
    pub interface: Interface,
    pub node_name: String,
    /// Fly the landers (otherwise only label).
    pub pilot: bool,
    pub continuous: bool,
    pub label_service: String,
    /// As a pilot: fly the episodes of seeds seed, seed + 1, ... (Gymnasium's reset(seed)),
    /// one reset each (None: fly on from wherever the landers are).
    pub seed: Option<u64>,
    /// As a pilot: stop after this many episodes (None: until stopped).
    pub episodes: Option<u64>,
    /// As a pilot with a seed: each episode ends a row of this CSV.
    pub episodes_csv: Option<PathBuf>,
}

/// The heuristic as a pilot: the action of the landers' action space.
pub struct Heuristic {
    pub kind: ActorKind,
}

impl Pilot for Heuristic {
    fn kind(&self) -> ActorKind {
        self.kind
    }

    async fn decide(
        &mut self,
        _: &[usize],
        states: &[&LanderState],
    ) -> Result<Vec<Decision>, CollectError> {
        let continuous = self.kind == ActorKind::Gaussian;
        Ok(states
            .iter()
            .map(|s| Decision {
                action: match heuristic(&s.observation(), continuous) {
                    Action::Discrete(a) => ActorAction::Discrete(a),
                    Action::Continuous([main, lateral]) => {
                        ActorAction::Continuous([main as f32, lateral as f32])
                    }
                },
                // The heuristic is deterministic.
                log_prob: 0.0,
            })
            .collect())
    }
}

/// The expert's answer to a labelling request: every key back, with the heuristic's
/// discrete action and throttles for its observation. A malformed request (lengths that
/// disagree, a value that is not finite) is answered with no labels, and the reason.
pub fn label(request: &LabelRequest) -> Result<LabelResponse, String> {
    let n = request.step.len();
    if request.lander.len() != n || request.episode.len() != n {
        return Err(format!(
            "{} landers, {} episodes and {} steps: the keys must come in threes",
            request.lander.len(),
            request.episode.len(),
            n
        ));
    }
    if request.observations.len() != 8 * n {
        return Err(format!(
            "{} observation values for {n} states (8 each)",
            request.observations.len()
        ));
    }
    if request.observations.iter().any(|v| !v.is_finite()) {
        return Err("an observation value is NaN or infinite".into());
    }
    let mut response = LabelResponse {
        lander: request.lander.clone(),
        episode: request.episode.clone(),
        step: request.step.clone(),
        action: Vec::with_capacity(n),
        throttle: Vec::with_capacity(2 * n),
    };
    for obs in request.observations.chunks_exact(8) {
        let obs: [f32; 8] = obs.try_into().expect("chunks of 8");
        let Action::Discrete(a) = heuristic(&obs, false) else {
            unreachable!("discrete heuristic")
        };
        let Action::Continuous([main, lateral]) = heuristic(&obs, true) else {
            unreachable!("continuous heuristic")
        };
        response.action.push(a as i32);
        response.throttle.extend([main as f32, lateral as f32]);
    }
    Ok(response)
}

/// Runs the expert until `stop` resolves (or, as a pilot with `episodes`, until they are
/// flown). Returns the pilot's episodes (empty as a labeller only).
pub async fn run(
    context: &Context,
    o: &ExpertOptions,
    stop: impl std::future::Future<Output = ()>,
) -> Result<EvalReport, ExpertError> {
    if o.fleet.is_empty() || o.episodes == Some(0) {
        return Err(ExpertError::Options(
            "landers and episodes must be at least 1".into(),
        ));
    }
    if o.episodes_csv.is_some() && !(o.pilot && o.seed.is_some()) {
        return Err(ExpertError::Options(
            "--episodes-csv needs --pilot and --seed: a row names its episode's seed".into(),
        ));
    }
    let mut rows = o
        .episodes_csv
        .as_deref()
        .map(|p| CsvLog::open(p, false))
        .transpose()?;
    let topics = if o.pilot {
        o.fleet.groups()
    } else {
        Vec::new()
    };
    let node = (o.fleet.home(), o.node_name.as_str());
    let mut collector = Collector::new(context, node, topics, o.interface)?;
    // Requests are read best effort, like every lock-step endpoint (a killed client must
    // not stall the expert's writes for RustDDS's 50 s lease); answers go out reliable, so
    // rclpy's default clients match them too.
    let server = endpoint(
        || format!("the service {}", o.label_service),
        collector
            .node_mut()
            .create_server::<LabelRequest, LabelResponse>(
                &name(&o.label_service)?,
                &label_service_type(),
                lock_step_qos(),
                default_qos(),
            ),
    )?;
    let labelling = async {
        let mut refused = 0u64;
        loop {
            let Ok((id, request)) = server.async_receive_request().await else {
                continue; // undecodable: nothing to answer
            };
            let response = label(&request).unwrap_or_else(|reason| {
                refused += 1;
                if refused <= 3 {
                    eprintln!("warning: a label request was refused: {reason}");
                }
                LabelResponse::default()
            });
            // A lost answer is asked again.
            let _ = server.send_response(id, response);
        }
    };
    let piloting = async {
        if !o.pilot {
            return std::future::pending().await;
        }
        let pilot = &mut Heuristic {
            kind: ActorKind::for_continuous(o.continuous),
        };
        // The outcomes, not the episodes: a demonstrator may fly for hours.
        let mut flown = EvalTally::default();
        let mut flying = vec![Flying::On; o.fleet.len()];
        let enough = |flown: &EvalTally| o.episodes.is_some_and(|n| flown.episodes() as u64 >= n);
        while !enough(&flown) {
            let done = match o.seed {
                // One reset per episode, as many at once as there are landers.
                Some(seed) => {
                    let next = seed + flown.episodes() as u64;
                    let left = o
                        .episodes
                        .map_or(o.fleet.len() as u64, |n| n - flown.episodes() as u64);
                    let seeds: Vec<u64> = (next..next + left.min(o.fleet.len() as u64)).collect();
                    let done = collector.seeded(pilot, &seeds).await?;
                    if let Some(rows) = rows.as_mut() {
                        for (&s, f) in seeds.iter().zip(&done) {
                            rows.write(&EpisodeRow::new(s, f))?;
                        }
                    }
                    done
                }
                None => {
                    let want = o.episodes.map_or(1, |n| n as usize - flown.episodes());
                    collector
                        .run(
                            pilot,
                            &mut flying,
                            &mut |f: &[Finished]| f.len() >= want,
                            Vec::new(),
                        )
                        .await?
                }
            };
            flown.add_up_to(&done, o.episodes);
        }
        Ok::<_, ExpertError>(flown)
    };
    tokio::select! {
        flown = piloting => Ok(flown?.report()),
        _ = labelling => unreachable!("the labeller runs until stopped"),
        _ = stop => Ok(EvalReport::default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_the_heuristic_in_both_action_spaces_with_the_keys_back() {
        let falling = [0.0, 0.5, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        let tilted = [0.3, 0.8, 0.1, -0.1, 0.3, 0.2, 0.0, 0.0];
        let request = LabelRequest {
            lander: vec![0, 5],
            episode: vec![3, 9],
            step: vec![10, 0],
            observations: [falling, tilted].concat(),
        };
        let r = label(&request).unwrap();
        assert_eq!(
            (r.lander, r.episode, r.step),
            (vec![0, 5], vec![3, 9], vec![10, 0])
        );
        for (i, obs) in [falling, tilted].iter().enumerate() {
            assert_eq!(heuristic(obs, false), Action::Discrete(r.action[i] as i64));
            let Action::Continuous(t) = heuristic(obs, true) else {
                panic!()
            };
            assert_eq!(
                [r.throttle[2 * i], r.throttle[2 * i + 1]],
                [t[0] as f32, t[1] as f32]
            );
        }
    }

    #[test]
    fn malformed_label_requests_are_refused_with_the_reason() {
        let ok = LabelRequest {
            lander: vec![0],
            episode: vec![1],
            step: vec![2],
            observations: vec![0.0; 8],
        };
        assert!(label(&ok).is_ok());
        let mut short = ok.clone();
        short.observations.pop();
        assert!(label(&short).unwrap_err().contains("7 observation values"));
        let mut keys = ok.clone();
        keys.episode.push(4);
        assert!(label(&keys).is_err());
        let mut nan = ok;
        nan.observations[3] = f32::NAN;
        assert!(label(&nan).unwrap_err().contains("NaN"));
    }
}
