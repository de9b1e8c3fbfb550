//! Environment options, as Gymnasium's `LunarLander-v3` constructor takes them.
use serde::{Deserialize, Serialize};

use super::SimError;
use crate::spec::{Choice, FloatSpec, Range};

/// Gymnasium asserts −12 < gravity < 0.
pub const GRAVITY: FloatSpec = FloatSpec {
    name: "gravity",
    description: "Gravity in m/s²",
    default: -10.0,
    range: Range::Between(-12.0, 0.0),
};
/// Gymnasium only warns outside [0, 20]: only non-finite or negative powers are refused.
pub const WIND_POWER: FloatSpec = FloatSpec {
    name: "wind_power",
    description: "Largest wind force with --enable-wind (Gymnasium recommends 0 to 20)",
    default: 15.0,
    range: Range::AtLeast(0.0),
};
/// Gymnasium only warns outside [0, 2].
pub const TURBULENCE_POWER: FloatSpec = FloatSpec {
    name: "turbulence_power",
    description: "Largest turbulence torque with --enable-wind (Gymnasium recommends 0 to 2)",
    default: 1.5,
    range: Range::AtLeast(0.0),
};

/// Which solver steps the world (docs/simulator.md compares them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhysicsProfile {
    /// Box2D 2.3's step, by hand (`sim/box2d/`): the island of lander and legs, its
    /// contacts with the ground and continuous collision, as Gymnasium's world solves them.
    /// What the nodes and training use: it meets the fidelity goals rapier misses, at ~15%
    /// more time a step in-process (docs/simulator.md).
    #[default]
    Box2d,
    /// rapier2d's multibody and contact solver from the third agent step on (Box2D's
    /// solve takes the reset step and the first two).
    Rapier,
}

impl PhysicsProfile {
    /// Whether every step is solved by Box2D's own solve, contacts included.
    pub fn box2d_throughout(self) -> bool {
        self == PhysicsProfile::Box2d
    }
}

impl Choice for PhysicsProfile {
    const ALL: &'static [Self] = &[PhysicsProfile::Box2d, PhysicsProfile::Rapier];

    fn name(self) -> &'static str {
        match self {
            PhysicsProfile::Box2d => "box2d",
            PhysicsProfile::Rapier => "rapier",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LanderConfig {
    pub continuous: bool,
    pub gravity: f64,
    pub enable_wind: bool,
    pub wind_power: f64,
    pub turbulence_power: f64,
    pub profile: PhysicsProfile,
}

impl Default for LanderConfig {
    fn default() -> Self {
        LanderConfig {
            continuous: false,
            gravity: GRAVITY.default,
            enable_wind: false,
            wind_power: WIND_POWER.default,
            turbulence_power: TURBULENCE_POWER.default,
            profile: PhysicsProfile::Box2d,
        }
    }
}

impl LanderConfig {
    pub fn validate(&self) -> Result<(), SimError> {
        GRAVITY
            .check(self.gravity)
            .map_err(SimError::GravityOutOfRange)?;
        for (spec, value) in [
            (WIND_POWER, self.wind_power),
            (TURBULENCE_POWER, self.turbulence_power),
        ] {
            spec.check(value).map_err(SimError::InvalidPower)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_bounds_are_strict() {
        for g in [-12.0, 0.0, 1.0, f64::NAN, f64::NEG_INFINITY] {
            let c = LanderConfig {
                gravity: g,
                ..Default::default()
            };
            assert!(
                matches!(c.validate(), Err(SimError::GravityOutOfRange(_))),
                "{g}"
            );
        }
        let ok = LanderConfig {
            gravity: -11.99,
            ..Default::default()
        };
        assert_eq!(ok.validate(), Ok(()));
    }

    #[test]
    fn nan_wind_power_is_refused() {
        let c = LanderConfig {
            wind_power: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(c.validate(), Err(SimError::InvalidPower { .. })));
    }
}
