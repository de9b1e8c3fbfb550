//! Box2D 2.3's continuous collision for a body against the static ground: the motion of a
//! body over a step (`b2Sweep`), the GJK distance between two convex point sets
//! (`b2Distance`) and the time of impact by conservative advancement on separating axes
//! (`b2TimeOfImpact`). A leg that would pass deeper than three slops into the ground in one
//! step is stopped at the time it gets there, which is how Box2D lets an impact through to
//! the lander a step later than a contact would.
use glam::Vec2;

use super::collide::Transform;
use super::LINEAR_SLOP;

/// FLT_EPSILON: Box2D's tolerances are float32's.
pub const EPSILON: f32 = f32::EPSILON;
/// b2_maxPolygonVertices: bounds the push-back iterations of one separating axis.
const MAX_POLYGON_VERTICES: usize = 8;

/// A body's motion over the step: from `(c0, a0)` at fraction `alpha0` to `(c, a)` at 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    pub local_center: Vec2,
    pub c0: Vec2,
    pub c: Vec2,
    pub a0: f32,
    pub a: f32,
    pub alpha0: f32,
}

impl Sweep {
    /// A body that does not move (the ground).
    pub fn fixed() -> Self {
        Sweep {
            local_center: Vec2::ZERO,
            c0: Vec2::ZERO,
            c: Vec2::ZERO,
            a0: 0.0,
            a: 0.0,
            alpha0: 0.0,
        }
    }

    /// The pose at fraction `beta` of what is left of the step.
    pub fn transform(&self, beta: f32) -> Transform {
        let c = (1.0 - beta) * self.c0 + beta * self.c;
        let a = (1.0 - beta) * self.a0 + beta * self.a;
        let q = Vec2::from_angle(a);
        Transform {
            p: c - q.rotate(self.local_center),
            q,
        }
    }

    /// Moves the start of the sweep forward to fraction `alpha` of the step.
    pub fn advance(&mut self, alpha: f32) {
        let beta = (alpha - self.alpha0) / (1.0 - self.alpha0);
        self.c0 = (1.0 - beta) * self.c0 + beta * self.c;
        self.a0 = (1.0 - beta) * self.a0 + beta * self.a;
        self.alpha0 = alpha;
    }

    /// Angles brought into [0, 2π) together: large angles make the root finder fail.
    fn normalized(mut self) -> Self {
        let two_pi = 2.0 * std::f32::consts::PI;
        let d = two_pi * (self.a0 / two_pi).floor();
        self.a0 -= d;
        self.a -= d;
        self
    }
}

/// A convex shape as GJK sees it: its vertices (the skin `radius` aside).
#[derive(Clone, Copy)]
pub struct Proxy<'a> {
    pub vertices: &'a [Vec2],
    pub radius: f32,
}

impl Proxy<'_> {
    fn support(&self, d: Vec2) -> usize {
        let mut best = 0;
        for i in 1..self.vertices.len() {
            if self.vertices[i].dot(d) > self.vertices[best].dot(d) {
                best = i;
            }
        }
        best
    }
}

#[derive(Clone, Copy, Default)]
struct SimplexVertex {
    w_a: Vec2,
    w_b: Vec2,
    /// w_b − w_a.
    w: Vec2,
    /// Barycentric coordinate of the closest point.
    a: f32,
    index_a: usize,
    index_b: usize,
}

/// What GJK keeps from one call to the next (`b2SimplexCache`).
#[derive(Clone, Copy, Default)]
struct SimplexCache {
    metric: f32,
    count: usize,
    index_a: [usize; 3],
    index_b: [usize; 3],
}

struct Simplex {
    v: [SimplexVertex; 3],
    count: usize,
}

impl Simplex {
    fn vertex(
        proxies: (&Proxy, &Proxy),
        xfs: (&Transform, &Transform),
        index_a: usize,
        index_b: usize,
    ) -> SimplexVertex {
        let w_a = xfs.0.apply(proxies.0.vertices[index_a]);
        let w_b = xfs.1.apply(proxies.1.vertices[index_b]);
        SimplexVertex {
            w_a,
            w_b,
            w: w_b - w_a,
            a: 0.0,
            index_a,
            index_b,
        }
    }

    fn read_cache(
        cache: &SimplexCache,
        proxies: (&Proxy, &Proxy),
        xfs: (&Transform, &Transform),
    ) -> Self {
        let mut s = Simplex {
            v: [SimplexVertex::default(); 3],
            count: cache.count,
        };
        for i in 0..s.count {
            s.v[i] = Self::vertex(proxies, xfs, cache.index_a[i], cache.index_b[i]);
        }
        // A simplex that changed much since it was cached is started afresh.
        if s.count > 1 {
            let (m1, m2) = (cache.metric, s.metric());
            if m2 < 0.5 * m1 || 2.0 * m1 < m2 || m2 < EPSILON {
                s.count = 0;
            }
        }
        if s.count == 0 {
            s.v[0] = Self::vertex(proxies, xfs, 0, 0);
            s.v[0].a = 1.0;
            s.count = 1;
        }
        s
    }

    fn write_cache(&self, cache: &mut SimplexCache) {
        cache.metric = self.metric();
        cache.count = self.count;
        for i in 0..self.count {
            cache.index_a[i] = self.v[i].index_a;
            cache.index_b[i] = self.v[i].index_b;
        }
    }

    fn metric(&self) -> f32 {
        match self.count {
            2 => self.v[0].w.distance(self.v[1].w),
            3 => (self.v[1].w - self.v[0].w).perp_dot(self.v[2].w - self.v[0].w),
            _ => 0.0,
        }
    }

    fn search_direction(&self) -> Vec2 {
        if self.count == 1 {
            return -self.v[0].w;
        }
        let e12 = self.v[1].w - self.v[0].w;
        if e12.perp_dot(-self.v[0].w) > 0.0 {
            e12.perp()
        } else {
            -e12.perp()
        }
    }

    fn witness_points(&self) -> (Vec2, Vec2) {
        let v = &self.v;
        match self.count {
            1 => (v[0].w_a, v[0].w_b),
            2 => (
                v[0].a * v[0].w_a + v[1].a * v[1].w_a,
                v[0].a * v[0].w_b + v[1].a * v[1].w_b,
            ),
            _ => {
                let p = v[0].a * v[0].w_a + v[1].a * v[1].w_a + v[2].a * v[2].w_a;
                (p, p)
            }
        }
    }

    /// The closest point of a segment, by barycentric coordinates.
    fn solve2(&mut self) {
        let (w1, w2) = (self.v[0].w, self.v[1].w);
        let e12 = w2 - w1;
        let d12_2 = -w1.dot(e12);
        if d12_2 <= 0.0 {
            self.v[0].a = 1.0;
            self.count = 1;
            return;
        }
        let d12_1 = w2.dot(e12);
        if d12_1 <= 0.0 {
            self.v[1].a = 1.0;
            self.count = 1;
            self.v[0] = self.v[1];
            return;
        }
        let inv = 1.0 / (d12_1 + d12_2);
        self.v[0].a = d12_1 * inv;
        self.v[1].a = d12_2 * inv;
        self.count = 2;
    }

    /// The closest point of a triangle: a vertex, an edge or the inside.
    fn solve3(&mut self) {
        let (w1, w2, w3) = (self.v[0].w, self.v[1].w, self.v[2].w);
        let e12 = w2 - w1;
        let (d12_1, d12_2) = (w2.dot(e12), -w1.dot(e12));
        let e13 = w3 - w1;
        let (d13_1, d13_2) = (w3.dot(e13), -w1.dot(e13));
        let e23 = w3 - w2;
        let (d23_1, d23_2) = (w3.dot(e23), -w2.dot(e23));
        let n123 = e12.perp_dot(e13);
        let d123_1 = n123 * w2.perp_dot(w3);
        let d123_2 = n123 * w3.perp_dot(w1);
        let d123_3 = n123 * w1.perp_dot(w2);
        if d12_2 <= 0.0 && d13_2 <= 0.0 {
            self.v[0].a = 1.0;
            self.count = 1;
        } else if d12_1 > 0.0 && d12_2 > 0.0 && d123_3 <= 0.0 {
            let inv = 1.0 / (d12_1 + d12_2);
            self.v[0].a = d12_1 * inv;
            self.v[1].a = d12_2 * inv;
            self.count = 2;
        } else if d13_1 > 0.0 && d13_2 > 0.0 && d123_2 <= 0.0 {
            let inv = 1.0 / (d13_1 + d13_2);
            self.v[0].a = d13_1 * inv;
            self.v[2].a = d13_2 * inv;
            self.count = 2;
            self.v[1] = self.v[2];
        } else if d12_1 <= 0.0 && d23_2 <= 0.0 {
            self.v[1].a = 1.0;
            self.count = 1;
            self.v[0] = self.v[1];
        } else if d13_1 <= 0.0 && d23_1 <= 0.0 {
            self.v[2].a = 1.0;
            self.count = 1;
            self.v[0] = self.v[2];
        } else if d23_1 > 0.0 && d23_2 > 0.0 && d123_1 <= 0.0 {
            let inv = 1.0 / (d23_1 + d23_2);
            self.v[1].a = d23_1 * inv;
            self.v[2].a = d23_2 * inv;
            self.count = 2;
            self.v[0] = self.v[2];
        } else {
            let inv = 1.0 / (d123_1 + d123_2 + d123_3);
            self.v[0].a = d123_1 * inv;
            self.v[1].a = d123_2 * inv;
            self.v[2].a = d123_3 * inv;
            self.count = 3;
        }
    }
}

/// `b2Distance` without the radii: the distance between the two point sets' hulls.
fn distance(
    cache: &mut SimplexCache,
    proxies: (&Proxy, &Proxy),
    xfs: (&Transform, &Transform),
) -> f32 {
    const MAX_ITERS: usize = 20;
    let mut simplex = Simplex::read_cache(cache, proxies, xfs);
    let mut iter = 0;
    while iter < MAX_ITERS {
        let saved: Vec<(usize, usize)> = simplex.v[..simplex.count]
            .iter()
            .map(|v| (v.index_a, v.index_b))
            .collect();
        match simplex.count {
            2 => simplex.solve2(),
            3 => simplex.solve3(),
            _ => {}
        }
        if simplex.count == 3 {
            break;
        }
        let d = simplex.search_direction();
        if d.length_squared() < EPSILON * EPSILON {
            break;
        }
        let (xf_a, xf_b) = xfs;
        let index_a = proxies.0.support(xf_a.rotate_inverse(-d));
        let index_b = proxies.1.support(xf_b.rotate_inverse(d));
        let vertex = Simplex::vertex(proxies, xfs, index_a, index_b);
        iter += 1;
        if saved.contains(&(index_a, index_b)) {
            break;
        }
        simplex.v[simplex.count] = vertex;
        simplex.count += 1;
    }
    let (p_a, p_b) = simplex.witness_points();
    simplex.write_cache(cache);
    p_a.distance(p_b)
}

/// The normal of the face `v1`–`v2` (in the frame of its body, at `xf`), turned to point at
/// `other` (a world point of the other shape), and the face's midpoint.
fn face_axis(v1: Vec2, v2: Vec2, xf: &Transform, other: Vec2) -> (Vec2, Vec2) {
    let mut axis = Vec2::new((v2 - v1).y, -(v2 - v1).x).normalize_or_zero();
    let mid = 0.5 * (v1 + v2);
    if (other - xf.apply(mid)).dot(xf.q.rotate(axis)) < 0.0 {
        axis = -axis;
    }
    (axis, mid)
}

#[derive(Clone, Copy, PartialEq)]
enum SeparationKind {
    Points,
    FaceA,
    FaceB,
}

/// `b2SeparationFunction`: the separation along the axis GJK last found, as the sweeps move.
struct Separation<'a> {
    proxies: (Proxy<'a>, Proxy<'a>),
    sweeps: (Sweep, Sweep),
    kind: SeparationKind,
    local_point: Vec2,
    axis: Vec2,
}

impl<'a> Separation<'a> {
    fn new(
        cache: &SimplexCache,
        proxies: (Proxy<'a>, Proxy<'a>),
        sweeps: (Sweep, Sweep),
        t1: f32,
    ) -> Self {
        let (xf_a, xf_b) = (sweeps.0.transform(t1), sweeps.1.transform(t1));
        let (pa, pb) = (&proxies.0, &proxies.1);
        let mut f = Separation {
            proxies,
            sweeps,
            kind: SeparationKind::Points,
            local_point: Vec2::ZERO,
            axis: Vec2::ZERO,
        };
        if cache.count == 1 {
            let a = xf_a.apply(pa.vertices[cache.index_a[0]]);
            let b = xf_b.apply(pb.vertices[cache.index_b[0]]);
            f.axis = (b - a).normalize_or_zero();
        } else if cache.index_a[0] == cache.index_a[1] {
            f.kind = SeparationKind::FaceB;
            let (b1, b2) = (pb.vertices[cache.index_b[0]], pb.vertices[cache.index_b[1]]);
            let point_a = xf_a.apply(pa.vertices[cache.index_a[0]]);
            (f.axis, f.local_point) = face_axis(b1, b2, &xf_b, point_a);
        } else {
            f.kind = SeparationKind::FaceA;
            let (a1, a2) = (pa.vertices[cache.index_a[0]], pa.vertices[cache.index_a[1]]);
            let point_b = xf_b.apply(pb.vertices[cache.index_b[0]]);
            (f.axis, f.local_point) = face_axis(a1, a2, &xf_a, point_b);
        }
        f
    }

    /// The deepest points along the axis at `t`, and their separation.
    fn find_min_separation(&self, t: f32) -> (usize, usize, f32) {
        let (xf_a, xf_b) = (self.sweeps.0.transform(t), self.sweeps.1.transform(t));
        let (pa, pb) = (&self.proxies.0, &self.proxies.1);
        match self.kind {
            SeparationKind::Points => {
                let ia = pa.support(xf_a.rotate_inverse(self.axis));
                let ib = pb.support(xf_b.rotate_inverse(-self.axis));
                (ia, ib, self.evaluate(ia, ib, t))
            }
            SeparationKind::FaceA => {
                let normal = xf_a.q.rotate(self.axis);
                let ib = pb.support(xf_b.rotate_inverse(-normal));
                (0, ib, self.evaluate(0, ib, t))
            }
            SeparationKind::FaceB => {
                let normal = xf_b.q.rotate(self.axis);
                let ia = pa.support(xf_a.rotate_inverse(-normal));
                (ia, 0, self.evaluate(ia, 0, t))
            }
        }
    }

    fn evaluate(&self, ia: usize, ib: usize, t: f32) -> f32 {
        let (xf_a, xf_b) = (self.sweeps.0.transform(t), self.sweeps.1.transform(t));
        let (pa, pb) = (&self.proxies.0, &self.proxies.1);
        match self.kind {
            SeparationKind::Points => {
                let a = xf_a.apply(pa.vertices[ia]);
                let b = xf_b.apply(pb.vertices[ib]);
                (b - a).dot(self.axis)
            }
            SeparationKind::FaceA => {
                let normal = xf_a.q.rotate(self.axis);
                let a = xf_a.apply(self.local_point);
                (xf_b.apply(pb.vertices[ib]) - a).dot(normal)
            }
            SeparationKind::FaceB => {
                let normal = xf_b.q.rotate(self.axis);
                let b = xf_b.apply(self.local_point);
                (xf_a.apply(pa.vertices[ia]) - b).dot(normal)
            }
        }
    }
}

/// When, as a fraction of what is left of the step, body B first comes within Box2D's
/// target distance of A; `None` when it stays clear (or the search gives up).
pub fn time_of_impact(a: Proxy, sweep_a: &Sweep, b: Proxy, sweep_b: &Sweep) -> Option<f32> {
    const MAX_ITERATIONS: usize = 20;
    let sweeps = (sweep_a.normalized(), sweep_b.normalized());
    let t_max = 1.0;
    let total_radius = a.radius + b.radius;
    let target = LINEAR_SLOP.max(total_radius - 3.0 * LINEAR_SLOP);
    let tolerance = 0.25 * LINEAR_SLOP;
    let mut t1 = 0.0;
    let mut cache = SimplexCache::default();
    for _ in 0..MAX_ITERATIONS {
        let (xf_a, xf_b) = (sweeps.0.transform(t1), sweeps.1.transform(t1));
        let d = distance(&mut cache, (&a, &b), (&xf_a, &xf_b));
        if d <= 0.0 {
            // Overlapping already: continuous collision gives up.
            return None;
        }
        if d < target + tolerance {
            return Some(t1);
        }
        let f = Separation::new(&cache, (a, b), sweeps, t1);
        let mut t2 = t_max;
        for _ in 0..MAX_POLYGON_VERTICES {
            let (ia, ib, mut s2) = f.find_min_separation(t2);
            if s2 > target + tolerance {
                return None;
            }
            if s2 > target - tolerance {
                t1 = t2;
                break;
            }
            let mut s1 = f.evaluate(ia, ib, t1);
            if s1 < target - tolerance {
                return None;
            }
            if s1 <= target + tolerance {
                return Some(t1);
            }
            // The root of s(t) = target by alternating bisection and the secant rule.
            let (mut a1, mut a2) = (t1, t2);
            for iter in 0..50 {
                let t = if iter & 1 == 1 {
                    a1 + (target - s1) * (a2 - a1) / (s2 - s1)
                } else {
                    0.5 * (a1 + a2)
                };
                let s = f.evaluate(ia, ib, t);
                if (s - target).abs() < tolerance {
                    t2 = t;
                    break;
                }
                if s > target {
                    a1 = t;
                    s1 = s;
                } else {
                    a2 = t;
                    s2 = s;
                }
            }
        }
    }
    // The root finder got stuck.
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn falling_square(from: f32, to: f32) -> Sweep {
        Sweep {
            local_center: Vec2::ZERO,
            c0: Vec2::new(0.0, from),
            c: Vec2::new(0.0, to),
            a0: 0.0,
            a: 0.0,
            alpha0: 0.0,
        }
    }

    const SQUARE: [Vec2; 4] = [
        Vec2::new(-0.5, -0.5),
        Vec2::new(0.5, -0.5),
        Vec2::new(0.5, 0.5),
        Vec2::new(-0.5, 0.5),
    ];
    const GROUND: [Vec2; 2] = [Vec2::new(-5.0, 0.0), Vec2::new(5.0, 0.0)];

    fn proxies() -> (Proxy<'static>, Proxy<'static>) {
        (
            Proxy {
                vertices: &GROUND,
                radius: 0.01,
            },
            Proxy {
                vertices: &SQUARE,
                radius: 0.01,
            },
        )
    }

    #[test]
    fn a_square_falling_through_the_ground_stops_at_the_target_distance() {
        let (ground, square) = proxies();
        // From 0.5 above to 0.5 below: the core shapes come within 0.005 at 0.495 of the way.
        let t = time_of_impact(ground, &Sweep::fixed(), square, &falling_square(1.0, 0.0))
            .expect("an impact");
        let gap = 1.0 - t - 0.5;
        assert!(
            (gap - 0.005).abs() <= 0.25 * LINEAR_SLOP,
            "t {t}, gap {gap}"
        );
    }

    #[test]
    fn a_square_that_stays_clear_has_no_impact() {
        let (ground, square) = proxies();
        let sweep = falling_square(1.0, 0.52);
        assert_eq!(
            time_of_impact(ground, &Sweep::fixed(), square, &sweep),
            None
        );
    }

    #[test]
    fn gjk_finds_the_gap_between_a_square_and_an_edge() {
        let (ground, square) = proxies();
        let mut cache = SimplexCache::default();
        let xf_b = Transform::new(Vec2::new(1.0, 0.8), 0.3);
        let d = distance(
            &mut cache,
            (&ground, &square),
            (&Transform::new(Vec2::ZERO, 0.0), &xf_b),
        );
        let lowest = SQUARE
            .iter()
            .map(|&v| xf_b.apply(v).y)
            .fold(f32::MAX, f32::min);
        assert!((d - lowest).abs() < 1e-6, "{d} vs {lowest}");
    }

    #[test]
    fn advancing_a_sweep_keeps_its_path() {
        let mut s = falling_square(1.0, 0.0);
        let mid = s.transform(0.5).p;
        s.advance(0.25);
        assert!((s.transform(1.0 / 3.0).p - mid).length() < 1e-6);
    }

    /// Regression: `b2Sweep::Advance` interpolates c0 = (1 − β)·c0 + β·c, not c0 += β·(c − c0).
    /// The two round differently in float32: in Gymnasium's seed 1, step 149, a leg's time of
    /// impact started 2.4e-7 m off Box2D's, which moved its angle by two ulps and every
    /// step after it (the leg's sweep and Box2D's advanced start are these).
    #[test]
    fn regression_a_sweep_advances_as_box2d_interpolates() {
        let mut s = Sweep {
            local_center: Vec2::ZERO,
            c0: Vec2::new(11.970704, 3.595728),
            c: Vec2::new(11.986952, 3.5540726),
            a0: 0.3428784,
            a: 0.32374805,
            alpha0: 0.0,
        };
        s.advance(0.40152594);
        assert_eq!(s.c0, Vec2::new(11.977228, 3.5790024));
        assert_eq!(s.a0, 0.33519706);
    }
}
