//! Culling: which objects a bundle of rays can possibly meet.
//!
//! The primary rays of a tile of the image all pass through a thin pyramid (a prism for the
//! orthographic camera) spanned by the rays through the tile's corners. The shadow rays from
//! the points that tile sees towards one light all lie in a capsule around the segment from
//! those points to the light. An object whose bounding sphere misses that volume cannot be
//! met by any of those rays, so the tile need not test it, and in a scene of a few spheres
//! most tiles are left with one object to test, or none. A mesh is bounded by spheres
//! around 64 patches of its surface rather than by one sphere around its box, so that the
//! shadow rays of the ground beside a model skip it; the sphere around its box is tested
//! first, as most tiles' volumes miss it and then the patches need no test, and then a
//! sphere around each eight neighbouring patches ([`PatchSpheres`]).
//!
//! The tests are conservative, with a margin far above rounding: they may keep an object
//! that no ray meets, but never drop one that a ray meets. So the image is the same, bit for
//! bit, as without culling.

use crate::camera::Camera;
use crate::geometry::{Mesh, Plane};
use crate::math::{Aabb, Vec3};

/// A sphere around an object: what the culling tests use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingSphere {
    /// The centre.
    pub center: Vec3,
    /// The radius.
    pub radius: f64,
}

impl BoundingSphere {
    /// The sphere through the corners of `aabb`.
    pub fn around(aabb: &Aabb) -> Self {
        Self {
            center: midpoint(aabb),
            radius: 0.5 * aabb.diagonal_length(),
        }
    }

    /// The sphere about the middle of the points' box, through the farthest of them.
    fn around_points(points: impl Iterator<Item = Vec3> + Clone) -> Self {
        let aabb = points.clone().fold(Aabb::EMPTY, Aabb::including);
        let center = midpoint(&aabb);
        let radius = points.fold(0.0, |radius: f64, p| radius.max((p - center).length()));
        Self { center, radius }
    }

    /// The sphere about the middle of the spheres' box that holds each of them.
    ///
    /// Its radius is rounded up by a relative 1e-12, far above the rounding of the distances
    /// it is made of, so that every sphere lies inside it as computed: whatever volume meets
    /// one of them, as the culling tests compute it, meets this one too.
    pub fn around_spheres(spheres: &[Self]) -> Self {
        let aabb = spheres.iter().fold(Aabb::EMPTY, |aabb, sphere| {
            let reach = Vec3::splat(sphere.radius);
            aabb.including(sphere.center - reach)
                .including(sphere.center + reach)
        });
        let center = midpoint(&aabb);
        let radius = spheres.iter().fold(0.0, |radius: f64, sphere| {
            radius.max((sphere.center - center).length() + sphere.radius)
        });
        Self {
            center,
            radius: radius * (1.0 + 1e-12),
        }
    }

    /// Spheres around runs of a mesh's triangles, at most `parts` of them: together they
    /// hold every triangle, and hug the surface far closer than one sphere around its box.
    /// The mesh keeps its triangles in BVH order, so each run is a compact patch.
    pub fn around_parts_of(mesh: &Mesh, parts: usize) -> Vec<Self> {
        let triangles = mesh.triangle_count();
        let run = triangles.div_ceil(parts.max(1)).max(1);
        let sphere_of_run = |first: usize| {
            let last = (first + run).min(triangles);
            Self::around_points((first..last).flat_map(|t| mesh.corners(t)))
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            (0..triangles)
                .into_par_iter()
                .step_by(run)
                .map(sphere_of_run)
                .collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            (0..triangles).step_by(run).map(sphere_of_run).collect()
        }
    }
}

/// How culling bounds a mesh: a sphere around its box, spheres around patches of its surface
/// ([`BoundingSphere::around_parts_of`]), and between the two a sphere around each
/// [`PATCHES_PER_GROUP`] neighbouring patches ([`BoundingSphere::around_spheres`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PatchSpheres {
    whole: BoundingSphere,
    groups: Vec<BoundingSphere>,
    patches: Vec<BoundingSphere>,
}

/// Patches per group of [`PatchSpheres`]: a tile whose volume misses the mesh but meets the
/// sphere around its box tests 8 groups and the patches of the groups it meets, instead of
/// all 64 patches (the patch tests were 3 % of a bunny render's instructions).
pub const PATCHES_PER_GROUP: usize = 8;

impl PatchSpheres {
    /// The spheres of `mesh`, with at most `patches` patches.
    pub fn of(mesh: &Mesh, patches: usize) -> Self {
        let patches = BoundingSphere::around_parts_of(mesh, patches);
        Self {
            whole: BoundingSphere::around(&mesh.bounds()),
            groups: patches
                .chunks(PATCHES_PER_GROUP)
                .map(BoundingSphere::around_spheres)
                .collect(),
            patches,
        }
    }

    /// Whether `may_meet` holds for some patch. A group's sphere holds its patches' spheres,
    /// and the box's sphere holds the whole mesh, so a patch that `may_meet` keeps is never
    /// behind a sphere that it drops: the answer is the one of testing every patch.
    pub fn any_may_meet(&self, may_meet: impl Fn(&BoundingSphere) -> bool) -> bool {
        may_meet(&self.whole)
            && self
                .groups
                .iter()
                .zip(self.patches.chunks(PATCHES_PER_GROUP))
                .any(|(group, patches)| may_meet(group) && patches.iter().any(&may_meet))
    }
}

/// The volume the rays through a rectangle of the image pass through: the intersection of
/// the four half-spaces bounded by the planes through neighbouring corner rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    /// A point of each side plane and its unit normal, pointing inwards.
    sides: [(Vec3, Vec3); 4],
    /// How far outside a side a sphere may reach and still be kept.
    margin: f64,
}

impl Frustum {
    /// The frustum of the pixel rectangle `[x0, x1] × [y0, y1]` (in pixel coordinates, as
    /// [`Camera::ray_through`] takes them) of a `width × height` image. `margin` is the slack
    /// for rounding, in scene units.
    pub fn of_pixels(
        camera: &Camera,
        (x0, y0): (f64, f64),
        (x1, y1): (f64, f64),
        (width, height): (u32, u32),
        margin: f64,
    ) -> Self {
        let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
            .map(|(x, y)| camera.ray_through(x, y, width, height));
        let middle = camera.ray_through(0.5 * (x0 + x1), 0.5 * (y0 + y1), width, height);
        let inside = middle.origin + middle.direction;
        let sides = std::array::from_fn(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            // The plane holds ray a and the point one unit along ray b: for a perspective
            // camera that is the plane of the two directions through the eye, for an
            // orthographic one the plane of the shared direction and the two origins.
            let normal = a
                .direction
                .cross(b.origin + b.direction - a.origin)
                .try_normalize()
                // Corner rays too close to span a plane: this side keeps everything.
                .unwrap_or(Vec3::ZERO);
            let inward = if normal.dot(inside - a.origin) < 0.0 {
                -normal
            } else {
                normal
            };
            (a.origin, inward)
        });
        Self { sides, margin }
    }

    /// Whether some ray of the frustum may meet the sphere. Written as "not surely outside",
    /// so that a NaN from overflowing coordinates keeps the sphere.
    pub fn may_meet(&self, sphere: &BoundingSphere) -> bool {
        !self.sides.iter().any(|(point, inward)| {
            inward.dot(sphere.center - *point) < -(sphere.radius + self.margin)
        })
    }
}

/// The volume the shadow rays from a box of surface points towards one light pass through:
/// a capsule of `radius` around the axis from the box's centre towards the light.
///
/// Any point on a segment from a point `p` of the box to the light `L` is `λp + (1−λ)L`,
/// which lies within `λ|p − b| ≤ radius` of the axis point `λb + (1−λ)L`. For a light
/// without a position the segments become rays along `L`, and so does the axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowVolume {
    start: Vec3,
    /// Unit vector from the box towards the light (zero when the light is at the centre).
    axis: Vec3,
    /// How far the axis reaches: to the light, or without end.
    length: f64,
    radius: f64,
}

impl ShadowVolume {
    /// The volume of the rays from the points of `points` towards a light at `position`, or
    /// in direction `to_light` for a light without a position. `slack` widens it: by how far
    /// a shadow ray's start and end may lie off the ideal segment, plus rounding.
    pub fn towards(points: &Aabb, light: LightSource, slack: f64) -> Self {
        let start = midpoint(points);
        let radius = 0.5 * points.diagonal_length() + slack;
        let (axis, length) = match light {
            LightSource::At(position) => {
                let to_light = position - start;
                (to_light.normalize_or_zero(), to_light.length())
            }
            LightSource::Towards(to_light) => (to_light.normalize_or_zero(), f64::INFINITY),
        };
        Self {
            start,
            axis,
            length,
            radius,
        }
    }

    /// Whether some shadow ray of the volume may meet the sphere.
    pub fn may_meet(&self, sphere: &BoundingSphere) -> bool {
        let along = (sphere.center - self.start)
            .dot(self.axis)
            .clamp(0.0, self.length);
        let nearest_on_axis = self.start + along * self.axis;
        let gap = (sphere.center - nearest_on_axis).length() - (sphere.radius + self.radius);
        // "Not surely apart", so that a NaN from overflowing coordinates keeps the sphere.
        gap <= 0.0 || gap.is_nan()
    }

    /// Whether some shadow ray of the volume may meet the plane: unless the whole capsule
    /// lies on one side of it.
    pub fn may_meet_plane(&self, plane: &Plane) -> bool {
        let height = |p: Vec3| (p - plane.point).dot(plane.normal);
        let start = height(self.start);
        let (above, below) = (start > self.radius, start < -self.radius);
        if self.length.is_finite() {
            let end = height(self.start + self.length * self.axis);
            !(above && end > self.radius || below && end < -self.radius)
        } else {
            let climb = self.axis.dot(plane.normal);
            !(above && climb >= 0.0 || below && climb <= 0.0)
        }
    }
}

/// The centre of a box, without overflow for coordinates near `f64::MAX`.
fn midpoint(aabb: &Aabb) -> Vec3 {
    aabb.min + 0.5 * (aabb.max - aabb.min)
}

/// Where a light is, as the shadow volume needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightSource {
    /// A light with a position: point and spot lights.
    At(Vec3),
    /// A light infinitely far away in this direction (`L`): directional lights.
    Towards(Vec3),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;

    fn camera(projection: Projection) -> Camera {
        Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), Vec3::Y, projection).unwrap()
    }

    fn sphere(center: Vec3, radius: f64) -> BoundingSphere {
        BoundingSphere { center, radius }
    }

    #[test]
    fn the_patch_spheres_of_a_mesh_hold_every_triangle_and_hug_it() {
        use crate::geometry::{MeshShading, Transform, mesh::icosphere};
        // A unit icosphere of 1280 triangles, stretched to 4 × 1 × 1 and moved to x = 10.
        let transform = Transform {
            scale: Vec3::new(4.0, 1.0, 1.0),
            translate: Vec3::new(10.0, 0.0, 0.0),
            ..Transform::default()
        };
        let (mesh, _) =
            Mesh::build(&icosphere(3), &transform, MeshShading::Flat, |_| 0, false).unwrap();
        let parts = BoundingSphere::around_parts_of(&mesh, 64);
        // 1280 triangles in runs of ⌈1280 / 64⌉ = 20: exactly 64 parts.
        assert_eq!(parts.len(), 64);
        // Run k holds triangles 20k … 20k + 19; every corner lies in its run's sphere (and so
        // does the whole triangle, the sphere being convex).
        for t in 0..mesh.triangle_count() {
            let part = &parts[t / 20];
            for corner in mesh.corners(t) {
                assert!(
                    (corner - part.center).length() <= part.radius,
                    "triangle {t}"
                );
            }
        }
        // One sphere around the 8 × 2 × 2 box has the radius √(16 + 1 + 1) ≈ 4.24; a patch
        // of 20 neighbouring triangles (in BVH order) is far smaller.
        let whole = BoundingSphere::around(&mesh.bounds());
        assert!((whole.radius - 18f64.sqrt()).abs() < 1e-6);
        assert!(parts.iter().all(|part| part.radius < 0.5 * whole.radius));
        // Fewer triangles than parts: one sphere per triangle.
        let (small, _) =
            Mesh::build(&icosphere(0), &transform, MeshShading::Flat, |_| 0, false).unwrap();
        assert_eq!(BoundingSphere::around_parts_of(&small, 64).len(), 20);
    }

    #[test]
    fn the_groups_of_patches_keep_exactly_what_the_patches_keep() {
        use crate::geometry::{MeshShading, Transform, mesh::icosphere};
        let (mesh, _) = Mesh::build(
            &icosphere(3),
            &Transform::default(),
            MeshShading::Flat,
            |_| 0,
            false,
        )
        .unwrap();
        let spheres = PatchSpheres::of(&mesh, 64);
        // 64 patches in 8 groups of 8, each group's sphere around its patches' spheres.
        assert_eq!((spheres.patches.len(), spheres.groups.len()), (64, 8));
        for (group, patches) in spheres.groups.iter().zip(spheres.patches.chunks(8)) {
            for patch in patches {
                assert!((patch.center - group.center).length() + patch.radius <= group.radius);
            }
        }
        // Thin shadow capsules from points around the sphere of radius 1 towards lights on
        // every side: the groups answer as all the patches do, both ways.
        let (mut kept, mut beside) = (0, 0);
        for i in 0..400 {
            let a = f64::from(i) * 0.37;
            let from = Vec3::new(1.3 * a.cos(), 0.9 * (1.7 * a).sin(), 1.2 * a.sin());
            let light = Vec3::new(-4.0 * (0.3 * a).sin(), 3.0 * a.cos(), 4.0);
            let seen = Aabb::EMPTY
                .including(from)
                .including(from + Vec3::splat(0.01));
            let volume = ShadowVolume::towards(&seen, LightSource::At(light), 1e-6);
            let every_patch = spheres.patches.iter().any(|patch| volume.may_meet(patch));
            assert_eq!(
                spheres.any_may_meet(|sphere| volume.may_meet(sphere)),
                every_patch,
                "capsule {i}"
            );
            match (every_patch, volume.may_meet(&spheres.whole)) {
                (true, _) => kept += 1,
                // Only the patches tell: the capsule passes through the box's sphere.
                (false, true) => beside += 1,
                (false, false) => {}
            }
        }
        assert!(kept > 0 && beside > 0, "kept {kept}, beside {beside}");
    }

    #[test]
    fn a_tile_keeps_the_sphere_it_looks_at_and_drops_one_beside_it() {
        // fov 90°, 100×100 image: the left half of the image sees x < 0 at z = −1.
        let camera = camera(Projection::Perspective {
            fov_y_degrees: 90.0,
        });
        let left_half = Frustum::of_pixels(&camera, (0.0, 0.0), (50.0, 100.0), (100, 100), 0.0);
        assert!(left_half.may_meet(&sphere(Vec3::new(-2.0, 0.0, -5.0), 1.0)));
        // At z = −5 the right edge of the left half is x = 0: a sphere of radius 1 at x = 1.5
        // misses it by 0.5.
        assert!(!left_half.may_meet(&sphere(Vec3::new(1.5, 0.0, -5.0), 1.0)));
        // Behind the eye nothing is seen.
        assert!(!left_half.may_meet(&sphere(Vec3::new(-2.0, 0.0, 5.0), 1.0)));
        // A sphere around the eye is always met.
        assert!(left_half.may_meet(&sphere(Vec3::new(3.0, 0.0, 0.0), 4.0)));
    }

    #[test]
    fn an_orthographic_tile_is_a_prism() {
        // Height 2 over 100 rows: the top row's rays have y in [0.98, 1].
        let camera = camera(Projection::Orthographic { ortho_height: 2.0 });
        let top_row = Frustum::of_pixels(&camera, (0.0, 0.0), (100.0, 1.0), (100, 100), 0.0);
        assert!(top_row.may_meet(&sphere(Vec3::new(0.0, 1.05, -50.0), 0.1)));
        assert!(!top_row.may_meet(&sphere(Vec3::new(0.0, 0.8, -50.0), 0.1)));
    }

    #[test]
    fn a_shadow_volume_holds_the_segments_from_its_box_to_the_light() {
        let points = Aabb::EMPTY
            .including(Vec3::new(-1.0, 0.0, -1.0))
            .including(Vec3::new(1.0, 0.0, 1.0));
        let volume =
            ShadowVolume::towards(&points, LightSource::At(Vec3::new(0.0, 10.0, 0.0)), 0.0);
        // Radius √2 about the y axis from 0 to 10.
        assert!(volume.may_meet(&sphere(Vec3::new(0.0, 5.0, 0.0), 0.1)));
        assert!(volume.may_meet(&sphere(Vec3::new(2.0, 5.0, 0.0), 0.6)));
        assert!(!volume.may_meet(&sphere(Vec3::new(2.0, 5.0, 0.0), 0.5)));
        // Beyond the light: 11.5 − 10 = 1.5 > √2 + 0.
        assert!(!volume.may_meet(&sphere(Vec3::new(0.0, 11.5, 0.0), 0.0)));
        let sun = ShadowVolume::towards(&points, LightSource::Towards(Vec3::Y), 0.0);
        assert!(sun.may_meet(&sphere(Vec3::new(0.0, 1e6, 0.0), 0.0)));
    }

    #[test]
    fn a_plane_that_the_capsule_stays_above_is_dropped() {
        let points = Aabb::EMPTY.including(Vec3::new(0.0, 1.0, 0.0));
        let ground = Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
        };
        let up = ShadowVolume::towards(&points, LightSource::At(Vec3::new(0.0, 5.0, 0.0)), 0.5);
        assert!(!up.may_meet_plane(&ground));
        let down = ShadowVolume::towards(&points, LightSource::At(Vec3::new(0.0, -5.0, 0.0)), 0.5);
        assert!(down.may_meet_plane(&ground));
        let sun =
            ShadowVolume::towards(&points, LightSource::Towards(Vec3::new(1.0, 1.0, 0.0)), 0.5);
        assert!(!sun.may_meet_plane(&ground));
        let low_sun = ShadowVolume::towards(
            &points,
            LightSource::Towards(Vec3::new(1.0, -1.0, 0.0)),
            0.5,
        );
        assert!(low_sun.may_meet_plane(&ground));
    }
}
