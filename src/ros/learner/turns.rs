//! The order in which the collector takes in the landers' states and answers them, so that
//! a run is the same whatever the timing: the landers are split into groups (each sim's
//! pipeline groups, and the landers on their own topics), and the groups take turns in a
//! fixed order. A group's turn takes in its held states, and ends once every lander of it
//! that is flying has a state waiting: then the caller may close the batch, or answer the
//! group in one forward pass. States that come early wait in the group's inbox; a group
//! that stays incomplete for [`PATIENCE`] (a sim gone, a link down) is answered as it is,
//! and the run is no longer repeatable from its seed, which [`Turns::irregular`] counts.
use std::time::{Duration, Instant};

use crate::ros::graph::msgs::LanderState;

/// How long a turn waits for the last of its group's states. A live lock-step sim
/// re-publishes an unanswered state every 200 ms, so a lost message costs less than this.
pub const PATIENCE: Duration = Duration::from_millis(750);

/// The groups' turns and the states held for them.
#[derive(Debug)]
pub struct Turns {
    /// Lander indices, by group.
    groups: Vec<Vec<usize>>,
    /// Group, by lander.
    group_of: Vec<usize>,
    /// States held for each group's turn, in the order they came.
    inbox: Vec<Vec<(usize, LanderState)>>,
    /// The group whose turn it is.
    turn: usize,
    /// When the current turn began waiting for a state.
    waiting_since: Option<Instant>,
    /// Turns answered before their group was complete.
    pub irregular: u64,
}

impl Turns {
    /// Turns for `groups` (lander indices 0..n, each in exactly one group; empty groups
    /// are left out).
    pub fn new(groups: Vec<Vec<usize>>) -> Self {
        let groups: Vec<Vec<usize>> = groups.into_iter().filter(|g| !g.is_empty()).collect();
        let n = groups.iter().map(Vec::len).sum();
        let mut group_of = vec![usize::MAX; n];
        for (g, landers) in groups.iter().enumerate() {
            for &l in landers {
                group_of[l] = g;
            }
        }
        assert!(
            group_of.iter().all(|&g| g != usize::MAX),
            "every lander in a group"
        );
        Turns {
            inbox: vec![Vec::new(); groups.len()],
            groups,
            group_of,
            turn: 0,
            waiting_since: None,
            irregular: 0,
        }
    }

    /// Holds `state` of `lander` for its group's turn.
    pub fn hold(&mut self, lander: usize, state: LanderState) {
        self.inbox[self.group_of[lander]].push((lander, state));
    }

    /// The group whose turn it is, skipping (and ending the turns of) groups none of whose
    /// landers `flies`; None when no lander flies.
    pub fn current(&mut self, flies: impl Fn(usize) -> bool) -> Option<usize> {
        for _ in 0..self.groups.len() {
            if self.groups[self.turn].iter().any(|&l| flies(l)) {
                return Some(self.turn);
            }
            self.advance();
        }
        None
    }

    /// The landers of group `g`.
    pub fn members(&self, g: usize) -> &[usize] {
        &self.groups[g]
    }

    /// Every state held for group `g`, in the order they came.
    pub fn take(&mut self, g: usize) -> Vec<(usize, LanderState)> {
        std::mem::take(&mut self.inbox[g])
    }

    /// The states held for landers `stopped` says no longer fly (they change no batch, and
    /// their groups may never have a turn again).
    pub fn release(&mut self, stopped: impl Fn(usize) -> bool) -> Vec<(usize, LanderState)> {
        let mut released = Vec::new();
        // Called on every pass of the collector's loop: an inbox with nothing to release
        // is left as it is.
        let holds = |inbox: &&mut Vec<(usize, LanderState)>| inbox.iter().any(|(l, _)| stopped(*l));
        for inbox in self.inbox.iter_mut().filter(holds) {
            let (out, kept) = std::mem::take(inbox)
                .into_iter()
                .partition(|(l, _)| stopped(*l));
            *inbox = kept;
            released.extend::<Vec<_>>(out);
        }
        released
    }

    /// Whether the current turn has waited [`PATIENCE`] for its group (the clock starts
    /// at the first call of a turn).
    pub fn out_of_patience(&mut self) -> bool {
        self.waiting_since
            .get_or_insert_with(Instant::now)
            .elapsed()
            >= PATIENCE
    }

    /// Ends the current turn; `complete`: its group had every flying lander's state.
    pub fn end_turn(&mut self, complete: bool) {
        self.irregular += u64::from(!complete);
        self.advance();
    }

    fn advance(&mut self) {
        self.turn = (self.turn + 1) % self.groups.len().max(1);
        self.waiting_since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(step: u32) -> LanderState {
        LanderState {
            step,
            ..Default::default()
        }
    }

    #[test]
    fn groups_take_turns_in_order_and_skip_those_with_nothing_flying() {
        let mut turns = Turns::new(vec![vec![0, 1], vec![], vec![2, 3], vec![4]]);
        assert_eq!(turns.current(|_| true), Some(0));
        turns.end_turn(true);
        assert_eq!(
            turns.current(|_| true),
            Some(1),
            "the empty group is left out"
        );
        assert_eq!(turns.members(1), &[2, 3]);
        turns.end_turn(true);
        // Lander 4 and 0..=1 do not fly: group 1 is next, after wrapping around.
        assert_eq!(turns.current(|l| l == 3), Some(1));
        assert_eq!(turns.current(|_| false), None);
    }

    #[test]
    fn early_states_wait_for_their_groups_turn_in_arrival_order() {
        let mut turns = Turns::new(vec![vec![0, 2], vec![1]]);
        turns.hold(1, state(7));
        turns.hold(2, state(5));
        turns.hold(0, state(6));
        let g = turns.current(|_| true).unwrap();
        let taken: Vec<(usize, u32)> = turns.take(g).iter().map(|(l, s)| (*l, s.step)).collect();
        assert_eq!(taken, vec![(2, 5), (0, 6)], "group 0's, not lander 1's");
        turns.end_turn(true);
        assert!(turns.release(|l| l == 0).is_empty());
        assert_eq!(
            turns.release(|l| l == 1).len(),
            1,
            "lander 1's was still held"
        );
        assert!(turns.take(1).is_empty());
    }

    #[test]
    fn only_incomplete_turns_count_as_irregular_and_patience_restarts_each_turn() {
        let mut turns = Turns::new(vec![vec![0], vec![1]]);
        assert!(!turns.out_of_patience());
        turns.waiting_since = Some(Instant::now() - PATIENCE);
        assert!(turns.out_of_patience());
        turns.end_turn(false);
        assert!(!turns.out_of_patience(), "a new turn, a new clock");
        turns.end_turn(true);
        assert_eq!(turns.irregular, 1);
    }
}
