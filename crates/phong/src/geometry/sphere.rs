//! The sphere `|p − c| = r`.

use crate::math::{Interval, Ray, Vec3};

/// A sphere of `radius` about `center`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    /// `c`.
    pub center: Vec3,
    /// `r > 0`.
    pub radius: f64,
}

impl Sphere {
    /// The first `t` in `interval` where `|o + t·d − c| = r`, for a unit direction `d`.
    ///
    /// With `oc = o − c` and `b = oc·d`, the roots are `t = −b ± √(r² − |oc − b·d|²)`.
    /// The discriminant is taken from `|oc − b·d|²` rather than `b² − |oc|² + r²` so that it
    /// does not cancel for far-away spheres, and the near root is computed as `c/q`
    /// (Ray Tracing Gems, ch. 7) so that it does not cancel when the ray starts on the sphere.
    #[inline]
    pub fn intersect(&self, ray: &Ray, interval: Interval) -> Option<f64> {
        let oc = ray.origin - self.center;
        let b = oc.dot(ray.direction);
        let c = oc.length_squared() - self.radius * self.radius;
        // Outside the sphere and moving away from it: both roots are negative.
        if c > 0.0 && b > 0.0 {
            return None;
        }
        let off_axis = oc - b * ray.direction;
        let discriminant = self.radius * self.radius - off_axis.length_squared();
        if discriminant < 0.0 {
            return None;
        }
        let root = discriminant.sqrt();
        let q = if b > 0.0 { -b - root } else { -b + root };
        if q == 0.0 {
            return None;
        }
        let (t_a, t_b) = (c / q, q);
        let (near, far) = if t_a <= t_b { (t_a, t_b) } else { (t_b, t_a) };
        if interval.surrounds(near) {
            Some(near)
        } else if interval.surrounds(far) {
            Some(far)
        } else {
            None
        }
    }

    /// The outward unit normal `(p − c)/r`.
    pub fn normal_at(&self, p: Vec3) -> Vec3 {
        ((p - self.center) / self.radius).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_sphere_at(z: f64) -> Sphere {
        Sphere {
            center: Vec3::new(0.0, 0.0, z),
            radius: 1.0,
        }
    }

    #[test]
    fn a_ray_aimed_at_the_centre_hits_the_near_side() {
        let ray = Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(
            unit_sphere_at(-5.0).intersect(&ray, Interval::POSITIVE),
            Some(4.0)
        );
    }

    #[test]
    fn a_ray_from_inside_hits_the_far_side() {
        let ray = Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(
            unit_sphere_at(0.0).intersect(&ray, Interval::POSITIVE),
            Some(1.0)
        );
    }

    #[test]
    fn a_ray_that_passes_by_misses() {
        let ray = Ray::new(Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(
            unit_sphere_at(-5.0).intersect(&ray, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn a_sphere_behind_the_ray_is_not_seen() {
        let ray = Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(
            unit_sphere_at(-5.0).intersect(&ray, Interval::POSITIVE),
            None
        );
    }

    #[test]
    fn an_off_centre_hit_is_where_the_equation_says() {
        // Ray along −z at height y = 0.6: the sphere surface there has z = −5 + 0.8.
        let ray = Ray::new(Vec3::new(0.0, 0.6, 0.0), Vec3::new(0.0, 0.0, -1.0));
        let t = unit_sphere_at(-5.0)
            .intersect(&ray, Interval::POSITIVE)
            .unwrap();
        assert!((t - 4.2).abs() < 1e-12);
        let normal = unit_sphere_at(-5.0).normal_at(ray.at(t));
        assert!((normal - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-12);
    }

    #[test]
    fn a_far_away_sphere_is_hit_precisely() {
        let sphere = Sphere {
            center: Vec3::new(0.0, 0.0, -1e6),
            radius: 1.0,
        };
        let ray = Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
        let t = sphere.intersect(&ray, Interval::POSITIVE).unwrap();
        assert_eq!(t, 1e6 - 1.0);
    }
}
