//! A triangle mesh ready to render: world-space positions and unit normals, the triangles
//! in the order of their BVH, and what shading needs at a hit (normals, texture coordinates,
//! vertex colours, the material of each triangle).

use crate::accel::{
    BUNDLE, Bounds32, BundleRays, Bvh, Entry, QUAD, RayArrays, RayLanes, first_bits, quads_of,
};
use crate::color::Color;
use crate::geometry::transform::Transform;
use crate::geometry::triangle::{
    ShearedQuad, ShearedRay, TriangleHit, TriangleTest, WithTriangleTest, intersect_triangle,
};
use crate::math::{Aabb, Interval, Ray, Vec3, Vectors4, mask_of};
use crate::mesh::{MeshData, NO_INDEX};
use wide::f64x4;

/// How a mesh's surface normal and lighting vary across a triangle (SPEC §3, `shading`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MeshShading {
    /// The face normal everywhere on a triangle.
    Flat,
    /// Each light's diffuse + specular evaluated at the three corners and interpolated.
    Gouraud,
    /// Vertex normals interpolated and renormalised (the default).
    #[default]
    Phong,
}

/// A mesh in world space with its own BVH.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<[f32; 3]>,
    /// World-space unit normals (empty for flat shading).
    normals: Vec<[f32; 3]>,
    /// Per triangle, the corners' indices into `normals`; `None`: the same as the positions.
    normal_indices: Option<Vec<[u32; 3]>>,
    texcoords: Vec<[f32; 2]>,
    texcoord_indices: Vec<[u32; 3]>,
    colors: Vec<[f32; 3]>,
    color_indices: Vec<[u32; 3]>,
    /// Per triangle, the corners' indices into `positions`, in BVH order.
    triangles: Vec<[u32; 3]>,
    /// Per triangle, the scene material index; empty when every triangle has `material`.
    triangle_materials: Vec<u32>,
    /// The scene material of triangles without their own.
    material: u32,
    bvh: Bvh,
    bounds: Aabb,
    shading: MeshShading,
}

/// Why a mesh cannot be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MeshBuildError {
    /// An index points past its array.
    #[error("triangle {triangle} refers to {what} {index}, but there are only {count}")]
    IndexOutOfRange {
        /// The triangle (0-based, in file order).
        triangle: usize,
        /// `vertex`, `normal`, …
        what: &'static str,
        /// The index.
        index: u32,
        /// The length of the array.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a coordinate that is not a finite number")]
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// No triangle is left to render.
    #[error("the mesh has no triangles{}", if *.degenerate > 0 { format!(" ({} degenerate ones were skipped)", degenerate) } else { String::new() })]
    Empty {
        /// How many zero-area triangles were dropped.
        degenerate: usize,
    },
}

/// What shading needs of one triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSurface {
    /// Unit face normal (world, following the winding p0 → p1 → p2).
    pub face_normal: Vec3,
    /// Unit shading normal: the face normal (flat) or the interpolated vertex normal.
    pub shading_normal: Vec3,
    /// The scene material index.
    pub material: usize,
    /// Interpolated texture coordinates, if the triangle has them.
    pub texcoord: Option<(f64, f64)>,
    /// Interpolated vertex colour, if the mesh has them.
    pub color: Option<Color>,
}

impl Mesh {
    /// Builds a world-space mesh from file data.
    ///
    /// `material_of(i)` maps the file's material `i` (or `None`, for triangles without one)
    /// to a scene material index. With `use_vertex_colors` false (the scene's material
    /// overrides the file's), vertex colours are dropped. Zero-area triangles are dropped;
    /// their number is returned.
    ///
    /// # Errors
    /// [`MeshBuildError`] for out-of-range indices, non-finite coordinates, or no triangles.
    pub fn build(
        data: &MeshData,
        transform: &Transform,
        shading: MeshShading,
        material_of: impl Fn(Option<u32>) -> u32,
        use_vertex_colors: bool,
    ) -> Result<(Self, usize), MeshBuildError> {
        validate(data)?;
        let geometry = MeshData {
            positions: data.positions.clone(),
            normals: data.normals.clone(),
            texcoords: data.texcoords.clone(),
            colors: data.colors.clone(),
            position_indices: data.position_indices.clone(),
            normal_indices: data.normal_indices.clone(),
            texcoord_indices: data.texcoord_indices.clone(),
            color_indices: data.color_indices.clone(),
            material_indices: data.material_indices.clone(),
            materials: Vec::new(),
            warnings: Vec::new(),
        };
        Self::from_valid(geometry, transform, shading, material_of, use_vertex_colors)
    }

    /// [`Mesh::build`] from file data that is no longer needed: its arrays become the
    /// mesh's, transformed in place, so that a large mesh is not held twice while its BVH is
    /// built. Take the file's materials and warnings out of `data` first.
    ///
    /// # Errors
    /// As [`Mesh::build`].
    pub fn from_data(
        data: MeshData,
        transform: &Transform,
        shading: MeshShading,
        material_of: impl Fn(Option<u32>) -> u32,
        use_vertex_colors: bool,
    ) -> Result<(Self, usize), MeshBuildError> {
        validate(&data)?;
        Self::from_valid(data, transform, shading, material_of, use_vertex_colors)
    }

    fn from_valid(
        mut data: MeshData,
        transform: &Transform,
        shading: MeshShading,
        material_of: impl Fn(Option<u32>) -> u32,
        use_vertex_colors: bool,
    ) -> Result<(Self, usize), MeshBuildError> {
        let kept = kept_triangles(&data);
        let degenerate = kept.iter().filter(|&&k| !k).count();
        if degenerate == kept.len() {
            return Err(MeshBuildError::Empty { degenerate });
        }
        if degenerate > 0 {
            retain_kept(&mut data.position_indices, &kept);
            retain_kept(&mut data.normal_indices, &kept);
            retain_kept(&mut data.texcoord_indices, &kept);
            retain_kept(&mut data.color_indices, &kept);
            retain_kept(&mut data.material_indices, &kept);
        }
        drop(kept);
        let prepared = transform.prepare();
        // Normals first: the computed ones are summed in the file's coordinates.
        let (normals, normal_indices) = if shading == MeshShading::Flat {
            (Vec::new(), None)
        } else {
            world_normals(&mut data, |n| prepared.normal(n))
        };
        let MeshData {
            mut positions,
            texcoords,
            colors,
            position_indices,
            texcoord_indices,
            color_indices,
            mut material_indices,
            ..
        } = data;
        transform_positions(&mut positions, |p| prepared.point(p));
        for m in &mut material_indices {
            *m = material_of((*m != NO_INDEX).then_some(*m));
        }
        let (colors, color_indices) = if use_vertex_colors {
            (colors, color_indices)
        } else {
            (Vec::new(), Vec::new())
        };
        let mut mesh = Self {
            triangles: position_indices,
            normal_indices,
            texcoord_indices,
            color_indices,
            triangle_materials: material_indices,
            material: material_of(None),
            positions,
            normals,
            texcoords,
            colors,
            bvh: Bvh::default(),
            bounds: Aabb::EMPTY,
            shading,
        };
        mesh.build_bvh();
        Ok((mesh, degenerate))
    }

    /// Builds the BVH and stores every per-triangle array in its order.
    fn build_bvh(&mut self) {
        // The corners are `f32`, so their boxes in `f32` are exact.
        let (positions, triangles) = (&self.positions, &self.triangles);
        let bounds_of = |t: usize| {
            let [i0, i1, i2] = triangles[t];
            Bounds32::around_triangle(
                positions[i0 as usize],
                positions[i1 as usize],
                positions[i2 as usize],
            )
        };
        let (bvh, order) = Bvh::build_f32(triangles.len(), bounds_of);
        self.bounds = bvh.bounds();
        self.bvh = bvh;
        permute(&mut self.triangles, &order);
        if let Some(indices) = &mut self.normal_indices {
            permute(indices, &order);
        }
        permute(&mut self.texcoord_indices, &order);
        permute(&mut self.color_indices, &order);
        permute(&mut self.triangle_materials, &order);
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The world-space box around the mesh.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// How the mesh is shaded.
    pub fn shading(&self) -> MeshShading {
        self.shading
    }

    /// Bytes of the vertex and index arrays, and of the BVH (for the memory report).
    pub fn memory_bytes(&self) -> (usize, usize) {
        let arrays = self.positions.len() * 12
            + self.normals.len() * 12
            + self.normal_indices.as_ref().map_or(0, |n| n.len() * 12)
            + self.texcoords.len() * 8
            + self.texcoord_indices.len() * 12
            + self.colors.len() * 12
            + self.color_indices.len() * 12
            + self.triangles.len() * 12
            + self.triangle_materials.len() * 4;
        (arrays, self.bvh.bytes())
    }

    /// The world-space corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [i0, i1, i2] = self.triangles[t];
        [
            to_vec3(&self.positions[i0 as usize]),
            to_vec3(&self.positions[i1 as usize]),
            to_vec3(&self.positions[i2 as usize]),
        ]
    }

    /// The closest triangle `ray` meets with `t` in `interval`: its index and hit.
    #[inline]
    pub fn intersect(&self, ray: &Ray, interval: Interval) -> Option<(usize, TriangleHit)> {
        self.intersect_from(Entry::ROOT, ray, interval)
    }

    /// Where the walks of a bundle of rays through the BVH may start: see [`Bvh::entry`].
    pub fn entry(&self, may_meet: impl Fn(&Aabb) -> bool) -> Entry {
        self.bvh.entry(may_meet)
    }

    /// [`Mesh::intersect`] for a ray of a bundle whose [`Mesh::entry`] is `entry`: the same
    /// answer, ties included.
    #[inline]
    pub fn intersect_from(
        &self,
        entry: Entry,
        ray: &Ray,
        interval: Interval,
    ) -> Option<(usize, TriangleHit)> {
        // The traversal, compiled once per axis permutation of the ray's triangle test.
        struct Closest<'a> {
            mesh: &'a Mesh,
            entry: Entry,
            ray: &'a Ray,
            interval: Interval,
        }
        impl WithTriangleTest for Closest<'_> {
            type Output = Option<(usize, TriangleHit)>;
            #[inline(always)]
            fn run(self, test: impl TriangleTest) -> Self::Output {
                let Closest {
                    mesh,
                    entry,
                    ray,
                    interval,
                } = self;
                let mut closest = None;
                mesh.bvh.closest_hit_from(entry, ray, interval, |t, range| {
                    let [p0, p1, p2] = mesh.corners(t);
                    let hit = test.intersect(p0, p1, p2, range)?;
                    closest = Some((t, hit));
                    Some(hit.t)
                });
                closest
            }
        }
        ShearedRay::new(ray).with_test(Closest {
            mesh: self,
            entry,
            ray,
            interval,
        })
    }

    /// [`Mesh::intersect_from`] for every ray of a bundle at once (at most
    /// [`crate::accel::BUNDLE`], whose walks may start at `entry`), through
    /// [`Bvh::closest_hits`]: the same answers, ties included, in `hits`. Returns false,
    /// leaving `hits` as it was, when two of the rays go opposite ways along an axis (a
    /// bundle's walk needs them to agree); the caller then traces them one by one.
    pub fn intersect_bundle(
        &self,
        entry: Entry,
        rays: &[Ray],
        intervals: &[Interval],
        hits: &mut [Option<(usize, TriangleHit)>],
    ) -> bool {
        let len = rays.len().min(BUNDLE);
        self.intersect_lanes(entry, &RayArrays::of(rays).lanes(), len, intervals, hits)
    }

    /// [`Mesh::intersect_bundle`] for rays `0..len` of `rays`, where a ray packet keeps
    /// them.
    pub fn intersect_lanes(
        &self,
        entry: Entry,
        rays: &RayLanes,
        len: usize,
        intervals: &[Interval],
        hits: &mut [Option<(usize, TriangleHit)>],
    ) -> bool {
        let len = len.min(BUNDLE).min(intervals.len()).min(hits.len());
        let bundle = BundleRays::from_lanes(rays, first_bits(len));
        let Some(bundle) = bundle.as_ref() else {
            return false;
        };
        // Each ray prepared for the triangle tests when a leaf first needs it.
        let mut sheared: [Option<ShearedRay>; BUNDLE] = [None; BUNDLE];
        hits[..len].fill(None);
        let mut closest = [None; BUNDLE];
        let intervals = &intervals[..len];
        self.bvh.closest_hits(
            entry,
            bundle,
            intervals,
            &mut closest,
            |rays_met, leaf, so_far| {
                // Four triangles at a time (a leaf holds more only where the builder could
                // not split it), each ray offering its hits in the leaf's order, as the
                // triangles are tested one by one: each hit must beat the ones before it.
                for first in leaf.clone().step_by(QUAD) {
                    let four = first..leaf.end.min(first + QUAD);
                    if four.len() == 1 {
                        let [p0, p1, p2] = self.corners(first);
                        for k in bits(rays_met) {
                            let ray =
                                sheared[k].get_or_insert_with(|| ShearedRay::new(&rays.ray(k)));
                            let interval = so_far[k].interval_for(first);
                            if let Some(hit) = intersect_triangle(ray, p0, p1, p2, interval) {
                                so_far[k].take(first, hit.t);
                                hits[k] = Some((first, hit));
                            }
                        }
                        continue;
                    }
                    // The corners in lanes, gathered once for all the rays.
                    let corners = self.corners_in_lanes(&four);
                    let lanes = (1u32 << four.len()) - 1;
                    for k in bits(rays_met) {
                        let ray = sheared[k].get_or_insert_with(|| ShearedRay::new(&rays.ray(k)));
                        let met = ray.meet_four(&corners, lanes);
                        for i in bits(u64::from(met.met)) {
                            let triangle = first + i;
                            if so_far[k].interval_for(triangle).surrounds(met.t[i]) {
                                so_far[k].take(triangle, met.t[i]);
                                hits[k] = Some((triangle, met.hit(i)));
                            }
                        }
                    }
                }
            },
        );
        true
    }

    /// The corners of the (two to four) triangles `four` in lanes, lane `i` holding triangle
    /// `four.start + i`; the lanes past them repeat the first.
    #[inline(always)]
    fn corners_in_lanes(&self, four: &std::ops::Range<usize>) -> [Vectors4; 3] {
        let indices = std::array::from_fn(|i| {
            let t = if i < four.len() {
                four.start + i
            } else {
                four.start
            };
            self.triangles[t]
        });
        corners_of_four(&self.positions, indices)
    }

    /// Whether any triangle meets `ray` with `t` in `interval`.
    #[inline]
    pub fn occludes(&self, ray: &Ray, interval: Interval) -> bool {
        struct Any<'a> {
            mesh: &'a Mesh,
            ray: &'a Ray,
            interval: Interval,
        }
        impl WithTriangleTest for Any<'_> {
            type Output = bool;
            #[inline(always)]
            fn run(self, test: impl TriangleTest) -> bool {
                let Any {
                    mesh,
                    ray,
                    interval,
                } = self;
                mesh.bvh.any_hit(ray, interval, |t, range| {
                    let [p0, p1, p2] = mesh.corners(t);
                    test.intersect(p0, p1, p2, range).is_some()
                })
            }
        }
        ShearedRay::new(ray).with_test(Any {
            mesh: self,
            ray,
            interval,
        })
    }

    /// [`Mesh::occludes`] for every ray of a bundle at once (at most
    /// [`crate::accel::BUNDLE`]), through [`Bvh::any_hits`]: bit `k` tells whether ray `k`
    /// meets the mesh with `t` in `intervals[k]`. `None` when two of the rays go opposite
    /// ways along an axis; the caller then tests them one by one.
    pub fn occludes_bundle(&self, rays: &[Ray], intervals: &[Interval]) -> Option<u64> {
        let len = rays.len().min(BUNDLE).min(intervals.len());
        let mut ranges = [Interval::new(0.0, 0.0); BUNDLE];
        ranges[..len].copy_from_slice(&intervals[..len]);
        self.occludes_lanes(&RayArrays::of(rays).lanes(), &ranges, first_bits(len))
    }

    /// [`Mesh::occludes_bundle`] for the rays of `lanes` (bit `k`: ray `k` of `rays`, within
    /// `intervals[k]`), where a ray packet keeps them: the other lanes are not looked at, and
    /// their bits in the answer are 0. `None` when two of the rays go opposite ways along an
    /// axis (or `lanes` is empty).
    pub fn occludes_lanes(
        &self,
        rays: &RayLanes,
        intervals: &[Interval; BUNDLE],
        lanes: u64,
    ) -> Option<u64> {
        // Borrowed where it was made, not moved out of the `Option`: a bundle is 2.4 KB.
        let bundle = BundleRays::from_lanes(rays, lanes);
        let bundle = bundle.as_ref()?;
        let mut quads = Quads::of(rays, lanes);
        Some(
            self.bvh
                .any_hits_among(bundle, intervals, lanes, |t, rays, ranges| {
                    // One triangle's corners, fetched once for all the quads that reach it.
                    let corners = self.corners(t);
                    quads_of(rays).fold(0, |hits, (q, lanes)| {
                        let range = ranges[QUAD * q..QUAD * q + QUAD]
                            .try_into()
                            .expect("a quad of intervals");
                        hits | u64::from(quads.get(q).meets(lanes, corners, range)) << (QUAD * q)
                    })
                }),
        )
    }

    /// The closest hit found by testing every triangle: the twin of [`Mesh::intersect`] for
    /// property tests.
    pub fn intersect_brute_force(
        &self,
        ray: &Ray,
        interval: Interval,
    ) -> Option<(usize, TriangleHit)> {
        let sheared = ShearedRay::new(ray);
        let mut closest = None;
        crate::accel::closest_hit_brute_force(self.triangles.len(), interval, |t, range| {
            let [p0, p1, p2] = self.corners(t);
            let hit = intersect_triangle(&sheared, p0, p1, p2, range)?;
            closest = Some((t, hit));
            Some(hit.t)
        });
        closest
    }

    /// The unit face normal of triangle `t`, `(p1 − p0) × (p2 − p0)` normalised.
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let [p0, p1, p2] = self.corners(t);
        (p1 - p0).cross(p2 - p0).normalize_or_zero()
    }

    /// The unit normals at the three corners of triangle `t` (the face normal where a corner's
    /// normal is zero, or for flat shading).
    pub fn corner_normals(&self, t: usize) -> [Vec3; 3] {
        self.corner_normals_or(t, self.face_normal(t))
    }

    /// [`Mesh::corner_normals`] with the face normal `face` already known.
    fn corner_normals_or(&self, t: usize, face: Vec3) -> [Vec3; 3] {
        if self.normals.is_empty() {
            return [face; 3];
        }
        let indices = match &self.normal_indices {
            Some(indices) => indices[t],
            None => self.triangles[t],
        };
        indices.map(|i| {
            let n = to_vec3(&self.normals[i as usize]);
            if n == Vec3::ZERO { face } else { n }
        })
    }

    /// What shading needs at barycentric weights `b` of triangle `t`.
    pub fn surface(&self, t: usize, b: [f64; 3]) -> MeshSurface {
        let face_normal = self.face_normal(t);
        let shading_normal = match self.shading {
            MeshShading::Flat => face_normal,
            MeshShading::Gouraud | MeshShading::Phong => {
                let [n0, n1, n2] = self.corner_normals_or(t, face_normal);
                (b[0] * n0 + b[1] * n1 + b[2] * n2)
                    .try_normalize()
                    .unwrap_or(face_normal)
            }
        };
        MeshSurface {
            face_normal,
            shading_normal,
            material: self.material_of(t),
            texcoord: self.interpolate_texcoord(t, b),
            color: self.interpolate_color(t, b),
        }
    }

    /// The scene material of triangle `t`.
    pub fn material_of(&self, t: usize) -> usize {
        self.triangle_materials
            .get(t)
            .copied()
            .unwrap_or(self.material) as usize
    }

    /// Whether the mesh has texture coordinates, which a texture needs.
    pub fn has_texture_coordinates(&self) -> bool {
        !self.texcoord_indices.is_empty()
    }

    /// Whether the mesh has vertex colours, which replace `kd` where they are given.
    pub fn has_vertex_colors(&self) -> bool {
        !self.color_indices.is_empty()
    }

    /// [`Mesh::surface`]'s face and shading normals for four hits at once: lane `k` is
    /// triangle `triangles[k]` at weights `barycentric[k]`. Each lane does the operations of
    /// [`Mesh::surface`] in the same order (glam's cross product and normalisations written
    /// out), so it gets the same normals, bit for bit; the square roots and divisions of four
    /// hits then overlap instead of following one another.
    pub fn normals_of_four(
        &self,
        triangles: [usize; 4],
        barycentric: [[f64; 3]; 4],
    ) -> (Vectors4, Vectors4) {
        let [p0, p1, p2] = corners_of_four(&self.positions, triangles.map(|t| self.triangles[t]));
        let e1 = (p1.0 - p0.0, p1.1 - p0.1, p1.2 - p0.2);
        let e2 = (p2.0 - p0.0, p2.1 - p0.1, p2.2 - p0.2);
        // `Vec3::cross`.
        let cross = (
            e1.1 * e2.2 - e2.1 * e1.2,
            e1.2 * e2.0 - e2.2 * e1.0,
            e1.0 * e2.1 - e2.0 * e1.1,
        );
        let face = normalized_or(cross, (f64x4::ZERO, f64x4::ZERO, f64x4::ZERO));
        let shading = match self.shading {
            MeshShading::Flat => face,
            MeshShading::Gouraud | MeshShading::Phong => {
                // `Mesh::corner_normals_or`: the face normal where there are no normals, or
                // where a corner's is zero.
                let [n0, n1, n2] = if self.normals.is_empty() {
                    [face; 3]
                } else {
                    let indices = triangles.map(|t| match &self.normal_indices {
                        Some(indices) => indices[t],
                        None => self.triangles[t],
                    });
                    corners_of_four(&self.normals, indices).map(|n| {
                        let zero = f64x4::ZERO;
                        let is_zero = n.0.simd_eq(zero) & n.1.simd_eq(zero) & n.2.simd_eq(zero);
                        (
                            is_zero.select(face.0, n.0),
                            is_zero.select(face.1, n.1),
                            is_zero.select(face.2, n.2),
                        )
                    })
                };
                let weight = |i: usize| f64x4::from(barycentric.map(|b| b[i]));
                let (b0, b1, b2) = (weight(0), weight(1), weight(2));
                // `b0·n0 + b1·n1 + b2·n2`, left to right.
                let sum = (
                    b0 * n0.0 + b1 * n1.0 + b2 * n2.0,
                    b0 * n0.1 + b1 * n1.1 + b2 * n2.1,
                    b0 * n0.2 + b1 * n1.2 + b2 * n2.2,
                );
                normalized_or(sum, face)
            }
        };
        (face, shading)
    }

    fn interpolate_texcoord(&self, t: usize, b: [f64; 3]) -> Option<(f64, f64)> {
        let indices = self.texcoord_indices.get(t)?;
        if indices.contains(&NO_INDEX) {
            return None;
        }
        let [u, v] = indices.iter().zip(b).fold([0.0, 0.0], |[u, v], (&i, w)| {
            let uv = self.texcoords[i as usize];
            [u + w * f64::from(uv[0]), v + w * f64::from(uv[1])]
        });
        Some((u, v))
    }

    fn interpolate_color(&self, t: usize, b: [f64; 3]) -> Option<Color> {
        let indices = self.color_indices.get(t)?;
        if indices.contains(&NO_INDEX) {
            return None;
        }
        Some(
            indices
                .iter()
                .zip(b)
                .map(|(&i, w)| w * to_vec3(&self.colors[i as usize]))
                .sum(),
        )
    }
}

/// A bundle's rays in quads for the shadow rays' triangle tests, each prepared when a leaf
/// first needs it: many of a bundle's rays reach no leaf (those that pass beside the model).
///
/// (The closest-hit walk tests its rays one by one: there, quads were slower on the dragon,
/// whose leaves most rays reach alone, for the weights of each lane's hit.)
struct Quads<'a> {
    rays: &'a RayLanes<'a>,
    lanes: u64,
    prepared: [Option<ShearedQuad>; BUNDLE / QUAD],
}

impl<'a> Quads<'a> {
    /// The quads of the rays of `lanes` (bits) among `rays`.
    fn of(rays: &'a RayLanes<'a>, lanes: u64) -> Self {
        Self {
            rays,
            lanes,
            prepared: [None; BUNDLE / QUAD],
        }
    }

    /// Quad `q`: rays `4q..4q + 4`, a lane outside `lanes` taking the quad's first ray
    /// inside them (its answer is never read).
    #[inline(always)]
    fn get(&mut self, q: usize) -> &ShearedQuad {
        let (rays, lanes) = (self.rays, self.lanes);
        self.prepared[q].get_or_insert_with(|| {
            let in_quad = (lanes >> (QUAD * q)) & 0xF;
            let first = QUAD * q + in_quad.trailing_zeros() as usize;
            let inside = mask_of(in_quad as u32);
            let four = |values: &[f64; BUNDLE]| {
                let lanes: [f64; QUAD] = std::array::from_fn(|k| values[QUAD * q + k]);
                inside.select(f64x4::from(lanes), f64x4::splat(values[first]))
            };
            ShearedQuad::from_lanes(rays.origin.map(four), rays.direction.map(four))
        })
    }
}

/// The set bits of `mask`, lowest first.
#[inline(always)]
fn bits(mask: u64) -> impl Iterator<Item = usize> {
    let mut rest = mask;
    std::iter::from_fn(move || {
        let bit = (rest != 0).then(|| rest.trailing_zeros() as usize)?;
        rest &= rest - 1;
        Some(bit)
    })
}

/// The three corners of four triangles, lane `k` of corner `i` being
/// `vertices[indices[k][i]]`.
#[inline(always)]
fn corners_of_four(vertices: &[[f32; 3]], indices: [[u32; 3]; 4]) -> [Vectors4; 3] {
    let mut corners = [[[0.0; 4]; 3]; 3];
    for (k, corners_of_lane) in indices.iter().enumerate() {
        for (corner, &index) in corners.iter_mut().zip(corners_of_lane) {
            let vertex = vertices[index as usize];
            for axis in 0..3 {
                corner[axis][k] = f64::from(vertex[axis]);
            }
        }
    }
    corners.map(|[x, y, z]| (f64x4::from(x), f64x4::from(y), f64x4::from(z)))
}

/// glam's `normalize_or` in four lanes: `v · (1 / √(v·v))` where that reciprocal is finite
/// and positive, `fallback` elsewhere.
fn normalized_or(v: Vectors4, fallback: Vectors4) -> Vectors4 {
    let length = (v.0 * v.0 + v.1 * v.1 + v.2 * v.2).sqrt();
    let reciprocal = f64x4::ONE / length;
    let usable = reciprocal.is_finite() & reciprocal.simd_gt(f64x4::ZERO);
    (
        usable.select(v.0 * reciprocal, fallback.0),
        usable.select(v.1 * reciprocal, fallback.1),
        usable.select(v.2 * reciprocal, fallback.2),
    )
}

fn to_vec3(p: &[f32; 3]) -> Vec3 {
    Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

/// `permuted[i] = original[order[i]]` (no-op for an empty array).
///
/// The items are gathered into a new array, in parallel. Each read is independent of the
/// others, so the memory system overlaps their cache misses; following the permutation's
/// cycles in place, one dependent read after another, took 93 ms for the dragon's 871k
/// triangles. The second array lives only while the items are copied, after the BVH builder
/// has freed its own memory, so the peak is not raised.
fn permute<T: Copy + Send + Sync>(items: &mut Vec<T>, order: &[u32]) {
    if items.is_empty() {
        return;
    }
    let gather = |&from: &u32| items[from as usize];
    #[cfg(feature = "parallel")]
    let permuted = {
        use rayon::prelude::*;
        order.par_iter().map(gather).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let permuted = order.iter().map(gather).collect();
    *items = permuted;
}

/// Keeps the items whose triangle is kept (a no-op for an empty array).
fn retain_kept<T>(items: &mut Vec<T>, kept: &[bool]) {
    if items.is_empty() {
        return;
    }
    // `retain` visits the items once each, in order.
    let mut keep = kept.iter();
    items.retain(|_| keep.next().copied().unwrap_or(false));
}

/// Checks every index and coordinate, so that building and rendering cannot panic.
fn validate(data: &MeshData) -> Result<(), MeshBuildError> {
    if let Some(vertex) = data
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(MeshBuildError::NonFinite { vertex });
    }
    let check = |indices: &[[u32; 3]], what, count: usize, allow_none: bool| {
        for (triangle, corners) in indices.iter().enumerate() {
            for &index in corners {
                if (index as usize) >= count && !(allow_none && index == NO_INDEX) {
                    return Err(MeshBuildError::IndexOutOfRange {
                        triangle,
                        what,
                        index,
                        count,
                    });
                }
            }
        }
        Ok(())
    };
    let triangles = data.triangle_count();
    check(
        &data.position_indices,
        "vertex",
        data.positions.len(),
        false,
    )?;
    check(&data.normal_indices, "normal", data.normals.len(), true)?;
    check(
        &data.texcoord_indices,
        "texture coordinate",
        data.texcoords.len(),
        true,
    )?;
    check(&data.color_indices, "colour", data.colors.len(), true)?;
    for (name, len) in [
        ("normal", data.normal_indices.len()),
        ("texture coordinate", data.texcoord_indices.len()),
        ("colour", data.color_indices.len()),
        ("material", data.material_indices.len()),
    ] {
        if len != 0 && len != triangles {
            return Err(MeshBuildError::IndexOutOfRange {
                triangle: len.min(triangles),
                what: name,
                index: 0,
                count: len,
            });
        }
    }
    if let Some((triangle, &index)) = data
        .material_indices
        .iter()
        .enumerate()
        .find(|&(_, &m)| m != NO_INDEX && m as usize >= data.materials.len())
    {
        return Err(MeshBuildError::IndexOutOfRange {
            triangle,
            what: "material",
            index,
            count: data.materials.len(),
        });
    }
    Ok(())
}

/// For each triangle, whether it is kept: not [degenerate](is_degenerate). In parallel with
/// the `parallel` feature (on the dragon this pass took 8 % of the scene's load).
fn kept_triangles(data: &MeshData) -> Vec<bool> {
    let kept = |t: usize| !is_degenerate(data, t);
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..data.triangle_count())
            .into_par_iter()
            .map(kept)
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        (0..data.triangle_count()).map(kept).collect()
    }
}

/// Moves every vertex to the world, `p ← transform(p)`, in parallel with the `parallel`
/// feature.
fn transform_positions(positions: &mut [[f32; 3]], transform: impl Fn(Vec3) -> Vec3 + Sync) {
    let move_one = |p: &mut [f32; 3]| *p = transform(to_vec3(p)).as_vec3().to_array();
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        positions
            .par_iter_mut()
            .with_min_len(4096)
            .for_each(move_one);
    }
    #[cfg(not(feature = "parallel"))]
    {
        positions.iter_mut().for_each(move_one);
    }
}

/// A triangle with a repeated corner or zero area.
fn is_degenerate(data: &MeshData, t: usize) -> bool {
    let [i0, i1, i2] = data.position_indices[t];
    if i0 == i1 || i1 == i2 || i0 == i2 {
        return true;
    }
    let [p0, p1, p2] = [i0, i1, i2].map(|i| to_vec3(&data.positions[i as usize]));
    (p1 - p0).cross(p2 - p0) == Vec3::ZERO
}

/// World-space unit normals and, when the file has its own, per-corner indices into them.
///
/// Corners without a normal in the file get the area-weighted mean of the face normals of
/// the triangles that share the vertex, computed in the file's coordinates (before the
/// transform): the sum of the unnormalised cross products, which are twice the area times
/// the normal.
fn world_normals(
    data: &mut MeshData,
    transform_normal: impl Fn(Vec3) -> Vec3 + Sync,
) -> (Vec<[f32; 3]>, Option<Vec<[u32; 3]>>) {
    let corner_has_normal = |t: usize, corner: usize| {
        data.normal_indices
            .get(t)
            .is_some_and(|n| n[corner] != NO_INDEX)
    };
    // Each vertex sums the (area-weighted) normals of its triangles in file order. The
    // vertices are shared out in ranges, one per thread, and every thread goes through all
    // the triangles adding only to its own vertices, so each sum is taken in the same order
    // as on one thread: the same bits.
    let add_triangles_to = |first_vertex: usize, sums: &mut [Vec3]| {
        let range = first_vertex..first_vertex + sums.len();
        for (t, corners) in data.position_indices.iter().enumerate() {
            if !corners.iter().any(|&v| range.contains(&(v as usize))) {
                continue;
            }
            if (0..3).all(|c| corner_has_normal(t, c)) {
                continue;
            }
            let [p0, p1, p2] = corners.map(|i| to_vec3(&data.positions[i as usize]));
            let weighted = (p1 - p0).cross(p2 - p0);
            for (corner, &vertex) in corners.iter().enumerate() {
                if range.contains(&(vertex as usize)) && !corner_has_normal(t, corner) {
                    sums[vertex as usize - first_vertex] += weighted;
                }
            }
        }
    };
    let mut vertex_sums = vec![Vec3::ZERO; data.positions.len()];
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let threads = rayon::current_num_threads().max(1);
        let per_thread = vertex_sums.len().div_ceil(threads).max(1 << 14);
        vertex_sums
            .par_chunks_mut(per_thread)
            .enumerate()
            .for_each(|(k, sums)| add_triangles_to(k * per_thread, sums));
    }
    #[cfg(not(feature = "parallel"))]
    add_triangles_to(0, &mut vertex_sums);
    let to_world = |&n: &Vec3| transform_normal(n).as_vec3().to_array();
    #[cfg(feature = "parallel")]
    let computed: Vec<[f32; 3]> = {
        use rayon::prelude::*;
        vertex_sums.par_iter().map(to_world).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let computed: Vec<[f32; 3]> = vertex_sums.iter().map(to_world).collect();
    drop(vertex_sums);
    if data.normal_indices.is_empty() {
        return (computed, None);
    }
    let file_count = data.normals.len() as u32;
    let mut normals = std::mem::take(&mut data.normals);
    for n in &mut normals {
        *n = transform_normal(to_vec3(n)).as_vec3().to_array();
    }
    normals.extend(computed);
    let mut indices = std::mem::take(&mut data.normal_indices);
    for (corners, positions) in indices.iter_mut().zip(&data.position_indices) {
        for c in 0..3 {
            if corners[c] == NO_INDEX {
                corners[c] = file_count + positions[c];
            }
        }
    }
    (normals, Some(indices))
}

/// An icosphere of unit radius about the origin: the icosahedron with each triangle split
/// into four `level` times (20·4^level triangles), vertices pushed onto the sphere. Used by
/// tests and benchmarks that need a mesh of a known size without files.
pub fn icosphere(level: u32) -> MeshData {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, phi, 0.0),
        (1.0, phi, 0.0),
        (-1.0, -phi, 0.0),
        (1.0, -phi, 0.0),
        (0.0, -1.0, phi),
        (0.0, 1.0, phi),
        (0.0, -1.0, -phi),
        (0.0, 1.0, -phi),
        (phi, 0.0, -1.0),
        (phi, 0.0, 1.0),
        (-phi, 0.0, -1.0),
        (-phi, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    MeshData {
        positions: positions.iter().map(|p| p.as_vec3().to_array()).collect(),
        position_indices: faces,
        ..MeshData::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "parallel")]
    #[test]
    fn computed_vertex_normals_are_the_same_bits_on_any_number_of_threads() {
        // 40,962 vertices: more than one range of vertices per thread.
        let data = icosphere(6);
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| world_normals(&mut data.clone(), |n| n).0)
        };
        let one_thread = on(1);
        assert_eq!(one_thread.len(), data.positions.len());
        for threads in [2, 3, 7] {
            assert_eq!(on(threads), one_thread, "{threads} threads");
        }
    }

    fn quad() -> MeshData {
        // The unit square in the xz-plane at y = 0, as two triangles wound upwards (+y).
        MeshData {
            positions: vec![
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 1.0],
                [1.0, 0.0, 0.0],
            ],
            position_indices: vec![[0, 1, 2], [0, 2, 3]],
            ..MeshData::default()
        }
    }

    fn build(data: &MeshData, shading: MeshShading) -> Mesh {
        Mesh::build(data, &Transform::default(), shading, |_| 0, true)
            .unwrap()
            .0
    }

    #[test]
    fn permuting_puts_the_ordered_item_at_each_place() {
        // order = [2, 0, 1, 4, 3]: place 0 takes item 2, place 1 item 0, place 2 item 1,
        // places 3 and 4 swap.
        let mut items = vec!['a', 'b', 'c', 'd', 'e'];
        permute(&mut items, &[2, 0, 1, 4, 3]);
        assert_eq!(items, ['c', 'a', 'b', 'e', 'd']);
        let mut nothing: Vec<char> = Vec::new();
        permute(&mut nothing, &[]);
        assert!(nothing.is_empty());
    }

    #[test]
    fn the_face_normal_follows_the_winding() {
        let mesh = build(&quad(), MeshShading::Flat);
        for t in 0..2 {
            assert_eq!(mesh.face_normal(t), Vec3::Y);
        }
    }

    #[test]
    fn vertex_normals_are_area_weighted() {
        // Two triangles meet at vertex 0: one in the xz-plane (normal +y, area 2), one in
        // the xy-plane (normal +z, area 0.5). The weighted mean is (0, 2, 0.5) normalised.
        let data = MeshData {
            positions: vec![
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 2.0],
                [2.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            position_indices: vec![[0, 1, 2], [0, 3, 4]],
            ..MeshData::default()
        };
        let mesh = build(&data, MeshShading::Phong);
        let t = (0..2).find(|&t| mesh.triangles[t] == [0, 1, 2]).unwrap();
        let [n0, _, _] = mesh.corner_normals(t);
        assert!((n0 - Vec3::new(0.0, 2.0, 0.5).normalize()).length() < 1e-6);
    }

    #[test]
    fn degenerate_triangles_are_skipped_and_counted() {
        let mut data = quad();
        data.position_indices.push([0, 0, 1]);
        data.positions.push([2.0, 0.0, 0.0]);
        data.position_indices.push([0, 3, 4]); // collinear: zero area
        let (mesh, degenerate) = Mesh::build(
            &data,
            &Transform::default(),
            MeshShading::Phong,
            |_| 0,
            true,
        )
        .unwrap();
        assert_eq!(degenerate, 2);
        assert_eq!(mesh.triangle_count(), 2);
    }

    #[test]
    fn an_out_of_range_index_is_an_error_not_a_panic() {
        let mut data = quad();
        data.position_indices.push([0, 1, 9]);
        let error = Mesh::build(
            &data,
            &Transform::default(),
            MeshShading::Phong,
            |_| 0,
            true,
        );
        assert!(matches!(
            error,
            Err(MeshBuildError::IndexOutOfRange {
                index: 9,
                count: 4,
                ..
            })
        ));
    }

    #[test]
    fn a_ray_down_onto_the_quad_hits_it_at_its_height() {
        let mesh = build(&quad(), MeshShading::Flat);
        let ray = Ray::new(Vec3::new(0.3, 2.0, 0.6), Vec3::new(0.0, -1.0, 0.0));
        let (_, hit) = mesh.intersect(&ray, Interval::POSITIVE).unwrap();
        assert_eq!(hit.t, 2.0);
        assert!(mesh.occludes(&ray, Interval::new(0.0, 3.0)));
        assert!(!mesh.occludes(&ray, Interval::new(0.0, 1.5)));
    }

    /// Lane `k` of [`Mesh::normals_of_four`], as the two normals of [`Mesh::surface`].
    fn lane(normals: (Vectors4, Vectors4), k: usize) -> [Vec3; 2] {
        let at = |v: Vectors4| Vec3::new(v.0.as_array()[k], v.1.as_array()[k], v.2.as_array()[k]);
        [at(normals.0), at(normals.1)]
    }

    fn assert_four_as_one(mesh: &Mesh, triangles: [usize; 4], barycentric: [[f64; 3]; 4]) {
        let four = mesh.normals_of_four(triangles, barycentric);
        for k in 0..4 {
            let one = mesh.surface(triangles[k], barycentric[k]);
            let [face, shading] = lane(four, k);
            // Bit for bit: `==` would let −0 pass for +0.
            let bits = |v: Vec3| v.to_array().map(f64::to_bits);
            assert_eq!(bits(face), bits(one.face_normal), "lane {k}: face normal");
            assert_eq!(
                bits(shading),
                bits(one.shading_normal),
                "lane {k}: shading normal"
            );
        }
    }

    #[test]
    fn four_hits_get_the_normals_of_each_hit_alone_where_the_shading_normal_falls_back() {
        // Corner normals that cancel at the middle of an edge, and one that is zero: there
        // the interpolated normal cannot be normalised and the face normal is taken.
        let data = MeshData {
            normals: vec![[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]],
            normal_indices: vec![[0, 1, 2], [0, 1, 2]],
            ..quad()
        };
        let mesh = build(&data, MeshShading::Phong);
        let weights = [
            [0.5, 0.5, 0.0],
            [0.0, 0.0, 1.0],
            [0.2, 0.3, 0.5],
            [1.0, 0.0, 0.0],
        ];
        assert_four_as_one(&mesh, [0, 1, 0, 1], weights);
        assert_eq!(lane(mesh.normals_of_four([0; 4], weights), 0)[1], Vec3::Y);
    }

    proptest::proptest! {
        #[test]
        fn four_hits_get_the_normals_of_each_hit_alone(
            normals in proptest::collection::vec(
                proptest::array::uniform3(-1.0f32..1.0), 162),
            zeroed in proptest::collection::vec(0usize..162, 0..20),
            triangles in proptest::array::uniform4(0usize..320),
            weights in proptest::array::uniform4(proptest::array::uniform3(0.0f64..1.0)),
        ) {
            // An icosphere of 320 triangles, given its own unit normals (some of them zero,
            // which the face normal replaces) or flat shading.
            let mut data = icosphere(2);
            let mut normals = normals;
            for i in zeroed {
                normals[i] = [0.0; 3];
            }
            data.normal_indices = data.position_indices.clone();
            data.normals = normals;
            let barycentric = weights.map(|[a, b, c]| {
                let sum = a + b + c + 1e-9;
                [a / sum, b / sum, c / sum]
            });
            for shading in [MeshShading::Phong, MeshShading::Flat] {
                assert_four_as_one(&build(&data, shading), triangles, barycentric);
            }
        }
    }

    #[test]
    fn an_icosphere_has_twenty_times_four_to_the_level_triangles() {
        assert_eq!(icosphere(0).triangle_count(), 20);
        assert_eq!(icosphere(2).triangle_count(), 320);
        let mesh = build(&icosphere(2), MeshShading::Phong);
        // Vertex normals of a sphere point outwards: at the top vertex-ish hit, n ≈ p.
        let ray = Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::new(0.0, -1.0, 0.0));
        let (t, hit) = mesh.intersect(&ray, Interval::POSITIVE).unwrap();
        let normal = mesh.surface(t, hit.barycentric).shading_normal;
        assert!(normal.y > 0.99);
    }
}
