//! Gymnasium's terrain: 11 chunks with a flat helipad, smoothed with its 0.33 quirk.
use glam::DVec2;

use super::rng::NumpyRng;
use super::{SimError, H, W};

pub const CHUNKS: usize = 11;
pub const HELIPAD_X1: f64 = W / (CHUNKS as f64 - 1.0) * (CHUNKS / 2 - 1) as f64;
pub const HELIPAD_X2: f64 = W / (CHUNKS as f64 - 1.0) * (CHUNKS / 2 + 1) as f64;
pub const HELIPAD_Y: f64 = H / 4.0;

#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    /// The 12 drawn chunk heights, before the helipad overwrite.
    pub heights_raw: [f64; CHUNKS + 1],
    /// The 11 vertex heights at x = 0, 2, ..., 20 that the ground is built from.
    pub smooth_y: [f64; CHUNKS],
}

impl Terrain {
    pub fn chunk_x(&self, i: usize) -> f64 {
        W / (CHUNKS as f64 - 1.0) * i as f64
    }

    /// Ground vertex `i` (0..CHUNKS).
    pub fn vertex(&self, i: usize) -> DVec2 {
        DVec2::new(self.chunk_x(i), self.smooth_y[i])
    }

    /// `uniform(0, H/2, size=CHUNKS+1)`, the first draw of every reset.
    pub fn draw(rng: &mut NumpyRng) -> Self {
        let raw = std::array::from_fn(|_| rng.uniform(0.0, H / 2.0));
        Self::from_heights(raw)
    }

    /// Applies the helipad and Gymnasium's smoothing: 0.33 (not 1/3) times three
    /// neighbours, with Python's wrap-around for index −1.
    pub fn from_heights(heights_raw: [f64; CHUNKS + 1]) -> Self {
        let mut h = heights_raw;
        for y in &mut h[CHUNKS / 2 - 2..=CHUNKS / 2 + 2] {
            *y = HELIPAD_Y;
        }
        let smooth_y = std::array::from_fn(|i| {
            let prev = if i == 0 { h[CHUNKS] } else { h[i - 1] };
            0.33 * (prev + h[i] + h[i + 1])
        });
        Terrain {
            heights_raw,
            smooth_y,
        }
    }

    /// Terrain given by its vertex heights directly (a scenario); they must be finite and
    /// leave room for the lander, which starts at y = H.
    pub fn from_smooth_y(smooth_y: [f64; CHUNKS]) -> Result<Self, SimError> {
        if let Some(y) = smooth_y
            .iter()
            .find(|y| !y.is_finite() || **y < 0.0 || **y >= H - 1.0)
        {
            return Err(SimError::InvalidScenario(format!(
                "terrain height {y} outside [0, {:.3})",
                H - 1.0
            )));
        }
        Ok(Terrain {
            heights_raw: [f64::NAN; CHUNKS + 1],
            smooth_y,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helipad_is_flat_at_099_of_its_height() {
        let t = Terrain::from_heights([1.0; CHUNKS + 1]);
        for i in 4..=6 {
            assert!((t.smooth_y[i] - 0.99 * HELIPAD_Y).abs() < 1e-12);
        }
        assert_eq!((HELIPAD_X1, HELIPAD_X2), (8.0, 12.0));
    }

    #[test]
    fn first_vertex_wraps_to_the_last_height() {
        let mut raw = [0.0; CHUNKS + 1];
        raw[CHUNKS] = 3.0;
        raw[0] = 1.0;
        raw[1] = 2.0;
        assert!((Terrain::from_heights(raw).smooth_y[0] - 0.33 * 6.0).abs() < 1e-12);
    }
}
