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
use rapier2d::prelude::*;

use super::box2d_island::BodyState;
use super::terrain::{Terrain, CHUNKS};
use super::{FPS, LANDER_POLY, LEG_AWAY, LEG_DOWN, LEG_H, LEG_SPRING_TORQUE, LEG_W, SCALE, W};

/// Box2D's polygon radius.
const SKIN: f32 = 0.01;
/// Box2D's angular slop (2°): how far a limit may be passed before it pushes back.
pub const ANGULAR_SLOP: f64 = 2.0 / 180.0 * std::f64::consts::PI;
/// Rapier's internal solver iterations per step: 4 leave landers rocking on their legs (78%
/// landed instead of Gymnasium's 95%), 32 land like Box2D, 64 change nothing measurable.
const SOLVER_ITERATIONS: usize = 32;
/// Makes rapier's velocity motor rigid, like Box2D's (the softness is 1/(dt·factor)).
const MOTOR_FACTOR: f32 = 1.0e6;
const GROUND_GROUP: Group = Group::GROUP_1;
const LANDER_GROUP: Group = Group::GROUP_2;

/// Leg `k` (0: Gymnasium's `legs[0]`, i = −1) has sign i; its motor speed is +0.3·i and its
/// resting limit is the one that motor drives it into.
pub const LEG_SIGNS: [f64; 2] = [-1.0, 1.0];

pub fn leg_limits(sign: f64) -> [f64; 2] {
    if sign < 0.0 {
        [0.4, 0.9]
    } else {
        [-0.9, -0.4]
    }
}

pub fn lander_vertices() -> Vec<[f64; 2]> {
    LANDER_POLY
        .iter()
        .map(|&(x, y)| [x / SCALE, y / SCALE])
        .collect()
}

pub fn leg_half_extents() -> [f64; 2] {
    [LEG_W / SCALE, LEG_H / SCALE]
}

/// Local anchor of the leg joint on the leg (Box2D's localAnchorB).
pub fn leg_anchor(sign: f64) -> [f64; 2] {
    [sign * LEG_AWAY / SCALE, LEG_DOWN / SCALE]
}

/// The lander's origin and velocity in Box2D's terms (the angle is unwrapped by the env).
#[derive(Clone, Copy, Debug)]
pub struct LanderKinematics {
    pub origin: [f64; 2],
    pub linvel: [f64; 2],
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
    lander_com: [f64; 2],
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32)
}

fn ground_collider(a: [f64; 2], b: [f64; 2], friction: f64) -> ColliderBuilder {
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

fn body_collider(shape: ColliderBuilder, density: f32, friction: f32) -> ColliderBuilder {
    shape
        .density(density)
        .friction(friction.sqrt())
        .friction_combine_rule(CoefficientCombineRule::GeometricMean)
        .restitution(0.0)
        .contact_skin(SKIN)
        .collision_groups(InteractionGroups::new(
            LANDER_GROUP,
            GROUND_GROUP,
            InteractionTestMode::And,
        ))
}

/// Mass properties as Box2D computes them from the fixtures (no skin): used by the reset step.
pub struct MassProperties {
    pub lander_mass: f64,
    pub lander_inertia: f64,
    pub lander_com: [f64; 2],
    pub leg_mass: f64,
    pub leg_inertia: f64,
}

impl MassProperties {
    /// Computed once: every episode's bodies are the same.
    pub fn get() -> &'static Self {
        static MASS: std::sync::OnceLock<MassProperties> = std::sync::OnceLock::new();
        MASS.get_or_init(Self::compute)
    }

    fn compute() -> Self {
        let lander = body_collider(
            ColliderBuilder::convex_hull(&lander_vertices().into_iter().map(v).collect::<Vec<_>>())
                .expect("the lander polygon is convex"),
            5.0,
            0.1,
        )
        .build();
        let [hx, hy] = leg_half_extents();
        let leg = body_collider(ColliderBuilder::cuboid(hx as f32, hy as f32), 1.0, 0.2).build();
        let lp = lander.mass_properties();
        let gp = leg.mass_properties();
        MassProperties {
            lander_mass: lp.mass() as f64,
            lander_inertia: lp.principal_inertia() as f64,
            lander_com: [lp.local_com.x as f64, lp.local_com.y as f64],
            leg_mass: gp.mass() as f64,
            leg_inertia: gp.principal_inertia() as f64,
        }
    }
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
            let a = [terrain.chunk_x(i), terrain.smooth_y[i]];
            let b = [terrain.chunk_x(i + 1), terrain.smooth_y[i + 1]];
            ground_colliders.push(world.insert_collider(ground_collider(a, b, 0.1), Some(ground)));
        }
        ground_colliders
            .push(world.insert_collider(ground_collider([0.0, 0.0], [W, 0.0], 0.2), Some(ground)));

        let mass = MassProperties::get();
        let [lander_state, leg_states @ ..] = bodies;
        let lander = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::new(v(lander_state.c), lander_state.a as f32))
                .can_sleep(false),
        );
        let com = v(mass.lander_com);
        let hull: Vec<Vector> = lander_vertices().into_iter().map(|p| v(p) - com).collect();
        let lander_collider = world.insert_collider(
            body_collider(
                ColliderBuilder::convex_hull(&hull).expect("the lander polygon is convex"),
                5.0,
                0.1,
            ),
            Some(lander),
        );
        let [hx, hy] = leg_half_extents();
        let mut legs = [lander; 2];
        let mut leg_colliders = [lander_collider; 2];
        let mut leg_joints = Vec::with_capacity(2);
        for (k, (state, &sign)) in leg_states.iter().zip(&LEG_SIGNS).enumerate() {
            legs[k] = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::new(v(state.c), state.a as f32))
                    .can_sleep(false),
            );
            leg_colliders[k] = world.insert_collider(
                body_collider(ColliderBuilder::cuboid(hx as f32, hy as f32), 1.0, 0.2),
                Some(legs[k]),
            );
            let [lo, hi] = leg_limits(sign);
            let mut joint: GenericJoint = RevoluteJointBuilder::new()
                .local_anchor2(v(leg_anchor(sign)))
                .motor_velocity(0.3 * sign as f32, MOTOR_FACTOR)
                .motor_max_force(LEG_SPRING_TORQUE as f32)
                .limits([(lo - ANGULAR_SLOP) as f32, (hi + ANGULAR_SLOP) as f32])
                .build()
                .into();
            // Box2D's localAnchorA is the lander origin; its reference angle is the leg's
            // initial angle 0.05·i, which a rotated frame on the lander side encodes.
            joint.set_local_frame1(Pose::new(com * -1.0, (0.05 * sign) as f32));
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
            lander_com: mass.lander_com,
        };
        this.set_state(bodies);
        this
    }

    /// Writes Box2D's post-reset poses and velocities into the multibody.
    pub fn set_state(&mut self, bodies: &[BodyState; 3]) {
        let lander = &bodies[0];
        self.world.bodies[self.lander].set_position(Pose::new(v(lander.c), lander.a as f32), true);
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.leg_joints[0])
            .expect("leg joint exists");
        // Rapier's default angular damping on multibody dofs would slow the spin and the legs.
        mb.damping_mut().fill(0.0);
        let mut vel = vec![0.0f32; mb.ndofs()];
        vel[0] = lander.v[0] as f32;
        vel[1] = lander.v[1] as f32;
        vel[2] = lander.w as f32;
        for (k, handle) in self.leg_joints.iter().enumerate() {
            let leg = &bodies[k + 1];
            let (mb, link_id) = self
                .world
                .multibody_joints
                .get_mut(*handle)
                .expect("leg joint exists");
            let link = mb.link_mut(link_id).expect("leg link exists");
            let angle = leg.a - lander.a - 0.05 * LEG_SIGNS[k];
            let current = link.joint.coords()[2] as f64;
            link.joint.apply_displacement(&[(angle - current) as f32]);
            let dof = link.assembly_id();
            vel[dof] = (leg.w - lander.w) as f32;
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
        root.apply_displacement(&[0.0, 0.0, (lander.a - current) as f32]);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        // The solver starts from the bodies' velocities as well as the multibody's.
        let handles = [self.lander, self.legs[0], self.legs[1]];
        for (h, b) in handles.iter().zip(bodies) {
            let rb = &mut self.world.bodies[*h];
            rb.set_linvel(v(b.v), true);
            rb.set_angvel(b.w as f32, true);
        }
    }

    /// Joint angle of leg `k` in Box2D's convention (leg angle − lander angle − reference).
    pub fn leg_angle(&self, k: usize) -> f64 {
        let (mb, link_id) = self
            .world
            .multibody_joints
            .get(self.leg_joints[k])
            .expect("leg joint exists");
        mb.link(link_id).expect("leg link exists").joint.coords()[2] as f64
    }

    /// Holds leg `k` with its motor (`hold`) or lets the motor drive it at its spring speed.
    pub fn set_leg_motor(&mut self, k: usize, hold: bool) {
        let target = if hold { 0.0 } else { 0.3 * LEG_SIGNS[k] as f32 };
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
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.leg_joints[0])
            .expect("leg joint exists");
        let q = mb.generalized_velocity();
        let lander = &self.world.bodies[self.lander];
        let (v0, w0) = self.lander_velocity();
        let c0 = lander.translation();
        let anchor = c0 + *lander.rotation() * (v(self.lander_com) * -1.0);
        let perp = |w: f32, r: Vector| Vector::new(-w * r.y, w * r.x);
        let mut out = [(v0, w0); 3];
        for (k, &handle) in self.leg_joints.iter().enumerate() {
            let (mb, link_id) = self
                .world
                .multibody_joints
                .get(handle)
                .expect("leg joint exists");
            let dof = mb.link(link_id).expect("leg link exists").assembly_id();
            let w = w0 + q[dof];
            let c = self.world.bodies[self.legs[k]].translation();
            out[k + 1] = (v0 + perp(w0, anchor - c0) + perp(w, c - anchor), w);
        }
        out
    }

    /// The lander's (root's) velocity, the first three generalized velocities.
    fn lander_velocity(&self) -> (Vector, f32) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.leg_joints[0])
            .expect("leg joint exists");
        let q = mb.generalized_velocity();
        (Vector::new(q[0], q[1]), q[2])
    }

    /// The lander's angle, wrapped to (−π, π].
    pub fn lander_angle(&self) -> f64 {
        self.world.bodies[self.lander].rotation().angle() as f64
    }

    pub fn lander(&self) -> LanderKinematics {
        let rb = &self.world.bodies[self.lander];
        let angle = rb.rotation().angle() as f64;
        let c = rb.translation();
        let (s, co) = angle.sin_cos();
        let [lx, ly] = self.lander_com;
        let (linvel, angvel) = self.lander_velocity();
        LanderKinematics {
            origin: [
                c.x as f64 - (co * lx - s * ly),
                c.y as f64 - (s * lx + co * ly),
            ],
            linvel: [linvel.x as f64, linvel.y as f64],
            angvel: angvel as f64,
        }
    }

    /// Lander centre of mass in world coordinates.
    pub fn lander_com_world(&self) -> [f64; 2] {
        let c = self.world.bodies[self.lander].translation();
        [c.x as f64, c.y as f64]
    }

    /// Every body below Box2D's sleep tolerances (0.01 m/s, 2°/s).
    pub fn all_below_sleep_tolerance(&self) -> bool {
        const LIN: f32 = 0.01;
        const ANG: f32 = 2.0 / 180.0 * std::f32::consts::PI;
        self.body_velocities()
            .iter()
            .all(|(v, w)| v.length_squared() <= LIN * LIN && w * w <= ANG * ANG)
    }

    /// Forces and torque on the lander for the coming step (engine impulses arrive as
    /// impulse/dt, which gives Box2D's velocity change in one step).
    pub fn step(&mut self, force: [f64; 2], torque: f64) {
        let rb = &mut self.world.bodies[self.lander];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force(v(force), true);
        rb.add_torque(torque as f32, true);
        self.world.step();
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
    pub fn leg_edge_contacts(&self) -> [Vec<bool>; 2] {
        std::array::from_fn(|k| {
            self.ground_colliders
                .iter()
                .map(|&g| self.touching(self.leg_colliders[k], g))
                .collect()
        })
    }

    /// Whether the lander body itself touches the ground (Gymnasium's game over).
    pub fn lander_touches_ground(&self) -> bool {
        self.ground_colliders
            .iter()
            .any(|&g| self.touching(self.lander_collider, g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lander and legs at rest relative to each other, the lander turned by `angle`.
    fn world_with(angle: f64, angvel: f64) -> LanderWorld {
        let mass = MassProperties::get();
        let (s, c) = angle.sin_cos();
        let lander = BodyState {
            c: [10.0 - s * mass.lander_com[1], 12.0 + c * mass.lander_com[1]],
            a: angle,
            v: [0.0; 2],
            w: angvel,
            inv_mass: 1.0 / mass.lander_mass,
            inv_i: 1.0 / mass.lander_inertia,
            local_center: mass.lander_com,
        };
        // Legs inside their limits (joint angles ±0.5); set_state places them at the anchors.
        let leg = |sign: f64| BodyState {
            a: angle + 0.05 * sign - 0.5 * sign,
            inv_mass: 1.0 / mass.leg_mass,
            inv_i: 1.0 / mass.leg_inertia,
            local_center: [0.0; 2],
            ..lander
        };
        let terrain = Terrain::from_heights([1.0; CHUNKS + 1]);
        let bodies = [lander, leg(LEG_SIGNS[0]), leg(LEG_SIGNS[1])];
        let mut world = LanderWorld::new(-10.0, &terrain, &bodies);
        for k in 0..2 {
            world.set_leg_motor(k, true);
        }
        world
    }

    #[test]
    fn regression_multibody_root_keeps_its_initial_angle() {
        // Taking the root pose from the body once reset the free joint's angle coordinate to 0.
        let mut world = world_with(0.3, 0.0);
        world.step([0.0; 2], 0.0);
        assert!(
            (world.lander_angle() - 0.3).abs() < 1e-4,
            "{}",
            world.lander_angle()
        );
    }

    #[test]
    fn regression_multibody_velocity_includes_this_steps_gravity() {
        // A multibody's body velocities are written before the solve; reading them gave the
        // previous step's velocity (here 0 instead of g·dt).
        let mut world = world_with(0.0, 0.0);
        world.step([0.0; 2], 0.0);
        let vy = world.lander().linvel[1];
        assert!((vy - (-10.0 / FPS)).abs() < 1e-3, "{vy}");
    }
}
