//! The lander's Box2D world: the island of lander and legs over the ground's edges, stepped
//! the way `b2World::Step` does it. Contacts are updated first from the poses the last step
//! left (`b2ContactManager::Collide`, which is when Gymnasium's contact listener hears of
//! them), then the island is solved with the touching ones, then the fixtures' fat bounding
//! boxes follow the bodies and new pairs become contacts (`FindNewContacts`), to be
//! evaluated at the next step. Last, continuous collision (`SolveTOI`): a body that would
//! pass too deep into an edge during the step is moved back to the time of impact and solved
//! against the ground alone for the rest of the step.
use glam::Vec2;

use super::body::BodyState;
use super::collide::{collide_edge_and_polygon, Aabb, Edge, Manifold, Polygon};
use super::contact::{self, Contact, ContactSolver};
use super::island::{Island, RevoluteJoint};
use super::toi::{time_of_impact, Proxy, Sweep, EPSILON};
#[cfg(test)]
use super::LINEAR_SLOP;
use super::{POLYGON_RADIUS, VELOCITY_ITERATIONS};

/// b2_aabbExtension: how far a fixture's broad-phase box reaches past the fixture.
const AABB_EXTENSION: f32 = 0.1;
/// b2_aabbMultiplier: how far a moved box is stretched along the body's displacement.
const AABB_MULTIPLIER: f32 = 2.0;
/// b2_maxSubSteps: time-of-impact events one contact may have in a step.
const MAX_SUB_STEPS: u32 = 8;
/// Position iterations of a time-of-impact solve.
const TOI_POSITION_ITERATIONS: usize = 20;

/// A body's collision shape and friction.
#[derive(Clone, Debug)]
pub struct Fixture {
    pub polygon: Polygon,
    pub friction: f32,
}

/// A ground edge and its friction, in the order Box2D created their proxies.
#[derive(Clone, Copy, Debug)]
pub struct GroundEdge {
    pub edge: Edge,
    pub friction: f32,
}

/// One `b2Contact`: a body's fixture and a ground edge whose fat boxes overlap.
#[derive(Clone, Debug)]
struct Pair {
    body: usize,
    edge: usize,
    /// Creation order: Box2D lists the newest contact first.
    created: u64,
    manifold: Manifold,
    touching: bool,
    /// Cleared when a time of impact finds it not touching, set again at its next update.
    enabled: bool,
    /// This step's time of impact, while still valid.
    toi: Option<f32>,
    toi_count: u32,
}

pub struct World {
    pub island: Island,
    fixtures: [Fixture; 3],
    ground: Vec<GroundEdge>,
    ground_boxes: Vec<Aabb>,
    fat_boxes: [Aabb; 3],
    pairs: Vec<Pair>,
    created: u64,
    leg_contact: [bool; 2],
    body_contact: bool,
    /// A step between [`World::begin_step`] and [`World::finish_step`].
    pending: Option<PendingStep>,
}

/// What a begun step's velocity iterations and its end need.
struct PendingStep {
    dt: f32,
    /// The touching pairs, in island order: `contacts[k]` is `pairs[order[k]]`.
    order: Vec<usize>,
    contacts: Vec<Contact>,
    solver: ContactSolver,
    /// The bodies at the start of the step, where their sweeps begin.
    start: [BodyState; 3],
}

/// Island order of the bodies: the seed is the body created last (`legs[1]`), then the
/// lander through its joint, then `legs[0]`; each body's contacts newest first.
const ISLAND_RANK: [usize; 3] = [1, 2, 0];

impl World {
    /// `bodies` and `fixtures` are `[lander, legs[0], legs[1]]`, as they are created.
    pub fn new(
        bodies: [BodyState; 3],
        joints: &[RevoluteJoint],
        fixtures: [Fixture; 3],
        ground: Vec<GroundEdge>,
    ) -> Self {
        let fat_boxes = std::array::from_fn(|i| {
            fixtures[i]
                .polygon
                .aabb(&bodies[i].transform())
                .grown(AABB_EXTENSION)
        });
        let ground_boxes = ground
            .iter()
            .map(|g| g.edge.aabb().grown(AABB_EXTENSION))
            .collect();
        let mut world = World {
            island: Island::new(bodies, joints),
            fixtures,
            ground,
            ground_boxes,
            fat_boxes,
            pairs: Vec::new(),
            created: 0,
            leg_contact: [false; 2],
            body_contact: false,
            pending: None,
        };
        world.find_new_contacts();
        world
    }

    /// One `b2World::Step` with the forces applied to the bodies since the last; returns
    /// whether the island's positions converged.
    #[cfg(test)]
    pub fn step(&mut self, gravity: Vec2, dt: f32) -> bool {
        self.begin_step(gravity, dt);
        self.solve_velocity();
        self.finish_step()
    }

    /// A step up to its velocity iterations: the contacts updated and the island set up.
    pub fn begin_step(&mut self, gravity: Vec2, dt: f32) {
        self.collide();
        let mut order: Vec<usize> = (0..self.pairs.len())
            .filter(|&i| self.pairs[i].touching)
            .collect();
        order.sort_by_key(|&i| {
            let p = &self.pairs[i];
            (ISLAND_RANK[p.body], std::cmp::Reverse(p.created))
        });
        let contacts: Vec<Contact> = order.iter().map(|&i| self.contact(i)).collect();
        let start = self.island.bodies;
        let solver = self.island.begin(gravity, dt, &contacts);
        self.pending = Some(PendingStep {
            dt,
            order,
            contacts,
            solver,
            start,
        });
    }

    /// The begun step's velocity iterations, this island alone.
    pub fn solve_velocity(&mut self) {
        let p = self.pending.as_mut().expect("a step begun");
        self.island.solve_velocity(&mut p.solver, &p.contacts, p.dt);
    }

    /// What the velocity iterations of the begun step work on: the island, its contacts
    /// and their solver, and the step's length.
    pub fn velocity_parts(&mut self) -> (&mut Island, &mut ContactSolver, &[Contact], f32) {
        let p = self.pending.as_mut().expect("a step begun");
        (&mut self.island, &mut p.solver, &p.contacts, p.dt)
    }

    /// The rest of the begun step, after its velocity iterations; returns whether the
    /// island's positions converged.
    pub fn finish_step(&mut self) -> bool {
        let PendingStep {
            dt,
            order,
            mut contacts,
            solver,
            start,
        } = self.pending.take().expect("a step begun");
        let solved = self.island.finish(dt, &solver, &mut contacts);
        for (&i, c) in order.iter().zip(&contacts) {
            self.pairs[i].manifold = c.manifold;
        }
        let mut sweeps: [Sweep; 3] = std::array::from_fn(|i| {
            let (b0, b) = (&start[i], &self.island.bodies[i]);
            Sweep {
                local_center: b.local_center,
                c0: b0.c,
                c: b.c,
                a0: b0.a,
                a: b.a,
                alpha0: 0.0,
            }
        });
        for (i, sweep) in sweeps.iter().enumerate() {
            self.synchronize(i, sweep);
        }
        self.find_new_contacts();
        self.solve_toi(&mut sweeps, dt);
        solved
    }

    /// Gymnasium's flags: a leg's is set when one of its contacts begins touching and cleared
    /// when one ends (so touching two edges and leaving one reads as no contact).
    pub fn leg_contact(&self) -> [bool; 2] {
        self.leg_contact
    }

    /// The lander body has begun touching the ground at some step (Gymnasium's game over).
    pub fn body_contact(&self) -> bool {
        self.body_contact
    }

    fn begin_contact(&mut self, body: usize) {
        match body {
            0 => self.body_contact = true,
            leg => self.leg_contact[leg - 1] = true,
        }
    }

    fn end_contact(&mut self, body: usize) {
        if body > 0 {
            self.leg_contact[body - 1] = false;
        }
    }

    /// `b2ContactManager::Collide`: newest contact first, drop those whose fat boxes parted,
    /// evaluate the rest at the current poses.
    fn collide(&mut self) {
        self.pairs.sort_by_key(|p| std::cmp::Reverse(p.created));
        let mut k = 0;
        while k < self.pairs.len() {
            let (body, edge) = (self.pairs[k].body, self.pairs[k].edge);
            if !self.fat_boxes[body].overlaps(&self.ground_boxes[edge]) {
                let pair = self.pairs.remove(k);
                if pair.touching {
                    self.end_contact(body);
                }
                continue;
            }
            self.update(k);
            k += 1;
        }
    }

    /// `b2Contact::Update`: the manifold at the bodies' poses, warm-started by feature id,
    /// and the listener told of a contact that began or ended touching.
    fn update(&mut self, k: usize) {
        let (body, edge) = (self.pairs[k].body, self.pairs[k].edge);
        let xf = self.island.bodies[body].transform();
        let mut manifold =
            collide_edge_and_polygon(&self.ground[edge].edge, &self.fixtures[body].polygon, &xf);
        let pair = &mut self.pairs[k];
        manifold.inherit_impulses(&pair.manifold);
        pair.manifold = manifold;
        pair.enabled = true;
        let (was, now) = (pair.touching, manifold.point_count > 0);
        pair.touching = now;
        if now && !was {
            self.begin_contact(body);
        } else if was && !now {
            self.end_contact(body);
        }
    }

    /// Pair `k` as the solver takes it, with Box2D's mixed friction √(f_A·f_B).
    fn contact(&self, k: usize) -> Contact {
        let p = &self.pairs[k];
        Contact {
            body: p.body,
            friction: (self.fixtures[p.body].friction * self.ground[p.edge].friction).sqrt(),
            manifold: p.manifold,
        }
    }

    /// `b2World::SolveTOI`: take the earliest time of impact of any contact, move its body
    /// back to it, solve that body against the ground for the rest of the step, and repeat
    /// until no contact has one left. The other bodies, joints included, wait for the next
    /// step. The ground's sweep is advanced with every event, as Box2D's static body's is.
    fn solve_toi(&mut self, sweeps: &mut [Sweep; 3], dt: f32) {
        let mut ground = Sweep::fixed();
        for p in &mut self.pairs {
            p.toi = None;
            p.toi_count = 0;
        }
        self.pairs.sort_by_key(|p| std::cmp::Reverse(p.created));
        loop {
            let mut earliest: Option<(usize, f32)> = None;
            for k in 0..self.pairs.len() {
                let p = &self.pairs[k];
                if !p.enabled || p.toi_count > MAX_SUB_STEPS {
                    continue;
                }
                let alpha = match p.toi {
                    Some(alpha) => alpha,
                    None => {
                        let sweep = &mut sweeps[p.body];
                        // Both sweeps on the same interval.
                        let alpha0 = if ground.alpha0 < sweep.alpha0 {
                            ground.advance(sweep.alpha0);
                            sweep.alpha0
                        } else {
                            if sweep.alpha0 < ground.alpha0 {
                                sweep.advance(ground.alpha0);
                            }
                            ground.alpha0
                        };
                        let edge = &self.ground[p.edge].edge;
                        let edge_vertices = [edge.v1, edge.v2];
                        let beta = time_of_impact(
                            Proxy {
                                vertices: &edge_vertices,
                                radius: POLYGON_RADIUS,
                            },
                            &ground,
                            Proxy {
                                vertices: &self.fixtures[p.body].polygon.vertices,
                                radius: POLYGON_RADIUS,
                            },
                            sweep,
                        );
                        let alpha = beta.map_or(1.0, |b| (alpha0 + (1.0 - alpha0) * b).min(1.0));
                        self.pairs[k].toi = Some(alpha);
                        alpha
                    }
                };
                if earliest.is_none_or(|(_, min)| alpha < min) && alpha < 1.0 {
                    earliest = Some((k, alpha));
                }
            }
            let Some((k, alpha)) = earliest else { break };
            if 1.0 - 10.0 * EPSILON < alpha {
                break;
            }
            let body = self.pairs[k].body;
            let (backup, ground_backup) = (sweeps[body], ground);
            sweeps[body].advance(alpha);
            ground.advance(alpha);
            self.set_pose(body, sweeps[body].c0, sweeps[body].a0);
            self.update(k);
            self.pairs[k].toi = None;
            self.pairs[k].toi_count += 1;
            if !self.pairs[k].touching {
                self.pairs[k].enabled = false;
                sweeps[body] = backup;
                ground = ground_backup;
                self.set_pose(body, backup.c, backup.a);
                continue;
            }
            // The body's other contacts with the ground, newest first, at the new pose.
            let mut members = vec![k];
            for j in 0..self.pairs.len() {
                if j != k && self.pairs[j].body == body {
                    self.update(j);
                    if self.pairs[j].touching {
                        members.push(j);
                    }
                }
            }
            let contacts: Vec<Contact> = members.iter().map(|&j| self.contact(j)).collect();
            let (safe_c, safe_a) = self.solve_toi_island(&contacts, body, (1.0 - alpha) * dt);
            let b = &self.island.bodies[body];
            sweeps[body].c0 = safe_c;
            sweeps[body].a0 = safe_a;
            sweeps[body].c = b.c;
            sweeps[body].a = b.a;
            self.synchronize(body, &sweeps[body]);
            for p in self.pairs.iter_mut().filter(|p| p.body == body) {
                p.toi = None;
            }
            self.find_new_contacts();
            self.pairs.sort_by_key(|p| std::cmp::Reverse(p.created));
        }
    }

    /// `b2Island::SolveTOI`: push `body` out of the ground (no other body moves), solve its
    /// velocity against the ground without warm starting, and move it on for `h`. Returns
    /// the pushed-out pose, where the body's sweep now starts.
    fn solve_toi_island(&mut self, contacts: &[Contact], body: usize, h: f32) -> (Vec2, f32) {
        let bodies = &mut self.island.bodies;
        for _ in 0..TOI_POSITION_ITERATIONS {
            if contact::solve_positions(contacts, bodies, contact::TIME_OF_IMPACT) {
                break;
            }
        }
        let safe = (bodies[body].c, bodies[body].a);
        let mut solver = ContactSolver::new(contacts, bodies, false);
        for _ in 0..VELOCITY_ITERATIONS {
            solver.solve_velocity(contacts, bodies);
        }
        bodies[body].integrate(h);
        safe
    }

    fn set_pose(&mut self, body: usize, c: Vec2, a: f32) {
        let b = &mut self.island.bodies[body];
        b.c = c;
        b.a = a;
    }
    /// `b2Body::SynchronizeFixtures`: a fixture whose box swept from the start of `sweep` to
    /// the body's pose leaves its fat box gets a new one, grown by the extension and
    /// stretched along the displacement.
    fn synchronize(&mut self, i: usize, sweep: &Sweep) {
        let before = sweep.transform(0.0);
        let after = self.island.bodies[i].transform();
        let polygon = &self.fixtures[i].polygon;
        let swept = polygon.aabb(&before).union(polygon.aabb(&after));
        if self.fat_boxes[i].contains(&swept) {
            return;
        }
        let mut fat = swept.grown(AABB_EXTENSION);
        let d = AABB_MULTIPLIER * (after.p - before.p);
        if d.x < 0.0 {
            fat.lower.x += d.x;
        } else {
            fat.upper.x += d.x;
        }
        if d.y < 0.0 {
            fat.lower.y += d.y;
        } else {
            fat.upper.y += d.y;
        }
        self.fat_boxes[i] = fat;
    }

    /// `FindNewContacts`: every overlapping pair without a contact gets one. Pairs found
    /// together are created in proxy order (the ground's edges were created before the
    /// lander's fixtures, the bottom edge first), so the highest edge is the newest.
    fn find_new_contacts(&mut self) {
        for edge in 0..self.ground.len() {
            for body in 0..3 {
                let known = self.pairs.iter().any(|p| p.body == body && p.edge == edge);
                if !known && self.fat_boxes[body].overlaps(&self.ground_boxes[edge]) {
                    self.created += 1;
                    self.pairs.push(Pair {
                        body,
                        edge,
                        created: self.created,
                        manifold: Manifold::default(),
                        touching: false,
                        enabled: true,
                        toi: None,
                        toi_count: 0,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HALF: Vec2 = Vec2::new(2.0 / 30.0, 8.0 / 30.0);

    fn body(c: Vec2, v: Vec2) -> BodyState {
        BodyState {
            c,
            a: 0.0,
            v,
            w: 0.0,
            inv_mass: 14.0,
            inv_i: 560.0,
            local_center: Vec2::ZERO,
            force: Vec2::ZERO,
            torque: 0.0,
        }
    }

    /// Three unjointed leg-sized boxes, `legs[0]` at `c` with velocity `v`, the others far up.
    fn world(c: Vec2, v: Vec2, ground: &[(Vec2, Vec2)]) -> World {
        let fixture = Fixture {
            polygon: Polygon::boxed(HALF),
            friction: 0.2,
        };
        let far = body(Vec2::new(0.0, 50.0), Vec2::ZERO);
        World::new(
            [far, body(c, v), far],
            &[],
            [fixture.clone(), fixture.clone(), fixture],
            ground
                .iter()
                .map(|&(v1, v2)| GroundEdge {
                    edge: Edge { v1, v2 },
                    friction: 0.1,
                })
                .collect(),
        )
    }

    fn lowest(w: &World, i: usize) -> f32 {
        let xf = w.island.bodies[i].transform();
        w.fixtures[i]
            .polygon
            .vertices
            .iter()
            .map(|&v| xf.apply(v).y)
            .fold(f32::MAX, f32::min)
    }

    /// A leg 5 cm above the ground at 5 m/s would end the step 5 cm inside it: no contact
    /// exists at the start of the step (it is beyond both skins), so only the time of impact
    /// stops it, and the listener hears of the contact in this step.
    #[test]
    fn a_fast_leg_is_stopped_at_its_time_of_impact() {
        let ground = [(Vec2::new(-5.0, 0.0), Vec2::new(5.0, 0.0))];
        let mut w = world(Vec2::new(0.0, HALF.y + 0.05), Vec2::new(0.0, -5.0), &ground);
        assert_eq!(w.leg_contact(), [false, false]);
        w.step(Vec2::ZERO, 0.02);
        assert_eq!(w.leg_contact(), [true, false]);
        let bottom = lowest(&w, 1);
        assert!(bottom > -2.0 * LINEAR_SLOP, "the leg went {bottom} m deep");
        assert!(
            w.island.bodies[1].v.y.abs() < 1e-6,
            "{}",
            w.island.bodies[1].v
        );
    }

    /// Gymnasium's listener clears a leg's flag when any of its contacts ends, so a leg that
    /// slides from two edges onto one reads as off the ground while it still touches.
    #[test]
    fn leaving_one_of_two_edges_clears_the_flag() {
        let ground = [
            (Vec2::new(-5.0, 0.0), Vec2::new(0.0, 0.0)),
            (Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0)),
        ];
        let mut w = world(Vec2::new(0.0, HALF.y + 0.015), Vec2::new(2.0, 0.0), &ground);
        w.step(Vec2::ZERO, 0.02);
        assert_eq!(w.leg_contact(), [true, false]);
        for _ in 0..5 {
            w.step(Vec2::ZERO, 0.02);
        }
        assert!(w.island.bodies[1].c.x - HALF.x > 0.0, "off the first edge");
        assert!(w.pairs.iter().any(|p| p.body == 1 && p.touching));
        assert_eq!(w.leg_contact(), [false, false]);
    }
}
