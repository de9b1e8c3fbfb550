//! The velocity iterations of many landers' islands at once, one lander to a SIMD lane.
//!
//! Gymnasium steps its world with 180 velocity iterations, and they are most of a step's
//! time: two revolute joints, solved one after the other, 180 times. Landers of one sim
//! process are independent, so their iterations run side by side, eight to an `f32x8`.
//! Every lane computes the scalar solver's formulas ([`super::island`]) in the same order,
//! and IEEE arithmetic is the same in a lane as in a scalar register, so each lander's
//! results are the scalar solver's to the bit. Branches become selects: a lane computes
//! both sides and keeps the one its own state takes. Contacts (a landing, a crash) are
//! solved per lane in scalar between the joint solves, where Box2D solves them.
use wide::f32x8;

use super::contact::{Contact, ContactSolver};
use super::island::{cross3, dot3, Island, JointSolver, LimitState};
use super::world::World;
use super::VELOCITY_ITERATIONS;

const LANES: usize = 8;
type F = f32x8;

/// Solves the velocity iterations of every world's begun step (between
/// [`World::begin_step`] and [`World::finish_step`]), `LANES` worlds at a time; a world
/// left alone in its chunk is solved in scalar.
pub fn solve_velocity(worlds: &mut [&mut World]) {
    for chunk in worlds.chunks_mut(LANES) {
        let mut parts: Vec<_> = chunk.iter_mut().map(|w| w.velocity_parts()).collect();
        let same_joints = parts.iter().all(|(island, ..)| {
            island.solvers.len() == parts[0].0.solvers.len()
                && island
                    .solvers
                    .iter()
                    .zip(&parts[0].0.solvers)
                    .all(|(a, b)| a.joint.leg == b.joint.leg)
        });
        if parts.len() == 1 || !same_joints {
            for (island, solver, contacts, dt) in parts {
                island.solve_velocity(solver, contacts, dt);
            }
            continue;
        }
        Lanes::gather(&parts).solve(&mut parts);
    }
}

type Parts<'a> = (&'a mut Island, &'a mut ContactSolver, &'a [Contact], f32);

/// One value per lane; lanes past the last world repeat its values, and are dropped.
fn lanes(parts: &[Parts], value: impl Fn(&Island) -> f32) -> F {
    F::new(std::array::from_fn(|l| {
        value(parts[l.min(parts.len() - 1)].0)
    }))
}

fn mask(parts: &[Parts], test: impl Fn(&Island) -> bool) -> F {
    lanes(parts, |i| if test(i) { 1.0 } else { 0.0 }).simd_eq(F::splat(1.0))
}

/// `x.clamp(lo, hi)` as Rust's `f32::clamp` computes it.
fn clamp(x: F, lo: F, hi: F) -> F {
    let x = x.simd_lt(lo).select(lo, x);
    x.simd_gt(hi).select(hi, x)
}

#[derive(Clone, Copy)]
struct Velocity {
    vx: F,
    vy: F,
    w: F,
}

/// A joint's [`JointSolver`] data, lane by lane.
struct JointLanes {
    /// The leg's body index (the same in every lane).
    leg: usize,
    m_a: F,
    m_b: F,
    i_a: F,
    i_b: F,
    /// The motor is solved (the limits are not equal).
    motor: F,
    limit: F,
    at_lower: F,
    at_upper: F,
    motor_speed: F,
    max_impulse: F,
    motor_mass: F,
    r_a: [F; 2],
    r_b: [F; 2],
    k: [[F; 3]; 3],
    ey_cross_ez: [F; 3],
    inv_det33: F,
    inv_det22: F,
    impulse: [F; 3],
    motor_impulse: F,
}

struct Lanes {
    bodies: [Velocity; 3],
    joints: Vec<JointLanes>,
    /// Lanes whose island has touching contacts.
    with_contacts: Vec<usize>,
}

impl Lanes {
    fn gather(parts: &[Parts]) -> Self {
        let bodies = std::array::from_fn(|b| Velocity {
            vx: lanes(parts, |i| i.bodies[b].v.x),
            vy: lanes(parts, |i| i.bodies[b].v.y),
            w: lanes(parts, |i| i.bodies[b].w),
        });
        let joints = (0..parts[0].0.solvers.len())
            .map(|j| {
                let s = |f: fn(&JointSolver) -> f32| lanes(parts, move |i| f(&i.solvers[j]));
                let state =
                    |f: fn(LimitState) -> bool| mask(parts, move |i| f(i.solvers[j].limit_state));
                let leg = parts[0].0.solvers[j].joint.leg;
                JointLanes {
                    leg,
                    m_a: lanes(parts, |i| i.bodies[0].inv_mass),
                    m_b: lanes(parts, |i| i.bodies[leg].inv_mass),
                    i_a: lanes(parts, |i| i.bodies[0].inv_i),
                    i_b: lanes(parts, |i| i.bodies[leg].inv_i),
                    motor: state(|l| l != LimitState::Equal),
                    limit: state(|l| l != LimitState::Inactive),
                    at_lower: state(|l| l == LimitState::AtLower),
                    at_upper: state(|l| l == LimitState::AtUpper),
                    motor_speed: s(|s| s.joint.motor_speed),
                    max_impulse: F::new(std::array::from_fn(|l| {
                        let (island, .., dt) = &parts[l.min(parts.len() - 1)];
                        dt * island.solvers[j].joint.max_motor_torque
                    })),
                    motor_mass: s(|s| s.motor_mass),
                    r_a: [s(|s| s.r_a.x), s(|s| s.r_a.y)],
                    r_b: [s(|s| s.r_b.x), s(|s| s.r_b.y)],
                    k: std::array::from_fn(|r| {
                        std::array::from_fn(|c| lanes(parts, |i| i.solvers[j].mass.k[r][c]))
                    }),
                    ey_cross_ez: std::array::from_fn(|c| {
                        lanes(parts, |i| i.solvers[j].mass.ey_cross_ez[c])
                    }),
                    inv_det33: s(|s| s.mass.inv_det33),
                    inv_det22: s(|s| s.mass.inv_det22),
                    impulse: std::array::from_fn(|c| lanes(parts, |i| i.solvers[j].impulse[c])),
                    motor_impulse: s(|s| s.motor_impulse),
                }
            })
            .collect();
        Lanes {
            bodies,
            joints,
            with_contacts: (0..parts.len())
                .filter(|&l| !parts[l].1.is_empty())
                .collect(),
        }
    }

    fn solve(mut self, parts: &mut [Parts]) {
        for _ in 0..VELOCITY_ITERATIONS {
            for j in &mut self.joints {
                let [lander, rest @ ..] = &mut self.bodies;
                j.solve(lander, &mut rest[j.leg - 1]);
            }
            if !self.with_contacts.is_empty() {
                self.solve_contacts(parts);
            }
        }
        self.scatter(parts);
    }

    /// Each lane with contacts solves them in scalar, on its lane's velocities.
    fn solve_contacts(&mut self, parts: &mut [Parts]) {
        let mut arrays = self.bodies.map(|b| [b.vx, b.vy, b.w].map(F::to_array));
        for &l in &self.with_contacts {
            let (island, solver, contacts, _) = &mut parts[l];
            for (body, a) in island.bodies.iter_mut().zip(&arrays) {
                (body.v.x, body.v.y, body.w) = (a[0][l], a[1][l], a[2][l]);
            }
            solver.solve_velocity(contacts, &mut island.bodies);
            for (body, a) in island.bodies.iter().zip(&mut arrays) {
                (a[0][l], a[1][l], a[2][l]) = (body.v.x, body.v.y, body.w);
            }
        }
        for (b, a) in self.bodies.iter_mut().zip(arrays) {
            (b.vx, b.vy, b.w) = (F::new(a[0]), F::new(a[1]), F::new(a[2]));
        }
    }

    /// Back into each world: the velocities and the joints' accumulated impulses.
    fn scatter(&self, parts: &mut [Parts]) {
        let bodies = self.bodies.map(|b| [b.vx, b.vy, b.w].map(F::to_array));
        let joints: Vec<([[f32; LANES]; 3], [f32; LANES])> = self
            .joints
            .iter()
            .map(|j| (j.impulse.map(F::to_array), j.motor_impulse.to_array()))
            .collect();
        for (l, (island, ..)) in parts.iter_mut().enumerate() {
            for (body, a) in island.bodies.iter_mut().zip(&bodies) {
                (body.v.x, body.v.y, body.w) = (a[0][l], a[1][l], a[2][l]);
            }
            for (s, (impulse, motor)) in island.solvers.iter_mut().zip(&joints) {
                s.impulse = impulse.map(|a| a[l]);
                s.motor_impulse = motor[l];
            }
        }
    }
}

impl JointLanes {
    /// `b2RevoluteJoint::SolveVelocityConstraints`, as [`JointSolver`] solves it.
    fn solve(&mut self, a: &mut Velocity, b: &mut Velocity) {
        let cdot = b.w - a.w - self.motor_speed;
        let impulse = -self.motor_mass * cdot;
        let old = self.motor_impulse;
        let motor_impulse = clamp(old + impulse, -self.max_impulse, self.max_impulse);
        let impulse = motor_impulse - old;
        self.motor_impulse = self.motor.select(motor_impulse, old);
        a.w = self.motor.select(a.w - self.i_a * impulse, a.w);
        b.w = self.motor.select(b.w + self.i_b * impulse, b.w);

        let (r_a, r_b) = (self.r_a, self.r_b);
        // ω × r, as `w * r.perp()`.
        let vel_b = [b.w * -r_b[1], b.w * r_b[0]];
        let vel_a = [a.w * -r_a[1], a.w * r_a[0]];
        let cdot1 = [
            b.vx + vel_b[0] - a.vx - vel_a[0],
            b.vy + vel_b[1] - a.vy - vel_a[1],
        ];
        let k = &self.k;
        let acc = self.impulse;

        // The limit is active: the 3×3 solve, or the 2×2 one with the limit's impulse
        // released when it would pull.
        let cdot2 = b.w - a.w;
        let full = self.solve33([cdot1[0], cdot1[1], cdot2]).map(|x| -x);
        let new_z = acc[2] + full[2];
        let release =
            (self.at_lower & new_z.simd_lt(F::ZERO)) | (self.at_upper & new_z.simd_gt(F::ZERO));
        let reduced = self.solve22([-cdot1[0] + acc[2] * k[0][2], -cdot1[1] + acc[2] * k[1][2]]);
        let released = [reduced[0], reduced[1], -acc[2]];
        let limit_imp: [F; 3] = std::array::from_fn(|c| release.select(released[c], full[c]));
        let limit_acc = [
            release.select(acc[0] + reduced[0], acc[0] + full[0]),
            release.select(acc[1] + reduced[1], acc[1] + full[1]),
            release.select(F::ZERO, acc[2] + full[2]),
        ];
        // The limit is inactive: the point constraint alone.
        let point = self.solve22([-cdot1[0], -cdot1[1]]);
        let point_acc = [acc[0] + point[0], acc[1] + point[1], acc[2]];

        let limit = self.limit;
        self.impulse = std::array::from_fn(|c| limit.select(limit_acc[c], point_acc[c]));
        let (px, py) = (
            limit.select(limit_imp[0], point[0]),
            limit.select(limit_imp[1], point[1]),
        );
        let pz = limit.select(limit_imp[2], F::ZERO);
        a.vx -= self.m_a * px;
        a.vy -= self.m_a * py;
        a.w -= self.i_a * ((r_a[0] * py - r_a[1] * px) + pz);
        b.vx += self.m_b * px;
        b.vy += self.m_b * py;
        b.w += self.i_b * ((r_b[0] * py - r_b[1] * px) + pz);
    }

    /// `EffectiveMass::solve33`.
    fn solve33(&self, b: [F; 3]) -> [F; 3] {
        let k = &self.k;
        let col = |j: usize| [k[0][j], k[1][j], k[2][j]];
        let (ex, ey, ez) = (col(0), col(1), col(2));
        let det = self.inv_det33;
        [
            det * dot3(b, self.ey_cross_ez),
            det * dot3(ex, cross3(b, ez)),
            det * dot3(ex, cross3(ey, b)),
        ]
    }

    /// `EffectiveMass::solve22`.
    fn solve22(&self, b: [F; 2]) -> [F; 2] {
        let k = &self.k;
        [
            self.inv_det22 * (k[1][1] * b[0] - k[0][1] * b[1]),
            self.inv_det22 * (k[0][0] * b[1] - k[1][0] * b[0]),
        ]
    }
}
