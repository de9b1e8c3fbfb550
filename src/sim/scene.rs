//! What a picture of the lander shows, in metres in the world frame (x right, y up, the
//! frame of `LanderState.position`): the terrain, the helipad and its flags, the lander body
//! polygon, the two legs, and the engine flames of a thrust. Gymnasium's `render()` draws the
//! same shapes in pixels (`SCALE` pixels a metre, y flipped); the markers and the GIF both
//! draw from here.
use glam::DVec2;

use super::action::Thrust;
use super::bodies;
use super::terrain::{Terrain, CHUNKS, HELIPAD_X1, HELIPAD_X2, HELIPAD_Y};
use super::{LANDER_POLY, MAIN_ENGINE_Y_LOCATION, SCALE, SIDE_ENGINE_AWAY, SIDE_ENGINE_HEIGHT};

/// Gymnasium's flag: a 50-pixel pole and a 25 × 10 pixel pennant at its top.
const FLAG_POLE: f64 = 50.0 / SCALE;
const FLAG_LENGTH: f64 = 25.0 / SCALE;
const FLAG_HEIGHT: f64 = 10.0 / SCALE;
/// A flame at full power: its length and its base width (pixels over SCALE).
const MAIN_FLAME: (f64, f64) = (30.0 / SCALE, 8.0 / SCALE);
const SIDE_FLAME: (f64, f64) = (15.0 / SCALE, 5.0 / SCALE);

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The ground line, x = 0 .. W.
    pub terrain: [DVec2; CHUNKS],
    /// The flags at the helipad's ends: pole (bottom, top) and pennant triangle.
    pub flags: [([DVec2; 2], [DVec2; 3]); 2],
    /// The lander body's origin (`LanderState.position`) and angle.
    pub origin: DVec2,
    pub angle: f64,
    /// The body polygon, world vertices.
    pub body: [DVec2; 6],
    /// `legs[0]`, `legs[1]`: the four corners of each.
    pub legs: [[DVec2; 4]; 2],
    pub legs_contact: [bool; 2],
}

fn placed(origin: DVec2, angle: f64, local: DVec2) -> DVec2 {
    origin + DVec2::from_angle(angle).rotate(local)
}

impl Scene {
    pub fn new(
        terrain: &Terrain,
        (origin, angle): (DVec2, f64),
        legs: [(DVec2, f64); 2],
        legs_contact: [bool; 2],
    ) -> Self {
        let flag = |x: f64| {
            let top = DVec2::new(x, HELIPAD_Y + FLAG_POLE);
            (
                [DVec2::new(x, HELIPAD_Y), top],
                [
                    top,
                    top - DVec2::new(0.0, FLAG_HEIGHT),
                    top + DVec2::new(FLAG_LENGTH, -FLAG_HEIGHT / 2.0),
                ],
            )
        };
        let half = bodies::leg_half_extents();
        let corners = [
            DVec2::new(-half.x, -half.y),
            DVec2::new(half.x, -half.y),
            half,
            DVec2::new(-half.x, half.y),
        ];
        Scene {
            terrain: std::array::from_fn(|i| terrain.vertex(i)),
            flags: [flag(HELIPAD_X1), flag(HELIPAD_X2)],
            origin,
            angle,
            body: LANDER_POLY.map(|(x, y)| placed(origin, angle, DVec2::new(x, y) / SCALE)),
            legs: legs.map(|(o, a)| corners.map(|c| placed(o, a, c))),
            legs_contact,
        }
    }

    /// The flames of `thrust`: triangles (base corners, then the tip) pointing away from the
    /// engines, as long as the power is high. The main engine fires from under the body;
    /// a side engine from the body's flank at `SIDE_ENGINE_HEIGHT`, outwards on the side
    /// opposite the push (Gymnasium's particles go the same ways).
    pub fn flames(&self, thrust: &Thrust) -> Vec<[DVec2; 3]> {
        let mut out = Vec::new();
        let mut flame = |at: DVec2, towards: DVec2, (length, width): (f64, f64), power: f64| {
            let across = towards.perp() * (width / 2.0);
            let at = placed(self.origin, self.angle, at);
            let towards = DVec2::from_angle(self.angle).rotate(towards);
            let across = DVec2::from_angle(self.angle).rotate(across);
            out.push([at - across, at + across, at + towards * (length * power)]);
        };
        if thrust.main > 0.0 {
            let at = DVec2::new(0.0, -MAIN_ENGINE_Y_LOCATION / SCALE);
            flame(at, DVec2::NEG_Y, MAIN_FLAME, thrust.main);
        }
        if thrust.side > 0.0 {
            let d = thrust.direction;
            let at = DVec2::new(-d * SIDE_ENGINE_AWAY, SIDE_ENGINE_HEIGHT) / SCALE;
            flame(at, DVec2::new(-d, 0.0), SIDE_FLAME, thrust.side);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Action, LanderConfig, LunarLander};

    #[test]
    fn the_body_polygon_follows_the_pose() {
        let mut env = LunarLander::new(LanderConfig::default(), 3).unwrap();
        for _ in 0..40 {
            env.step(Action::Discrete(1)).unwrap();
        }
        let (scene, pose) = (env.scene(), env.pose());
        assert_eq!(scene.origin.to_array(), pose.position);
        assert_eq!(scene.angle, pose.angle);
        // The body's first vertex is (−14, 17) pixels from the origin, turned by the angle.
        let expect = DVec2::from(pose.position)
            + DVec2::from_angle(pose.angle).rotate(DVec2::new(-14.0, 17.0) / SCALE);
        assert!((scene.body[0] - expect).length() < 1e-12);
        // legs[0] is on the body's +x side, legs[1] on its −x side, both below it.
        let local = |k: usize| {
            let centre = scene.legs[k].iter().sum::<DVec2>() / 4.0;
            DVec2::from_angle(-pose.angle).rotate(centre - scene.origin)
        };
        assert!(local(0).x > 0.0 && local(1).x < 0.0, "{scene:?}");
        assert!(local(0).y < 0.0 && local(1).y < 0.0, "{scene:?}");
        // The helipad lies at 0.99 of HELIPAD_Y (Gymnasium smooths with 0.33, not 1/3).
        assert!((scene.terrain[5].y - 0.99 * HELIPAD_Y).abs() < 1e-12);
    }

    #[test]
    fn flames_point_away_from_the_engines_and_scale_with_power() {
        let mut env = LunarLander::new(LanderConfig::default(), 0).unwrap();
        env.step(Action::Discrete(0)).unwrap();
        let scene = env.scene();
        let main = |power| Thrust {
            main: power,
            side: 0.0,
            direction: 0.0,
        };
        assert!(scene.flames(&main(0.0)).is_empty());
        let [a, b, tip] = scene.flames(&main(1.0))[0];
        let [_, _, half_tip] = scene.flames(&main(0.5))[0];
        let base = (a + b) / 2.0;
        let down = DVec2::from_angle(scene.angle).rotate(DVec2::NEG_Y);
        assert!(((tip - base).dot(down) - MAIN_FLAME.0).abs() < 1e-12);
        assert!(((half_tip - base).length() - MAIN_FLAME.0 / 2.0).abs() < 1e-12);
        let right = Thrust {
            main: 0.0,
            side: 1.0,
            direction: 1.0,
        };
        let [a, b, tip] = scene.flames(&right)[0];
        let out = DVec2::from_angle(scene.angle).rotate(DVec2::NEG_X);
        assert!((tip - (a + b) / 2.0).dot(out) > 0.0);
    }
}
