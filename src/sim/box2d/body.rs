//! A rigid body as Box2D's solver keeps it (`b2Body` and its sweep): state, mass, impulses,
//! integration.
use glam::Vec2;

use super::collide::{MassData, Transform};
use super::{MAX_ROTATION, MAX_TRANSLATION};

/// `v` turned by `a` radians.
pub(super) fn rot(a: f32, v: Vec2) -> Vec2 {
    Vec2::from_angle(a).rotate(v)
}

/// One body's state: the centre of mass `c` in world coordinates, as Box2D's solver keeps it,
/// and the force and torque applied since the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    pub c: Vec2,
    pub a: f32,
    pub v: Vec2,
    pub w: f32,
    pub inv_mass: f32,
    pub inv_i: f32,
    pub local_center: Vec2,
    pub force: Vec2,
    pub torque: f32,
}

impl BodyState {
    /// A body at rest with its origin at `origin`, given its one fixture's mass
    /// (`b2Body::ResetMassData`).
    pub fn new(origin: Vec2, angle: f32, fixture: &MassData) -> Self {
        let inv_mass = 1.0 / fixture.mass;
        let local_center = fixture.mass * fixture.center * inv_mass;
        let inertia = fixture.inertia - fixture.mass * local_center.dot(local_center);
        BodyState {
            c: Transform::new(origin, angle).apply(local_center),
            a: angle,
            v: Vec2::ZERO,
            w: 0.0,
            inv_mass,
            inv_i: 1.0 / inertia,
            local_center,
            force: Vec2::ZERO,
            torque: 0.0,
        }
    }

    pub fn origin(&self) -> Vec2 {
        self.c - rot(self.a, self.local_center)
    }

    /// The body's pose, as `b2Body::SynchronizeTransform` sets it from the sweep.
    pub fn transform(&self) -> Transform {
        Transform::new(self.origin(), self.a)
    }

    /// `b2Body::ApplyLinearImpulse`.
    pub fn apply_linear_impulse(&mut self, impulse: Vec2, point: Vec2) {
        self.v += self.inv_mass * impulse;
        self.w += self.inv_i * (point - self.c).perp_dot(impulse);
    }

    /// Moves the body on at its velocity, which Box2D first caps at 2 m and 90° a step.
    pub fn integrate(&mut self, dt: f32) {
        let translation = dt * self.v;
        if translation.dot(translation) > MAX_TRANSLATION * MAX_TRANSLATION {
            self.v *= MAX_TRANSLATION / translation.length();
        }
        let r = dt * self.w;
        if r * r > MAX_ROTATION * MAX_ROTATION {
            self.w *= MAX_ROTATION / r.abs();
        }
        self.c += dt * self.v;
        self.a += dt * self.w;
    }
}
