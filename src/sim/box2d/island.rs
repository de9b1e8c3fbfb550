//! Box2D 2.3's island solve (`b2Island::Solve`) for the lander and its legs: three bodies,
//! two revolute joints with motor and limits, and the touching contacts with the ground.
//!
//! The box2d profile solves every step here. The rapier profile solves only the reset step
//! and the first [`SETTLING_STEPS`] agent steps here, then writes the result into rapier:
//! Gymnasium creates the legs with their joint anchors 0.6 m apart and the joint angles
//! outside their limits, and Box2D's reset step snaps them into place with 180 velocity and
//! up to 60 position iterations (position corrections move bodies without adding velocity).
//! Rapier corrects joint errors with bias velocities instead, which leaves the legs and the
//! lander's spin visibly different for the whole flight. The snap's impulses are then
//! warm-started into the next steps, where Box2D's motor has not converged yet (the legs turn
//! at ±0.296 rad/s instead of ±0.3 in the first agent step) and rapier's exact multibody
//! motor would differ.

use std::ops::{Add, Mul, Sub};

use glam::Vec2;

use super::body::{rot, BodyState};
use super::contact::{self, Contact, ContactSolver};
use super::{
    below_sleep_tolerance, ANGULAR_SLOP, LINEAR_SLOP, MAX_ANGULAR_CORRECTION, POSITION_ITERATIONS,
    VELOCITY_ITERATIONS,
};

/// Agent steps solved here after the reset step; by then Box2D's legs turn within 2e-4 rad/s
/// of their motor speed.
pub const SETTLING_STEPS: u32 = 2;

/// A revolute joint from the lander (body A) to one leg (body B), with motor and limits.
#[derive(Clone, Copy, Debug)]
pub struct RevoluteJoint {
    pub leg: usize,
    pub local_anchor_a: Vec2,
    pub local_anchor_b: Vec2,
    pub reference_angle: f32,
    pub lower: f32,
    pub upper: f32,
    pub motor_speed: f32,
    pub max_motor_torque: f32,
}

impl RevoluteJoint {
    /// The anchors relative to each body's centre of mass, in world axes.
    fn arms(&self, a: &BodyState, b: &BodyState) -> (Vec2, Vec2) {
        let arm = |body: &BodyState, anchor: Vec2| rot(body.a, anchor - body.local_center);
        (arm(a, self.local_anchor_a), arm(b, self.local_anchor_b))
    }
}

#[derive(Clone, Copy, PartialEq)]
pub(super) enum LimitState {
    Inactive,
    AtLower,
    AtUpper,
    Equal,
}

/// Per-joint solver data (b2RevoluteJoint's members set in InitVelocityConstraints).
pub(super) struct JointSolver {
    pub(super) joint: RevoluteJoint,
    pub(super) r_a: Vec2,
    pub(super) r_b: Vec2,
    pub(super) mass: EffectiveMass,
    pub(super) motor_mass: f32,
    pub(super) impulse: [f32; 3],
    pub(super) motor_impulse: f32,
    pub(super) limit_state: LimitState,
}

/// `b2Cross` of 3-vectors, in f32 or in SIMD lanes ([`super::lanes`]).
pub(super) fn cross3<T: Copy + Mul<Output = T> + Sub<Output = T>>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `b2Dot` of 3-vectors, in f32 or in SIMD lanes.
pub(super) fn dot3<T: Copy + Mul<Output = T> + Add<Output = T>>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// 1/x, or 0 for a singular matrix's determinant (as b2Mat33's solves do).
fn inverse_or_zero(det: f32) -> f32 {
    if det != 0.0 {
        1.0 / det
    } else {
        det
    }
}

/// `b2Mat33::Solve33` and `Solve22` of the joint's effective mass, with what depends on the
/// matrix alone computed once a step rather than in each of the 180 iterations (the same
/// operations, so the same results).
pub(super) struct EffectiveMass {
    pub(super) k: [[f32; 3]; 3],
    pub(super) ey_cross_ez: [f32; 3],
    pub(super) inv_det33: f32,
    pub(super) inv_det22: f32,
}

impl EffectiveMass {
    fn new(k: [[f32; 3]; 3]) -> Self {
        let ey_cross_ez = cross3(Self::col(&k, 1), Self::col(&k, 2));
        EffectiveMass {
            inv_det33: inverse_or_zero(dot3(Self::col(&k, 0), ey_cross_ez)),
            inv_det22: inverse_or_zero(k[0][0] * k[1][1] - k[0][1] * k[1][0]),
            ey_cross_ez,
            k,
        }
    }

    /// Columns ex, ey, ez of b2Mat33.
    fn col(k: &[[f32; 3]; 3], j: usize) -> [f32; 3] {
        [k[0][j], k[1][j], k[2][j]]
    }

    fn solve33(&self, b: [f32; 3]) -> [f32; 3] {
        let (ex, ey, ez) = (
            Self::col(&self.k, 0),
            Self::col(&self.k, 1),
            Self::col(&self.k, 2),
        );
        let det = self.inv_det33;
        [
            det * dot3(b, self.ey_cross_ez),
            det * dot3(ex, cross3(b, ez)),
            det * dot3(ex, cross3(ey, b)),
        ]
    }

    fn solve22(&self, b: Vec2) -> Vec2 {
        let k = &self.k;
        solve22_with(self.inv_det22, k[0][0], k[0][1], k[1][0], k[1][1], b)
    }
}

fn solve22_with(inv_det: f32, a11: f32, a12: f32, a21: f32, a22: f32, b: Vec2) -> Vec2 {
    Vec2::new(
        inv_det * (a22 * b.x - a12 * b.y),
        inv_det * (a11 * b.y - a21 * b.x),
    )
}

fn solve22(a11: f32, a12: f32, a21: f32, a22: f32, b: Vec2) -> Vec2 {
    solve22_with(
        inverse_or_zero(a11 * a22 - a12 * a21),
        a11,
        a12,
        a21,
        a22,
        b,
    )
}

impl JointSolver {
    fn new(joint: RevoluteJoint) -> Self {
        JointSolver {
            joint,
            r_a: Vec2::ZERO,
            r_b: Vec2::ZERO,
            mass: EffectiveMass::new([[0.0; 3]; 3]),
            motor_mass: 0.0,
            impulse: [0.0; 3],
            motor_impulse: 0.0,
            limit_state: LimitState::Inactive,
        }
    }

    /// b2RevoluteJoint::InitVelocityConstraints, warm-starting with last step's impulses.
    fn prepare(&mut self, a: &mut BodyState, b: &mut BodyState, warm_start: bool) {
        let joint = self.joint;
        let (r_a, r_b) = joint.arms(a, b);
        let (m_a, m_b, i_a, i_b) = (a.inv_mass, b.inv_mass, a.inv_i, b.inv_i);
        let mut k = [[0.0; 3]; 3];
        k[0][0] = m_a + m_b + r_a.y * r_a.y * i_a + r_b.y * r_b.y * i_b;
        k[0][1] = -r_a.y * r_a.x * i_a - r_b.y * r_b.x * i_b;
        k[0][2] = -r_a.y * i_a - r_b.y * i_b;
        k[1][0] = k[0][1];
        k[1][1] = m_a + m_b + r_a.x * r_a.x * i_a + r_b.x * r_b.x * i_b;
        k[1][2] = r_a.x * i_a + r_b.x * i_b;
        k[2][0] = k[0][2];
        k[2][1] = k[1][2];
        k[2][2] = i_a + i_b;
        self.r_a = r_a;
        self.r_b = r_b;
        self.mass = EffectiveMass::new(k);
        self.motor_mass = if i_a + i_b > 0.0 {
            1.0 / (i_a + i_b)
        } else {
            0.0
        };
        let angle = b.a - a.a - joint.reference_angle;
        let state = if (joint.upper - joint.lower).abs() < 2.0 * ANGULAR_SLOP {
            LimitState::Equal
        } else if angle <= joint.lower {
            LimitState::AtLower
        } else if angle >= joint.upper {
            LimitState::AtUpper
        } else {
            LimitState::Inactive
        };
        if state != self.limit_state || state == LimitState::Inactive {
            self.impulse[2] = 0.0;
        }
        self.limit_state = state;
        if warm_start {
            let p = Vec2::new(self.impulse[0], self.impulse[1]);
            let (motor, z) = (self.motor_impulse, self.impulse[2]);
            a.v -= m_a * p;
            a.w -= i_a * (r_a.perp_dot(p) + motor + z);
            b.v += m_b * p;
            b.w += i_b * (r_b.perp_dot(p) + motor + z);
        } else {
            self.impulse = [0.0; 3];
            self.motor_impulse = 0.0;
        }
    }

    fn solve_velocity(&mut self, a: &mut BodyState, b: &mut BodyState, dt: f32) {
        let (m_a, m_b, i_a, i_b) = (a.inv_mass, b.inv_mass, a.inv_i, b.inv_i);
        if self.limit_state != LimitState::Equal {
            let cdot = b.w - a.w - self.joint.motor_speed;
            let mut impulse = -self.motor_mass * cdot;
            let old = self.motor_impulse;
            let max = dt * self.joint.max_motor_torque;
            self.motor_impulse = (old + impulse).clamp(-max, max);
            impulse = self.motor_impulse - old;
            a.w -= i_a * impulse;
            b.w += i_b * impulse;
        }
        // ω × r: the anchors' velocities from each body's spin.
        let vel_b = b.w * self.r_b.perp();
        let vel_a = a.w * self.r_a.perp();
        let cdot1 = b.v + vel_b - a.v - vel_a;
        let mass = &self.mass;
        let k = &mass.k;
        let (p, pz) = if self.limit_state != LimitState::Inactive {
            let cdot2 = b.w - a.w;
            let mut imp = mass.solve33([cdot1.x, cdot1.y, cdot2]).map(|x| -x);
            let new_z = self.impulse[2] + imp[2];
            let clamp = match self.limit_state {
                LimitState::AtLower => new_z < 0.0,
                LimitState::AtUpper => new_z > 0.0,
                _ => false,
            };
            if clamp {
                let rhs = Vec2::new(
                    -cdot1.x + self.impulse[2] * k[0][2],
                    -cdot1.y + self.impulse[2] * k[1][2],
                );
                let reduced = mass.solve22(rhs);
                imp = [reduced.x, reduced.y, -self.impulse[2]];
                self.impulse[0] += reduced.x;
                self.impulse[1] += reduced.y;
                self.impulse[2] = 0.0;
            } else {
                for (acc, d) in self.impulse.iter_mut().zip(imp) {
                    *acc += d;
                }
            }
            (Vec2::new(imp[0], imp[1]), imp[2])
        } else {
            let imp = mass.solve22(-cdot1);
            self.impulse[0] += imp.x;
            self.impulse[1] += imp.y;
            (imp, 0.0)
        };
        a.v -= m_a * p;
        a.w -= i_a * (self.r_a.perp_dot(p) + pz);
        b.v += m_b * p;
        b.w += i_b * (self.r_b.perp_dot(p) + pz);
    }

    /// One position iteration; true when this joint is within Box2D's slop.
    fn solve_position(&self, a: &mut BodyState, b: &mut BodyState) -> bool {
        let j = &self.joint;
        let mut angular_error = 0.0;
        if self.limit_state != LimitState::Inactive {
            let angle = b.a - a.a - j.reference_angle;
            let limit_impulse = match self.limit_state {
                LimitState::Equal => {
                    let c =
                        (angle - j.lower).clamp(-MAX_ANGULAR_CORRECTION, MAX_ANGULAR_CORRECTION);
                    angular_error = c.abs();
                    -self.motor_mass * c
                }
                LimitState::AtLower => {
                    let c = angle - j.lower;
                    angular_error = -c;
                    -self.motor_mass * (c + ANGULAR_SLOP).clamp(-MAX_ANGULAR_CORRECTION, 0.0)
                }
                LimitState::AtUpper => {
                    let c = angle - j.upper;
                    angular_error = c;
                    -self.motor_mass * (c - ANGULAR_SLOP).clamp(0.0, MAX_ANGULAR_CORRECTION)
                }
                LimitState::Inactive => 0.0,
            };
            a.a -= a.inv_i * limit_impulse;
            b.a += b.inv_i * limit_impulse;
        }
        let (r_a, r_b) = j.arms(a, b);
        let c = b.c + r_b - a.c - r_a;
        let position_error = c.length();
        let (m_a, m_b, i_a, i_b) = (a.inv_mass, b.inv_mass, a.inv_i, b.inv_i);
        let k11 = m_a + m_b + i_a * r_a.y * r_a.y + i_b * r_b.y * r_b.y;
        let k12 = -i_a * r_a.x * r_a.y - i_b * r_b.x * r_b.y;
        let k22 = m_a + m_b + i_a * r_a.x * r_a.x + i_b * r_b.x * r_b.x;
        let imp = -solve22(k11, k12, k12, k22, c);
        a.c -= m_a * imp;
        a.a -= i_a * r_a.perp_dot(imp);
        b.c += m_b * imp;
        b.a += i_b * r_b.perp_dot(imp);
        position_error <= LINEAR_SLOP && angular_error <= ANGULAR_SLOP
    }
}

/// The lander and its legs as one Box2D island: bodies `[lander, legs[0], legs[1]]`.
pub struct Island {
    pub bodies: [BodyState; 3],
    pub(super) solvers: Vec<JointSolver>,
    /// Box2D's dtRatio is 0 in a new world's first step: nothing to warm-start from.
    stepped: bool,
}

impl Island {
    /// Every body below Box2D's sleep tolerances.
    pub fn below_sleep_tolerance(&self) -> bool {
        self.bodies
            .iter()
            .all(|b| below_sleep_tolerance(b.v.length_squared(), b.w))
    }

    /// `joints` in island order (Gymnasium's world lists the joint of the leg created last
    /// first).
    pub fn new(bodies: [BodyState; 3], joints: &[RevoluteJoint]) -> Self {
        Island {
            bodies,
            solvers: joints.iter().map(|j| JointSolver::new(*j)).collect(),
            stepped: false,
        }
    }

    /// The start of `b2Island::Solve`: the forces integrated, the joints and the touching
    /// `contacts` (in island order) set up and warm-started. The velocity iterations come
    /// next ([`Island::solve_velocity`], or many islands at once in [`super::lanes`]), then
    /// [`Island::finish`].
    pub fn begin(&mut self, gravity: Vec2, dt: f32, contacts: &[Contact]) -> ContactSolver {
        let bodies = &mut self.bodies;
        for b in bodies.iter_mut() {
            b.v += dt * (gravity + b.inv_mass * b.force);
            b.w += dt * b.inv_i * b.torque;
            (b.force, b.torque) = (Vec2::ZERO, 0.0);
        }
        let contact_solver = ContactSolver::new(contacts, bodies, self.stepped);
        for s in &mut self.solvers {
            let [lander, rest @ ..] = bodies;
            s.prepare(lander, &mut rest[s.joint.leg - 1], self.stepped);
        }
        self.stepped = true;
        contact_solver
    }

    /// Gymnasium's velocity iterations: the joints, then the contacts, each time.
    pub fn solve_velocity(
        &mut self,
        contact_solver: &mut ContactSolver,
        contacts: &[Contact],
        dt: f32,
    ) {
        for _ in 0..VELOCITY_ITERATIONS {
            for s in &mut self.solvers {
                let [lander, rest @ ..] = &mut self.bodies;
                s.solve_velocity(lander, &mut rest[s.joint.leg - 1], dt);
            }
            contact_solver.solve_velocity(contacts, &mut self.bodies);
        }
    }

    /// The end of `b2Island::Solve`: the contacts' impulses kept for the next step, the
    /// positions integrated and corrected. Returns whether the position iterations
    /// converged, which Box2D requires before an island may sleep.
    pub fn finish(
        &mut self,
        dt: f32,
        contact_solver: &ContactSolver,
        contacts: &mut [Contact],
    ) -> bool {
        let bodies = &mut self.bodies;
        contact_solver.store_impulses(contacts);
        for b in bodies.iter_mut() {
            b.integrate(dt);
        }
        for _ in 0..POSITION_ITERATIONS {
            let mut ok = contact::solve_positions(contacts, bodies, contact::DISCRETE);
            for s in &self.solvers {
                let [lander, rest @ ..] = bodies;
                ok &= s.solve_position(lander, &mut rest[s.joint.leg - 1]);
            }
            if ok {
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::box2d::collide::Polygon;

    /// `ResetMassData` and `ApplyLinearImpulse`: a unit box whose centre is 1 m along the
    /// body's x axis, the body turned 90°, has its centre of mass 1 m above its origin and
    /// its inertia about that centre; an impulse through the centre only pushes, one off it
    /// also turns.
    #[test]
    fn a_body_keeps_its_mass_about_its_centre_and_takes_impulses_there() {
        let square = Polygon::new(&[
            Vec2::new(0.5, -0.5),
            Vec2::new(1.5, -0.5),
            Vec2::new(1.5, 0.5),
            Vec2::new(0.5, 0.5),
        ]);
        let mut b = BodyState::new(
            Vec2::new(5.0, 5.0),
            std::f32::consts::FRAC_PI_2,
            &square.mass(2.0),
        );
        assert!((b.c - Vec2::new(5.0, 6.0)).length() < 1e-6, "{}", b.c);
        assert!((b.origin() - Vec2::new(5.0, 5.0)).length() < 1e-6);
        assert!((b.inv_mass - 0.5).abs() < 1e-6);
        assert!((b.inv_i - 3.0).abs() < 1e-4, "{}", b.inv_i);
        b.apply_linear_impulse(Vec2::new(0.0, 1.0), b.c);
        assert_eq!((b.v, b.w), (Vec2::new(0.0, 0.5), 0.0));
        b.apply_linear_impulse(Vec2::new(0.0, 1.0), b.c + Vec2::X);
        assert!((b.w - 3.0).abs() < 1e-4, "{}", b.w);
    }
}
