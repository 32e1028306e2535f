//! The infinite plane `(p − p0)·n = 0`.

use crate::math::{Interval, Ray, Vec3};

/// The plane through `point` with unit `normal`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    /// `p0`, any point of the plane.
    pub point: Vec3,
    /// `n`, unit length.
    pub normal: Vec3,
}

impl Plane {
    /// `t = (p0 − o)·n / (d·n)`, when the ray is not parallel to the plane and `t` is in
    /// `interval`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, interval: Interval) -> Option<f64> {
        let denominator = ray.direction.dot(self.normal);
        if denominator == 0.0 {
            return None;
        }
        let t = (self.point - ray.origin).dot(self.normal) / denominator;
        interval.surrounds(t).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ground() -> Plane {
        Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
        }
    }

    #[test]
    fn a_ray_down_onto_the_ground_hits_at_its_height() {
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, -1.0, 0.0));
        assert_eq!(ground().intersect(&ray, Interval::POSITIVE), Some(2.0));
    }

    #[test]
    fn a_slanted_ray_hits_at_height_over_cosine() {
        // Down at 60° from the normal: t = 2 / cos 60° = 4.
        let direction = Vec3::new(3f64.sqrt() / 2.0, -0.5, 0.0);
        let ray = Ray::new(Vec3::new(0.0, 2.0, 0.0), direction);
        let t = ground().intersect(&ray, Interval::POSITIVE).unwrap();
        assert!((t - 4.0).abs() < 1e-12);
    }

    #[test]
    fn a_parallel_ray_misses() {
        let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::X);
        assert_eq!(ground().intersect(&ray, Interval::POSITIVE), None);
    }

    #[test]
    fn the_plane_behind_a_ray_is_not_seen() {
        let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        assert_eq!(ground().intersect(&ray, Interval::POSITIVE), None);
    }
}
