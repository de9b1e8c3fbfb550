//! Which sims [`Interface::Auto`](super::fleet::Interface::Auto) drives through their
//! batch endpoints: it waits until it has seen each sim (its batch endpoint, or every one
//! of its landers' state topics; up to [`SIM_DISCOVERY`]), then a grace for the batch
//! endpoint of a sim seen by its landers alone. Waiting for the sim rather than a fixed
//! time matters on a secured graph, whose handshakes take seconds: a fixed 1.5 s sent every
//! secured run through each lander's own topics, at a third of the batch endpoint's speed.
//! A sim announces its batch endpoint after its landers; on a secured graph it showed
//! 0.1–1.9 s after the first of them and at most 0.4 s after the last (docs/benchmarks.md).
use std::time::{Duration, Instant};

/// How long a sim whose landers are all seen is given to show its batch endpoint too.
pub const BATCH_GRACE: Duration = Duration::from_millis(1500);

/// How long to wait for a sim never seen before its landers' own topics are taken (the
/// collector then waits for their states, and says so while they are silent). A secured
/// sim's landers showed within 1.2 s.
pub const SIM_DISCOVERY: Duration = Duration::from_secs(10);

/// After this long without seeing a sim, the wait says which it is waiting for.
pub const NOTICE: Duration = Duration::from_secs(2);

/// What has been seen of one sim so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sighting {
    /// Its batch endpoint's publisher.
    pub batch: bool,
    /// When its batch endpoint, or the last of its landers' state publishers, was first
    /// seen.
    pub since: Option<Instant>,
}

impl Sighting {
    /// Takes in a look at the graph at `now`: whether the batch endpoint is there, and
    /// whether every one of the landers' state publishers is.
    pub fn look(&mut self, now: Instant, batch: bool, landers: bool) {
        self.batch |= batch;
        if (batch || landers) && self.since.is_none() {
            self.since = Some(now);
        }
    }

    /// Nothing more to wait for at `now`: the batch endpoint is seen, or the landers were
    /// seen without it for [`BATCH_GRACE`].
    fn settled(&self, now: Instant) -> bool {
        self.batch || self.since.is_some_and(|t| now - t >= BATCH_GRACE)
    }
}

/// Whether the wait that began at `start` is over at `now`: every sim settled, or
/// [`SIM_DISCOVERY`] gone by.
pub fn settled(sims: &[Sighting], start: Instant, now: Instant) -> bool {
    sims.iter().all(|s| s.settled(now)) || now - start >= SIM_DISCOVERY
}

/// Looks at the graph with `look` (for each sim: its batch endpoint seen, all of its
/// landers' seen) every 20 ms until [`settled`]; for each sim, whether it offers a batch
/// endpoint. After [`NOTICE`], `unseen` is told once of the sims not seen yet. Discovery
/// runs on RustDDS's threads: polling it blocks nothing else.
pub fn batch_endpoints(
    sims: usize,
    look: impl Fn(usize) -> (bool, bool),
    unseen: impl FnOnce(&[usize]),
) -> Vec<bool> {
    let start = Instant::now();
    let mut seen = vec![Sighting::default(); sims];
    let mut unseen = Some(unseen);
    loop {
        let now = Instant::now();
        for (i, s) in seen.iter_mut().enumerate() {
            let (batch, landers) = look(i);
            s.look(now, batch, landers);
        }
        if settled(&seen, start, now) {
            return seen.iter().map(|s| s.batch).collect();
        }
        if now - start >= NOTICE {
            if let Some(tell) = unseen.take() {
                let missing: Vec<usize> = (0..sims).filter(|&i| seen[i].since.is_none()).collect();
                if !missing.is_empty() {
                    tell(&missing);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    /// A secured sim showed no batch endpoint in the learner's first 1.5 s (its handshakes
    /// were still under way), and the learner drove its landers through their own topics
    /// for the whole run, at a third of the speed.
    #[test]
    fn regression_a_sim_not_seen_yet_is_waited_for_past_the_batch_grace() {
        let t0 = Instant::now();
        let mut sim = [Sighting::default()];
        assert!(!settled(&sim, t0, t0 + BATCH_GRACE + MS));
        sim[0].look(t0 + 4000 * MS, true, true);
        assert!(settled(&sim, t0, t0 + 4000 * MS));
        assert!(sim[0].batch);
    }

    #[test]
    fn a_sim_seen_by_its_landers_alone_gets_the_grace_for_its_batch_endpoint() {
        let t0 = Instant::now();
        let mut sims = [Sighting::default(); 2];
        sims[0].look(t0, true, true);
        sims[1].look(t0 + 100 * MS, false, true);
        assert!(!settled(&sims, t0, t0 + 100 * MS + BATCH_GRACE - MS));
        assert!(settled(&sims, t0, t0 + 100 * MS + BATCH_GRACE));
        // The first sighting starts the grace; later looks do not restart it.
        sims[1].look(t0 + 1000 * MS, false, true);
        assert_eq!(sims[1].since, Some(t0 + 100 * MS));
        assert!(!sims[1].batch);
    }

    #[test]
    fn a_sim_never_seen_ends_the_wait_at_the_discovery_limit() {
        let t0 = Instant::now();
        let sims = [Sighting::default()];
        assert!(!settled(&sims, t0, t0 + SIM_DISCOVERY - MS));
        assert!(settled(&sims, t0, t0 + SIM_DISCOVERY));
    }
}
