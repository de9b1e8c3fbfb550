//! Environment options, as Gymnasium's `LunarLander-v3` constructor takes them.
use serde::{Deserialize, Serialize};

use super::SimError;

/// How rapier is asked to solve each step (see `physics.rs` for the choices both share).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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

    pub fn name(self) -> &'static str {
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
            gravity: -10.0,
            enable_wind: false,
            wind_power: 15.0,
            turbulence_power: 1.5,
            profile: PhysicsProfile::Default,
        }
    }
}

impl LanderConfig {
    /// Gymnasium asserts −12 < gravity < 0; wind and turbulence outside [0, 20] and [0, 2]
    /// only warn there, so only non-finite or negative powers are refused here.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.gravity > -12.0 && self.gravity < 0.0) {
            return Err(SimError::GravityOutOfRange(self.gravity));
        }
        for (name, value) in [
            ("wind_power", self.wind_power),
            ("turbulence_power", self.turbulence_power),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(SimError::InvalidPower { name, value });
            }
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
