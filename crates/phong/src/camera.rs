//! The camera and the pixel convention (SPEC §2): which ray belongs to which pixel.
//!
//! ```text
//! forward = normalize(look_at − position)     right = normalize(forward × up)
//! true_up = right × forward                    a = width / height
//! sx = 2(x + 0.5)/width − 1                    sy = 1 − 2(y + 0.5)/height
//! perspective:  origin = position,  direction = normalize(forward + sx·tan(fov_y/2)·a·right
//!                                                                 + sy·tan(fov_y/2)·true_up)
//! orthographic: origin = position + sx·(h/2)·a·right + sy·(h/2)·true_up,  direction = forward
//! ```
//!
//! Pixel `(x, y)` counts `x` rightwards and `y` downwards from the top-left corner; `(0.5, 0.5)`
//! inside a pixel is its centre. Right-handed world; angles in the scene file are degrees.

use crate::math::{Ray, Vec3};

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole camera with vertical field of view `fov_y` (degrees).
    Perspective {
        /// Vertical field of view, degrees, in (0, 180).
        fov_y_degrees: f64,
    },
    /// Parallel rays; `ortho_height` is the world height of the view.
    Orthographic {
        /// World height of the view, > 0.
        ortho_height: f64,
    },
}

/// A camera with an orthonormal frame, ready to make primary rays.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// The eye.
    pub position: Vec3,
    /// `forward = normalize(look_at − position)`.
    pub forward: Vec3,
    /// `right = normalize(forward × up)`.
    pub right: Vec3,
    /// `true_up = right × forward`.
    pub true_up: Vec3,
    /// Perspective or orthographic.
    pub projection: Projection,
    /// `tan(fov_y/2)`, computed once (perspective only).
    tan_half_fov_y: f64,
}

/// Why a camera cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CameraError {
    /// `look_at` equals `position`.
    #[error("look_at is the same point as position, so there is no view direction")]
    NoViewDirection,
    /// `up` is zero or parallel to `forward`.
    #[error("up is parallel to the view direction (look_at − position), so the image has no up")]
    UpParallelToView,
}

impl Camera {
    /// The camera at `position` looking at `look_at`, with `up` (any length, not parallel to
    /// the view direction).
    ///
    /// # Errors
    /// [`CameraError`] when the frame is degenerate.
    pub fn look_at(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        projection: Projection,
    ) -> Result<Self, CameraError> {
        let forward = (look_at - position)
            .try_normalize()
            .ok_or(CameraError::NoViewDirection)?;
        let right = forward
            .cross(up)
            .try_normalize()
            .ok_or(CameraError::UpParallelToView)?;
        let true_up = right.cross(forward);
        let tan_half_fov_y = match projection {
            Projection::Perspective { fov_y_degrees } => (fov_y_degrees.to_radians() / 2.0).tan(),
            Projection::Orthographic { .. } => 0.0,
        };
        Ok(Self {
            position,
            forward,
            right,
            true_up,
            projection,
            tan_half_fov_y,
        })
    }

    /// The ray through the image point `(px, py)`, in pixels from the top-left corner of a
    /// `width × height` image: `(x + 0.5, y + 0.5)` is the centre of pixel `(x, y)`.
    pub fn ray_through(&self, px: f64, py: f64, width: u32, height: u32) -> Ray {
        let (width, height) = (f64::from(width), f64::from(height));
        let aspect = width / height;
        let sx = 2.0 * px / width - 1.0;
        let sy = 1.0 - 2.0 * py / height;
        match self.projection {
            Projection::Perspective { .. } => {
                let tan_half = self.tan_half_fov_y;
                let direction = self.forward
                    + sx * tan_half * aspect * self.right
                    + sy * tan_half * self.true_up;
                Ray::new(self.position, direction.normalize())
            }
            Projection::Orthographic { ortho_height } => {
                let half = ortho_height / 2.0;
                let origin =
                    self.position + sx * half * aspect * self.right + sy * half * self.true_up;
                Ray::new(origin, self.forward)
            }
        }
    }

    /// `tan(fov_y / 2)` of a perspective camera (0 for an orthographic one).
    pub(crate) fn tan_half_fov_y(&self) -> f64 {
        self.tan_half_fov_y
    }

    /// The ray through the centre of pixel `(x, y)`.
    pub fn pixel_center_ray(&self, x: u32, y: u32, width: u32, height: u32) -> Ray {
        self.ray_through(f64::from(x) + 0.5, f64::from(y) + 0.5, width, height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn perspective(fov_y_degrees: f64) -> Camera {
        Camera::look_at(
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::Y,
            Projection::Perspective { fov_y_degrees },
        )
        .unwrap()
    }

    #[test]
    fn the_frame_is_right_handed_and_orthonormal() {
        let camera = perspective(45.0);
        assert_eq!(camera.forward, Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(camera.right, Vec3::X);
        assert_eq!(camera.true_up, Vec3::Y);
    }

    #[test]
    fn up_need_not_be_unit_or_perpendicular() {
        let camera = Camera::look_at(
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(0.0, 5.0, 3.0),
            Projection::Perspective {
                fov_y_degrees: 45.0,
            },
        )
        .unwrap();
        assert!((camera.true_up - Vec3::Y).length() < 1e-15);
    }

    #[test]
    fn up_parallel_to_the_view_is_refused() {
        let error = Camera::look_at(
            Vec3::ZERO,
            Vec3::new(0.0, -2.0, 0.0),
            Vec3::Y,
            Projection::Perspective {
                fov_y_degrees: 45.0,
            },
        );
        assert_eq!(error, Err(CameraError::UpParallelToView));
    }

    #[test]
    fn the_centre_of_an_odd_image_looks_straight_ahead() {
        let ray = perspective(45.0).pixel_center_ray(1, 1, 3, 3);
        assert_eq!(ray.direction, Vec3::new(0.0, 0.0, -1.0));
    }

    #[test]
    fn a_corner_pixel_centre_follows_the_formula() {
        // 2×2 image, fov 90°: tan 45° = 1, a = 1. Pixel (0,0): sx = −0.5, sy = 0.5.
        // direction = normalize((0,0,−1) + (−0.5, 0, 0) + (0, 0.5, 0)) = (−0.5, 0.5, −1)/√1.5.
        let ray = perspective(90.0).pixel_center_ray(0, 0, 2, 2);
        let expected = Vec3::new(-0.5, 0.5, -1.0) / 1.5f64.sqrt();
        assert!((ray.direction - expected).length() < 1e-15);
        assert_eq!(ray.origin, Vec3::ZERO);
    }

    #[test]
    fn the_aspect_ratio_widens_the_horizontal_view() {
        // 4×2 image, fov 90°: a = 2. Pixel (3,1): sx = 0.75, sy = −0.5.
        // direction ∝ (0.75·1·2, −0.5, −1) = (1.5, −0.5, −1).
        let ray = perspective(90.0).pixel_center_ray(3, 1, 4, 2);
        let expected = Vec3::new(1.5, -0.5, -1.0).normalize();
        assert!((ray.direction - expected).length() < 1e-15);
    }

    #[test]
    fn orthographic_rays_are_parallel_and_offset() {
        let camera = Camera::look_at(
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::ZERO,
            Vec3::Y,
            Projection::Orthographic { ortho_height: 4.0 },
        )
        .unwrap();
        // 2×2 image: pixel (1,0) has sx = 0.5, sy = 0.5; half height 2, a = 1.
        // origin = (0,0,5) + 0.5·2·(1,0,0) + 0.5·2·(0,1,0) = (1, 1, 5).
        let ray = camera.pixel_center_ray(1, 0, 2, 2);
        assert_eq!(ray.origin, Vec3::new(1.0, 1.0, 5.0));
        assert_eq!(ray.direction, Vec3::new(0.0, 0.0, -1.0));
    }
}
