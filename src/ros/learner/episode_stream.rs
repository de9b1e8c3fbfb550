//! One lander's state stream turned into whole episodes, without DDS: which state needs an
//! action, which is a re-publication to answer again, which breaks the episode in progress.
//! `collector.rs` only moves messages.
use crate::learn::episode::Episode;
use crate::learn::rollout::{ActorAction, Decision, EpisodeBuilder};
use std::time::{Duration, Instant};

use crate::ros::graph::msgs::LanderState;

/// How long copies of older states may still arrive after the stream has moved on: the
/// episodes before a reset call's, and older steps (the sim publishes a reset's first state
/// and the stepped ones through different writers, and answers a resent command again).
/// Later, an older id is a restarted sim's, counting from episode 1 again.
const STALE: Duration = Duration::from_secs(1);

/// A copy of the state answered last that comes sooner than this after the answer went out
/// is the sim's answer to a resent command, repeated, not a re-publication asking again (the
/// sim re-publishes after 200 ms): answering it would echo one resend after another.
const ECHO_WINDOW: Duration = Duration::from_millis(100);

/// What to do after taking in a state.
#[derive(Clone, Debug, PartialEq)]
pub enum Next {
    /// Nothing (an old or repeated state, or a terminal state that finished nothing).
    Nothing,
    /// The state needs an action.
    Act,
    /// The sim re-published a state already answered: send this answer again.
    Resend(LanderState, ActorAction),
    /// An episode ended; here it is with its last state.
    Finished(Box<(Episode, LanderState)>),
}

/// Builds whole episodes from one lander's state stream by (episode, step) ids: each action
/// is paired with the state it answered and the reward of the state that followed. Every
/// non-terminal state gets an action (a learner or controller that joins mid-episode still
/// flies the lander), but only episodes followed from step 0 are returned; one whose stream
/// breaks (a sim restart, a lost state) is dropped.
#[derive(Debug, Default)]
pub struct EpisodeStream {
    building: EpisodeBuilder,
    /// Whether the episode in progress was followed from its first state.
    tracked: bool,
    /// The state answered last, the answer, and when it (or its last resend) went out.
    answered: Option<(LanderState, ActorAction, Instant)>,
    /// A state waiting for an action.
    waiting: Option<LanderState>,
    /// States of episodes below this id are old news for a moment after a reset call
    /// ([`STALE`]; None after it, or before any reset).
    floor: Option<(u64, Instant)>,
    /// When the stream last took a state in as new (older copies are old news for [`STALE`]).
    moved_at: Option<Instant>,
    pub dropped: u64,
}

impl EpisodeStream {
    pub fn waiting(&self) -> Option<&LanderState> {
        self.waiting.as_ref()
    }

    /// Records the decision sent for the waiting state; returns that state.
    pub fn answered(&mut self, decision: Decision) -> LanderState {
        let state = self.waiting.take().expect("answer only a waiting state");
        if self.tracked {
            self.building.act(state.observation(), decision);
        }
        self.answered = Some((state.clone(), decision.action, Instant::now()));
        state
    }

    /// Starts over from `state` (what a reset call returned), ignoring older episodes.
    pub fn restart_with(&mut self, state: LanderState) {
        self.floor = Some((state.episode, Instant::now()));
        self.start(state);
    }

    fn start(&mut self, state: LanderState) -> Next {
        self.building = EpisodeBuilder::default();
        self.answered = None;
        self.tracked = state.step == 0;
        self.waiting = None;
        self.moved_at = Some(Instant::now());
        if state.is_last() {
            return Next::Nothing;
        }
        self.waiting = Some(state);
        Next::Act
    }

    pub fn receive(&mut self, state: LanderState) -> Next {
        if let Some((floor, since)) = self.floor {
            if since.elapsed() >= STALE {
                self.floor = None;
            } else if state.episode < floor {
                return Next::Nothing;
            }
        }
        let current = self
            .answered
            .as_ref()
            .map(|a| &a.0)
            .or(self.waiting.as_ref());
        let older = current.is_some_and(|c| {
            (state.episode == c.episode && state.step < c.step)
                || (state.is_last() && state.episode + 1 == c.episode)
        });
        if older && self.moved_at.is_some_and(|t| t.elapsed() < STALE) {
            return Next::Nothing;
        }
        if let Some((last, action, sent)) = &mut self.answered {
            if (state.episode, state.step) == (last.episode, last.step) {
                if sent.elapsed() < ECHO_WINDOW {
                    return Next::Nothing;
                }
                *sent = Instant::now();
                return Next::Resend(state, *action);
            }
            if state.episode == last.episode && state.step == last.step + 1 {
                self.answered = None;
                if self.tracked {
                    self.building.reward(state.reward);
                }
                if !state.is_last() {
                    self.waiting = Some(state);
                    self.moved_at = Some(Instant::now());
                    return Next::Act;
                }
                let building = std::mem::take(&mut self.building);
                let cut_at = (state.truncated && !state.terminated).then(|| state.observation());
                return match building.finish(cut_at).filter(|_| self.tracked) {
                    Some(ep) => Next::Finished(Box::new((ep, state))),
                    None => Next::Nothing,
                };
            }
        }
        if self
            .waiting
            .as_ref()
            .is_some_and(|w| (w.episode, w.step) == (state.episode, state.step))
        {
            return Next::Nothing; // re-published before we answered
        }
        // Anything else breaks the episode in progress.
        if self.tracked && (self.building.steps() > 0 || self.answered.is_some()) {
            self.dropped += 1;
        }
        self.start(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(episode: u64, step: u32, reward: f64, last: bool) -> LanderState {
        LanderState {
            episode,
            step,
            reward,
            terminated: last,
            x: step as f32,
            ..Default::default()
        }
    }

    fn fly(stream: &mut EpisodeStream, s: LanderState) -> Next {
        let next = stream.receive(s);
        if next == Next::Act {
            stream.answered(Decision {
                action: ActorAction::Discrete(2),
                log_prob: -1.0,
            });
        }
        next
    }

    #[test]
    fn pairs_actions_with_the_following_rewards() {
        let mut st = EpisodeStream::default();
        assert_eq!(fly(&mut st, state(1, 0, 0.0, false)), Next::Act);
        assert_eq!(fly(&mut st, state(1, 1, 1.5, false)), Next::Act);
        let Next::Finished(done) = fly(&mut st, state(1, 2, -100.0, true)) else {
            panic!("episode should finish")
        };
        let (ep, last) = *done;
        assert_eq!(ep.rewards, vec![1.5, -100.0]);
        assert_eq!(
            ep.observations.iter().map(|o| o[0]).collect::<Vec<_>>(),
            vec![0.0, 1.0]
        );
        assert_eq!((last.episode, last.step), (1, 2));
        assert_eq!(st.dropped, 0);
    }

    #[test]
    fn a_sim_restart_drops_the_broken_episode() {
        let mut st = EpisodeStream::default();
        fly(&mut st, state(7, 0, 0.0, false));
        fly(&mut st, state(7, 1, 0.5, false));
        // The sim restarted: episode ids begin again at 1.
        assert_eq!(fly(&mut st, state(1, 0, 0.0, false)), Next::Act);
        assert_eq!(st.dropped, 1);
        // A lost state (step 2 never seen) breaks the new one too; the lander is still flown.
        fly(&mut st, state(1, 1, 0.1, false));
        assert_eq!(fly(&mut st, state(1, 3, 0.1, false)), Next::Act);
        assert_eq!(st.dropped, 2);
        // ...but nothing is learnt from it.
        assert_eq!(fly(&mut st, state(1, 4, 0.1, true)), Next::Nothing);
        assert_eq!(fly(&mut st, state(2, 0, 0.0, false)), Next::Act);
        assert!(matches!(
            fly(&mut st, state(2, 1, 1.0, true)),
            Next::Finished(_)
        ));
    }

    #[test]
    fn a_republished_state_gets_the_same_answer_again() {
        let mut st = EpisodeStream::default();
        fly(&mut st, state(3, 0, 0.0, false));
        st.answered.as_mut().unwrap().2 -= ECHO_WINDOW;
        assert!(matches!(
            st.receive(state(3, 0, 0.0, false)),
            Next::Resend(_, ActorAction::Discrete(2))
        ));
        assert_eq!(fly(&mut st, state(3, 1, 0.2, false)), Next::Act);
        assert_eq!(st.dropped, 0);
    }

    /// Regression: the sim answers a resent command again (the last state of an episode
    /// and the next one's first); that repeated answer broke the next episode (counted as
    /// dropped, and not learnt from), and a repeated state answered again echoed resend
    /// after resend. Two runs of one seed then differed.
    #[test]
    fn a_resent_commands_repeated_answer_breaks_nothing() {
        let mut st = EpisodeStream::default();
        fly(&mut st, state(5, 0, 0.0, false));
        // The sim re-published step 0 after 200 ms: the answer goes again.
        st.answered.as_mut().unwrap().2 -= ECHO_WINDOW;
        assert!(matches!(
            st.receive(state(5, 0, 0.0, false)),
            Next::Resend(..)
        ));
        // The first answer's states, then the next episode flown...
        assert!(matches!(
            fly(&mut st, state(5, 1, -100.0, true)),
            Next::Finished(_)
        ));
        assert_eq!(fly(&mut st, state(6, 0, 0.0, false)), Next::Act);
        // ...then the resend's answer, repeated: nothing to do.
        assert_eq!(st.receive(state(5, 1, -100.0, true)), Next::Nothing);
        assert_eq!(st.receive(state(6, 0, 0.0, false)), Next::Nothing);
        assert!(matches!(
            fly(&mut st, state(6, 1, 1.0, true)),
            Next::Finished(_)
        ));
        assert_eq!(st.dropped, 0);
    }

    /// Regression: the sim publishes a reset's first state through another writer than the
    /// stepped states, so its copy could come after the next step's: it broke the episode.
    /// A second later, an older step is a restarted sim's and is flown.
    #[test]
    fn an_older_steps_late_copy_is_ignored_for_a_moment() {
        let mut st = EpisodeStream::default();
        st.restart_with(state(12, 0, 0.0, false));
        fly(&mut st, state(12, 0, 0.0, false));
        st.answered(Decision {
            action: ActorAction::Discrete(1),
            log_prob: -1.0,
        });
        assert_eq!(fly(&mut st, state(12, 1, 0.5, false)), Next::Act);
        assert_eq!(st.receive(state(12, 0, 0.0, false)), Next::Nothing);
        assert_eq!(st.dropped, 0);
        st.moved_at = st.moved_at.map(|t| t - STALE);
        st.floor = None;
        assert_eq!(
            fly(&mut st, state(12, 0, 0.0, false)),
            Next::Act,
            "a restarted sim"
        );
        assert_eq!(st.dropped, 1);
    }

    #[test]
    fn joining_mid_episode_flies_but_does_not_learn() {
        let mut st = EpisodeStream::default();
        assert_eq!(fly(&mut st, state(4, 37, 0.0, false)), Next::Act);
        assert_eq!(fly(&mut st, state(4, 38, 0.5, true)), Next::Nothing);
        assert_eq!(st.dropped, 0);
    }

    #[test]
    fn after_a_reset_call_older_episodes_are_ignored() {
        let mut st = EpisodeStream::default();
        st.restart_with(state(9, 0, 0.0, false));
        // The auto-reset state of the episode before arrives late.
        assert_eq!(st.receive(state(8, 0, 0.0, false)), Next::Nothing);
        assert_eq!(st.waiting().map(|s| s.episode), Some(9));
    }

    /// Regression: after a reset call (the learner starts every lander over; evaluations
    /// do too), a restarted sim's episodes, counting from 1 again, were old news for ever:
    /// the learner waited on a lander it would never answer.
    #[test]
    fn a_sim_restarted_after_a_reset_call_is_flown() {
        let mut st = EpisodeStream::default();
        st.restart_with(state(9, 0, 0.0, false));
        fly(&mut st, state(9, 0, 0.0, false));
        if let Some((_, since)) = &mut st.floor {
            *since -= STALE;
        }
        assert_eq!(fly(&mut st, state(1, 0, 0.0, false)), Next::Act);
        assert_eq!(st.dropped, 0, "episode 9 had no step yet");
        assert!(matches!(
            fly(&mut st, state(1, 1, 1.0, true)),
            Next::Finished(_)
        ));
    }
}
