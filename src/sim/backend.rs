//! Who solves the next step. Box2D's solve by hand takes Gymnasium's reset step and the
//! first agent steps; in the box2d profile it goes on solving, contacts included, in the
//! rapier profile rapier's world takes over for good after them. Both offer the same
//! operations.
use glam::{DVec2, Vec2};

use super::bodies::{gymnasium_bodies, leg_anchor, leg_limits, LEG_SIGNS};
use super::box2d::body::BodyState;
use super::box2d::collide::Edge;
use super::box2d::island::{RevoluteJoint, SETTLING_STEPS};
use super::box2d::world::{GroundEdge, World};
use super::config::LanderConfig;
use super::engines::Loads;
use super::physics::{LanderKinematics, LanderWorld};
use super::terrain::{Terrain, CHUNKS};
use super::{
    BOTTOM_EDGE_FRICTION, FPS, LEG_MOTOR_SPEED, LEG_REFERENCE_ANGLE, LEG_SPRING_TORQUE,
    TERRAIN_FRICTION, W,
};

// One per lander, replaced once an episode: boxing either variant buys nothing.
#[allow(clippy::large_enum_variant)]
pub enum Backend {
    Box2d {
        world: World,
        /// The bodies as the reset step left them. Rapier's world starts from them and is
        /// moved to the island's state at the hand-over (building it from the hand-over
        /// state instead rounds the legs' f32 joint coordinates differently, which moves
        /// every later step by ~1e-7).
        after_reset: [BodyState; 3],
    },
    Rapier(LanderWorld),
}

/// What a step leaves for Box2D's sleep rule.
#[derive(Clone, Copy, Debug)]
pub struct Settling {
    /// Every body below Box2D's sleep tolerances.
    pub below_sleep_tolerance: bool,
    /// The position iterations converged (an island sleeps only after such a step).
    pub position_solved: bool,
}

/// Box2D builds islands from the most recently created body and joint first, so the joint of
/// `legs[1]` is solved before that of `legs[0]`.
fn leg_joints_in_island_order() -> [RevoluteJoint; 2] {
    let joint = |k: usize| {
        let sign = LEG_SIGNS[k];
        let [lower, upper] = leg_limits(sign);
        RevoluteJoint {
            leg: k + 1,
            local_anchor_a: Vec2::ZERO,
            local_anchor_b: leg_anchor(sign).as_vec2(),
            reference_angle: (sign * LEG_REFERENCE_ANGLE) as f32,
            lower: lower as f32,
            upper: upper as f32,
            motor_speed: (LEG_MOTOR_SPEED * sign) as f32,
            max_motor_torque: LEG_SPRING_TORQUE as f32,
        }
    };
    [joint(1), joint(0)]
}

/// Gymnasium's moon: the bottom edge it is created with, then one edge per terrain chunk.
fn ground(terrain: &Terrain) -> Vec<GroundEdge> {
    let bottom = GroundEdge {
        edge: Edge {
            v1: Vec2::ZERO,
            v2: Vec2::new(W as f32, 0.0),
        },
        friction: BOTTOM_EDGE_FRICTION as f32,
    };
    std::iter::once(bottom)
        .chain((0..CHUNKS - 1).map(|i| GroundEdge {
            edge: Edge {
                v1: terrain.vertex(i).as_vec2(),
                v2: terrain.vertex(i + 1).as_vec2(),
            },
            friction: TERRAIN_FRICTION as f32,
        }))
        .collect()
}

/// Gymnasium's loads handed to Box2D as it takes them (each value rounded to float32 on the
/// way in): forces and torque accumulate on the lander, impulses change its velocity at
/// once; then the start of one `b2World::Step`.
fn begin_box2d(world: &mut World, loads: &Loads) {
    let lander = &mut world.island.bodies[0];
    for f in &loads.forces {
        lander.force += f.as_vec2();
    }
    lander.torque += loads.torque as f32;
    for (point, impulse) in &loads.impulses {
        lander.apply_linear_impulse(impulse.as_vec2(), point.as_vec2());
    }
    world.begin_step(Vec2::new(0.0, loads.gravity as f32), (1.0 / FPS) as f32);
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    a - two_pi * (a / two_pi).round()
}

impl Backend {
    /// Gymnasium's reset ends with step(0): one physics step with the initial force (and
    /// wind), no engine. Box2D's solve of it is reproduced by hand.
    pub fn after_reset_step(loads: &Loads, terrain: &Terrain) -> Self {
        let (fixtures, bodies) = gymnasium_bodies();
        let mut world = World::new(
            *bodies,
            &leg_joints_in_island_order(),
            fixtures.clone(),
            ground(terrain),
        );
        begin_box2d(&mut world, loads);
        world.solve_velocity();
        world.finish_step();
        Backend::Box2d {
            after_reset: world.island.bodies,
            world,
        }
    }

    pub fn kinematics(&self) -> LanderKinematics {
        match self {
            Backend::Box2d { world, .. } => {
                let b = &world.island.bodies[0];
                LanderKinematics {
                    origin: b.origin().as_dvec2(),
                    linvel: b.v.as_dvec2(),
                    angvel: b.w as f64,
                }
            }
            Backend::Rapier(world) => world.lander(),
        }
    }

    /// The lander's angle, unwrapped.
    pub fn initial_angle(&self) -> f64 {
        match self {
            Backend::Box2d { world, .. } => world.island.bodies[0].a as f64,
            Backend::Rapier(world) => world.lander_angle(),
        }
    }

    /// The start of an agent step: Box2D's up to its velocity iterations, rapier's nothing
    /// (it steps whole in [`Backend::finish_step`]).
    pub fn begin_step(&mut self, loads: &Loads) {
        if let Backend::Box2d { world, .. } = self {
            begin_box2d(world, loads);
        }
    }

    /// The Box2D world of a begun step, whose velocity iterations come next.
    pub fn box2d_world(&mut self) -> Option<&mut World> {
        match self {
            Backend::Box2d { world, .. } => Some(world),
            Backend::Rapier(_) => None,
        }
    }

    /// The rest of the agent step begun with `loads` (`done` agent steps came before it);
    /// `angle` is the lander's unwrapped angle, brought up to date.
    pub fn finish_step(
        &mut self,
        loads: &Loads,
        angle: &mut f64,
        done: u32,
        config: &LanderConfig,
        terrain: &Terrain,
    ) -> Settling {
        match self {
            Backend::Box2d { world, after_reset } => {
                let position_solved = world.finish_step();
                *angle = world.island.bodies[0].a as f64;
                let settling = Settling {
                    below_sleep_tolerance: world.island.below_sleep_tolerance(),
                    position_solved,
                };
                let keep = done + 1 < SETTLING_STEPS || config.profile.box2d_throughout();
                if !keep {
                    let mut rapier = LanderWorld::new(config.gravity, terrain, after_reset);
                    rapier.set_state(&world.island.bodies);
                    *self = Backend::Rapier(rapier);
                }
                settling
            }
            Backend::Rapier(world) => {
                let before = world.lander_angle();
                let (force, torque) = loads.resultant(world.lander_com_world());
                world.step(force, torque);
                *angle += wrap_angle(world.lander_angle() - before);
                Settling {
                    below_sleep_tolerance: world.all_below_sleep_tolerance(),
                    position_solved: true,
                }
            }
        }
    }

    /// Each leg's origin and angle, `[legs[0], legs[1]]`.
    pub fn leg_poses(&self) -> [(DVec2, f64); 2] {
        match self {
            Backend::Box2d { world, .. } => [1, 2].map(|i| {
                let b = &world.island.bodies[i];
                (b.origin().as_dvec2(), b.a as f64)
            }),
            Backend::Rapier(world) => world.leg_poses(),
        }
    }

    /// Each leg's contact flag, as Gymnasium's observation has it.
    pub fn leg_contact(&self) -> [bool; 2] {
        match self {
            Backend::Box2d { world, .. } => world.leg_contact(),
            Backend::Rapier(world) => world.leg_contact(),
        }
    }

    /// Whether the lander body has touched the ground (Gymnasium's game over).
    pub fn body_contact(&self) -> bool {
        match self {
            Backend::Box2d { world, .. } => world.body_contact(),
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
