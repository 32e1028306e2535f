//! The object transform of SPEC §3: `p' = R·(S∘p) + T`, scale, then rotate, then translate,
//! with `R = Rz·Ry·Rx` about the fixed world axes (degrees, right-handed). Normals transform
//! by the inverse transpose, `R·(S⁻¹∘n)`, and are renormalised.

use glam::{DMat3, DQuat, EulerRot};

use crate::math::Vec3;

/// Scale, rotation (degrees about x, then y, then z) and translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// `S`, per axis; every component > 0.
    pub scale: Vec3,
    /// Rotation angles in degrees about the world x, y and z axes, applied in that order.
    pub rotate_degrees: Vec3,
    /// `T`.
    pub translate: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            scale: Vec3::ONE,
            rotate_degrees: Vec3::ZERO,
            translate: Vec3::ZERO,
        }
    }
}

impl Transform {
    /// `R = Rz·Ry·Rx`.
    pub fn rotation(&self) -> DMat3 {
        let r = self.rotate_degrees;
        // EulerRot::ZYX composes Rz·Ry·Rx: x is applied first, about the fixed world axes.
        DMat3::from_quat(DQuat::from_euler(
            EulerRot::ZYX,
            r.z.to_radians(),
            r.y.to_radians(),
            r.x.to_radians(),
        ))
    }

    /// A prepared transform, with the rotation matrix computed once.
    pub fn prepare(&self) -> PreparedTransform {
        PreparedTransform {
            rotation: self.rotation(),
            scale: self.scale,
            translate: self.translate,
        }
    }
}

/// A [`Transform`] with its rotation matrix.
#[derive(Clone, Copy, Debug)]
pub struct PreparedTransform {
    rotation: DMat3,
    scale: Vec3,
    translate: Vec3,
}

impl PreparedTransform {
    /// `p' = R·(S∘p) + T`.
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.rotation * (self.scale * p) + self.translate
    }

    /// `n' = normalize(R·(S⁻¹∘n))`, zero when `n` is zero.
    pub fn normal(&self, n: Vec3) -> Vec3 {
        (self.rotation * (n / self.scale)).normalize_or_zero()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn scale_comes_before_rotation_and_translation() {
        // (1,0,0) scaled by 2 → (2,0,0); 90° about z → (0,2,0); + (1,1,1) → (1,3,1).
        let transform = Transform {
            scale: Vec3::splat(2.0),
            rotate_degrees: Vec3::new(0.0, 0.0, 90.0),
            translate: Vec3::ONE,
        };
        assert!(close(
            transform.prepare().point(Vec3::X),
            Vec3::new(1.0, 3.0, 1.0)
        ));
    }

    #[test]
    fn rotations_apply_about_x_then_y_then_z() {
        // y-axis: 90° about x → (0,0,1); then 90° about y → (1,0,0); then 90° about z → (0,1,0).
        let transform = Transform {
            rotate_degrees: Vec3::splat(90.0),
            ..Transform::default()
        };
        assert!(close(transform.prepare().point(Vec3::Y), Vec3::Y));
        // x-axis: Rx leaves it; Ry(90°) → (0,0,−1); Rz leaves it.
        assert!(close(
            transform.prepare().point(Vec3::X),
            Vec3::new(0.0, 0.0, -1.0)
        ));
    }

    #[test]
    fn normals_use_the_inverse_transpose_under_non_uniform_scale() {
        // The plane x + y = 0 has normal (1,1,0)/√2. Scaling x by 2 maps it to x/2 + y = 0,
        // whose normal is (1/2, 1, 0) normalised — not the scaled normal (2, 1, 0).
        let transform = Transform {
            scale: Vec3::new(2.0, 1.0, 1.0),
            ..Transform::default()
        };
        let n = transform.prepare().normal(Vec3::new(1.0, 1.0, 0.0));
        assert!(close(n, Vec3::new(0.5, 1.0, 0.0).normalize()));
    }
}
