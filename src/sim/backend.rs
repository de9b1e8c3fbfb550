//! Who solves the next step. Box2D's island solve by hand takes Gymnasium's reset step and
//! the first agent steps (and, in the exact profile, all of free flight); rapier's world takes
//! over for good once a contact could begin. Both offer the same operations.
use glam::DVec2;

use super::box2d_island::{BodyState, Island, Loads, RevoluteJoint, SETTLING_STEPS};
use super::config::LanderConfig;
use super::physics::{self, LanderKinematics, LanderWorld, MassProperties, LEG_SIGNS};
use super::terrain::Terrain;
use super::{FPS, H, LEG_AWAY, LEG_MOTOR_SPEED, LEG_REFERENCE_ANGLE, LEG_SPRING_TORQUE, SCALE, W};

// One per lander, replaced once an episode: boxing either variant buys nothing.
#[allow(clippy::large_enum_variant)]
pub enum Backend {
    Box2d {
        island: Island,
        /// The bodies as the reset step left them. Rapier's world starts from them and is
        /// moved to the island's state at the hand-over (building it from the hand-over
        /// state instead rounds the legs' f32 joint coordinates differently, which moves
        /// every later step by ~1e-7).
        after_reset: [BodyState; 3],
    },
    Rapier(LanderWorld),
}

/// The three bodies as Gymnasium creates them, before the reset step: `[lander, legs[0], legs[1]]`.
fn initial_bodies(mass: &MassProperties) -> [BodyState; 3] {
    let lander = BodyState {
        c: DVec2::new(W / 2.0, H) + mass.lander_com,
        a: 0.0,
        v: DVec2::ZERO,
        w: 0.0,
        inv_mass: 1.0 / mass.lander_mass,
        inv_i: 1.0 / mass.lander_inertia,
        local_center: mass.lander_com,
    };
    let leg = |sign: f64| BodyState {
        c: DVec2::new(W / 2.0 - sign * LEG_AWAY / SCALE, H),
        a: sign * LEG_REFERENCE_ANGLE,
        v: DVec2::ZERO,
        w: 0.0,
        inv_mass: 1.0 / mass.leg_mass,
        inv_i: 1.0 / mass.leg_inertia,
        local_center: DVec2::ZERO,
    };
    [lander, leg(LEG_SIGNS[0]), leg(LEG_SIGNS[1])]
}

/// Box2D builds islands from the most recently created body and joint first, so the joint of
/// `legs[1]` is solved before that of `legs[0]`.
fn leg_joints_in_island_order() -> [RevoluteJoint; 2] {
    let joint = |k: usize| {
        let sign = LEG_SIGNS[k];
        let [lower, upper] = physics::leg_limits(sign);
        RevoluteJoint {
            leg: k + 1,
            local_anchor_a: DVec2::ZERO,
            local_anchor_b: physics::leg_anchor(sign),
            reference_angle: sign * LEG_REFERENCE_ANGLE,
            lower,
            upper,
            motor_speed: LEG_MOTOR_SPEED * sign,
            max_motor_torque: LEG_SPRING_TORQUE,
        }
    };
    [joint(1), joint(0)]
}

/// Whether no collider of the island can come within both contact skins of the ground during
/// the next step (with a margin for what engines and wind can add in one step).
fn no_contact_next_step(island: &Island, terrain: &Terrain) -> bool {
    const SKINS: f64 = 0.02;
    const MARGIN: f64 = 0.05;
    const REACH: f64 = 1.0; // no point of the lander or a leg is farther from its centre
    let mut clearance = f64::INFINITY;
    let mut speed: f64 = 0.0;
    let half = physics::leg_half_extents();
    let leg = [
        DVec2::new(-half.x, -half.y),
        DVec2::new(half.x, -half.y),
        half,
        DVec2::new(-half.x, half.y),
    ];
    for (i, b) in island.bodies.iter().enumerate() {
        let local = if i == 0 {
            physics::lander_vertices()
        } else {
            leg.to_vec()
        };
        let (o, turn) = (b.origin(), DVec2::from_angle(b.a));
        let world: Vec<DVec2> = local.iter().map(|&p| o + turn.rotate(p)).collect();
        clearance = clearance.min(terrain.distance_to_polygon(&world));
        speed = speed.max(b.v.length() + b.w.abs() * REACH);
    }
    clearance > SKINS + MARGIN + 2.0 * speed / FPS
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    a - two_pi * (a / two_pi).round()
}

impl Backend {
    /// Gymnasium's reset ends with step(0): one physics step with the initial force (and
    /// wind), no engine. Box2D's solve of it is reproduced by hand.
    pub fn after_reset_step(loads: &Loads) -> Self {
        let mut island = Island::new(
            initial_bodies(MassProperties::get()),
            &leg_joints_in_island_order(),
        );
        island.step(loads, 1.0 / FPS);
        Backend::Box2d {
            after_reset: island.bodies,
            island,
        }
    }

    pub fn kinematics(&self) -> LanderKinematics {
        match self {
            Backend::Box2d { island, .. } => {
                let b = &island.bodies[0];
                LanderKinematics {
                    origin: b.origin(),
                    linvel: b.v,
                    angvel: b.w,
                }
            }
            Backend::Rapier(world) => world.lander(),
        }
    }

    /// The lander's centre of mass in world coordinates.
    pub fn center_of_mass(&self) -> DVec2 {
        match self {
            Backend::Box2d { island, .. } => island.bodies[0].c,
            Backend::Rapier(world) => world.lander_com_world(),
        }
    }

    /// The lander's angle, unwrapped.
    pub fn initial_angle(&self) -> f64 {
        match self {
            Backend::Box2d { island, .. } => island.bodies[0].a,
            Backend::Rapier(world) => world.lander_angle(),
        }
    }

    /// One agent step (`done` agent steps came before it); `angle` is the lander's unwrapped
    /// angle, brought up to date. Returns whether every body is below Box2D's sleep
    /// tolerances afterwards.
    pub fn step(
        &mut self,
        loads: &Loads,
        angle: &mut f64,
        done: u32,
        config: &LanderConfig,
        terrain: &Terrain,
    ) -> bool {
        match self {
            Backend::Box2d {
                island,
                after_reset,
            } => {
                // Far above the terrain: no contacts.
                island.step(loads, 1.0 / FPS);
                *angle = island.bodies[0].a;
                let at_rest = island.below_sleep_tolerance();
                let keep = done + 1 < SETTLING_STEPS
                    || (config.profile.box2d_free_flight()
                        && no_contact_next_step(island, terrain));
                if !keep {
                    let mut world = LanderWorld::new(config.gravity, terrain, after_reset);
                    world.set_state(&island.bodies);
                    *self = Backend::Rapier(world);
                }
                at_rest
            }
            Backend::Rapier(world) => {
                let before = world.lander_angle();
                world.step(loads.force, loads.torque);
                *angle += wrap_angle(world.lander_angle() - before);
                world.all_below_sleep_tolerance()
            }
        }
    }

    /// Each leg's origin and angle, `[legs[0], legs[1]]`.
    pub fn leg_poses(&self) -> [(DVec2, f64); 2] {
        match self {
            Backend::Box2d { island, .. } => {
                [1, 2].map(|i| (island.bodies[i].origin(), island.bodies[i].a))
            }
            Backend::Rapier(world) => world.leg_poses(),
        }
    }

    /// Each leg's contact flag (none while Box2D's island flies: it has no ground).
    pub fn leg_contact(&self) -> [bool; 2] {
        match self {
            Backend::Box2d { .. } => [false; 2],
            Backend::Rapier(world) => world.leg_contact(),
        }
    }

    /// Whether the lander body has touched the ground (Gymnasium's game over).
    pub fn body_contact(&self) -> bool {
        match self {
            Backend::Box2d { .. } => false,
            Backend::Rapier(world) => world.body_contact(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_keeps_small_differences() {
        assert!((wrap_angle(0.1) - 0.1).abs() < 1e-15);
        let d = wrap_angle(-3.1 - 3.1);
        assert!((d - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-12);
    }
}
