//! Box2D 2.3's narrow phase for the one pair the lander has: a terrain edge (no ghost
//! vertices, as Gymnasium creates them) against a convex polygon (the lander or a leg).
//! `b2CollideEdgeAndPolygon`'s collider, its feature ids (which carry the impulses from one
//! step to the next) and `b2WorldManifold`'s contact points.
use glam::DVec2;

use super::{ANGULAR_SLOP, POLYGON_RADIUS};

/// A body's pose as Box2D keeps it: the origin `p` and the rotation `q` (cos, sin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub p: DVec2,
    pub q: DVec2,
}

impl Transform {
    pub fn new(p: DVec2, angle: f64) -> Self {
        Transform {
            p,
            q: DVec2::from_angle(angle),
        }
    }

    /// A local point in world coordinates.
    pub fn apply(&self, v: DVec2) -> DVec2 {
        self.q.rotate(v) + self.p
    }

    /// A world point in local coordinates.
    pub fn apply_inverse(&self, v: DVec2) -> DVec2 {
        self.rotate_inverse(v - self.p)
    }

    /// A world direction in local axes.
    pub fn rotate_inverse(&self, v: DVec2) -> DVec2 {
        DVec2::new(self.q.x, -self.q.y).rotate(v)
    }
}

/// A convex polygon in its body's frame, ordered and with normals as `b2PolygonShape::Set`
/// leaves them.
#[derive(Clone, Debug)]
pub struct Polygon {
    pub vertices: Vec<DVec2>,
    pub normals: Vec<DVec2>,
    pub centroid: DVec2,
}

impl Polygon {
    /// `b2PolygonShape::Set`: the hull is wrapped counter-clockwise from the rightmost vertex
    /// (the lowest of equals), which fixes the feature indices Box2D matches impulses by.
    pub fn new(points: &[DVec2], centroid: DVec2) -> Self {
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
        let vertices: Vec<DVec2> = hull.iter().map(|&i| points[i]).collect();
        let normals = (0..vertices.len())
            .map(|i| {
                let edge = vertices[(i + 1) % vertices.len()] - vertices[i];
                DVec2::new(edge.y, -edge.x).normalize()
            })
            .collect();
        Polygon {
            vertices,
            normals,
            centroid,
        }
    }

    /// `b2PolygonShape::SetAsBox`.
    pub fn boxed(half: DVec2) -> Self {
        Polygon {
            vertices: vec![
                DVec2::new(-half.x, -half.y),
                DVec2::new(half.x, -half.y),
                half,
                DVec2::new(-half.x, half.y),
            ],
            normals: vec![
                DVec2::new(0.0, -1.0),
                DVec2::new(1.0, 0.0),
                DVec2::new(0.0, 1.0),
                DVec2::new(-1.0, 0.0),
            ],
            centroid: DVec2::ZERO,
        }
    }

    /// The bounding box at `xf`, grown by the skin (`b2PolygonShape::ComputeAABB`).
    pub fn aabb(&self, xf: &Transform) -> Aabb {
        let mut lower = DVec2::splat(f64::INFINITY);
        let mut upper = DVec2::splat(f64::NEG_INFINITY);
        for &v in &self.vertices {
            let w = xf.apply(v);
            lower = lower.min(w);
            upper = upper.max(w);
        }
        Aabb { lower, upper }.grown(POLYGON_RADIUS)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub lower: DVec2,
    pub upper: DVec2,
}

impl Aabb {
    pub fn grown(self, r: f64) -> Aabb {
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
    pub v1: DVec2,
    pub v2: DVec2,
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
    pub local_point: DVec2,
    pub normal_impulse: f64,
    pub tangent_impulse: f64,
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
    pub local_normal: DVec2,
    pub local_point: DVec2,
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
    pub fn world_points(&self, xf_b: &Transform, radius: f64) -> (DVec2, [DVec2; 2]) {
        let mut points = [DVec2::ZERO; 2];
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
    v: DVec2,
    id: FeatureId,
}

/// `b2ClipSegmentToLine`: the part of the segment behind the plane (normal, offset).
fn clip_segment_to_line(
    input: &[ClipVertex; 2],
    normal: DVec2,
    offset: f64,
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
    separation: f64,
}

/// `b2CollideEdgeAndPolygon` for an edge without neighbours: the manifold of `polygon` at
/// `xf_b` against `edge`, empty when they are farther apart than both skins.
pub fn collide_edge_and_polygon(edge: &Edge, polygon: &Polygon, xf_b: &Transform) -> Manifold {
    let mut manifold = Manifold::default();
    let (v1, v2) = (edge.v1, edge.v2);
    let centroid_b = xf_b.apply(polygon.centroid);
    let edge1 = (v2 - v1).normalize();
    let normal1 = DVec2::new(edge1.y, -edge1.x);
    let front = normal1.dot(centroid_b - v1) >= 0.0;
    // Without neighbours the normal may only be the edge's own, on the polygon's side.
    let (normal, lower_limit, upper_limit) = if front {
        (normal1, -normal1, -normal1)
    } else {
        (-normal1, normal1, normal1)
    };
    let vertices: Vec<DVec2> = polygon.vertices.iter().map(|&v| xf_b.apply(v)).collect();
    let normals: Vec<DVec2> = polygon.normals.iter().map(|&n| xf_b.q.rotate(n)).collect();
    let count = vertices.len();
    let radius = 2.0 * POLYGON_RADIUS;

    let edge_axis = Axis {
        kind: AxisKind::EdgeA,
        index: if front { 0 } else { 1 },
        separation: vertices
            .iter()
            .map(|&v| normal.dot(v - v1))
            .fold(f64::MAX, f64::min),
    };
    if edge_axis.separation > radius {
        return manifold;
    }
    let polygon_axis = {
        let mut axis = Axis {
            kind: AxisKind::Unknown,
            index: 0,
            separation: f64::MIN,
        };
        let perp = DVec2::new(-normal.y, normal.x);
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
    const RELATIVE_TOL: f64 = 0.98;
    const ABSOLUTE_TOL: f64 = 0.001;
    let primary = if polygon_axis.kind != AxisKind::Unknown
        && polygon_axis.separation > RELATIVE_TOL * edge_axis.separation + ABSOLUTE_TOL
    {
        polygon_axis
    } else {
        edge_axis
    };

    let clip = |v: DVec2, index_a: usize, index_b: usize, type_a, type_b| ClipVertex {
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
    let side1 = DVec2::new(rnormal.y, -rnormal.x);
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
            v1: DVec2::new(-5.0, 0.0),
            v2: DVec2::new(5.0, 0.0),
        }
    }

    #[test]
    fn a_box_resting_on_an_edge_touches_at_two_points_on_the_edge_face() {
        let square = Polygon::boxed(DVec2::splat(0.5));
        let xf = Transform::new(DVec2::new(0.0, 0.515), 0.0);
        let m = collide_edge_and_polygon(&ground(), &square, &xf);
        assert_eq!(m.point_count, 2);
        assert_eq!(m.kind, ManifoldKind::FaceA);
        let (normal, points) = m.world_points(&xf, POLYGON_RADIUS);
        assert!((normal - DVec2::Y).length() < 1e-12);
        for p in points {
            // Midway between the box's skin (0.005) and the edge's (0.01).
            assert!((p.y - 0.0075).abs() < 1e-12, "{p}");
        }
        // Feature ids stay put as the box moves a little, so impulses carry over.
        let moved = collide_edge_and_polygon(
            &ground(),
            &square,
            &Transform::new(DVec2::new(0.01, 0.514), 0.0),
        );
        assert_eq!(m.points[0].id, moved.points[0].id);
        assert_eq!(m.points[1].id, moved.points[1].id);
    }

    #[test]
    fn a_box_beyond_both_skins_makes_no_points() {
        let square = Polygon::boxed(DVec2::splat(0.5));
        let xf = Transform::new(DVec2::new(0.0, 0.5201), 0.0);
        assert_eq!(
            collide_edge_and_polygon(&ground(), &square, &xf).point_count,
            0
        );
        let xf = Transform::new(DVec2::new(0.0, 0.519), 0.0);
        assert_eq!(
            collide_edge_and_polygon(&ground(), &square, &xf).point_count,
            2
        );
    }

    #[test]
    fn a_tilted_box_touches_with_its_corner() {
        let square = Polygon::boxed(DVec2::splat(0.5));
        let corner = 0.5 * std::f64::consts::SQRT_2;
        let xf = Transform::new(DVec2::new(0.0, corner + 0.01), std::f64::consts::FRAC_PI_4);
        let m = collide_edge_and_polygon(&ground(), &square, &xf);
        assert_eq!(m.point_count, 1);
        let (_, points) = m.world_points(&xf, POLYGON_RADIUS);
        assert!(points[0].x.abs() < 1e-9 && (points[0].y - 0.005).abs() < 1e-9);
    }

    #[test]
    fn polygon_vertices_start_at_the_rightmost_lowest() {
        let pts = [
            DVec2::new(-1.0, 1.0),
            DVec2::new(-1.0, -1.0),
            DVec2::new(1.0, -1.0),
            DVec2::new(1.0, 0.0),
        ];
        let p = Polygon::new(&pts, DVec2::ZERO);
        assert_eq!(p.vertices[0], DVec2::new(1.0, -1.0));
        assert_eq!(p.vertices[1], DVec2::new(1.0, 0.0));
        assert_eq!(p.vertices.len(), 4);
        assert!((p.normals[0] - DVec2::X).length() < 1e-12);
    }
}
