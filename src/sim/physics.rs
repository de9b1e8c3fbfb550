//! The rapier2d world of one episode: terrain, lander and legs.
//!
//! Choices made to behave like Gymnasium's Box2D world (measured with `lander replay`):
//! - One solver substep per 1/50 s step: rapier's substeps shift positions by
//!   g·dt²·(n−1)/(2n) per step, far beyond the replay tolerance.
//! - The legs hang on *multibody* (reduced-coordinate) revolute joints rooted at the lander, so
//!   the joints hold exactly instead of drifting and leaking spin into the lander as impulse
//!   joints do. Rapier integrates a free multibody root about its frame origin with the
//!   centre-of-mass velocity, so the lander's rapier frame sits at its centre of mass.
//! - Box2D's leg limit acts only from the step after the angle crosses it (the leg overshoots
//!   by up to one step of motor travel) and then stops the relative rotation. Rapier's limit
//!   stops the leg exactly at the limit, a step early, which jolts the lander's spin. So the
//!   motor holds the leg (target speed 0, the same 40 N·m) while it is at its resting limit,
//!   and rapier's own limits, widened by Box2D's 2° slop, only catch hard impacts.
//! - Every collider has a 0.01 m contact skin, Box2D's polygon radius, and friction combines
//!   by geometric mean as Box2D's does. Rapier's own sleeping is off: the at-rest rule is
//!   Box2D's and lives in the environment.
use glam::DVec2;
use rapier2d::prelude::*;

use super::bodies::{lander_vertices, leg_anchor, leg_half_extents, leg_limits, LEG_SIGNS};
use super::box2d::body::BodyState;
use super::box2d::{ANGULAR_SLEEP_TOLERANCE, ANGULAR_SLOP, LINEAR_SLEEP_TOLERANCE, POLYGON_RADIUS};
use super::terrain::{Terrain, CHUNKS};
use super::{
    BOTTOM_EDGE_FRICTION, FPS, LANDER_DENSITY, LANDER_FRICTION, LEG_DENSITY, LEG_FRICTION,
    LEG_MOTOR_SPEED, LEG_REFERENCE_ANGLE, LEG_SPRING_TORQUE, TERRAIN_FRICTION, W,
};

/// Every collider's contact skin.
const SKIN: f32 = POLYGON_RADIUS;
/// Rapier's internal solver iterations per step: 4 leave landers rocking on their legs (78%
/// landed instead of Gymnasium's 95%), 32 land like Box2D, 64 change nothing measurable.
const SOLVER_ITERATIONS: usize = 32;
/// Makes rapier's velocity motor rigid, like Box2D's (the softness is 1/(dt·factor)).
const MOTOR_FACTOR: f32 = 1.0e6;
const GROUND_GROUP: Group = Group::GROUP_1;
const LANDER_GROUP: Group = Group::GROUP_2;

/// The lander's origin and velocity in Box2D's terms (the angle is unwrapped by the env).
#[derive(Clone, Copy, Debug)]
pub struct LanderKinematics {
    pub origin: DVec2,
    pub linvel: DVec2,
    pub angvel: f64,
}

pub struct LanderWorld {
    world: PhysicsWorld,
    lander: RigidBodyHandle,
    legs: [RigidBodyHandle; 2],
    leg_joints: [MultibodyJointHandle; 2],
    lander_collider: ColliderHandle,
    leg_colliders: [ColliderHandle; 2],
    /// The 10 terrain chunk edges, then the bottom edge.
    ground_colliders: Vec<ColliderHandle>,
    /// Lander centre of mass in its Box2D body frame.
    lander_com: DVec2,
    /// Whether each leg's motor holds it at its resting limit (see `hold_legs`).
    leg_held: [bool; 2],
    /// Which ground edges each leg touched after the last step (Box2D's contact events).
    leg_edges: [Vec<bool>; 2],
    leg_contact: [bool; 2],
    /// The lander body touched the ground (Gymnasium's game over); it stays set.
    body_contact: bool,
}

fn v(p: DVec2) -> Vector {
    p.as_vec2()
}

fn ground_collider(a: DVec2, b: DVec2, friction: f64) -> ColliderBuilder {
    ColliderBuilder::segment(v(a), v(b))
        .friction(friction.sqrt() as f32)
        .friction_combine_rule(CoefficientCombineRule::GeometricMean)
        .contact_skin(SKIN)
        .collision_groups(InteractionGroups::new(
            GROUND_GROUP,
            LANDER_GROUP,
            InteractionTestMode::And,
        ))
}

fn body_collider(shape: ColliderBuilder, density: f64, friction: f64) -> ColliderBuilder {
    shape
        .density(density as f32)
        // Combined by geometric mean below: each side carries the square root.
        .friction((friction as f32).sqrt())
        .friction_combine_rule(CoefficientCombineRule::GeometricMean)
        .restitution(0.0)
        .contact_skin(SKIN)
        .collision_groups(InteractionGroups::new(
            LANDER_GROUP,
            GROUND_GROUP,
            InteractionTestMode::And,
        ))
}

impl LanderWorld {
    /// Builds the world with the three bodies in the state Box2D's reset step left them.
    /// `bodies` is `[lander, legs[0], legs[1]]`, positions at the centres of mass.
    pub fn new(gravity: f64, terrain: &Terrain, bodies: &[BodyState; 3]) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, gravity as f32);
        let p = &mut world.integration_parameters;
        p.dt = (1.0 / FPS) as f32;
        p.num_solver_iterations = 1;
        p.num_internal_pgs_iterations = SOLVER_ITERATIONS;
        // Box2D has no speculative contacts: a contact exists once the shapes are within both
        // skins at the start of a step. Rapier's prediction margin would stop a falling leg a
        // step earlier.
        p.normalized_prediction_distance = 0.0;

        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let mut ground_colliders = Vec::with_capacity(CHUNKS);
        for i in 0..CHUNKS - 1 {
            let (a, b) = (terrain.vertex(i), terrain.vertex(i + 1));
            let edge = ground_collider(a, b, TERRAIN_FRICTION);
            ground_colliders.push(world.insert_collider(edge, Some(ground)));
        }
        let bottom = ground_collider(DVec2::ZERO, DVec2::new(W, 0.0), BOTTOM_EDGE_FRICTION);
        ground_colliders.push(world.insert_collider(bottom, Some(ground)));

        let [lander_state, leg_states @ ..] = bodies;
        let lander_com = lander_state.local_center.as_dvec2();
        let lander = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::new(lander_state.c, lander_state.a))
                .can_sleep(false),
        );
        let com = v(lander_com);
        let hull: Vec<Vector> = lander_vertices().into_iter().map(|p| v(p) - com).collect();
        let lander_collider = world.insert_collider(
            body_collider(
                ColliderBuilder::convex_hull(&hull).expect("the lander polygon is convex"),
                LANDER_DENSITY,
                LANDER_FRICTION,
            ),
            Some(lander),
        );
        let half = leg_half_extents().as_vec2();
        let mut legs = [lander; 2];
        let mut leg_colliders = [lander_collider; 2];
        let mut leg_joints = Vec::with_capacity(2);
        for (k, (state, &sign)) in leg_states.iter().zip(&LEG_SIGNS).enumerate() {
            legs[k] = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::new(state.c, state.a))
                    .can_sleep(false),
            );
            leg_colliders[k] = world.insert_collider(
                body_collider(
                    ColliderBuilder::cuboid(half.x, half.y),
                    LEG_DENSITY,
                    LEG_FRICTION,
                ),
                Some(legs[k]),
            );
            let [lo, hi] = leg_limits(sign);
            let mut joint: GenericJoint = RevoluteJointBuilder::new()
                .local_anchor2(v(leg_anchor(sign)))
                .motor_velocity((LEG_MOTOR_SPEED * sign) as f32, MOTOR_FACTOR)
                .motor_max_force(LEG_SPRING_TORQUE as f32)
                .limits([lo as f32 - ANGULAR_SLOP, hi as f32 + ANGULAR_SLOP])
                .build()
                .into();
            // Box2D's localAnchorA is the lander origin; its reference angle is the leg's
            // initial angle 0.05·i, which a rotated frame on the lander side encodes.
            joint.set_local_frame1(Pose::new(com * -1.0, (LEG_REFERENCE_ANGLE * sign) as f32));
            leg_joints.push(
                world
                    .insert_multibody_joint(lander, legs[k], joint)
                    .expect("lander and legs form a tree"),
            );
        }
        let leg_joints = [leg_joints[0], leg_joints[1]];
        let mut this = LanderWorld {
            world,
            lander,
            legs,
            leg_joints,
            lander_collider,
            leg_colliders,
            ground_colliders,
            lander_com,
            leg_held: [false; 2],
            leg_edges: [Vec::new(), Vec::new()],
            leg_contact: [false; 2],
            body_contact: false,
        };
        this.set_state(bodies);
        this
    }

    /// Writes Box2D's post-reset poses and velocities into the multibody.
    pub fn set_state(&mut self, bodies: &[BodyState; 3]) {
        let lander = &bodies[0];
        self.world.bodies[self.lander].set_position(Pose::new(lander.c, lander.a), true);
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.leg_joints[0])
            .expect("leg joint exists");
        // Rapier's default angular damping on multibody dofs would slow the spin and the legs.
        mb.damping_mut().fill(0.0);
        let mut vel = vec![0.0f32; mb.ndofs()];
        vel[0] = lander.v.x;
        vel[1] = lander.v.y;
        vel[2] = lander.w;
        for (k, handle) in self.leg_joints.iter().enumerate() {
            let leg = &bodies[k + 1];
            let (mb, link_id) = self
                .world
                .multibody_joints
                .get_mut(*handle)
                .expect("leg joint exists");
            let link = mb.link_mut(link_id).expect("leg link exists");
            let angle = leg.a as f64 - lander.a as f64 - LEG_REFERENCE_ANGLE * LEG_SIGNS[k];
            let current = link.joint.coords()[2] as f64;
            link.joint.apply_displacement(&[(angle - current) as f32]);
            let dof = link.assembly_id();
            vel[dof] = leg.w - lander.w;
        }
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.leg_joints[0])
            .expect("leg joint exists");
        mb.generalized_velocity_mut().copy_from_slice(&vel);
        mb.forward_kinematics(&self.world.bodies, true);
        // Taking the root pose from the body sets the free joint's rotation but not its angle
        // coordinate, which the next integration starts from: set that too.
        let root = &mut mb.root_mut().joint;
        let current = root.coords()[2] as f64;
        root.apply_displacement(&[0.0, 0.0, (lander.a as f64 - current) as f32]);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        // The solver starts from the bodies' velocities as well as the multibody's.
        let handles = [self.lander, self.legs[0], self.legs[1]];
        for (h, b) in handles.iter().zip(bodies) {
            let rb = &mut self.world.bodies[*h];
            rb.set_linvel(b.v, true);
            rb.set_angvel(b.w, true);
        }
    }

    /// Joint angle of leg `k` in Box2D's convention (leg angle − lander angle − reference).
    fn leg_angle(&self, k: usize) -> f64 {
        let (mb, link_id) = self.leg_link(k);
        mb.link(link_id).expect("leg link exists").joint.coords()[2] as f64
    }

    /// Holds leg `k` with its motor (`hold`) or lets the motor drive it at its spring speed.
    fn set_leg_motor(&mut self, k: usize, hold: bool) {
        let target = if hold {
            0.0
        } else {
            (LEG_MOTOR_SPEED * LEG_SIGNS[k]) as f32
        };
        let (mb, link_id) = self
            .world
            .multibody_joints
            .get_mut(self.leg_joints[k])
            .expect("leg joint exists");
        mb.link_mut(link_id)
            .expect("leg link exists")
            .joint
            .data
            .set_motor_velocity(JointAxis::AngX, target, MOTOR_FACTOR);
    }

    /// Velocities of `[lander, legs[0], legs[1]]` at their centres of mass after the last step.
    /// Rapier copies a multibody's velocities to its bodies before the solve, so the bodies'
    /// own `linvel` lags a step: these come from the generalized velocities instead.
    fn body_velocities(&self) -> [(Vector, f32); 3] {
        let q = self.leg_link(0).0.generalized_velocity();
        let lander = &self.world.bodies[self.lander];
        let (v0, w0) = self.lander_velocity();
        let c0 = lander.translation();
        let anchor = c0 + *lander.rotation() * (v(self.lander_com) * -1.0);
        // ω × r.
        let perp = |w: f32, r: Vector| Vector::new(-w * r.y, w * r.x);
        let mut out = [(v0, w0); 3];
        for k in 0..2 {
            let (mb, link_id) = self.leg_link(k);
            let dof = mb.link(link_id).expect("leg link exists").assembly_id();
            let w = w0 + q[dof];
            let c = self.world.bodies[self.legs[k]].translation();
            out[k + 1] = (v0 + perp(w0, anchor - c0) + perp(w, c - anchor), w);
        }
        out
    }

    /// The multibody of lander and legs, and leg `k`'s link in it.
    fn leg_link(&self, k: usize) -> (&Multibody, usize) {
        self.world
            .multibody_joints
            .get(self.leg_joints[k])
            .expect("leg joint exists")
    }

    /// The lander's (root's) velocity, the first three generalized velocities.
    fn lander_velocity(&self) -> (Vector, f32) {
        let q = self.leg_link(0).0.generalized_velocity();
        (Vector::new(q[0], q[1]), q[2])
    }

    /// The lander's angle, wrapped to (−π, π].
    pub fn lander_angle(&self) -> f64 {
        self.world.bodies[self.lander].rotation().angle() as f64
    }

    pub fn lander(&self) -> LanderKinematics {
        let rb = &self.world.bodies[self.lander];
        let angle = rb.rotation().angle() as f64;
        let (linvel, angvel) = self.lander_velocity();
        LanderKinematics {
            origin: self.lander_com_world() - DVec2::from_angle(angle).rotate(self.lander_com),
            linvel: linvel.as_dvec2(),
            angvel: angvel as f64,
        }
    }

    /// Lander centre of mass in world coordinates.
    pub fn lander_com_world(&self) -> DVec2 {
        self.world.bodies[self.lander].translation().as_dvec2()
    }

    /// Every body below Box2D's sleep tolerances.
    pub fn all_below_sleep_tolerance(&self) -> bool {
        // Compared in f32, the precision rapier's velocities have.
        const LIN: f32 = LINEAR_SLEEP_TOLERANCE;
        const ANG: f32 = ANGULAR_SLEEP_TOLERANCE;
        self.body_velocities()
            .iter()
            .all(|(v, w)| v.length_squared() <= LIN * LIN && w * w <= ANG * ANG)
    }

    /// Box2D's limit holds a leg from the step after the leg reaches it. It is one-sided and
    /// unbounded, so a held leg under load stays held; the motor that stands in for it
    /// gives a little, so it lets go only past the slop.
    fn hold_legs(&mut self) {
        for (k, &sign) in LEG_SIGNS.iter().enumerate() {
            // How far the leg is from its resting limit, positive away from it.
            let [lower, upper] = leg_limits(sign);
            let angle = self.leg_angle(k);
            let away = if sign < 0.0 {
                angle - lower
            } else {
                upper - angle
            };
            let slack = if self.leg_held[k] {
                ANGULAR_SLOP as f64
            } else {
                0.0
            };
            self.leg_held[k] = away <= slack;
            self.set_leg_motor(k, self.leg_held[k]);
        }
    }

    /// One step with `force` and `torque` on the lander (engine impulses arrive as
    /// impulse/dt, which gives Box2D's velocity change in one step), then the contact
    /// events it caused.
    pub fn step(&mut self, force: DVec2, torque: f64) {
        self.hold_legs();
        let rb = &mut self.world.bodies[self.lander];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force(v(force), true);
        rb.add_torque(torque as f32, true);
        self.world.step();
        self.update_contacts();
    }

    /// Box2D's contact listener as Gymnasium uses it: a leg's flag is set when it begins
    /// touching any ground edge and cleared when it stops touching any edge (so touching two
    /// edges and leaving one reads as no contact, Gymnasium's quirk).
    fn update_contacts(&mut self) {
        let now = self.leg_edge_contacts();
        for (k, edges) in now.iter().enumerate() {
            let before = &self.leg_edges[k];
            let was = |i: usize| before.get(i).copied().unwrap_or(false);
            if edges.iter().enumerate().any(|(i, &t)| t && !was(i)) {
                self.leg_contact[k] = true;
            }
            if edges.iter().enumerate().any(|(i, &t)| !t && was(i)) {
                self.leg_contact[k] = false;
            }
        }
        self.leg_edges = now;
        self.body_contact |= self.lander_touches_ground();
    }

    /// Each leg's origin and angle (a leg's centre of mass is its origin).
    pub fn leg_poses(&self) -> [(DVec2, f64); 2] {
        self.legs.map(|h| {
            let rb = &self.world.bodies[h];
            (rb.translation().as_dvec2(), rb.rotation().angle() as f64)
        })
    }

    /// Each leg's contact flag, as Gymnasium's observation has it.
    pub fn leg_contact(&self) -> [bool; 2] {
        self.leg_contact
    }

    /// Whether the lander body has touched the ground (Gymnasium's game over).
    pub fn body_contact(&self) -> bool {
        self.body_contact
    }

    fn touching(&self, a: ColliderHandle, b: ColliderHandle) -> bool {
        self.world
            .narrow_phase
            .contact_pair(a, b)
            .is_some_and(|pair| {
                pair.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|p| p.dist < 2.0 * SKIN))
            })
    }

    /// Which ground edges each leg touches, Box2D style (within both skins).
    fn leg_edge_contacts(&self) -> [Vec<bool>; 2] {
        std::array::from_fn(|k| {
            self.ground_colliders
                .iter()
                .map(|&g| self.touching(self.leg_colliders[k], g))
                .collect()
        })
    }

    /// Whether the lander body itself touches the ground now.
    fn lander_touches_ground(&self) -> bool {
        self.ground_colliders
            .iter()
            .any(|&g| self.touching(self.lander_collider, g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lander and legs at rest relative to each other, the lander turned by `angle`.
    fn world_with(angle: f32, angvel: f32) -> LanderWorld {
        let [mut lander, leg0, leg1] = super::super::bodies::gymnasium_bodies().1;
        lander.c = Vec2::new(10.0, 12.0) + Vec2::from_angle(angle).rotate(lander.local_center);
        lander.a = angle;
        lander.w = angvel;
        // Legs 0.01 rad past their resting limits, where the motors hold them (rapier's own
        // limits sit a slop further out); set_state places them at the anchors.
        let leg = |leg: BodyState, sign: f64| BodyState {
            a: angle + (LEG_REFERENCE_ANGLE * sign - 0.39 * sign) as f32,
            inv_mass: leg.inv_mass,
            inv_i: leg.inv_i,
            local_center: leg.local_center,
            ..lander
        };
        let terrain = Terrain::from_heights([1.0; CHUNKS + 1]);
        let bodies = [lander, leg(leg0, LEG_SIGNS[0]), leg(leg1, LEG_SIGNS[1])];
        LanderWorld::new(-10.0, &terrain, &bodies)
    }

    /// Rapier quirk 2: setting a multibody root's pose from its rigid body sets the free
    /// joint's rotation but not its angle coordinate, which the next integration starts from:
    ///
    /// ```text
    /// bodies[root].set_position(Isometry::rotation(0.3), true);
    /// multibody.forward_kinematics(&bodies, true);
    /// // root.joint.coords()[2] is still 0; after one step the root's angle is ~0, not 0.3
    /// ```
    #[test]
    fn regression_multibody_root_keeps_its_initial_angle() {
        let mut world = world_with(0.3, 0.0);
        world.step(DVec2::ZERO, 0.0);
        assert!(
            (world.lander_angle() - 0.3).abs() < 1e-4,
            "{}",
            world.lander_angle()
        );
    }

    /// Rapier quirk 3: a multibody's link velocities are copied to its rigid bodies before
    /// the solve, so `RigidBody::linvel` lags one step behind:
    ///
    /// ```text
    /// pipeline.step(...);   // gravity -10, dt 0.02, the multibody starting at rest
    /// bodies[root].linvel() // 0, where the generalized velocity says -0.2
    /// ```
    #[test]
    fn regression_multibody_velocity_includes_this_steps_gravity() {
        let mut world = world_with(0.0, 0.0);
        world.step(DVec2::ZERO, 0.0);
        let vy = world.lander().linvel.y;
        assert!((vy - (-10.0 / FPS)).abs() < 1e-3, "{vy}");
    }
}
