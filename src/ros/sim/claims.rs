//! Who flies which lander of a sim process: the claims its batch endpoint hands out
//! (`<namespace>/claim`, `lander_msgs/srv/Claim`), so that several Gymnasium envs against one
//! `lander sim --landers N` each take a lander of their own, and one that finds none is told
//! so. A claim holds until it is released or its claimant is gone: the lander's thrust topic
//! has had no publisher for [`GONE_AFTER`], once [`GRACE`] has passed since the claim (the
//! claimant's writer needs that long to be discovered). A crashed claimant's writer leaves
//! discovery with its DDS lease (Fast DDS: 20 s unless configured).
use std::time::{Duration, Instant};

/// How long after a claim the claimant's command writer may still be undiscovered.
pub const GRACE: Duration = Duration::from_secs(5);
/// How long a claimed lander's thrust topic may have no publisher before the claim ends.
pub const GONE_AFTER: Duration = Duration::from_secs(1);

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ClaimError {
    #[error("this sim process has no lander {lander}: its landers are {landers}")]
    UnknownLander { lander: String, landers: String },
    #[error("the lander {lander} is claimed by {by}")]
    Taken { lander: String, by: String },
    #[error("the lander {lander} is commanded by a node that did not claim it (a publisher on its thrust topic)")]
    Commanded { lander: String },
    #[error("every lander of this sim process is taken ({taken}): start the sim with more (lander sim --landers N), or close an env")]
    Full { taken: String },
    #[error("{claimant} holds no lander {lander}")]
    NotHeld { claimant: String, lander: String },
}

impl ClaimError {
    /// The `verdict` of a `lander_msgs/srv/Claim` answer that refuses for this reason.
    pub fn verdict(&self) -> u8 {
        use crate::ros::graph::msgs as m;
        match self {
            ClaimError::UnknownLander { .. } => m::CLAIM_UNKNOWN_LANDER,
            ClaimError::Taken { .. } => m::CLAIM_TAKEN,
            ClaimError::Commanded { .. } => m::CLAIM_COMMANDED,
            ClaimError::Full { .. } => m::CLAIM_FULL,
            ClaimError::NotHeld { .. } => m::CLAIM_NOT_HELD,
        }
    }
}

#[derive(Debug, Clone)]
struct Holder {
    claimant: String,
    since: Instant,
    /// Since when the thrust topic has had no publisher, while it has none.
    unseen_since: Option<Instant>,
}

/// One lander: its namespace, who holds it, and when it was last given back (its
/// claimant's writer may linger in discovery a moment after).
#[derive(Debug, Clone)]
struct Slot {
    namespace: String,
    holder: Option<Holder>,
    released: Option<Instant>,
}

/// The process's landers, by namespace, and who holds each.
#[derive(Debug, Clone)]
pub struct Claims {
    landers: Vec<Slot>,
}

impl Claims {
    /// No lander claimed; `namespaces` in batch-index order.
    pub fn new(namespaces: Vec<String>) -> Self {
        Claims {
            landers: namespaces
                .into_iter()
                .map(|namespace| Slot {
                    namespace,
                    holder: None,
                    released: None,
                })
                .collect(),
        }
    }

    fn index(&self, lander: &str) -> Result<usize, ClaimError> {
        self.landers
            .iter()
            .position(|s| s.namespace == lander)
            .ok_or_else(|| ClaimError::UnknownLander {
                lander: lander.into(),
                landers: self
                    .landers
                    .iter()
                    .map(|s| s.namespace.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Gives `claimant` the lander `wanted` (any free one, the first, when empty): one no one
    /// holds and no one commands (`commanded(i)`: lander i's thrust topic has a publisher).
    /// A lander the claimant holds already is granted again. Returns its namespace, and
    /// whether the claim is new (a claimant's repeated request is not).
    pub fn claim(
        &mut self,
        claimant: &str,
        wanted: &str,
        commanded: impl Fn(usize) -> bool,
        now: Instant,
    ) -> Result<(String, bool), ClaimError> {
        // A writer seen within GONE_AFTER of a release is taken for the releaser's.
        let commanded = |i: usize, slot: &Slot| {
            commanded(i) && slot.released.is_none_or(|t| now - t >= GONE_AFTER)
        };
        let free = |i: usize| -> Result<(), ClaimError> {
            let slot = &self.landers[i];
            match &slot.holder {
                Some(h) if h.claimant != claimant => Err(ClaimError::Taken {
                    lander: slot.namespace.clone(),
                    by: h.claimant.clone(),
                }),
                Some(_) => Ok(()),
                None if commanded(i, slot) => Err(ClaimError::Commanded {
                    lander: slot.namespace.clone(),
                }),
                None => Ok(()),
            }
        };
        let index = if wanted.is_empty() {
            let held = self
                .landers
                .iter()
                .position(|s| s.holder.as_ref().is_some_and(|h| h.claimant == claimant));
            match held.or_else(|| (0..self.landers.len()).find(|&i| free(i).is_ok())) {
                Some(i) => i,
                None => {
                    let taken = self
                        .landers
                        .iter()
                        .map(|s| match &s.holder {
                            Some(h) => format!("{} by {}", s.namespace, h.claimant),
                            None => format!("{} commanded without a claim", s.namespace),
                        })
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(ClaimError::Full { taken });
                }
            }
        } else {
            let i = self.index(wanted)?;
            free(i)?;
            i
        };
        let slot = &mut self.landers[index];
        let new = slot.holder.is_none();
        if new {
            slot.holder = Some(Holder {
                claimant: claimant.into(),
                since: now,
                unseen_since: None,
            });
        }
        Ok((slot.namespace.clone(), new))
    }

    /// Ends `claimant`'s claim on `lander`, or on every lander it holds when empty (none held
    /// is no error then). Returns the landers released.
    pub fn release(
        &mut self,
        claimant: &str,
        lander: &str,
        now: Instant,
    ) -> Result<Vec<String>, ClaimError> {
        let holds = |s: &Slot| s.holder.as_ref().is_some_and(|h| h.claimant == claimant);
        if !lander.is_empty() && !holds(&self.landers[self.index(lander)?]) {
            return Err(ClaimError::NotHeld {
                claimant: claimant.into(),
                lander: lander.into(),
            });
        }
        let mut released = Vec::new();
        for s in &mut self.landers {
            if holds(s) && (lander.is_empty() || s.namespace == lander) {
                s.holder = None;
                s.released = Some(now);
                released.push(s.namespace.clone());
            }
        }
        Ok(released)
    }

    /// Ends the claims whose claimant is gone: past [`GRACE`], a thrust topic without a
    /// publisher for [`GONE_AFTER`]. Returns (lander, claimant) of each claim ended.
    pub fn expire(
        &mut self,
        commanded: impl Fn(usize) -> bool,
        now: Instant,
    ) -> Vec<(String, String)> {
        let mut ended = Vec::new();
        for (i, slot) in self.landers.iter_mut().enumerate() {
            let Some(h) = &mut slot.holder else { continue };
            if commanded(i) {
                h.unseen_since = None;
                continue;
            }
            let unseen = *h.unseen_since.get_or_insert(now);
            if now - h.since >= GRACE && now - unseen >= GONE_AFTER {
                ended.push((slot.namespace.clone(), h.claimant.clone()));
                slot.holder = None;
            }
        }
        ended
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three() -> Claims {
        Claims::new(vec!["/l_0".into(), "/l_1".into(), "/l_2".into()])
    }

    #[test]
    fn claimants_get_free_landers_in_order_and_a_fourth_is_refused_naming_the_holders() {
        let mut c = three();
        let t = Instant::now();
        let none = |_| false;
        assert_eq!(c.claim("/a", "", none, t).unwrap().0, "/l_0");
        assert_eq!(c.claim("/b", "", none, t).unwrap().0, "/l_1");
        // Asking again (an answer lost) gives the same lander, and no new claim.
        assert_eq!(
            c.claim("/a", "", none, t).unwrap(),
            ("/l_0".to_string(), false)
        );
        assert_eq!(c.claim("/c", "/l_2", none, t).unwrap().0, "/l_2");
        let full = c.claim("/d", "", none, t).unwrap_err();
        assert_eq!(
            full.to_string(),
            "every lander of this sim process is taken (/l_0 by /a, /l_1 by /b, /l_2 by /c): start the sim with more (lander sim --landers N), or close an env"
        );
        // The refusal left nothing claimed for /d.
        assert_eq!(c.release("/d", "", t).unwrap(), Vec::<String>::new());
    }

    #[test]
    fn a_held_or_commanded_lander_is_refused_and_a_released_one_is_free_again() {
        let mut c = three();
        let t = Instant::now();
        c.claim("/a", "/l_1", |_| false, t).unwrap();
        assert_eq!(
            c.claim("/b", "/l_1", |_| false, t).unwrap_err(),
            ClaimError::Taken {
                lander: "/l_1".into(),
                by: "/a".into()
            }
        );
        // Lander 0 is flown by a node that never claimed it: skipped, or refused by name.
        assert_eq!(c.claim("/b", "", |i| i == 0, t).unwrap().0, "/l_2");
        assert!(matches!(
            c.claim("/c", "/l_0", |i| i == 0, t),
            Err(ClaimError::Commanded { .. })
        ));
        assert!(matches!(
            c.claim("/c", "/l_9", |_| false, t),
            Err(ClaimError::UnknownLander { .. })
        ));
        assert!(matches!(
            c.release("/b", "/l_1", t),
            Err(ClaimError::NotHeld { .. })
        ));
        assert_eq!(c.release("/a", "", t).unwrap(), vec!["/l_1".to_string()]);
        // The releaser's writer may linger in discovery a moment: not taken for a commander.
        assert_eq!(c.claim("/c", "/l_1", |_| true, t).unwrap().0, "/l_1");
        c.release("/c", "/l_1", t).unwrap();
        assert!(matches!(
            c.claim("/c", "/l_1", |_| true, t + GONE_AFTER),
            Err(ClaimError::Commanded { .. })
        ));
    }

    /// A claimant that never shows a writer, or whose writer leaves, loses its lander once
    /// the grace has passed; one whose writer stays keeps it.
    #[test]
    fn claims_end_when_the_claimants_writer_is_gone() {
        let mut c = three();
        let t = Instant::now();
        c.claim("/a", "/l_0", |_| false, t).unwrap();
        c.claim("/b", "/l_1", |_| false, t).unwrap();
        let writers = |i| i == 1;
        assert!(
            c.expire(writers, t + Duration::from_secs(5)).is_empty(),
            "within the grace"
        );
        assert!(
            c.expire(writers, t + GRACE).is_empty(),
            "unseen for less than GONE_AFTER"
        );
        assert_eq!(
            c.expire(writers, t + GRACE + GONE_AFTER),
            vec![("/l_0".to_string(), "/a".to_string())]
        );
        // /b's writer goes away later.
        let later = t + GRACE * 3;
        assert!(c.expire(|_| false, later).is_empty());
        assert_eq!(c.expire(|_| false, later + GONE_AFTER).len(), 1);
        assert_eq!(c.claim("/c", "", |_| false, later).unwrap().0, "/l_0");
    }
}
