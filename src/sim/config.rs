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

/// How rapier is asked to solve each step (see `physics.rs` for the choices both share).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhysicsProfile {
    /// What the nodes and training use: rapier from the third agent step on.
    #[default]
    Default,
    /// Box2D's island solve, by hand, for as long as no contact can begin; rapier after.
    Exact,
}

impl PhysicsProfile {
    /// Whether free flight is solved by Box2D's own island solve.
    pub fn box2d_free_flight(self) -> bool {
        self == PhysicsProfile::Exact
    }
}

impl Choice for PhysicsProfile {
    const ALL: &'static [Self] = &[PhysicsProfile::Default, PhysicsProfile::Exact];

    fn name(self) -> &'static str {
        match self {
            PhysicsProfile::Default => "default",
            PhysicsProfile::Exact => "exact",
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
            profile: PhysicsProfile::Default,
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
