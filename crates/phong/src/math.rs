//! Vectors, rays and parameter intervals: the vocabulary every other module speaks.
//!
//! All geometry is in `f64` (glam's `DVec3`): the renderer is a reference for other people's
//! shaders, so it keeps every step of the equation at double precision and rounds once, when
//! the pixel is encoded. Nothing here knows about materials, lights or scenes.

pub use glam::DVec3 as Vec3;
use wide::f64x4;

/// Four vectors coordinate by coordinate, for the code that works on four lanes at once:
/// lane `k` of each value is vector `k`'s.
pub type Vectors4 = (f64x4, f64x4, f64x4);

/// The vectors `vector(0)`, …, `vector(3)` as [`Vectors4`].
#[inline(always)]
pub fn four_vectors(vector: impl Fn(usize) -> Vec3) -> Vectors4 {
    let v: [Vec3; 4] = std::array::from_fn(vector);
    (
        f64x4::from(v.map(|v| v.x)),
        f64x4::from(v.map(|v| v.y)),
        f64x4::from(v.map(|v| v.z)),
    )
}

/// The SIMD mask of the lanes whose bits are set in `bits` (of the lowest four).
pub fn mask_of(bits: u32) -> f64x4 {
    /// Every mask of four lanes, by its bits: one load instead of a loop.
    const MASKS: [[u64; 4]; 16] = {
        let mut masks = [[0; 4]; 16];
        let mut bits = 0;
        while bits < 16 {
            let mut k = 0;
            while k < 4 {
                if bits & (1 << k) != 0 {
                    masks[bits][k] = u64::MAX;
                }
                k += 1;
            }
            bits += 1;
        }
        masks
    };
    wide::bytemuck::cast(MASKS[(bits & 0xF) as usize])
}

/// A half-line `origin + t·direction`. `direction` is unit length wherever the renderer makes one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Which way it goes (unit length).
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction` (which should be unit length).
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        debug_assert!(origin.is_finite() && direction.is_finite());
        Self { origin, direction }
    }

    /// The point at parameter `t`: `origin + t·direction`.
    pub fn at(&self, t: f64) -> Vec3 {
        self.origin + t * self.direction
    }
}

/// A range of ray parameters `t`. [`Interval::surrounds`] is the open test used for hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
}

impl Interval {
    /// The interval `(min, max)`.
    pub const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// Every positive `t`: what a camera or mirror ray may see (SPEC §2: only `t > 0` is visible).
    pub const POSITIVE: Self = Self::new(0.0, f64::INFINITY);

    /// `min < t < max`: strictly inside.
    pub fn surrounds(&self, t: f64) -> bool {
        self.min < t && t < self.max
    }
}

/// An axis-aligned box, used for the scene's size (ray offsets) and for the BVH.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Self = Self {
        min: Vec3::splat(f64::INFINITY),
        max: Vec3::splat(f64::NEG_INFINITY),
    };

    /// The box that holds `self` and the point `p`.
    pub fn including(self, p: Vec3) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The box that holds both boxes.
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// True when nothing has been added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// Length of the diagonal; 0 for an empty box or a single point.
    pub fn diagonal_length(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            (self.max - self.min).length()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_at_t_is_origin_plus_t_times_direction() {
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(ray.at(2.5), Vec3::new(1.0, 2.0, 0.5));
    }

    #[test]
    fn surrounds_excludes_both_ends() {
        let interval = Interval::new(0.0, 1.0);
        assert!(!interval.surrounds(0.0));
        assert!(interval.surrounds(0.5));
        assert!(!interval.surrounds(1.0));
    }

    #[test]
    fn a_box_grows_to_hold_its_points() {
        let aabb = Aabb::EMPTY
            .including(Vec3::ZERO)
            .including(Vec3::new(3.0, 4.0, 0.0));
        assert_eq!(aabb.diagonal_length(), 5.0);
        assert_eq!(Aabb::EMPTY.diagonal_length(), 0.0);
    }
}
