//! The two action spaces and how an action sets the engines.
use serde::{Deserialize, Serialize};

use super::SimError;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActionSpace {
    /// 0 noop, 1 left orientation engine, 2 main engine, 3 right orientation engine.
    Discrete,
    /// [main throttle, lateral throttle], each in [−1, 1].
    Continuous,
}

impl ActionSpace {
    pub fn name(self) -> &'static str {
        match self {
            ActionSpace::Discrete => "discrete",
            ActionSpace::Continuous => "continuous",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Action {
    Discrete(i64),
    Continuous([f64; 2]),
}

impl Action {
    pub const NOOP_DISCRETE: Action = Action::Discrete(0);
    pub const NOOP_CONTINUOUS: Action = Action::Continuous([0.0, 0.0]);

    pub fn space(&self) -> ActionSpace {
        match self {
            Action::Discrete(_) => ActionSpace::Discrete,
            Action::Continuous(_) => ActionSpace::Continuous,
        }
    }

    /// Engine settings for this action, or why it cannot be applied.
    pub fn thrust(&self, space: ActionSpace) -> Result<Thrust, SimError> {
        if self.space() != space {
            return Err(SimError::ActionSpaceMismatch {
                expected: space.name(),
                got: self.space().name(),
            });
        }
        match *self {
            Action::Discrete(a) => {
                let (main, side, direction) = match a {
                    0 => (0.0, 0.0, 0.0),
                    1 => (0.0, 1.0, -1.0),
                    2 => (1.0, 0.0, 0.0),
                    3 => (0.0, 1.0, 1.0),
                    _ => return Err(SimError::DiscreteActionOutOfRange(a)),
                };
                Ok(Thrust {
                    main,
                    side,
                    direction,
                })
            }
            Action::Continuous(a) => {
                for (index, &value) in a.iter().enumerate() {
                    if !value.is_finite() {
                        return Err(SimError::NonFiniteThrottle { index, value });
                    }
                }
                // Gymnasium clips to the action space, then applies its dead zones.
                let [m, s] = a.map(|x| x.clamp(-1.0, 1.0));
                let main = if m > 0.0 {
                    (m.clamp(0.0, 1.0) + 1.0) * 0.5
                } else {
                    0.0
                };
                let (side, direction) = if s.abs() > 0.5 {
                    (s.abs().clamp(0.5, 1.0), s.signum())
                } else {
                    (0.0, 0.0)
                };
                Ok(Thrust {
                    main,
                    side,
                    direction,
                })
            }
        }
    }
}

/// Engine powers in [0, 1] (`m_power`, `s_power`) and the side engine's direction (±1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Thrust {
    pub main: f64,
    pub side: f64,
    pub direction: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_dead_zones() {
        let t = Action::Continuous([0.0, 0.5])
            .thrust(ActionSpace::Continuous)
            .unwrap();
        assert_eq!((t.main, t.side), (0.0, 0.0));
        let t = Action::Continuous([0.5, -0.75])
            .thrust(ActionSpace::Continuous)
            .unwrap();
        assert_eq!((t.main, t.side, t.direction), (0.75, 0.75, -1.0));
        let t = Action::Continuous([7.0, 3.0])
            .thrust(ActionSpace::Continuous)
            .unwrap();
        assert_eq!((t.main, t.side, t.direction), (1.0, 1.0, 1.0));
    }

    #[test]
    fn bad_actions_are_typed_errors() {
        assert_eq!(
            Action::Discrete(4).thrust(ActionSpace::Discrete),
            Err(SimError::DiscreteActionOutOfRange(4))
        );
        assert_eq!(
            Action::Discrete(-1).thrust(ActionSpace::Discrete),
            Err(SimError::DiscreteActionOutOfRange(-1))
        );
        assert!(matches!(
            Action::Continuous([f64::NAN, 0.0]).thrust(ActionSpace::Continuous),
            Err(SimError::NonFiniteThrottle { index: 0, .. })
        ));
        assert!(matches!(
            Action::Continuous([0.0, f64::INFINITY]).thrust(ActionSpace::Continuous),
            Err(SimError::NonFiniteThrottle { index: 1, .. })
        ));
        assert!(matches!(
            Action::Discrete(0).thrust(ActionSpace::Continuous),
            Err(SimError::ActionSpaceMismatch { .. })
        ));
    }
}
