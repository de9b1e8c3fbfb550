//! Box2D 2.3's narrow phase for the one pair the lander has: a terrain edge (no ghost
//! vertices, as Gymnasium creates them) against a convex polygon (the lander or a leg).
//! `b2CollideEdgeAndPolygon`'s collider, its feature ids (which carry the impulses from one
//! step to the next) and `b2WorldManifold`'s contact points.
use glam::Vec2;

use super::{ANGULAR_SLOP, POLYGON_RADIUS};

/// A body's pose as Box2D keeps it: the origin `p` and the rotation `q` (cos, sin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub p: Vec2,
    pub q: Vec2,
}

impl Transform {
    pub fn new(p: Vec2, angle: f32) -> Self {
        Transform {
            p,
            q: Vec2::from_angle(angle),
        }
    }

    /// A local point in world coordinates.
    pub fn apply(&self, v: Vec2) -> Vec2 {
        self.q.rotate(v) + self.p
    }

    /// A world point in local coordinates.
    pub fn apply_inverse(&self, v: Vec2) -> Vec2 {
        self.rotate_inverse(v - self.p)
    }

    /// A world direction in local axes.
    pub fn rotate_inverse(&self, v: Vec2) -> Vec2 {
        Vec2::new(self.q.x, -self.q.y).rotate(v)
    }
}

/// A convex polygon in its body's frame, ordered and with normals as `b2PolygonShape::Set`
/// leaves them.
#[derive(Clone, Debug)]
pub struct Polygon {
    pub vertices: Vec<Vec2>,
    pub normals: Vec<Vec2>,
    pub centroid: Vec2,
}

impl Polygon {
    /// `b2PolygonShape::Set`: the hull is wrapped counter-clockwise from the rightmost vertex
    /// (the lowest of equals), which fixes the feature indices Box2D matches impulses by.
    pub fn new(points: &[Vec2]) -> Self {
        let mut start = 0;
        for (i, p) in points.iter().enumerate() {
            let best = points[start];
            if p.x > best.x || (p.x == best.x && p.y < best.y) {
                start = i;
            }
        }
        let mut hull = Vec::with_capacity(points.len());
        let mut current = start;
        loop {
            hull.push(current);
            let mut next = 0;
            for j in 1..points.len() {
                if next == current {
                    next = j;
                    continue;
                }
                let r = points[next] - points[current];
                let v = points[j] - points[current];
                let c = r.perp_dot(v);
                if c < 0.0 || (c == 0.0 && v.length_squared() > r.length_squared()) {
                    next = j;
                }
            }
            current = next;
            if next == start {
                break;
            }
        }
        let vertices: Vec<Vec2> = hull.iter().map(|&i| points[i]).collect();
        let normals = (0..vertices.len())
            .map(|i| {
                let edge = vertices[(i + 1) % vertices.len()] - vertices[i];
                Vec2::new(edge.y, -edge.x).normalize()
            })
            .collect();
        Polygon {
            centroid: centroid(&vertices),
            vertices,
            normals,
        }
    }

    /// `b2PolygonShape::ComputeMass`: triangles from the vertices' mean, the inertia about the
    /// body origin.
    pub fn mass(&self, density: f32) -> MassData {
        let n = self.vertices.len();
        let mut s = Vec2::ZERO;
        for &v in &self.vertices {
            s += v;
        }
        s *= 1.0 / n as f32;
        let inv3 = 1.0 / 3.0;
        let (mut center, mut area, mut inertia) = (Vec2::ZERO, 0.0, 0.0);
        for i in 0..n {
            let e1 = self.vertices[i] - s;
            let e2 = self.vertices[(i + 1) % n] - s;
            let d = e1.perp_dot(e2);
            let triangle_area = 0.5 * d;
            area += triangle_area;
            center += triangle_area * inv3 * (e1 + e2);
            let intx2 = e1.x * e1.x + e2.x * e1.x + e2.x * e2.x;
            let inty2 = e1.y * e1.y + e2.y * e1.y + e2.y * e2.y;
            inertia += (0.25 * inv3 * d) * (intx2 + inty2);
        }
        let mass = density * area;
        center *= 1.0 / area;
        let body_center = center + s;
        MassData {
            mass,
            center: body_center,
            inertia: density * inertia + mass * (body_center.dot(body_center) - center.dot(center)),
        }
    }

    /// `b2PolygonShape::SetAsBox`.
    pub fn boxed(half: Vec2) -> Self {
        Polygon {
            vertices: vec![
                Vec2::new(-half.x, -half.y),
                Vec2::new(half.x, -half.y),
                half,
                Vec2::new(-half.x, half.y),
            ],
            normals: vec![
                Vec2::new(0.0, -1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(-1.0, 0.0),
            ],
            centroid: Vec2::ZERO,
        }
    }

    /// The bounding box at `xf`, grown by the skin (`b2PolygonShape::ComputeAABB`).
    pub fn aabb(&self, xf: &Transform) -> Aabb {
        let mut lower = Vec2::splat(f32::INFINITY);
        let mut upper = Vec2::splat(f32::NEG_INFINITY);
        for &v in &self.vertices {
            let w = xf.apply(v);
            lower = lower.min(w);
            upper = upper.max(w);
        }
        Aabb { lower, upper }.grown(POLYGON_RADIUS)
    }
}

/// `b2PolygonShape`'s `ComputeCentroid`: triangles from the origin.
fn centroid(vertices: &[Vec2]) -> Vec2 {
    let n = vertices.len();
    let inv3 = 1.0 / 3.0;
    let (mut c, mut area) = (Vec2::ZERO, 0.0);
    for i in 0..n {
        let (p1, p2, p3) = (Vec2::ZERO, vertices[i], vertices[(i + 1) % n]);
        let d = (p2 - p1).perp_dot(p3 - p1);
        let triangle_area = 0.5 * d;
        area += triangle_area;
        c += triangle_area * inv3 * (p1 + p2 + p3);
    }
    c * (1.0 / area)
}

/// `b2MassData`: a fixture's mass, centre of mass and inertia about the body origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassData {
    pub mass: f32,
    pub center: Vec2,
    pub inertia: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub lower: Vec2,
    pub upper: Vec2,
}

impl Aabb {
    pub fn grown(self, r: f32) -> Aabb {
        Aabb {
            lower: self.lower - r,
            upper: self.upper + r,
        }
    }

    pub fn union(self, other: Aabb) -> Aabb {
        Aabb {
            lower: self.lower.min(other.lower),
            upper: self.upper.max(other.upper),
        }
    }

    pub fn contains(&self, other: &Aabb) -> bool {
        self.lower.cmple(other.lower).all() && other.upper.cmple(self.upper).all()
    }

    pub fn overlaps(&self, other: &Aabb) -> bool {
        !(other.lower.x - self.upper.x > 0.0
            || other.lower.y - self.upper.y > 0.0
            || self.lower.x - other.upper.x > 0.0
            || self.lower.y - other.upper.y > 0.0)
    }
}

/// A ground edge, in world coordinates (the ground body sits at the origin).
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    pub v1: Vec2,
    pub v2: Vec2,
}

impl Edge {
    pub fn aabb(&self) -> Aabb {
        Aabb {
            lower: self.v1.min(self.v2),
            upper: self.v1.max(self.v2),
        }
        .grown(POLYGON_RADIUS)
    }
}

/// `b2ContactFeature`: which vertex or face of each shape made a contact point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FeatureId {
    pub index_a: u8,
    pub index_b: u8,
    pub type_a: Feature,
    pub type_b: Feature,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Feature {
    #[default]
    Vertex,
    Face,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ManifoldPoint {
    /// In the frame of the body that does not own the reference face.
    pub local_point: Vec2,
    pub normal_impulse: f32,
    pub tangent_impulse: f32,
    pub id: FeatureId,
}

/// Whose face the normal belongs to: the edge's (A) or the polygon's (B).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ManifoldKind {
    #[default]
    FaceA,
    FaceB,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Manifold {
    pub points: [ManifoldPoint; 2],
    pub point_count: usize,
    pub local_normal: Vec2,
    pub local_point: Vec2,
    pub kind: ManifoldKind,
}

impl Manifold {
    pub fn points(&self) -> &[ManifoldPoint] {
        &self.points[..self.point_count]
    }

    /// `b2Contact::Update`'s warm start: every new point whose feature id matches an old
    /// one takes over its impulses.
    pub fn inherit_impulses(&mut self, old: &Manifold) {
        for p in &mut self.points[..self.point_count] {
            p.normal_impulse = 0.0;
            p.tangent_impulse = 0.0;
            if let Some(q) = old.points().iter().find(|q| q.id == p.id) {
                p.normal_impulse = q.normal_impulse;
                p.tangent_impulse = q.tangent_impulse;
            }
        }
    }

    /// `b2WorldManifold::Initialize` with the ground (A) at the origin: the world normal
    /// from the edge towards the polygon and each point midway between the two surfaces.
    pub fn world_points(&self, xf_b: &Transform, radius: f32) -> (Vec2, [Vec2; 2]) {
        let mut points = [Vec2::ZERO; 2];
        match self.kind {
            ManifoldKind::FaceA => {
                let normal = self.local_normal;
                let plane = self.local_point;
                for (out, mp) in points.iter_mut().zip(self.points()) {
                    let clip = xf_b.apply(mp.local_point);
                    let c_a = clip + (radius - (clip - plane).dot(normal)) * normal;
                    let c_b = clip - radius * normal;
                    *out = 0.5 * (c_a + c_b);
                }
                (normal, points)
            }
            ManifoldKind::FaceB => {
                let normal = xf_b.q.rotate(self.local_normal);
                let plane = xf_b.apply(self.local_point);
                for (out, mp) in points.iter_mut().zip(self.points()) {
                    let clip = mp.local_point;
                    let c_b = clip + (radius - (clip - plane).dot(normal)) * normal;
                    let c_a = clip - radius * normal;
                    *out = 0.5 * (c_a + c_b);
                }
                (-normal, points)
            }
        }
    }
}

#[derive(Clone, Copy)]
struct ClipVertex {
    v: Vec2,
    id: FeatureId,
}

/// `b2ClipSegmentToLine`: the part of the segment behind the plane (normal, offset).
fn clip_segment_to_line(
    input: &[ClipVertex; 2],
    normal: Vec2,
    offset: f32,
    vertex_index_a: usize,
) -> Option<[ClipVertex; 2]> {
    let mut out = Vec::with_capacity(2);
    let d0 = normal.dot(input[0].v) - offset;
    let d1 = normal.dot(input[1].v) - offset;
    if d0 <= 0.0 {
        out.push(input[0]);
    }
    if d1 <= 0.0 {
        out.push(input[1]);
    }
    if d0 * d1 < 0.0 {
        let interp = d0 / (d0 - d1);
        out.push(ClipVertex {
            v: input[0].v + interp * (input[1].v - input[0].v),
            id: FeatureId {
                index_a: vertex_index_a as u8,
                index_b: input[0].id.index_b,
                type_a: Feature::Vertex,
                type_b: Feature::Face,
            },
        });
    }
    (out.len() == 2).then(|| [out[0], out[1]])
}

#[derive(Clone, Copy, PartialEq)]
enum AxisKind {
    Unknown,
    EdgeA,
    EdgeB,
}

#[derive(Clone, Copy)]
struct Axis {
    kind: AxisKind,
    index: usize,
    separation: f32,
}

/// `b2CollideEdgeAndPolygon` for an edge without neighbours: the manifold of `polygon` at
/// `xf_b` against `edge`, empty when they are farther apart than both skins.
pub fn collide_edge_and_polygon(edge: &Edge, polygon: &Polygon, xf_b: &Transform) -> Manifold {
    let mut manifold = Manifold::default();
    let (v1, v2) = (edge.v1, edge.v2);
    let centroid_b = xf_b.apply(polygon.centroid);
    let edge1 = (v2 - v1).normalize();
    let normal1 = Vec2::new(edge1.y, -edge1.x);
    let front = normal1.dot(centroid_b - v1) >= 0.0;
    // Without neighbours the normal may only be the edge's own, on the polygon's side.
    let (normal, lower_limit, upper_limit) = if front {
        (normal1, -normal1, -normal1)
    } else {
        (-normal1, normal1, normal1)
    };
    let vertices: Vec<Vec2> = polygon.vertices.iter().map(|&v| xf_b.apply(v)).collect();
    let normals: Vec<Vec2> = polygon.normals.iter().map(|&n| xf_b.q.rotate(n)).collect();
    let count = vertices.len();
    let radius = 2.0 * POLYGON_RADIUS;

    let edge_axis = Axis {
        kind: AxisKind::EdgeA,
        index: if front { 0 } else { 1 },
        separation: vertices
            .iter()
            .map(|&v| normal.dot(v - v1))
            .fold(f32::MAX, f32::min),
    };
    if edge_axis.separation > radius {
        return manifold;
    }
    let polygon_axis = {
        let mut axis = Axis {
            kind: AxisKind::Unknown,
            index: 0,
            separation: f32::MIN,
        };
        let perp = Vec2::new(-normal.y, normal.x);
        for i in 0..count {
            let n = -normals[i];
            let s = n.dot(vertices[i] - v1).min(n.dot(vertices[i] - v2));
            if s > radius {
                axis = Axis {
                    kind: AxisKind::EdgeB,
                    index: i,
                    separation: s,
                };
                break;
            }
            let limit = if n.dot(perp) >= 0.0 {
                upper_limit
            } else {
                lower_limit
            };
            if (n - limit).dot(normal) < -ANGULAR_SLOP {
                continue;
            }
            if s > axis.separation {
                axis = Axis {
                    kind: AxisKind::EdgeB,
                    index: i,
                    separation: s,
                };
            }
        }
        axis
    };
    if polygon_axis.kind != AxisKind::Unknown && polygon_axis.separation > radius {
        return manifold;
    }
    // Box2D's hysteresis against flipping between axes.
    const RELATIVE_TOL: f32 = 0.98;
    const ABSOLUTE_TOL: f32 = 0.001;
    let primary = if polygon_axis.kind != AxisKind::Unknown
        && polygon_axis.separation > RELATIVE_TOL * edge_axis.separation + ABSOLUTE_TOL
    {
        polygon_axis
    } else {
        edge_axis
    };

    let clip = |v: Vec2, index_a: usize, index_b: usize, type_a, type_b| ClipVertex {
        v,
        id: FeatureId {
            index_a: index_a as u8,
            index_b: index_b as u8,
            type_a,
            type_b,
        },
    };
    // The incident edge and the reference face (i1, i2, v1, v2, normal).
    let (incident, rf) = if primary.kind == AxisKind::EdgeA {
        manifold.kind = ManifoldKind::FaceA;
        let mut best = 0;
        for i in 1..count {
            if normal.dot(normals[i]) < normal.dot(normals[best]) {
                best = i;
            }
        }
        let next = (best + 1) % count;
        let incident = [
            clip(vertices[best], 0, best, Feature::Face, Feature::Vertex),
            clip(vertices[next], 0, next, Feature::Face, Feature::Vertex),
        ];
        let rf = if front {
            (0, 1, v1, v2, normal1)
        } else {
            (1, 0, v2, v1, -normal1)
        };
        (incident, rf)
    } else {
        manifold.kind = ManifoldKind::FaceB;
        let i = primary.index;
        let incident = [
            clip(v1, 0, i, Feature::Vertex, Feature::Face),
            clip(v2, 0, i, Feature::Vertex, Feature::Face),
        ];
        let i2 = (i + 1) % count;
        (incident, (i, i2, vertices[i], vertices[i2], normals[i]))
    };
    let (i1, i2, rv1, rv2, rnormal) = rf;
    let side1 = Vec2::new(rnormal.y, -rnormal.x);
    let side2 = -side1;
    let Some(clipped) = clip_segment_to_line(&incident, side1, side1.dot(rv1), i1) else {
        return manifold;
    };
    let Some(clipped) = clip_segment_to_line(&clipped, side2, side2.dot(rv2), i2) else {
        return manifold;
    };
    if primary.kind == AxisKind::EdgeA {
        manifold.local_normal = rnormal;
        manifold.local_point = rv1;
    } else {
        manifold.local_normal = polygon.normals[i1];
        manifold.local_point = polygon.vertices[i1];
    }
    for cv in clipped {
        if rnormal.dot(cv.v - rv1) <= radius {
            let point = &mut manifold.points[manifold.point_count];
            if primary.kind == AxisKind::EdgeA {
                point.local_point = xf_b.apply_inverse(cv.v);
                point.id = cv.id;
            } else {
                point.local_point = cv.v;
                point.id = FeatureId {
                    index_a: cv.id.index_b,
                    index_b: cv.id.index_a,
                    type_a: cv.id.type_b,
                    type_b: cv.id.type_a,
                };
            }
            manifold.point_count += 1;
        }
    }
    manifold
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ground() -> Edge {
        Edge {
            v1: Vec2::new(-5.0, 0.0),
            v2: Vec2::new(5.0, 0.0),
        }
    }

    #[test]
    fn a_box_resting_on_an_edge_touches_at_two_points_on_the_edge_face() {
        let square = Polygon::boxed(Vec2::splat(0.5));
        let xf = Transform::new(Vec2::new(0.0, 0.515), 0.0);
        let m = collide_edge_and_polygon(&ground(), &square, &xf);
        assert_eq!(m.point_count, 2);
        assert_eq!(m.kind, ManifoldKind::FaceA);
        let (normal, points) = m.world_points(&xf, POLYGON_RADIUS);
        assert!((normal - Vec2::Y).length() < 1e-6);
        for p in points {
            // Midway between the box's skin (0.005) and the edge's (0.01).
            assert!((p.y - 0.0075).abs() < 1e-6, "{p}");
        }
        // Feature ids stay put as the box moves a little, so impulses carry over.
        let moved = collide_edge_and_polygon(
            &ground(),
            &square,
            &Transform::new(Vec2::new(0.01, 0.514), 0.0),
        );
        assert_eq!(m.points[0].id, moved.points[0].id);
        assert_eq!(m.points[1].id, moved.points[1].id);
    }

    #[test]
    fn a_box_beyond_both_skins_makes_no_points() {
        let square = Polygon::boxed(Vec2::splat(0.5));
        let xf = Transform::new(Vec2::new(0.0, 0.5201), 0.0);
        assert_eq!(
            collide_edge_and_polygon(&ground(), &square, &xf).point_count,
            0
        );
        let xf = Transform::new(Vec2::new(0.0, 0.519), 0.0);
        assert_eq!(
            collide_edge_and_polygon(&ground(), &square, &xf).point_count,
            2
        );
    }

    #[test]
    fn a_tilted_box_touches_with_its_corner() {
        let square = Polygon::boxed(Vec2::splat(0.5));
        let corner = 0.5 * std::f32::consts::SQRT_2;
        let xf = Transform::new(Vec2::new(0.0, corner + 0.01), std::f32::consts::FRAC_PI_4);
        let m = collide_edge_and_polygon(&ground(), &square, &xf);
        assert_eq!(m.point_count, 1);
        let (_, points) = m.world_points(&xf, POLYGON_RADIUS);
        assert!(points[0].x.abs() < 1e-6 && (points[0].y - 0.005).abs() < 1e-6);
    }

    #[test]
    fn polygon_vertices_start_at_the_rightmost_lowest() {
        let pts = [
            Vec2::new(-1.0, 1.0),
            Vec2::new(-1.0, -1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(1.0, 0.0),
        ];
        let p = Polygon::new(&pts);
        assert_eq!(p.vertices[0], Vec2::new(1.0, -1.0));
        assert_eq!(p.vertices[1], Vec2::new(1.0, 0.0));
        assert_eq!(p.vertices.len(), 4);
        assert!((p.normals[0] - Vec2::X).length() < 1e-6);
    }

    /// A 2 m × 1 m box of density 3 away from the origin: mass 6 at the box's centre, the
    /// inertia about the body origin m(w² + h²)/12 + m|c|², the centroid at the centre.
    #[test]
    fn an_offset_box_has_its_closed_form_mass() {
        let p = Polygon::new(&[
            Vec2::new(1.0, 1.0),
            Vec2::new(3.0, 1.0),
            Vec2::new(3.0, 2.0),
            Vec2::new(1.0, 2.0),
        ]);
        let m = p.mass(3.0);
        let center = Vec2::new(2.0, 1.5);
        assert!((m.mass - 6.0).abs() < 1e-5, "{}", m.mass);
        assert!((m.center - center).length() < 1e-6, "{}", m.center);
        let about_origin = 6.0 * (4.0 + 1.0) / 12.0 + 6.0 * center.length_squared();
        assert!((m.inertia - about_origin).abs() < 1e-4, "{}", m.inertia);
        assert!((p.centroid - center).length() < 1e-6, "{}", p.centroid);
    }
}
