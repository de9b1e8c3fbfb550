//! What the sim node decides, without DDS: which commands apply to which state, counting
//! what is refused, auto-reset, sim time. `node.rs` only moves messages.
use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::ros::graph::msgs::{LanderState, SimStatus, ThrustCommand, Time};
use crate::sim::action::Thrust;
use crate::sim::scene::Scene;
use crate::sim::{Action, LanderConfig, LunarLander, SimError, Step, FPS};
use crate::spec::Choice;

/// How the simulation advances.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Steps only when the command answering the current state arrives (training).
    #[default]
    LockStep,
    /// Steps at 50 Hz with the newest command, falling back to no-op after a silence.
    RealTime,
}

impl Choice for Mode {
    const ALL: &'static [Self] = &[Mode::LockStep, Mode::RealTime];

    fn name(self) -> &'static str {
        match self {
            Mode::LockStep => "lock_step",
            Mode::RealTime => "real_time",
        }
    }

    fn flag_name(self) -> &'static str {
        match self {
            Mode::LockStep => "lock-step",
            Mode::RealTime => "real-time",
        }
    }
}

/// Why a command was not applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    Stale,
    Future,
    OtherEpisode,
    InvalidAction,
    NotOwner,
}

impl Rejection {
    pub fn describe(self) -> &'static str {
        match self {
            Rejection::Stale => "answers a state older than the current one",
            Rejection::Future => "answers a state not published yet",
            Rejection::OtherEpisode => "answers another episode",
            Rejection::InvalidAction => "has an out-of-range action or a non-finite throttle",
            Rejection::NotOwner => {
                "comes from another publisher than the episode's commander, which owns the lander until it is silent for the command timeout"
            }
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub applied: u64,
    pub repeated: u64,
    pub stale: u64,
    pub future: u64,
    pub other_episode: u64,
    pub invalid_action: u64,
    pub malformed: u64,
    pub not_owner: u64,
}

/// A lock-step command checked against the current state.
enum LockStepCheck {
    /// Answered without a step: refused, or a resent command's answer again.
    Answered(Result<Vec<LanderState>, Rejection>),
    /// It answers the current state: step with this action.
    Step(Action),
}

pub struct SimSession {
    env: LunarLander,
    /// Options for the next episode (the node's parameters may change them).
    next_config: LanderConfig,
    /// Seeds the next reset that comes without a seed (the node's `seed` parameter).
    next_seed: Option<u64>,
    episode: u64,
    steps_total: u64,
    /// The state published last: the one a lock-step command must answer.
    current: LanderState,
    /// Real-time: the newest valid command and when (sim steps) it arrived.
    held: Option<(ThrustCommand, u64)>,
    /// Real-time: the publisher commanding this episode and when (in steps) it last did.
    owner: Option<([u8; 16], u64)>,
    /// Real-time: steps of the owner's silence after which another publisher may take over
    /// (None: every publisher's commands are taken).
    owner_timeout: Option<u64>,
    /// Lock-step: the (episode, step) the last applied command answered, and the states it
    /// led to, published again if the same command comes again (its answer was lost). None
    /// after a reset through the service: those states are no longer current.
    last_answer: Option<((u64, u32), Vec<LanderState>)>,
    counters: Counters,
    publishers: BTreeSet<[u8; 16]>,
    /// The thrust of the step that led to the current state (None at step 0): its flames.
    thrust: Option<Thrust>,
    /// The last state of the episode that ended last, as a picture would show it: the sim
    /// has started the next episode by the time anyone asks to see how the last one ended.
    ended: Option<Picture>,
}

/// What a picture of one state shows.
#[derive(Clone, Debug)]
pub struct Picture {
    /// The state's (episode, step).
    pub key: (u64, u32),
    pub scene: Scene,
    /// The engines' flames, as [`Scene::flames`] makes them.
    pub flames: Vec<[glam::DVec2; 3]>,
}

impl SimSession {
    pub fn new(config: LanderConfig, seed: u64) -> Result<Self, SimError> {
        let env = LunarLander::new(config, seed)?;
        let mut s = SimSession {
            env,
            next_config: config,
            next_seed: None,
            episode: 1,
            steps_total: 0,
            current: LanderState::default(),
            held: None,
            owner: None,
            owner_timeout: None,
            last_answer: None,
            counters: Counters::default(),
            publishers: BTreeSet::new(),
            thrust: None,
            ended: None,
        };
        s.current = s.state_msg(None);
        Ok(s)
    }

    /// What a picture of the lander shows now.
    pub fn scene(&self) -> crate::sim::scene::Scene {
        self.env.scene()
    }

    /// The picture of the state `(episode, step)` if it is the current one or the last of the
    /// episode that just ended; else of the current state. Its key says which it shows.
    pub fn picture(&self, wanted: (u64, u32)) -> Picture {
        match &self.ended {
            Some(ended) if ended.key == wanted => ended.clone(),
            _ => {
                let scene = self.env.scene();
                let flames = self.thrust.map(|t| scene.flames(&t)).unwrap_or_default();
                Picture {
                    key: (self.current.episode, self.current.step),
                    scene,
                    flames,
                }
            }
        }
    }

    pub fn current(&self) -> &LanderState {
        &self.current
    }

    pub fn counters(&self) -> Counters {
        self.counters
    }

    pub fn sim_time(&self) -> Time {
        Time::from_nanos(self.steps_total * (1e9 / FPS) as u64)
    }

    fn state_msg(&self, step: Option<&Step>) -> LanderState {
        LanderState::new(
            self.sim_time(),
            self.episode,
            self.env.steps(),
            self.env.observation(),
            &self.env.pose(),
            step,
        )
    }

    /// Options for the episodes that start from now on; refused if invalid.
    pub fn set_next_config(&mut self, config: LanderConfig) -> Result<(), SimError> {
        config.validate()?;
        self.next_config = config;
        Ok(())
    }

    /// The next episode starts from `seed`, unless its reset brings a seed of its own.
    pub fn seed_next_reset(&mut self, seed: u64) {
        self.next_seed = Some(seed);
    }

    /// Starts the next episode (Gymnasium's `reset(seed)`; `None` takes the seed set by
    /// [`Self::seed_next_reset`] if one is pending, else continues the random stream, unless the options
    /// changed, which starts a stream seeded by the episode id). Returns the new first state.
    pub fn reset(&mut self, seed: Option<u64>) -> &LanderState {
        self.last_answer = None;
        let pending = self.next_seed.take();
        let seed = seed.or(pending);
        if self.next_config != *self.env.config() {
            let seed = seed.unwrap_or(self.episode + 1);
            self.env = LunarLander::new(self.next_config, seed).expect("validated when set");
        } else {
            self.env.reset(seed);
        }
        self.episode += 1;
        self.held = None;
        self.owner = None;
        self.thrust = None;
        self.current = self.state_msg(None);
        &self.current
    }

    /// Records who sent a command; true if this is a publisher not seen before and there
    /// are now several.
    /// Real-time: the first publisher to command an episode owns it; others' commands are
    /// refused until it has been silent for `timeout_steps` (None: anyone's are taken).
    pub fn require_owner(&mut self, timeout_steps: Option<u64>) {
        self.owner_timeout = timeout_steps;
    }

    /// Bytes on the command topic that did not decode as a command.
    pub fn note_malformed(&mut self) {
        self.counters.malformed += 1;
    }

    pub fn note_publisher(&mut self, gid: [u8; 16]) -> bool {
        self.publishers.insert(gid) && self.publishers.len() > 1
    }

    fn action(&self, cmd: &ThrustCommand) -> Action {
        if self.env.config().continuous {
            Action::Continuous([cmd.throttle[0] as f64, cmd.throttle[1] as f64])
        } else {
            Action::Discrete(cmd.action as i64)
        }
    }

    fn reject(&mut self, r: Rejection) -> Result<Vec<LanderState>, Rejection> {
        match r {
            Rejection::Stale => self.counters.stale += 1,
            Rejection::Future => self.counters.future += 1,
            Rejection::OtherEpisode => self.counters.other_episode += 1,
            Rejection::InvalidAction => self.counters.invalid_action += 1,
            Rejection::NotOwner => self.counters.not_owner += 1,
        }
        Err(r)
    }

    /// Steps with `action`; returns the states to publish (the new one, and after an
    /// episode's last state the next episode's first).
    fn advance(&mut self, action: Action) -> Result<Vec<LanderState>, SimError> {
        let step = self.env.step(action);
        self.advanced(step)
    }

    /// What [`Self::advance`] does once the env has stepped.
    fn advanced(&mut self, step: Result<Step, SimError>) -> Result<Vec<LanderState>, SimError> {
        let step = step?;
        self.steps_total += 1;
        self.current = self.state_msg(Some(&step));
        self.thrust = Some(step.thrust);
        let mut out = vec![self.current.clone()];
        if self.env.is_done() {
            self.ended = Some(self.picture((self.current.episode, self.current.step)));
            out.push(self.reset(None).clone());
        }
        Ok(out)
    }

    /// Lock-step: applies `cmd` if it answers the current state.
    pub fn command_lock_step(
        &mut self,
        cmd: &ThrustCommand,
    ) -> Result<Vec<LanderState>, Rejection> {
        match self.check_lock_step(cmd) {
            LockStepCheck::Answered(verdict) => verdict,
            LockStepCheck::Step(action) => {
                let step = self.env.step(action);
                self.lock_step_stepped(cmd, step)
            }
        }
    }

    /// Lock-step for many sessions at once, each command applied as
    /// [`Self::command_lock_step`] applies it, and the landers that step stepped together
    /// ([`LunarLander::step_many`]): the verdicts, in order.
    pub fn command_lock_step_many<'a>(
        commands: impl IntoIterator<Item = (&'a mut SimSession, &'a ThrustCommand)>,
    ) -> Vec<Result<Vec<LanderState>, Rejection>> {
        let mut checked: Vec<_> = commands
            .into_iter()
            .map(|(session, cmd)| {
                let check = session.check_lock_step(cmd);
                (session, cmd, check)
            })
            .collect();
        let mut steps = LunarLander::step_many(checked.iter_mut().filter_map(
            |(session, _, check)| match check {
                LockStepCheck::Step(action) => Some((&mut session.env, *action)),
                LockStepCheck::Answered(_) => None,
            },
        ))
        .into_iter();
        checked
            .into_iter()
            .map(|(session, cmd, check)| match check {
                LockStepCheck::Answered(verdict) => verdict,
                LockStepCheck::Step(_) => {
                    let step = steps.next().expect("one step per stepping command");
                    session.lock_step_stepped(cmd, step)
                }
            })
            .collect()
    }

    /// Whether `cmd` answers the current state (then the action to step with), or its
    /// verdict without a step.
    fn check_lock_step(&mut self, cmd: &ThrustCommand) -> LockStepCheck {
        if let Some((key, states)) = &self.last_answer {
            if *key == (cmd.episode, cmd.step) {
                // Still stale, but resent because its answer was lost: answer it again.
                self.counters.stale += 1;
                self.counters.repeated += 1;
                return LockStepCheck::Answered(Ok(states.clone()));
            }
        }
        let refused = if cmd.episode != self.current.episode {
            Rejection::OtherEpisode
        } else if cmd.step < self.current.step {
            Rejection::Stale
        } else if cmd.step > self.current.step {
            Rejection::Future
        } else {
            return LockStepCheck::Step(self.action(cmd));
        };
        LockStepCheck::Answered(self.reject(refused))
    }

    /// The verdict on `cmd` once the env stepped for it.
    fn lock_step_stepped(
        &mut self,
        cmd: &ThrustCommand,
        step: Result<Step, SimError>,
    ) -> Result<Vec<LanderState>, Rejection> {
        match self.advanced(step) {
            Ok(states) => {
                self.counters.applied += 1;
                self.last_answer = Some(((cmd.episode, cmd.step), states.clone()));
                Ok(states)
            }
            Err(_) => self.reject(Rejection::InvalidAction),
        }
    }

    /// Real-time: holds `cmd` as the newest command if it is valid for this episode.
    pub fn command_real_time(
        &mut self,
        cmd: &ThrustCommand,
        publisher: [u8; 16],
    ) -> Result<(), Rejection> {
        if let (Some(timeout), Some((owner, last))) = (self.owner_timeout, self.owner) {
            if owner != publisher && self.steps_total - last < timeout {
                return self.reject(Rejection::NotOwner).map(drop);
            }
        }
        if cmd.episode != self.current.episode {
            return self.reject(Rejection::OtherEpisode).map(drop);
        }
        if cmd.step > self.current.step {
            return self.reject(Rejection::Future).map(drop);
        }
        if self.held.as_ref().is_some_and(|(h, _)| cmd.step < h.step) {
            return self.reject(Rejection::Stale).map(drop);
        }
        if self.action(cmd).thrust(self.env.action_space()).is_err() {
            return self.reject(Rejection::InvalidAction).map(drop);
        }
        self.held = Some((cmd.clone(), self.steps_total));
        self.owner = Some((publisher, self.steps_total));
        self.counters.applied += 1;
        Ok(())
    }

    /// Real-time: one 50 Hz tick with the held command, or no-op once it is older than
    /// `timeout_steps`.
    pub fn tick_real_time(&mut self, timeout_steps: u64) -> Vec<LanderState> {
        let action = match &self.held {
            Some((cmd, at)) if self.steps_total - at < timeout_steps => self.action(cmd),
            _ if self.env.config().continuous => Action::NOOP_CONTINUOUS,
            _ => Action::NOOP_DISCRETE,
        };
        self.advance(action).expect("held commands were validated")
    }

    pub fn status(&self, mode: Mode) -> SimStatus {
        SimStatus {
            stamp: self.sim_time(),
            episode: self.current.episode,
            step: self.current.step,
            mode: mode.name().into(),
            continuous: self.env.config().continuous,
            steps_total: self.steps_total,
            commands_applied: self.counters.applied,
            commands_repeated: self.counters.repeated,
            rejected_stale: self.counters.stale,
            rejected_future: self.counters.future,
            rejected_other_episode: self.counters.other_episode,
            rejected_invalid_action: self.counters.invalid_action,
            rejected_malformed: self.counters.malformed,
            rejected_not_owner: self.counters.not_owner,
            // Counted for the whole process, by the batch endpoint: the node fills it in.
            rejected_batch_element: 0,
            command_publishers: self.publishers.len() as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(s: &LanderState, action: i32) -> ThrustCommand {
        ThrustCommand {
            episode: s.episode,
            step: s.step,
            action,
            throttle: [0.0; 2],
        }
    }

    #[test]
    fn lock_step_applies_only_the_answer_to_the_current_state() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        let first = s.current().clone();
        assert_eq!((first.episode, first.step), (1, 0));
        let states = s.command_lock_step(&answer(&first, 2)).unwrap();
        assert_eq!(states[0].step, 1);
        // The same answer again is not applied again.
        assert_eq!(s.command_lock_step(&answer(&first, 2)), Ok(states));
        s.command_lock_step(&answer(s.current(), 0)).unwrap();
        assert_eq!(
            s.command_lock_step(&answer(&first, 2)),
            Err(Rejection::Stale)
        );
        let mut future = answer(s.current(), 0);
        future.step += 5;
        assert_eq!(s.command_lock_step(&future), Err(Rejection::Future));
        let mut other = answer(s.current(), 0);
        other.episode = 9;
        assert_eq!(s.command_lock_step(&other), Err(Rejection::OtherEpisode));
        let bad = answer(s.current(), 7);
        assert_eq!(s.command_lock_step(&bad), Err(Rejection::InvalidAction));
        // Nothing refused moved the lander.
        assert_eq!(s.current().step, 2);
        let c = s.counters();
        assert_eq!(
            (
                c.applied,
                c.repeated,
                c.stale,
                c.future,
                c.other_episode,
                c.invalid_action
            ),
            (2, 1, 2, 1, 1, 1)
        );
    }

    /// The commands a round of [`many_sessions_commanded_together_are_each_commanded_alone`]
    /// sends: mostly answers, and now and then a refused or resent one.
    fn round_commands(
        sessions: &[SimSession],
        previous: &[ThrustCommand],
        round: u32,
    ) -> Vec<ThrustCommand> {
        sessions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut cmd = answer(s.current(), ((round as usize * 7 + i * 3) % 4) as i32);
                cmd.throttle = [
                    ((round % 5) as f32 - 2.0) / 2.0,
                    ((i % 3) as f32 - 1.0) / 2.0,
                ];
                match (round + i as u32) % 17 {
                    3 if round > 0 => return previous[i].clone(),
                    5 => cmd.step += 2,
                    7 => cmd.episode += 1,
                    11 => cmd.action = 9,
                    13 if cmd.step > 0 => cmd.step -= 1,
                    _ => {}
                }
                cmd
            })
            .collect()
    }

    #[test]
    fn many_sessions_commanded_together_are_each_commanded_alone() {
        let config = |i: usize| LanderConfig {
            continuous: i % 4 == 3,
            ..LanderConfig::default()
        };
        let new = || -> Vec<SimSession> {
            (0..10)
                .map(|i| SimSession::new(config(i), i as u64).unwrap())
                .collect()
        };
        let (mut together, mut alone) = (new(), new());
        let mut previous = Vec::new();
        for round in 0..400 {
            let commands = round_commands(&together, &previous, round);
            let verdicts = SimSession::command_lock_step_many(together.iter_mut().zip(&commands));
            for ((s, cmd), verdict) in alone.iter_mut().zip(&commands).zip(verdicts) {
                assert_eq!(verdict, s.command_lock_step(cmd), "round {round}, {cmd:?}");
            }
            previous = commands;
        }
        for (i, (t, a)) in together.iter().zip(&alone).enumerate() {
            let c = t.counters();
            assert_eq!(c, a.counters());
            assert!(c.applied > 250 && c.repeated > 0 && c.stale > 0, "{c:?}");
            assert!(c.future > 0 && c.other_episode > 0, "{c:?}");
            assert_eq!(c.invalid_action > 0, !config(i).continuous, "{c:?}");
        }
        assert!(
            together.iter().any(|s| s.current().episode > 1),
            "an episode ended"
        );
    }

    /// Regression: a lost state left a resending commander waiting for the sim's 200 ms
    /// re-publish, and a lost last state of an episode for ever (the sim re-published only
    /// the next episode's first state, which does not answer the resent command).
    #[test]
    fn a_resent_command_gets_its_answer_again_even_an_episodes_last() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        let mut answered = (s.current().clone(), Vec::new());
        while s.current().episode == 1 {
            let asked = s.current().clone();
            answered = (
                asked.clone(),
                s.command_lock_step(&answer(&asked, 0)).unwrap(),
            );
        }
        let (last_asked, last_answer) = answered;
        assert_eq!(
            last_answer.len(),
            2,
            "the last state and the next episode's first"
        );
        assert!(last_answer[0].terminated);
        assert_eq!((last_answer[1].episode, last_answer[1].step), (2, 0));
        assert_eq!(
            s.command_lock_step(&answer(&last_asked, 0)),
            Ok(last_answer)
        );
        assert_eq!(s.counters().repeated, 1);
        // After a reset through the service, those states are not current: refused.
        s.reset(Some(3));
        assert_eq!(
            s.command_lock_step(&answer(&last_asked, 0)),
            Err(Rejection::OtherEpisode)
        );
        assert_eq!(s.counters().repeated, 1);
    }

    #[test]
    fn nan_throttle_is_refused_in_both_modes() {
        let config = LanderConfig {
            continuous: true,
            ..Default::default()
        };
        let mut s = SimSession::new(config, 0).unwrap();
        let mut cmd = answer(s.current(), 0);
        cmd.throttle = [f32::NAN, 0.0];
        assert_eq!(s.command_lock_step(&cmd), Err(Rejection::InvalidAction));
        assert_eq!(
            s.command_real_time(&cmd, [1; 16]),
            Err(Rejection::InvalidAction)
        );
        assert_eq!(s.tick_real_time(25)[0].step, 1);
    }

    #[test]
    fn episode_end_auto_resets_with_the_next_id() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        let mut last = Vec::new();
        while s.current().episode == 1 {
            last = s.command_lock_step(&answer(s.current(), 0)).unwrap();
        }
        assert_eq!(last.len(), 2);
        assert!(last[0].is_last());
        assert_eq!((last[1].episode, last[1].step), (2, 0));
    }

    #[test]
    fn real_time_holds_then_falls_back_to_noop() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        s.command_real_time(&answer(s.current(), 2), [1; 16])
            .unwrap();
        assert!(s.tick_real_time(3)[0].main_engine > 0.0);
        assert!(s.tick_real_time(3)[0].main_engine > 0.0);
        assert!(s.tick_real_time(3)[0].main_engine > 0.0);
        assert_eq!(s.tick_real_time(3)[0].main_engine, 0.0);
    }

    /// Issue 13: in real-time mode a second publisher could take over a lander mid-episode.
    #[test]
    fn real_time_the_episodes_first_commander_owns_the_lander() {
        let (a, b) = ([1; 16], [2; 16]);
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        s.require_owner(Some(3));
        s.command_real_time(&answer(s.current(), 2), a).unwrap();
        s.tick_real_time(25);
        assert_eq!(
            s.command_real_time(&answer(s.current(), 0), b),
            Err(Rejection::NotOwner)
        );
        assert!(
            s.tick_real_time(25)[0].main_engine > 0.0,
            "a's command holds"
        );
        s.command_real_time(&answer(s.current(), 2), a).unwrap();
        s.tick_real_time(25);
        s.tick_real_time(25);
        s.tick_real_time(25);
        // a silent for 3 steps: b takes over, and owns it from now on.
        s.command_real_time(&answer(s.current(), 0), b).unwrap();
        assert_eq!(s.tick_real_time(25)[0].main_engine, 0.0);
        assert_eq!(
            s.command_real_time(&answer(s.current(), 2), a),
            Err(Rejection::NotOwner)
        );
        // A new episode has no owner yet.
        s.reset(None);
        s.command_real_time(&answer(s.current(), 2), a).unwrap();
        assert_eq!(s.counters().not_owner, 2);
        // Without owners (--any-commander), both are taken.
        s.require_owner(None);
        s.command_real_time(&answer(s.current(), 0), b).unwrap();
    }

    #[test]
    fn reset_with_new_config_and_seed() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        let wind = LanderConfig {
            enable_wind: true,
            ..Default::default()
        };
        s.set_next_config(wind).unwrap();
        let st = s.reset(Some(5)).clone();
        assert_eq!((st.episode, st.step), (2, 0));
        let again = LunarLander::new(wind, 5).unwrap();
        assert_eq!(st.observation(), again.observation());
        let bad = LanderConfig {
            gravity: 3.0,
            ..Default::default()
        };
        assert!(s.set_next_config(bad).is_err());
        assert_eq!(s.reset(None).episode, 3);
    }

    /// `ros2 param set /lander/sim seed 5` used to succeed and change nothing.
    #[test]
    fn regression_the_seed_parameter_seeds_the_next_reset_only() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        s.seed_next_reset(5);
        let mut env = LunarLander::new(LanderConfig::default(), 5).unwrap();
        assert_eq!(s.reset(None).observation(), env.observation());
        // The stream then continues from it, as Gymnasium's reset() after reset(seed=5).
        env.reset(None);
        assert_eq!(s.reset(None).observation(), env.observation());
        // An explicit seed wins over a pending one.
        s.seed_next_reset(6);
        let seven = LunarLander::new(LanderConfig::default(), 7).unwrap();
        assert_eq!(s.reset(Some(7)).observation(), seven.observation());
    }

    #[test]
    fn a_second_publisher_is_noticed() {
        let mut s = SimSession::new(LanderConfig::default(), 0).unwrap();
        assert!(!s.note_publisher([1; 16]));
        assert!(!s.note_publisher([1; 16]));
        assert!(s.note_publisher([2; 16]));
    }
}
