//! Surfaces a ray can hit: analytic spheres and planes (triangle meshes come with `mesh`).
//!
//! Each shape answers two questions: at which `t` does a ray first meet it inside an interval,
//! and what is its geometric normal at a point. Shapes know nothing of materials or lights.

mod plane;
mod sphere;

pub use plane::Plane;
pub use sphere::Sphere;

use crate::math::{Aabb, Interval, Ray, Vec3};

/// A closed set of shapes, dispatched with `match` (no `dyn` on the hot path).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
}

impl Shape {
    /// The smallest `t` in `interval` (open) at which `ray` meets the shape.
    #[inline]
    pub fn intersect(&self, ray: &Ray, interval: Interval) -> Option<f64> {
        match self {
            Shape::Sphere(sphere) => sphere.intersect(ray, interval),
            Shape::Plane(plane) => plane.intersect(ray, interval),
        }
    }

    /// The unit geometric normal at a point `p` on the surface (outward for a sphere).
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        match self {
            Shape::Sphere(sphere) => sphere.normal_at(p),
            Shape::Plane(plane) => plane.normal,
        }
    }

    /// A box around the shape's finite part: the sphere's box, or the plane's anchor point
    /// (a plane is infinite; its point still tells how large the scene is).
    pub fn extent(&self) -> Aabb {
        match self {
            Shape::Sphere(sphere) => Aabb::EMPTY
                .including(sphere.center - Vec3::splat(sphere.radius))
                .including(sphere.center + Vec3::splat(sphere.radius)),
            Shape::Plane(plane) => Aabb::EMPTY.including(plane.point),
        }
    }

    /// The name of the kind of shape, as the scene file spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere(_) => "sphere",
            Shape::Plane(_) => "plane",
        }
    }
}
