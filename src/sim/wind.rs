//! Gymnasium's wind and turbulence: two indices into a mixture of sines, advanced every step
//! in which no leg touches the ground.
use serde::{Deserialize, Serialize};

use super::config::LanderConfig;

/// The wind state: Gymnasium's two indices into its sine mixture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wind {
    pub wind_idx: i64,
    pub torque_idx: i64,
}

fn wind_mix(idx: i64) -> f64 {
    let i = idx as f64;
    ((0.02 * i).sin() + (std::f64::consts::PI * 0.01 * i).sin()).tanh()
}

/// Wind force and turbulence torque for this step (zero when off or a leg touches), advancing
/// the indices as Gymnasium does.
pub fn next_wind(config: &LanderConfig, wind: &mut Option<Wind>, legs: [bool; 2]) -> (f64, f64) {
    match wind {
        Some(w) if !(legs[0] || legs[1]) => {
            let force = wind_mix(w.wind_idx) * config.wind_power;
            w.wind_idx += 1;
            let torque = wind_mix(w.torque_idx) * config.turbulence_power;
            w.torque_idx += 1;
            (force, torque)
        }
        _ => (0.0, 0.0),
    }
}
