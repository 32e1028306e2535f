//! Watertight ray/triangle intersection (Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2013).
//!
//! The ray is sheared so that it runs along +z from the origin; the triangle's corners are
//! transformed the same way, and the hit is decided by the signs of three 2-D edge functions.
//! Two triangles that share an edge compute that edge's function from the same two corners in
//! the same way, so a ray through the edge is never missed by both: closed meshes have no
//! cracks. Everything is in `f64`.

use crate::math::{Interval, Ray, Vec3};

/// A ray prepared for triangle tests: the axis permutation and shear of Woop et al.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3,
    axes: [usize; 3],
    shear: Vec3,
}

impl ShearedRay {
    /// Prepares `ray`: `kz` is the axis along which the direction is largest, `kx`, `ky` the
    /// other two (swapped when `d[kz] < 0`, to keep the winding).
    pub fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let kz = d.abs().max_position();
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Self {
            origin: ray.origin,
            axes: [kx, ky, kz],
            shear: Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
        }
    }
}

/// Where a ray meets a triangle: `t` and the barycentric weights of its three corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// The ray parameter.
    pub t: f64,
    /// Weights `(b0, b1, b2)` of corners `p0, p1, p2`; they sum to 1.
    pub barycentric: [f64; 3],
}

/// The hit of the prepared ray with the triangle `(p0, p1, p2)`, if `t` is inside `interval`.
/// Either side of the triangle counts: meshes are two-sided.
#[inline]
pub fn intersect_triangle(
    ray: &ShearedRay,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
    interval: Interval,
) -> Option<TriangleHit> {
    let [kx, ky, kz] = ray.axes;
    let a = p0 - ray.origin;
    let b = p1 - ray.origin;
    let c = p2 - ray.origin;
    // Shear and scale the corners into the ray's frame.
    let (ax, ay) = (a[kx] - ray.shear.x * a[kz], a[ky] - ray.shear.y * a[kz]);
    let (bx, by) = (b[kx] - ray.shear.x * b[kz], b[ky] - ray.shear.y * b[kz]);
    let (cx, cy) = (c[kx] - ray.shear.x * c[kz], c[ky] - ray.shear.y * c[kz]);
    // Scaled barycentric coordinates: edge functions of the three edges. Opposite signs
    // of `u` and `v` already mean a miss (most tests miss), so `w` waits for that check.
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    if (u < 0.0 && v > 0.0) || (u > 0.0 && v < 0.0) {
        return None;
    }
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let determinant = u + v + w;
    if determinant == 0.0 {
        return None;
    }
    let (az, bz, cz) = (
        ray.shear.z * a[kz],
        ray.shear.z * b[kz],
        ray.shear.z * c[kz],
    );
    let t = (u * az + v * bz + w * cz) / determinant;
    if !interval.surrounds(t) {
        return None;
    }
    Some(TriangleHit {
        t,
        barycentric: [u / determinant, v / determinant, w / determinant],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down(x: f64, z: f64) -> Ray {
        Ray::new(Vec3::new(x, 5.0, z), Vec3::new(0.0, -1.0, 0.0))
    }

    const P0: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    const P1: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const P2: Vec3 = Vec3::new(0.0, 0.0, 1.0);

    #[test]
    fn a_ray_through_the_inside_hits_with_the_right_weights() {
        // Point (0.25, 0, 0.5) = 0.25·p0 + 0.25·p1 + 0.5·p2; from y = 5 straight down t = 5.
        let ray = ShearedRay::new(&down(0.25, 0.5));
        let hit = intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE).unwrap();
        assert_eq!(hit.t, 5.0);
        for (got, want) in hit.barycentric.iter().zip([0.25, 0.25, 0.5]) {
            assert!((got - want).abs() < 1e-15);
        }
    }

    #[test]
    fn both_windings_are_hit() {
        let ray = ShearedRay::new(&down(0.2, 0.2));
        assert!(intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE).is_some());
        assert!(intersect_triangle(&ray, P0, P2, P1, Interval::POSITIVE).is_some());
    }

    #[test]
    fn a_ray_outside_misses() {
        let ray = ShearedRay::new(&down(0.8, 0.8));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_of_the_two_triangles() {
        // The square [0,1]² split along its diagonal; rays through points of the diagonal.
        let q = Vec3::new(1.0, 0.0, 1.0);
        for i in 1..100 {
            let s = f64::from(i) / 100.0;
            let ray = ShearedRay::new(&down(s, 1.0 - s));
            let first = intersect_triangle(&ray, P0, P1, P2, Interval::POSITIVE);
            let second = intersect_triangle(&ray, P1, q, P2, Interval::POSITIVE);
            assert!(
                first.is_some() || second.is_some(),
                "slipped through at s = {s}"
            );
        }
    }

    #[test]
    fn a_degenerate_triangle_is_never_hit() {
        let ray = ShearedRay::new(&down(0.5, 0.0));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P1, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn hits_outside_the_interval_are_ignored() {
        let ray = ShearedRay::new(&down(0.2, 0.2));
        assert_eq!(
            intersect_triangle(&ray, P0, P1, P2, Interval::new(0.0, 4.0)),
            None
        );
    }
}
