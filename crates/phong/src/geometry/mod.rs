//! Surfaces a ray can hit: analytic spheres and planes, and triangle meshes.
//!
//! Each shape answers: where does a ray first meet it inside an interval (and, for a mesh,
//! on which triangle and where on it), and does a ray meet it at all (for shadows). Shapes
//! know nothing of materials or lights.

pub mod mesh;
mod plane;
mod sphere;
pub mod transform;
pub mod triangle;

pub use mesh::{Mesh, MeshShading};
pub use plane::Plane;
pub use sphere::Sphere;
pub use transform::Transform;

use crate::math::{Aabb, Interval, Ray, Vec3};

/// A closed set of shapes, dispatched with `match` (no `dyn` on the hot path).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A triangle mesh with its own BVH.
    Mesh(Box<Mesh>),
}

/// Where a ray met a shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    /// The ray parameter.
    pub t: f64,
    /// The triangle of a mesh (0 for other shapes).
    pub primitive: u32,
    /// The barycentric weights on that triangle (unused for other shapes).
    pub barycentric: [f64; 3],
}

impl ShapeHit {
    fn analytic(t: f64) -> Self {
        Self {
            t,
            primitive: 0,
            barycentric: [0.0; 3],
        }
    }
}

impl Shape {
    /// The first hit of `ray` with the shape with `t` in `interval` (open).
    #[inline]
    pub fn intersect(&self, ray: &Ray, interval: Interval) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(sphere) => sphere.intersect(ray, interval).map(ShapeHit::analytic),
            Shape::Plane(plane) => plane.intersect(ray, interval).map(ShapeHit::analytic),
            Shape::Mesh(mesh) => mesh.intersect(ray, interval).map(|(t, hit)| ShapeHit {
                t: hit.t,
                primitive: t as u32,
                barycentric: hit.barycentric,
            }),
        }
    }

    /// Whether `ray` meets the shape with `t` in `interval`.
    #[inline]
    pub fn occludes(&self, ray: &Ray, interval: Interval) -> bool {
        match self {
            Shape::Sphere(sphere) => sphere.intersect(ray, interval).is_some(),
            Shape::Plane(plane) => plane.intersect(ray, interval).is_some(),
            Shape::Mesh(mesh) => mesh.occludes(ray, interval),
        }
    }

    /// The box around the shape, or `None` for an unbounded plane.
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(sphere) => Some(
                Aabb::EMPTY
                    .including(sphere.center - Vec3::splat(sphere.radius))
                    .including(sphere.center + Vec3::splat(sphere.radius)),
            ),
            Shape::Plane(_) => None,
            Shape::Mesh(mesh) => Some(mesh.bounds()),
        }
    }

    /// A box around the shape's finite part, for the scene's size: the bounds, or the
    /// plane's anchor point (a plane is infinite; its point still tells where the scene is).
    pub fn extent(&self) -> Aabb {
        match self {
            Shape::Plane(plane) => Aabb::EMPTY.including(plane.point),
            other => other.bounds().unwrap_or(Aabb::EMPTY),
        }
    }

    /// The name of the kind of shape, as the scene file spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere(_) => "sphere",
            Shape::Plane(_) => "plane",
            Shape::Mesh(_) => "mesh",
        }
    }
}
