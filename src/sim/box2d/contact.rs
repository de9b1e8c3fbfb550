//! `b2ContactSolver` for contacts between the static ground (body A, at the origin) and one
//! body of the island (body B): friction, the two-point block solver, warm starting and
//! Baumgarte position correction. Restitution is 0 on every fixture of the lander, so the
//! restitution bias is always 0 and left out.
use glam::Vec2;

use super::body::BodyState;
use super::collide::{Manifold, ManifoldKind};
use super::{LINEAR_SLOP, POLYGON_RADIUS};

/// How hard a position iteration pushes, and when it is done: the discrete step's
/// (b2_baumgarte, three slops) or a time of impact's (b2_toiBaumgarte, one and a half).
#[derive(Clone, Copy)]
pub struct PositionCorrection {
    pub baumgarte: f32,
    pub tolerance: f32,
}

pub const DISCRETE: PositionCorrection = PositionCorrection {
    baumgarte: 0.2,
    tolerance: 3.0 * LINEAR_SLOP,
};

pub const TIME_OF_IMPACT: PositionCorrection = PositionCorrection {
    baumgarte: 0.75,
    tolerance: 1.5 * LINEAR_SLOP,
};
/// b2_maxLinearCorrection.
const MAX_LINEAR_CORRECTION: f32 = 0.2;
/// The block solver gives up on two points this badly conditioned and keeps one.
const MAX_CONDITION_NUMBER: f32 = 1000.0;

/// A touching contact as the island solves it.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The island body the polygon belongs to.
    pub body: usize,
    pub friction: f32,
    pub manifold: Manifold,
}

#[derive(Clone, Copy, Default)]
struct VelocityPoint {
    r_b: Vec2,
    normal_impulse: f32,
    tangent_impulse: f32,
    normal_mass: f32,
    tangent_mass: f32,
}

struct Constraint {
    normal: Vec2,
    points: [VelocityPoint; 2],
    /// Points the velocity solve uses (one, when the block would be ill-conditioned).
    count: usize,
    k: [[f32; 2]; 2],
    inverse_k: [[f32; 2]; 2],
}

fn mul22(m: &[[f32; 2]; 2], v: Vec2) -> Vec2 {
    Vec2::new(m[0][0] * v.x + m[0][1] * v.y, m[1][0] * v.x + m[1][1] * v.y)
}

fn inverse22(m: &[[f32; 2]; 2]) -> [[f32; 2]; 2] {
    let (a, b, c, d) = (m[0][0], m[0][1], m[1][0], m[1][1]);
    let mut det = a * d - b * c;
    if det != 0.0 {
        det = 1.0 / det;
    }
    [[det * d, -det * b], [-det * c, det * a]]
}

/// `b2Cross(w, r)`: the velocity of arm `r` spinning at `w`.
fn spin(w: f32, r: Vec2) -> Vec2 {
    w * r.perp()
}

pub struct ContactSolver {
    constraints: Vec<Constraint>,
}

impl ContactSolver {
    /// `InitializeVelocityConstraints`, with each point's impulse from last step, then
    /// `WarmStart` when `warm_start`.
    pub fn new(contacts: &[Contact], bodies: &mut [BodyState], warm_start: bool) -> Self {
        let mut constraints = Vec::with_capacity(contacts.len());
        for contact in contacts {
            let body = &bodies[contact.body];
            let (m_b, i_b) = (body.inv_mass, body.inv_i);
            let (normal, world) = contact
                .manifold
                .world_points(&body.transform(), POLYGON_RADIUS);
            let tangent = Vec2::new(normal.y, -normal.x);
            let mut points = [VelocityPoint::default(); 2];
            for (vp, (mp, w)) in points
                .iter_mut()
                .zip(contact.manifold.points().iter().zip(world))
            {
                let r_b = w - body.c;
                let rn = r_b.perp_dot(normal);
                let rt = r_b.perp_dot(tangent);
                let k_normal = m_b + i_b * rn * rn;
                let k_tangent = m_b + i_b * rt * rt;
                *vp = VelocityPoint {
                    r_b,
                    normal_impulse: if warm_start { mp.normal_impulse } else { 0.0 },
                    tangent_impulse: if warm_start { mp.tangent_impulse } else { 0.0 },
                    normal_mass: if k_normal > 0.0 { 1.0 / k_normal } else { 0.0 },
                    tangent_mass: if k_tangent > 0.0 {
                        1.0 / k_tangent
                    } else {
                        0.0
                    },
                };
            }
            let mut c = Constraint {
                normal,
                points,
                count: contact.manifold.point_count,
                k: [[0.0; 2]; 2],
                inverse_k: [[0.0; 2]; 2],
            };
            if c.count == 2 {
                let rn1 = c.points[0].r_b.perp_dot(normal);
                let rn2 = c.points[1].r_b.perp_dot(normal);
                let k11 = m_b + i_b * rn1 * rn1;
                let k22 = m_b + i_b * rn2 * rn2;
                let k12 = m_b + i_b * rn1 * rn2;
                if k11 * k11 < MAX_CONDITION_NUMBER * (k11 * k22 - k12 * k12) {
                    c.k = [[k11, k12], [k12, k22]];
                    c.inverse_k = inverse22(&c.k);
                } else {
                    c.count = 1;
                }
            }
            constraints.push(c);
        }
        if warm_start {
            for (c, contact) in constraints.iter().zip(contacts) {
                let b = &mut bodies[contact.body];
                let tangent = Vec2::new(c.normal.y, -c.normal.x);
                for vp in &c.points[..c.count] {
                    let p = vp.normal_impulse * c.normal + vp.tangent_impulse * tangent;
                    b.w += b.inv_i * vp.r_b.perp_dot(p);
                    b.v += b.inv_mass * p;
                }
            }
        }
        ContactSolver { constraints }
    }

    /// One velocity iteration over every contact: friction first, then the normal impulses.
    pub fn solve_velocity(&mut self, contacts: &[Contact], bodies: &mut [BodyState]) {
        for (c, contact) in self.constraints.iter_mut().zip(contacts) {
            let b = &mut bodies[contact.body];
            let (m_b, i_b) = (b.inv_mass, b.inv_i);
            let (mut v, mut w) = (b.v, b.w);
            let normal = c.normal;
            let tangent = Vec2::new(normal.y, -normal.x);
            for vp in &mut c.points[..c.count] {
                let dv = v + spin(w, vp.r_b);
                let lambda = vp.tangent_mass * -dv.dot(tangent);
                let max_friction = contact.friction * vp.normal_impulse;
                let new = (vp.tangent_impulse + lambda).clamp(-max_friction, max_friction);
                let lambda = new - vp.tangent_impulse;
                vp.tangent_impulse = new;
                let p = lambda * tangent;
                v += m_b * p;
                w += i_b * vp.r_b.perp_dot(p);
            }
            if c.count == 1 {
                let vp = &mut c.points[0];
                let dv = v + spin(w, vp.r_b);
                let lambda = -vp.normal_mass * dv.dot(normal);
                let new = (vp.normal_impulse + lambda).max(0.0);
                let lambda = new - vp.normal_impulse;
                vp.normal_impulse = new;
                let p = lambda * normal;
                v += m_b * p;
                w += i_b * vp.r_b.perp_dot(p);
            } else {
                let [cp1, cp2] = &mut c.points;
                let a = Vec2::new(cp1.normal_impulse, cp2.normal_impulse);
                let vn1 = (v + spin(w, cp1.r_b)).dot(normal);
                let vn2 = (v + spin(w, cp2.r_b)).dot(normal);
                let b_ = Vec2::new(vn1, vn2) - mul22(&c.k, a);
                // Total enumeration of the 2-point LCP: both active, one, or none.
                let x = -mul22(&c.inverse_k, b_);
                let candidates = [
                    (x, x.x >= 0.0 && x.y >= 0.0),
                    {
                        let x1 = -cp1.normal_mass * b_.x;
                        let vn2 = c.k[1][0] * x1 + b_.y;
                        (Vec2::new(x1, 0.0), x1 >= 0.0 && vn2 >= 0.0)
                    },
                    {
                        let x2 = -cp2.normal_mass * b_.y;
                        let vn1 = c.k[0][1] * x2 + b_.x;
                        (Vec2::new(0.0, x2), x2 >= 0.0 && vn1 >= 0.0)
                    },
                    (Vec2::ZERO, b_.x >= 0.0 && b_.y >= 0.0),
                ];
                // No solution is possible in degenerate cases; Box2D then applies nothing.
                if let Some(&(x, _)) = candidates.iter().find(|(_, ok)| *ok) {
                    let d = x - a;
                    let (p1, p2) = (d.x * normal, d.y * normal);
                    v += m_b * (p1 + p2);
                    w += i_b * (cp1.r_b.perp_dot(p1) + cp2.r_b.perp_dot(p2));
                    cp1.normal_impulse = x.x;
                    cp2.normal_impulse = x.y;
                }
            }
            b.v = v;
            b.w = w;
        }
    }

    /// No touching contact: the velocity iterations are the joints' alone.
    pub fn is_empty(&self) -> bool {
        self.constraints.is_empty()
    }

    /// `StoreImpulses`: what the next step warm-starts from.
    pub fn store_impulses(&self, contacts: &mut [Contact]) {
        for (c, contact) in self.constraints.iter().zip(contacts) {
            for (mp, vp) in contact.manifold.points.iter_mut().zip(&c.points[..c.count]) {
                mp.normal_impulse = vp.normal_impulse;
                mp.tangent_impulse = vp.tangent_impulse;
            }
        }
    }
}

/// One position iteration (`SolvePositionConstraints`, or `SolveTOIPositionConstraints`
/// where the ground is the only other body); true when no contact is deeper than the
/// tolerance.
pub fn solve_positions(
    contacts: &[Contact],
    bodies: &mut [BodyState],
    correction: PositionCorrection,
) -> bool {
    let mut min_separation: f32 = 0.0;
    for contact in contacts {
        let b = &mut bodies[contact.body];
        let (m_b, i_b) = (b.inv_mass, b.inv_i);
        let m = &contact.manifold;
        for mp in m.points() {
            let xf = b.transform();
            let (normal, point, separation) = match m.kind {
                ManifoldKind::FaceA => {
                    let clip = xf.apply(mp.local_point);
                    let s = (clip - m.local_point).dot(m.local_normal)
                        - POLYGON_RADIUS
                        - POLYGON_RADIUS;
                    (m.local_normal, clip, s)
                }
                ManifoldKind::FaceB => {
                    let normal = xf.q.rotate(m.local_normal);
                    let plane = xf.apply(m.local_point);
                    let s = (mp.local_point - plane).dot(normal) - POLYGON_RADIUS - POLYGON_RADIUS;
                    (-normal, mp.local_point, s)
                }
            };
            let r_b = point - b.c;
            min_separation = min_separation.min(separation);
            let c = (correction.baumgarte * (separation + LINEAR_SLOP))
                .clamp(-MAX_LINEAR_CORRECTION, 0.0);
            let rn = r_b.perp_dot(normal);
            let k = m_b + i_b * rn * rn;
            let impulse = if k > 0.0 { -c / k } else { 0.0 };
            let p = impulse * normal;
            b.c += m_b * p;
            b.a += i_b * r_b.perp_dot(p);
        }
    }
    min_separation >= -correction.tolerance
}

#[cfg(test)]
mod tests {
    use super::super::collide::{collide_edge_and_polygon, Edge, Polygon};
    use super::*;

    fn resting_box(y: f32) -> (BodyState, Contact) {
        let body = BodyState {
            c: Vec2::new(0.0, y),
            a: 0.0,
            v: Vec2::new(0.0, -1.0),
            w: 0.0,
            inv_mass: 1.0,
            inv_i: 6.0,
            local_center: Vec2::ZERO,
            force: Vec2::ZERO,
            torque: 0.0,
        };
        let edge = Edge {
            v1: Vec2::new(-5.0, 0.0),
            v2: Vec2::new(5.0, 0.0),
        };
        let manifold =
            collide_edge_and_polygon(&edge, &Polygon::boxed(Vec2::splat(0.5)), &body.transform());
        (
            body,
            Contact {
                body: 0,
                friction: 0.5,
                manifold,
            },
        )
    }

    #[test]
    fn a_falling_box_stops_on_the_ground_without_spinning() {
        let (body, contact) = resting_box(0.515);
        let mut bodies = [body];
        let mut contacts = [contact];
        let mut solver = ContactSolver::new(&contacts, &mut bodies, true);
        for _ in 0..10 {
            solver.solve_velocity(&contacts, &mut bodies);
        }
        solver.store_impulses(&mut contacts);
        assert!(bodies[0].v.length() < 1e-6 && bodies[0].w.abs() < 1e-6);
        let total: f32 = contacts[0]
            .manifold
            .points()
            .iter()
            .map(|p| p.normal_impulse)
            .sum();
        assert!((total - 1.0).abs() < 1e-6, "impulse {total}");
    }

    #[test]
    fn position_correction_brings_a_sunken_box_back_within_three_slops() {
        let (body, contact) = resting_box(0.49);
        let mut bodies = [body];
        let contacts = std::slice::from_ref(&contact);
        // 0.03 inside both skins: each iteration corrects a fifth of what passes the slop.
        assert!(!solve_positions(contacts, &mut bodies, DISCRETE));
        let first = bodies[0].c.y - 0.49;
        assert!(first > 0.0 && first <= 0.2 * 0.025 + 1e-6, "{first}");
        let solved = (0..60).any(|_| solve_positions(contacts, &mut bodies, DISCRETE));
        assert!(solved);
        assert!(bodies[0].c.y > 0.5 && bodies[0].a.abs() < 1e-3);
    }
}
