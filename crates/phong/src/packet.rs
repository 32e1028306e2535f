//! Packets: the rays of a tile traced and shaded together, one stage at a time.
//!
//! [`crate::render`] follows one ray at a time from the camera to its pixel. This module takes
//! the same path with up to [`PACKET`] rays at once, kept as arrays of coordinates (one array
//! for the `x` of every ray, one for the `y`, …) in SIMD values of four lanes
//! ([`wide::f64x4`]: one AVX instruction in the workspace's x86-64-v3 build, two SSE2 ones
//! in a build for any x86-64; see [`crate::cpu`]). The camera makes all the primary
//! rays, each sphere and plane the tile may see is tested against all of them, and the
//! equation is evaluated one light at a time for all the hits, shadow rays included (the
//! normals and materials of a mesh's hits are found four lanes at a time, or by the one-ray
//! code for a Gouraud-shaded, textured or vertex-coloured mesh). A tile that sees only
//! spheres, planes and meshes of the first kind keeps its hits where its rays are, lane `i`
//! being ray `i` ([`trace_lanes`], [`shade_lanes`]); other tiles list their hits and fill the
//! lanes from the list ([`trace_primary`], [`shade`]). A mesh is met by all the packet's
//! rays at once, primary and then shadow rays, walking its BVH together
//! ([`Mesh::intersect_lanes`], [`Mesh::occludes_lanes`]). What does not fit lanes stays
//! scalar, lane by lane, with the one-ray code: powers, spot cones, Blinn-Phong's
//! halfway vector, the triangle tests, Gouraud shading (lit at the corners), mirrors.
//!
//! Every lane computes exactly the operations of the one-ray path, in the same order (each
//! function names the one it follows): `+ − × ÷ √` round the same in a SIMD lane as in a
//! scalar register, and Rust never fuses a multiply and an add. So the image is the same bit
//! for bit; `tests/packets.rs` compares the two on random scenes. The lanes of the last SIMD
//! value past a packet's length hold stale numbers: they are computed with the others and
//! never read.

use crate::accel::{Entry, RayLanes};
use crate::camera::Projection;
use crate::color::Color;
use crate::cull::{BoundingSphere, Frustum};
use crate::geometry::{Mesh, MeshShading, Plane, Shape, Sphere};
use crate::light::Light;
use crate::material::{Illumination, Material};
use crate::math::{Aabb, Interval, Ray, Vec3, four_vectors, mask_of};
use crate::render::{self, PrimaryHit, RenderStats, Tile};
use crate::scene::{Candidates, Intersection, NamedMaterial, Scene};
use crate::shading::{SpecularModel, Terms, Viewer, blinn_phong_specular};
use arrayvec::ArrayVec;
use wide::f64x4;

/// The most rays in a packet: one 8 × 8 tile at one sample per pixel.
pub const PACKET: usize = 64;

/// Lanes computed by one SIMD value.
const WIDTH: usize = 4;

/// SIMD values per packet.
const CHUNKS: usize = PACKET / WIDTH;

/// One number per lane, in SIMD values of [`WIDTH`] lanes.
#[derive(Clone, Copy)]
struct Lanes([f64x4; CHUNKS]);

impl Lanes {
    const ZERO: Self = Self([f64x4::ZERO; CHUNKS]);

    fn get(&self, lane: usize) -> f64 {
        self.0[lane / WIDTH].as_array()[lane % WIDTH]
    }

    fn set(&mut self, lane: usize, value: f64) {
        self.0[lane / WIDTH].as_mut_array()[lane % WIDTH] = value;
    }

    /// The lanes as one array.
    fn as_array(&self) -> &[f64; PACKET] {
        wide::bytemuck::cast_ref(&self.0)
    }
}

/// A yes or no per lane, as SIMD comparisons give them: every bit set for yes.
#[derive(Clone, Copy)]
struct Mask([f64x4; CHUNKS]);

impl Mask {
    const NONE: Self = Self([f64x4::ZERO; CHUNKS]);

    fn is_set(&self, lane: usize) -> bool {
        self.0[lane / WIDTH].to_bitmask() & (1 << (lane % WIDTH)) != 0
    }

    fn set(&mut self, lane: usize, yes: bool) {
        let bits = if yes { u64::MAX } else { 0 };
        self.0[lane / WIDTH].as_mut_array()[lane % WIDTH] = f64::from_bits(bits);
    }
}

/// One vector per lane, by coordinate.
#[derive(Clone, Copy)]
struct Vectors {
    x: Lanes,
    y: Lanes,
    z: Lanes,
}

impl Vectors {
    const ZERO: Self = Self {
        x: Lanes::ZERO,
        y: Lanes::ZERO,
        z: Lanes::ZERO,
    };

    fn get(&self, lane: usize) -> Vec3 {
        Vec3::new(self.x.get(lane), self.y.get(lane), self.z.get(lane))
    }

    /// The coordinates as arrays, as [`RayLanes`] takes them.
    fn arrays(&self) -> [&[f64; PACKET]; 3] {
        [self.x.as_array(), self.y.as_array(), self.z.as_array()]
    }

    fn set(&mut self, lane: usize, v: Vec3) {
        self.x.set(lane, v.x);
        self.y.set(lane, v.y);
        self.z.set(lane, v.z);
    }

    /// The SIMD values of chunk `c`.
    fn chunk(&self, c: usize) -> (f64x4, f64x4, f64x4) {
        (self.x.0[c], self.y.0[c], self.z.0[c])
    }

    fn set_chunk(&mut self, c: usize, (x, y, z): (f64x4, f64x4, f64x4)) {
        self.x.0[c] = x;
        self.y.0[c] = y;
        self.z.0[c] = z;
    }
}

/// The chunks that hold the first `len` lanes (bounded, so that the compiler knows every
/// index is in bounds).
fn chunks(len: usize) -> std::ops::Range<usize> {
    0..len.div_ceil(WIDTH).min(CHUNKS)
}

/// `a·b` of three coordinates each, summed in the order of `Vec3::dot`.
fn dot(a: (f64x4, f64x4, f64x4), b: (f64x4, f64x4, f64x4)) -> f64x4 {
    a.0 * b.0 + a.1 * b.1 + a.2 * b.2
}

/// `if a < b { a } else { b }` in every lane: `Vec3::min`'s rule (and `f64::min`'s when `b` is
/// not NaN).
fn min(a: f64x4, b: f64x4) -> f64x4 {
    a.simd_lt(b).select(a, b)
}

/// `shading::saturate` of one channel in every lane: beyond the largest finite `f64`, back to it.
fn saturate(channel: f64x4) -> f64x4 {
    min(channel, f64x4::splat(f64::MAX))
}

/// Whether a term of the equation at a sphere or plane of `scene` can come near the largest
/// finite `f64`, so that [`saturate`] can change it. No term exceeds
/// `ke + ka·Ia + Σ_l Il·(kd + ks)` (the factors `f`, `c`, `N·L` and `spec` are at most 1), so
/// with the largest coefficient `k` every term is below `k·(1 + max Ia + Σ_l max Il)`: when
/// that is far below `f64::MAX`, as in any ordinary scene, saturating is the identity and is
/// skipped.
fn may_saturate(scene: &Scene) -> bool {
    let largest = |color: Color| color.max_element();
    let lights: f64 = scene
        .lights
        .iter()
        .map(|light| match light {
            Light::Point(point) => largest(point.intensity),
            Light::Directional(sun) => largest(sun.intensity),
            Light::Spot(spot) => largest(spot.intensity),
        })
        .sum();
    let coefficient = scene
        .materials
        .iter()
        .map(|named| {
            let m = &named.material;
            largest(m.ka)
                .max(largest(m.kd))
                .max(largest(m.ks))
                .max(largest(m.ke))
        })
        .fold(0.0, f64::max);
    let bound = coefficient * (1.0 + largest(scene.ambient) + lights);
    bound.is_nan() || bound >= 1e300
}

/// The arrays of a packet's stages, made once per thread and reused for every tile: at some
/// 20 KB, zeroing them for each tile cost more than the work done in them.
pub struct Workspace {
    /// The tile's objects, each with where its rays start their walks through its BVH (the
    /// root for an object without one).
    visible: Vec<(u32, Entry)>,
    rays: RayPacket,
    surfaces: Surfaces,
    light: LightLanes,
    diffuse: Vectors,
    specular: Vectors,
}

impl Workspace {
    /// Arrays for one packet, on the heap.
    pub fn new() -> Box<Self> {
        Box::new(Self {
            visible: Vec::new(),
            rays: RayPacket {
                len: 0,
                origin: Vectors::ZERO,
                direction: Vectors::ZERO,
                t: Lanes::ZERO,
                object: [NO_OBJECT; PACKET],
                primitive: [0; PACKET],
                barycentric: [[0.0; 3]; PACKET],
            },
            surfaces: Surfaces::new(),
            light: LightLanes {
                to_light: Vectors::ZERO,
                scale: Lanes::ZERO,
                n_dot_l: Lanes::ZERO,
                lit: Mask::NONE,
                spec: Lanes::ZERO,
                diffuse: Vectors::ZERO,
                specular: Vectors::ZERO,
                shadow_origin: Vectors::ZERO,
                shadow_intervals: [Interval::new(0.0, 0.0); PACKET],
                blockers: Vec::new(),
            },
            diffuse: Vectors::ZERO,
            specular: Vectors::ZERO,
        })
    }
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Workspace")
    }
}

/// No object met yet.
const NO_OBJECT: u32 = u32::MAX;

/// The rays of a packet and the closest hit each has met so far.
struct RayPacket {
    /// How many lanes are in use.
    len: usize,
    origin: Vectors,
    direction: Vectors,
    /// The closest `t` so far: the upper end of the interval still searched.
    t: Lanes,
    object: [u32; PACKET],
    primitive: [u32; PACKET],
    barycentric: [[f64; 3]; PACKET],
}

impl RayPacket {
    /// The indices of the lanes in use.
    fn lanes(&self) -> std::ops::Range<usize> {
        0..self.len.min(PACKET)
    }

    /// The lanes of chunk `c` set in `met` now meet `object`, a sphere or a plane.
    fn record(&mut self, c: usize, met: f64x4, object: u32) {
        let bits = met.to_bitmask();
        if bits == 0 {
            return;
        }
        for k in 0..WIDTH {
            if bits & (1 << k) != 0 {
                self.object[c * WIDTH + k] = object;
            }
        }
    }
}

/// Traces the primary rays of `tile` (each pixel's samples in turn, pixels in rows) against
/// `objects` only, pushing each ray and its closest hit to `out`: what
/// [`Scene::closest_hit_among`] gives the rays of `render::primary_ray` one by one. The rays
/// pass through `frustum`; a mesh's rays start their walk through its BVH where the frustum
/// leaves them ([`crate::geometry::Mesh::entry`]).
pub fn trace_primary(
    scene: &Scene,
    tile: &Tile,
    frustum: &Frustum,
    objects: &[u32],
    workspace: &mut Workspace,
    out: &mut Vec<PrimaryHit>,
) {
    find_entries(scene, frustum, objects, &mut workspace.visible);
    let (objects, rays) = (&workspace.visible, &mut workspace.rays);
    for_each_packet(scene, tile, |image_x, image_y, len| {
        trace_rays(scene, image_x, image_y, len, objects, rays);
        push_hits(rays, out);
    });
}

/// Whether a tile of `rays` primary rays that may meet only `objects` can be shaded from
/// one packet's lanes as they are ([`trace_lanes`], [`shade_lanes`]): the rays fit one
/// packet, and the objects are spheres and planes, none of them a mirror that is traced.
pub fn fits_lanes(scene: &Scene, rays: usize, objects: &[u32]) -> bool {
    let mirrors_traced = scene.settings.max_depth > 0;
    rays <= PACKET
        && objects.iter().all(|&object| {
            let object = &scene.objects[object as usize];
            match &object.shape {
                Shape::Mesh(mesh) => takes_in_lanes(scene, mesh),
                _ => !(mirrors_traced && scene.materials[object.material].material.is_mirror()),
            }
        })
}

/// Whether the hits on `mesh` can be made into lanes four at a time
/// ([`Surfaces::take_mesh_lanes`]): not Gouraud-shaded (its lighting is evaluated at the
/// corners), without vertex colours, with no texture that could apply to it (a texture
/// needs the mesh's texture coordinates) and no mirror to trace among the scene's
/// materials (a mesh's triangles may have any of them).
fn takes_in_lanes(scene: &Scene, mesh: &Mesh) -> bool {
    let mirrors_traced = scene.settings.max_depth > 0;
    let textured = mesh.has_texture_coordinates()
        && scene
            .materials
            .iter()
            .any(|named| named.diffuse_texture.is_some());
    let mirrored = mirrors_traced
        && scene
            .materials
            .iter()
            .any(|named| named.material.is_mirror());
    mesh.shading() != MeshShading::Gouraud && !mesh.has_vertex_colors() && !textured && !mirrored
}

/// Traces the primary rays of `tile` against `objects`, as [`trace_primary`] does, when
/// [`fits_lanes`] holds, and keeps their hits in the workspace's lanes for [`shade_lanes`].
/// Returns how many rays were traced and the box of the points they hit.
pub fn trace_lanes(
    scene: &Scene,
    tile: &Tile,
    frustum: &Frustum,
    objects: &[u32],
    workspace: &mut Workspace,
) -> (usize, Aabb) {
    find_entries(scene, frustum, objects, &mut workspace.visible);
    let Workspace {
        visible,
        rays,
        surfaces,
        ..
    } = workspace;
    let mut seen = Aabb::EMPTY;
    for_each_packet(scene, tile, |image_x, image_y, len| {
        trace_rays(scene, image_x, image_y, len, visible, rays);
        seen = surfaces.take_rays(scene, rays);
    });
    (surfaces.len, seen)
}

/// The shaded value of each ray that [`trace_lanes`] traced, pushed to `values` in order,
/// as [`shade`] gives it.
pub fn shade_lanes(
    scene: &Scene,
    blockers: &[Candidates],
    workspace: &mut Workspace,
    stats: &mut RenderStats,
    values: &mut Vec<Color>,
) {
    let Workspace {
        surfaces,
        light,
        diffuse,
        specular,
        ..
    } = workspace;
    let first = values.len();
    values.resize(first + surfaces.len, scene.settings.background);
    let lights = (light, diffuse, specular);
    surfaces.shade(scene, &[], blockers, lights, stats, &mut values[first..]);
}

/// The tile's objects, each with where its rays start their walks through its BVH: where
/// `frustum` leaves them for a mesh ([`crate::geometry::Mesh::entry`]), the root otherwise.
fn find_entries(
    scene: &Scene,
    frustum: &Frustum,
    objects: &[u32],
    visible: &mut Vec<(u32, Entry)>,
) {
    visible.clear();
    visible.extend(objects.iter().map(|&object| {
        let entry = match &scene.objects[object as usize].shape {
            Shape::Mesh(mesh) => {
                mesh.entry(|bounds| frustum.may_meet(&BoundingSphere::around(bounds)))
            }
            _ => Entry::ROOT,
        };
        (object, entry)
    }));
}

/// Calls `trace(image_x, image_y, len)` for each packet of the image points of `tile`'s
/// primary rays: each pixel's samples in turn, pixels in rows.
fn for_each_packet(scene: &Scene, tile: &Tile, mut trace: impl FnMut(&Lanes, &Lanes, usize)) {
    let samples = scene.settings.samples.max(1);
    let mut image_x = Lanes::ZERO;
    let mut image_y = Lanes::ZERO;
    // A whole tile of one ray per pixel: its centres four at a time, the same sums
    // (`x + 0.5` and `y + 0.5` are exact, in whichever order they are added).
    if samples == 1 && tile.width as usize == 2 * WIDTH && tile.height as usize == PACKET / 8 {
        let steps = f64x4::from([0.0, 1.0, 2.0, 3.0]);
        for c in 0..CHUNKS {
            let x = f64::from(tile.x0) + (WIDTH * (c % 2)) as f64 + 0.5;
            let y = f64::from(tile.y0) + (c / 2) as f64 + 0.5;
            image_x.0[c] = f64x4::splat(x) + steps;
            image_y.0[c] = f64x4::splat(y);
        }
        trace(&image_x, &image_y, PACKET);
        return;
    }
    let mut filled = 0;
    for y in tile.y0..tile.y0 + tile.height {
        for x in tile.x0..tile.x0 + tile.width {
            for sample in 0..samples {
                // The centre for the first (`sample_offset(0)`, without its two `floor`s).
                let (dx, dy) = match sample {
                    0 => (0.5, 0.5),
                    _ => render::sample_offset(sample),
                };
                image_x.set(filled, f64::from(x) + dx);
                image_y.set(filled, f64::from(y) + dy);
                filled += 1;
                if filled == PACKET {
                    trace(&image_x, &image_y, filled);
                    filled = 0;
                }
            }
        }
    }
    if filled > 0 {
        trace(&image_x, &image_y, filled);
    }
}

/// The rays through the first `len` image points `(image_x[i], image_y[i])`, traced against
/// `objects` in their order (a mesh's from its entry).
fn trace_rays(
    scene: &Scene,
    image_x: &Lanes,
    image_y: &Lanes,
    len: usize,
    objects: &[(u32, Entry)],
    rays: &mut RayPacket,
) {
    rays.len = len;
    rays.t = Lanes([f64x4::splat(f64::INFINITY); CHUNKS]);
    rays.object = [NO_OBJECT; PACKET];
    camera_rays(scene, image_x, image_y, rays);
    for &(object, entry) in objects {
        match &scene.objects[object as usize].shape {
            Shape::Sphere(sphere) => meet(sphere, sphere_hits, object, rays),
            Shape::Plane(plane) => meet(plane, plane_hits, object, rays),
            Shape::Mesh(mesh) => meet_mesh(mesh, entry, object, rays),
        }
    }
}

/// Each ray of the packet with its closest hit, pushed to `out`.
fn push_hits(rays: &RayPacket, out: &mut Vec<PrimaryHit>) {
    for lane in rays.lanes() {
        let ray = Ray::new(rays.origin.get(lane), rays.direction.get(lane));
        // The triangle fields mean something for a mesh only (a sphere's or a plane's may
        // hold a farther mesh hit's), as `Intersection` says.
        let hit = (rays.object[lane] != NO_OBJECT).then(|| Intersection {
            t: rays.t.get(lane),
            object: rays.object[lane] as usize,
            primitive: rays.primitive[lane],
            barycentric: rays.barycentric[lane],
        });
        out.push((ray, hit));
    }
}

/// The camera's rays through the image points: [`crate::Camera::ray_through`] in lanes.
fn camera_rays(scene: &Scene, image_x: &Lanes, image_y: &Lanes, rays: &mut RayPacket) {
    let camera = &scene.camera;
    let splat3 = |v: Vec3| (f64x4::splat(v.x), f64x4::splat(v.y), f64x4::splat(v.z));
    let (forward, right, up) = (
        splat3(camera.forward),
        splat3(camera.right),
        splat3(camera.true_up),
    );
    let position = splat3(camera.position);
    let width = f64::from(scene.settings.width);
    let height = f64::from(scene.settings.height);
    let aspect = f64x4::splat(width / height);
    let (width, height) = (f64x4::splat(width), f64x4::splat(height));
    let (one, two) = (f64x4::ONE, f64x4::splat(2.0));
    for c in chunks(rays.len) {
        let sx = two * image_x.0[c] / width - one;
        let sy = one - two * image_y.0[c] / height;
        match camera.projection {
            Projection::Perspective { .. } => {
                let tan_half = f64x4::splat(camera.tan_half_fov_y());
                let along_right = sx * tan_half * aspect;
                let along_up = sy * tan_half;
                let x = forward.0 + along_right * right.0 + along_up * up.0;
                let y = forward.1 + along_right * right.1 + along_up * up.1;
                let z = forward.2 + along_right * right.2 + along_up * up.2;
                let inverse_length = one / (x * x + y * y + z * z).sqrt();
                rays.direction.set_chunk(
                    c,
                    (x * inverse_length, y * inverse_length, z * inverse_length),
                );
                rays.origin.set_chunk(c, position);
            }
            Projection::Orthographic { ortho_height } => {
                let half = f64x4::splat(ortho_height / 2.0);
                let along_right = sx * half * aspect;
                let along_up = sy * half;
                rays.origin.set_chunk(
                    c,
                    (
                        position.0 + along_right * right.0 + along_up * up.0,
                        position.1 + along_right * right.1 + along_up * up.1,
                        position.2 + along_right * right.2 + along_up * up.2,
                    ),
                );
                rays.direction.set_chunk(c, forward);
            }
        }
    }
}

/// [`Sphere::intersect`] in lanes: for rays from `o` along unit `d`, whether each meets the
/// sphere with `0 < t < closest`, and its `t` there.
fn sphere_hits(
    sphere: &Sphere,
    o: (f64x4, f64x4, f64x4),
    d: (f64x4, f64x4, f64x4),
    closest: f64x4,
) -> (f64x4, f64x4) {
    let zero = f64x4::ZERO;
    let radius = f64x4::splat(sphere.radius);
    let center = sphere.center;
    let oc = (
        o.0 - f64x4::splat(center.x),
        o.1 - f64x4::splat(center.y),
        o.2 - f64x4::splat(center.z),
    );
    let b = dot(oc, d);
    let c = dot(oc, oc) - radius * radius;
    let receding = c.simd_gt(zero) & b.simd_gt(zero);
    let off_axis = (oc.0 - b * d.0, oc.1 - b * d.1, oc.2 - b * d.2);
    let discriminant = radius * radius - dot(off_axis, off_axis);
    // Most rays of a packet pass most spheres by: then the root and the division are not needed.
    if (receding | discriminant.simd_lt(zero)).all() {
        return (zero, zero);
    }
    let root = discriminant.sqrt();
    let q = b.simd_gt(zero).select(-b - root, -b + root);
    let (t_a, t_b) = (c / q, q);
    let in_order = t_a.simd_le(t_b);
    let (near, far) = (in_order.select(t_a, t_b), in_order.select(t_b, t_a));
    let near_inside = zero.simd_lt(near) & near.simd_lt(closest);
    let far_inside = zero.simd_lt(far) & far.simd_lt(closest);
    let met =
        !receding & !discriminant.simd_lt(zero) & q.simd_ne(zero) & (near_inside | far_inside);
    (met, near_inside.select(near, far))
}

/// [`Plane::intersect`] in lanes, as [`sphere_hits`].
fn plane_hits(
    plane: &Plane,
    o: (f64x4, f64x4, f64x4),
    d: (f64x4, f64x4, f64x4),
    closest: f64x4,
) -> (f64x4, f64x4) {
    let zero = f64x4::ZERO;
    let splat3 = |v: Vec3| (f64x4::splat(v.x), f64x4::splat(v.y), f64x4::splat(v.z));
    let (point, normal) = (splat3(plane.point), splat3(plane.normal));
    let denominator = dot(d, normal);
    let t = dot((point.0 - o.0, point.1 - o.1, point.2 - o.2), normal) / denominator;
    let met = denominator.simd_ne(zero) & zero.simd_lt(t) & t.simd_lt(closest);
    (met, t)
}

/// The rays of the packet meet `object`, a sphere or a plane (`hits` is [`sphere_hits`] or
/// [`plane_hits`]): a nearer hit becomes a ray's closest.
fn meet<S>(
    shape: &S,
    hits: impl Fn(&S, (f64x4, f64x4, f64x4), (f64x4, f64x4, f64x4), f64x4) -> (f64x4, f64x4),
    object: u32,
    rays: &mut RayPacket,
) {
    for c in chunks(rays.len) {
        let closest = rays.t.0[c];
        let (met, t) = hits(
            shape,
            rays.origin.chunk(c),
            rays.direction.chunk(c),
            closest,
        );
        rays.t.0[c] = met.select(t, closest);
        rays.record(c, met, object);
    }
}

/// A mesh: all the rays walking its BVH together from `entry` ([`Mesh::intersect_lanes`]),
/// or one at a time when they do not all go the same way along each axis.
fn meet_mesh(mesh: &Mesh, entry: Entry, object: u32, rays: &mut RayPacket) {
    let lanes = rays.lanes();
    let lane_rays = RayLanes {
        origin: rays.origin.arrays(),
        direction: rays.direction.arrays(),
    };
    let intervals: [Interval; PACKET] = std::array::from_fn(|i| Interval::new(0.0, rays.t.get(i)));
    let mut hits = [None; PACKET];
    let together = mesh.intersect_lanes(entry, &lane_rays, lanes.len(), &intervals, &mut hits);
    for i in lanes {
        let hit = if together {
            hits[i]
        } else {
            mesh.intersect_from(entry, &lane_rays.ray(i), intervals[i])
        };
        if let Some((triangle, hit)) = hit {
            rays.t.set(i, hit.t);
            rays.object[i] = object;
            rays.primitive[i] = triangle as u32;
            rays.barycentric[i] = hit.barycentric;
        }
    }
}

/// The shaded value of each of `hits` (primary rays), pushed to `values` in order: the
/// background where a ray met nothing, else `render::shade_among(…).total()` at depth 0 with
/// `blockers` (one list per light). Hits are shaded in packets, except those on Gouraud-shaded
/// meshes, which are lit at their triangle's corners one by one.
pub fn shade(
    scene: &Scene,
    hits: &[PrimaryHit],
    blockers: &[Candidates],
    workspace: &mut Workspace,
    stats: &mut RenderStats,
    values: &mut Vec<Color>,
) {
    let first = values.len();
    values.resize(first + hits.len(), scene.settings.background);
    let values = &mut values[first..];
    let Workspace {
        surfaces,
        light,
        diffuse,
        specular,
        ..
    } = workspace;
    surfaces.clear();
    let mut next = 0;
    while next < hits.len() {
        // A miss takes no lane; skipping it first keeps `next_four` from scanning the same
        // misses again.
        if hits[next].1.is_none() {
            next += 1;
            continue;
        }
        if surfaces.len % WIDTH == 0
            && let Some((four, after)) = next_four(scene, hits, next)
        {
            surfaces.push_chunk(scene, four);
            next = after;
        } else {
            let index = next;
            next += 1;
            let (ray, Some(hit)) = &hits[index] else {
                continue;
            };
            let object = &scene.objects[hit.object];
            match &object.shape {
                Shape::Sphere(sphere) => {
                    let outward = sphere.normal_at(ray.at(hit.t));
                    surfaces.push(scene, index, ray, hit, outward, None);
                }
                Shape::Plane(plane) => {
                    let own_plane = Some(hit.object as u32);
                    surfaces.push(scene, index, ray, hit, plane.normal, own_plane);
                }
                Shape::Mesh(mesh) if mesh.shading() == MeshShading::Gouraud => {
                    values[index] =
                        render::shade_among(scene, ray, hit, 0, stats, blockers).total();
                    continue;
                }
                Shape::Mesh(_) => {
                    surfaces.push_surface(index, &render::surface_point(scene, ray, hit));
                }
            }
        }
        if surfaces.len == PACKET {
            surfaces.shade(
                scene,
                hits,
                blockers,
                (light, diffuse, specular),
                stats,
                values,
            );
            surfaces.clear();
        }
    }
    if surfaces.len > 0 {
        surfaces.shade(
            scene,
            hits,
            blockers,
            (light, diffuse, specular),
            stats,
            values,
        );
    }
}

/// The next four hits from `hits[next..]` (misses skipped), with the position after the
/// fourth, when [`Surfaces::push_chunk`] can take them together: all on spheres and planes,
/// or all on one mesh that is not Gouraud-shaded and has no vertex colours or textures.
#[allow(clippy::type_complexity)]
fn next_four<'a>(
    scene: &'a Scene,
    hits: &'a [PrimaryHit],
    next: usize,
) -> Option<([(usize, &'a Ray, &'a Intersection); WIDTH], usize)> {
    let mut found = ArrayVec::<(usize, &Ray, &Intersection), WIDTH>::new();
    let mut position = next;
    while !found.is_full() {
        let (ray, hit) = hits.get(position)?;
        if let Some(hit) = hit {
            found.push((position, ray, hit));
        }
        position += 1;
    }
    let four = found.into_inner().ok()?;
    let object = four[0].2.object;
    let together = match &scene.objects[object].shape {
        Shape::Mesh(mesh) => {
            mesh.shading() != MeshShading::Gouraud
                && !mesh.has_vertex_colors()
                && four.iter().all(|&(_, _, hit)| {
                    hit.object == object
                        && scene.materials[mesh.material_of(hit.primitive as usize)]
                            .diffuse_texture
                            .is_none()
                })
        }
        _ => four
            .iter()
            .all(|&(_, _, hit)| !matches!(scene.objects[hit.object].shape, Shape::Mesh(_))),
    };
    together.then_some((four, position))
}

/// The hits of a packet with what the equation needs of them, after the two-sided flip:
/// `render::surface_point` in lanes (its result, for the meshes it must be called for).
struct Surfaces {
    /// How many lanes are filled, `active` or not.
    len: usize,
    /// The lanes that hold a hit, as bits (bit `i`: lane `i`). Lanes taken from a ray packet
    /// as they are ([`Surfaces::take_rays`]) may hold a ray that met nothing: those are not
    /// active, take no light and give no value.
    active: u64,
    /// Which of the hits each lane is.
    index: [usize; PACKET],
    point: Vectors,
    /// `N_g`, facing the viewer: the side a shadow ray leaves by. Not read while
    /// `normals_agree` (and then not written by [`Surfaces::take_rays`]).
    geometric_normal: Vectors,
    /// Whether `N = N_g` in every lane, as on spheres and planes: then a lit lane's shadow
    /// ray leaves by the side of `N`.
    normals_agree: bool,
    /// `N`, facing the viewer (`N = N_g` on spheres and planes).
    normal: Vectors,
    /// `V = −d`.
    to_eye: Vectors,
    /// The plane a lane's point lies on, which its shadow rays cannot meet.
    own_plane: [Option<u32>; PACKET],
    /// The first few planes that lanes lie on, each with those lanes as bits.
    planes: ArrayVec<(u32, u64), 4>,
    /// The object's material, with `ka = kd` where it follows `kd`.
    ka: Vectors,
    kd: Vectors,
    ks: Vectors,
    ke: Vectors,
    ns: [f64; PACKET],
    illumination: [Illumination; PACKET],
    /// Whether the material takes light at all (not `illum 0`, colour only).
    takes_light: Mask,
    /// Whether it has a specular term: `illum 2` and `ks ≠ 0`.
    has_specular: Mask,
    /// Whether a mirror ray must be traced.
    mirror: [bool; PACKET],
}

/// One light's terms at every lane, before shadows.
struct LightLanes {
    /// `L`.
    to_light: Vectors,
    /// `f·c`, the attenuation times the cone factor.
    scale: Lanes,
    /// `N·L`.
    n_dot_l: Lanes,
    /// Whether the light adds anything: `L` is defined, `N·L > 0` outside the tangent plane,
    /// the material takes light, and the terms are not both 0.
    lit: Mask,
    /// `spec_l` (first `V·R`, on the way to it).
    spec: Lanes,
    /// `f·c·Il·kd·max(N·L, 0)` and `f·c·Il·ks·spec`, saturated.
    diffuse: Vectors,
    specular: Vectors,
    /// The shadow rays, for the meshes, which test them together: each lane's origin (its
    /// direction is `to_light`) and interval.
    shadow_origin: Vectors,
    shadow_intervals: [Interval; PACKET],
    /// The light's candidate blockers that may block some lit lane.
    blockers: Vec<u32>,
}

impl Surfaces {
    /// The indices of the lanes in use, as [`RayPacket::lanes`].
    fn lanes(&self) -> std::ops::Range<usize> {
        0..self.len.min(PACKET)
    }

    /// No lanes.
    fn clear(&mut self) {
        self.len = 0;
        self.active = 0;
        self.planes.clear();
        self.normals_agree = true;
    }

    /// The lanes `bits` lie on the plane `object`.
    fn note_plane(&mut self, object: u32, bits: u64) {
        match self.planes.iter_mut().find(|(plane, _)| *plane == object) {
            Some((_, on)) => *on |= bits,
            // Past the first few planes the lanes are not noted: such a plane stays among a
            // light's blockers (`may_block_any`), which is always right.
            None => {
                let _ = self.planes.try_push((object, bits));
            }
        }
    }

    /// Whether `object` may block the shadow ray of any of the `lit` lanes (bits): not when
    /// it is a plane that all of them lie on.
    fn may_block_any(&self, scene: &Scene, object: u32, lit: u64) -> bool {
        if !matches!(scene.objects[object as usize].shape, Shape::Plane(_)) {
            return true;
        }
        let on = self
            .planes
            .iter()
            .find(|(plane, _)| *plane == object)
            .map_or(0, |&(_, on)| on);
        lit & !on != 0
    }

    fn new() -> Self {
        Self {
            len: 0,
            active: 0,
            index: [0; PACKET],
            point: Vectors::ZERO,
            geometric_normal: Vectors::ZERO,
            normals_agree: true,
            normal: Vectors::ZERO,
            to_eye: Vectors::ZERO,
            own_plane: [None; PACKET],
            planes: ArrayVec::new(),
            ka: Vectors::ZERO,
            kd: Vectors::ZERO,
            ks: Vectors::ZERO,
            ke: Vectors::ZERO,
            ns: [0.0; PACKET],
            illumination: [Illumination::Full; PACKET],
            takes_light: Mask::NONE,
            has_specular: Mask::NONE,
            mirror: [false; PACKET],
        }
    }

    /// Adds the hit `index` of a ray on a sphere or plane whose outward normal there is
    /// `outward`; `own_plane` is the plane's object.
    fn push(
        &mut self,
        scene: &Scene,
        index: usize,
        ray: &Ray,
        hit: &Intersection,
        outward: Vec3,
        own_plane: Option<u32>,
    ) {
        let to_eye = -ray.direction;
        let sign = if outward.dot(to_eye) < 0.0 { -1.0 } else { 1.0 };
        let normal = sign * outward;
        let named = &scene.materials[scene.objects[hit.object].material];
        let material = &named.material;
        let ka = if named.ka_follows_kd {
            material.kd
        } else {
            material.ka
        };
        let point = ray.at(hit.t);
        self.push_lane(
            index,
            [point, normal, normal, to_eye],
            own_plane,
            material,
            ka,
        );
    }

    /// Adds the hit `index` on a mesh, from its surface point (not a Gouraud-shaded one: its
    /// lighting is not evaluated at the point).
    fn push_surface(&mut self, index: usize, surface: &render::SurfacePoint) {
        let vectors = [
            surface.point,
            surface.geometric_normal,
            surface.normal,
            surface.to_eye,
        ];
        let material = &surface.material;
        self.normals_agree = false;
        self.push_lane(index, vectors, None, material, material.ka);
    }

    /// Adds four hits as the next chunk of lanes (the lanes filled so far must be whole
    /// chunks): what [`Surfaces::push`], or [`render::surface_point`] and
    /// [`Surfaces::push_surface`], make of each, made four at a time. Only for hits that
    /// [`next_four`] lets through.
    fn push_chunk(&mut self, scene: &Scene, four: [(usize, &Ray, &Intersection); WIDTH]) {
        let c = self.len / WIDTH;
        let o = four_vectors(|k| four[k].1.origin);
        let d = four_vectors(|k| four[k].1.direction);
        let t = f64x4::from(four.map(|(_, _, hit)| hit.t));
        // `Ray::at`: `o + t·d`; and `V = −d`, a flip of the sign bit as `Neg` is.
        let point = (o.0 + t * d.0, o.1 + t * d.1, o.2 + t * d.2);
        let sign_bit = f64x4::splat(-0.0);
        let to_eye = (d.0 ^ sign_bit, d.1 ^ sign_bit, d.2 ^ sign_bit);
        self.point.set_chunk(c, point);
        self.to_eye.set_chunk(c, to_eye);
        self.takes_light.0[c] = f64x4::ZERO;
        self.has_specular.0[c] = f64x4::ZERO;
        for (k, &(index, _, _)) in four.iter().enumerate() {
            self.index[c * WIDTH + k] = index;
        }
        let objects = four.map(|(_, _, hit)| hit.object);
        match &scene.objects[objects[0]].shape {
            Shape::Mesh(mesh) => {
                let on = four.map(|(_, _, hit)| (hit.primitive as usize, hit.barycentric));
                self.take_mesh_lanes(scene, c, mesh, 0xF, on, to_eye);
            }
            _ => {
                for (object, same) in groups(objects) {
                    self.take_object(scene, c, object as u32, same, point, to_eye);
                }
                // `N_g = N` on spheres and planes, read when other lanes are on a mesh.
                self.geometric_normal.set_chunk(c, self.normal.chunk(c));
            }
        }
        self.len += WIDTH;
        self.active |= 0xF << (c * WIDTH);
    }

    /// The lanes `same` (bits) of chunk `c` met `mesh`, lane `k` at the weights `on[k].1` of
    /// triangle `on[k].0`, seen along `to_eye`: their normals (flipped to face the viewer)
    /// and materials, as [`render::surface_point`] and [`Surfaces::push_surface`] give them.
    /// Only for the meshes that [`takes_in_lanes`] lets through.
    #[inline(never)]
    fn take_mesh_lanes(
        &mut self,
        scene: &Scene,
        c: usize,
        mesh: &Mesh,
        same: u32,
        mut on: [(usize, [f64; 3]); WIDTH],
        to_eye: (f64x4, f64x4, f64x4),
    ) {
        // The other lanes repeat a lane of the mesh; their results are not kept.
        let first = on[same.trailing_zeros() as usize];
        for k in (0..WIDTH).filter(|&k| same & (1 << k) == 0) {
            on[k] = first;
        }
        let triangles = on.map(|(triangle, _)| triangle);
        let (outward, shading) = mesh.normals_of_four(triangles, on.map(|(_, weights)| weights));
        // The two-sided flip of `render::surface_point`.
        let sign = dot(outward, to_eye)
            .simd_lt(f64x4::ZERO)
            .select(-f64x4::ONE, f64x4::ONE);
        let flip = |v: (f64x4, f64x4, f64x4)| (sign * v.0, sign * v.1, sign * v.2);
        blend(&mut self.geometric_normal, c, same, flip(outward));
        blend(&mut self.normal, c, same, flip(shading));
        self.normals_agree = false;
        let materials = triangles.map(|t| mesh.material_of(t));
        for (material, lanes) in groups(materials) {
            if lanes & same != 0 {
                self.take_material(c, lanes & same, &scene.materials[material], None);
            }
        }
    }

    /// Takes the packet's rays as the lanes, each where it is (lane `i` is hit `i`), when
    /// every object they may meet is a sphere, a plane or a mesh that [`takes_in_lanes`]
    /// lets through: what [`Surfaces::push`] and [`Surfaces::push_surface`] make of them one
    /// by one, made a chunk at a time. A ray that met nothing leaves its lane inactive.
    /// Returns the box of the points hit.
    fn take_rays(&mut self, scene: &Scene, rays: &RayPacket) -> Aabb {
        self.clear();
        self.len = rays.len.min(PACKET);
        // The box of the points, lane by lane (a lane that met nothing adds nothing).
        let infinity = f64x4::splat(f64::INFINITY);
        let mut low = (infinity, infinity, infinity);
        let mut high = (-infinity, -infinity, -infinity);
        // The lanes on meshes, as bits.
        let mut on_meshes = 0u64;
        for c in chunks(self.len) {
            let (o, d, t) = (rays.origin.chunk(c), rays.direction.chunk(c), rays.t.0[c]);
            // `Ray::at`: `o + t·d`; and `V = −d`, a flip of the sign bit as `Neg` is.
            let point = (o.0 + t * d.0, o.1 + t * d.1, o.2 + t * d.2);
            let sign_bit = f64x4::splat(-0.0);
            let to_eye = (d.0 ^ sign_bit, d.1 ^ sign_bit, d.2 ^ sign_bit);
            self.point.set_chunk(c, point);
            self.to_eye.set_chunk(c, to_eye);
            self.takes_light.0[c] = f64x4::ZERO;
            self.has_specular.0[c] = f64x4::ZERO;
            let in_use = (1u32 << (self.len - c * WIDTH).min(WIDTH)) - 1;
            let lanes = c * WIDTH..c * WIDTH + WIDTH;
            let objects = &rays.object[lanes.clone()];
            let lanes_meeting =
                |object| (0..WIDTH).fold(0, |bits, k| bits | u32::from(objects[k] == object) << k);
            let met = !lanes_meeting(NO_OBJECT) & in_use;
            for (k, index) in self.index[lanes.clone()].iter_mut().enumerate() {
                *index = c * WIDTH + k;
            }
            self.mirror[lanes].fill(false);
            self.active |= u64::from(met) << (c * WIDTH);
            let mut rest = met;
            while rest != 0 {
                let object = objects[rest.trailing_zeros() as usize];
                let same = lanes_meeting(object) & in_use;
                rest &= !same;
                match &scene.objects[object as usize].shape {
                    Shape::Mesh(mesh) => {
                        let on = std::array::from_fn(|k| {
                            let lane = c * WIDTH + k;
                            (rays.primitive[lane] as usize, rays.barycentric[lane])
                        });
                        self.take_mesh_lanes(scene, c, mesh, same, on, to_eye);
                        on_meshes |= u64::from(same) << (c * WIDTH);
                    }
                    _ => self.take_object(scene, c, object, same, point, to_eye),
                }
            }
            let (lowest, highest) = if met == 0xF {
                (point, point)
            } else {
                let met = mask_of(met);
                (
                    (
                        met.select(point.0, infinity),
                        met.select(point.1, infinity),
                        met.select(point.2, infinity),
                    ),
                    (
                        met.select(point.0, -infinity),
                        met.select(point.1, -infinity),
                        met.select(point.2, -infinity),
                    ),
                )
            };
            // The points are finite (a hit's `t` is), so no NaN to care for.
            low = (
                low.0.fast_min(lowest.0),
                low.1.fast_min(lowest.1),
                low.2.fast_min(lowest.2),
            );
            high = (
                high.0.fast_max(highest.0),
                high.1.fast_max(highest.1),
                high.2.fast_max(highest.2),
            );
        }
        if on_meshes != 0 {
            // `N_g = N` on spheres and planes: read, now that lanes are on a mesh.
            for c in chunks(self.len) {
                let others = !(on_meshes >> (c * WIDTH)) as u32 & 0xF;
                blend(&mut self.geometric_normal, c, others, self.normal.chunk(c));
            }
        }
        (0..WIDTH).fold(Aabb::EMPTY, |seen, k| Aabb {
            min: seen.min.min(lane_of(low, k)),
            max: seen.max.max(lane_of(high, k)),
        })
    }

    /// The lanes `same` (bits) of chunk `c` met `object`, a sphere or a plane, at `point`,
    /// seen along `to_eye`: their normals (flipped to face the viewer) and material, as
    /// [`Surfaces::push`] gives them.
    fn take_object(
        &mut self,
        scene: &Scene,
        c: usize,
        object: u32,
        same: u32,
        point: (f64x4, f64x4, f64x4),
        to_eye: (f64x4, f64x4, f64x4),
    ) {
        let splat3 = |v: Vec3| (f64x4::splat(v.x), f64x4::splat(v.y), f64x4::splat(v.z));
        let the_object = &scene.objects[object as usize];
        let (outward, own_plane) = match &the_object.shape {
            // `Sphere::normal_at`: `((p − center) / radius).normalize()`, which is
            // `q · (1 / √(q·q))`.
            Shape::Sphere(sphere) => {
                let radius = f64x4::splat(sphere.radius);
                let center = splat3(sphere.center);
                let q = (
                    (point.0 - center.0) / radius,
                    (point.1 - center.1) / radius,
                    (point.2 - center.2) / radius,
                );
                let inverse_length = f64x4::ONE / dot(q, q).sqrt();
                let n = (
                    q.0 * inverse_length,
                    q.1 * inverse_length,
                    q.2 * inverse_length,
                );
                (n, None)
            }
            Shape::Plane(plane) => {
                self.note_plane(object, u64::from(same) << (c * WIDTH));
                (splat3(plane.normal), Some(object))
            }
            // Never here: meshes take their lanes in `take_mesh_lanes`.
            Shape::Mesh(_) => return,
        };
        let sign = dot(outward, to_eye)
            .simd_lt(f64x4::ZERO)
            .select(-f64x4::ONE, f64x4::ONE);
        let normal = (sign * outward.0, sign * outward.1, sign * outward.2);
        blend(&mut self.normal, c, same, normal);
        self.take_material(c, same, &scene.materials[the_object.material], own_plane);
    }

    /// The lanes `same` (bits) of chunk `c` take the material `named` and lie on the plane
    /// `own_plane` if any, as [`Surfaces::push_lane`] sets them.
    fn take_material(
        &mut self,
        c: usize,
        same: u32,
        named: &NamedMaterial,
        own_plane: Option<u32>,
    ) {
        let splat3 = |v: Vec3| (f64x4::splat(v.x), f64x4::splat(v.y), f64x4::splat(v.z));
        let material = &named.material;
        let ka = if named.ka_follows_kd {
            material.kd
        } else {
            material.ka
        };
        let takes_light = material.illumination != Illumination::ColorOnly;
        let has_specular =
            material.illumination == Illumination::Full && material.ks != Color::ZERO;
        let mask = mask_of(same);
        let blend = |vectors: &mut Vectors, value| blend(vectors, c, same, value);
        blend(&mut self.ka, splat3(ka));
        blend(&mut self.kd, splat3(material.kd));
        blend(&mut self.ks, splat3(material.ks));
        blend(&mut self.ke, splat3(material.ke));
        if takes_light {
            self.takes_light.0[c] |= mask;
        }
        if has_specular {
            self.has_specular.0[c] |= mask;
        }
        let lanes = c * WIDTH..c * WIDTH + WIDTH;
        let own_planes = &mut self.own_plane[lanes.clone()];
        let ns = &mut self.ns[lanes.clone()];
        let illumination = &mut self.illumination[lanes.clone()];
        let mirror = &mut self.mirror[lanes];
        let is_mirror = material.is_mirror();
        for k in 0..WIDTH {
            if same & (1 << k) != 0 {
                own_planes[k] = own_plane;
                ns[k] = material.ns;
                illumination[k] = material.illumination;
                mirror[k] = is_mirror;
            }
        }
    }

    /// Adds a lane: the hit `index` at `point`, its `N_g`, `N` and `V`, the plane it lies on
    /// if any, its material and the `ka` that material takes there.
    fn push_lane(
        &mut self,
        index: usize,
        [point, geometric_normal, normal, to_eye]: [Vec3; 4],
        own_plane: Option<u32>,
        material: &Material,
        ka: Color,
    ) {
        let lane = self.len;
        self.len += 1;
        self.active |= 1 << lane;
        self.index[lane] = index;
        self.point.set(lane, point);
        self.geometric_normal.set(lane, geometric_normal);
        self.normal.set(lane, normal);
        self.to_eye.set(lane, to_eye);
        self.own_plane[lane] = own_plane;
        if let Some(plane) = own_plane {
            self.note_plane(plane, 1 << lane);
        }
        self.ka.set(lane, ka);
        self.kd.set(lane, material.kd);
        self.ks.set(lane, material.ks);
        self.ke.set(lane, material.ke);
        self.ns[lane] = material.ns;
        self.illumination[lane] = material.illumination;
        self.takes_light
            .set(lane, material.illumination != Illumination::ColorOnly);
        self.has_specular.set(
            lane,
            material.illumination == Illumination::Full && material.ks != Color::ZERO,
        );
        self.mirror[lane] = material.is_mirror();
    }

    /// Shades the lanes: `render::shade_among` in lanes, writing each total to
    /// `values[index]`.
    fn shade(
        &self,
        scene: &Scene,
        hits: &[PrimaryHit],
        blockers: &[Candidates],
        (lanes, diffuse, specular): (&mut LightLanes, &mut Vectors, &mut Vectors),
        stats: &mut RenderStats,
        values: &mut [Color],
    ) {
        let saturating = may_saturate(scene);
        *diffuse = Vectors::ZERO;
        *specular = Vectors::ZERO;
        for (index, light) in scene.lights.iter().enumerate() {
            self.incidence(scene, light, lanes);
            self.specular_factors(scene, lanes);
            self.light_terms(light, saturating, lanes);
            if scene.settings.shadows && light.casts_shadows() {
                let candidates = blockers.get(index).unwrap_or(&Candidates::All);
                self.shadows(scene, light, candidates, stats, lanes);
            }
            for c in chunks(self.len) {
                let lit = lanes.lit.0[c];
                let (dx, dy, dz) = diffuse.chunk(c);
                let (lx, ly, lz) = lanes.diffuse.chunk(c);
                diffuse.set_chunk(c, (dx + (lx & lit), dy + (ly & lit), dz + (lz & lit)));
                let (sx, sy, sz) = specular.chunk(c);
                let (lx, ly, lz) = lanes.specular.chunk(c);
                specular.set_chunk(c, (sx + (lx & lit), sy + (ly & lit), sz + (lz & lit)));
            }
        }
        // `I = ke + ka·Ia + Σ diffuse + Σ specular + kr·I_mirror` (`shading::Terms::total`),
        // where `illum 0` is colour only: `I = kd`, carried as the emission.
        let zero = f64x4::ZERO;
        let ambient = (
            f64x4::splat(scene.ambient.x),
            f64x4::splat(scene.ambient.y),
            f64x4::splat(scene.ambient.z),
        );
        for c in chunks(self.len) {
            let takes_light = self.takes_light.0[c];
            let (ka, kd, ke) = (self.ka.chunk(c), self.kd.chunk(c), self.ke.chunk(c));
            let (d, s) = (diffuse.chunk(c), specular.chunk(c));
            let channel = |ka: f64x4, kd: f64x4, ke: f64x4, ia: f64x4, d: f64x4, s: f64x4| {
                let emission = takes_light.select(ke, kd);
                let ambient = (ka * ia) & takes_light;
                let total = emission + ambient + d + s + zero;
                if saturating { saturate(total) } else { total }
            };
            let total = (
                channel(ka.0, kd.0, ke.0, ambient.0, d.0, s.0),
                channel(ka.1, kd.1, ke.1, ambient.1, d.1, s.1),
                channel(ka.2, kd.2, ke.2, ambient.2, d.2, s.2),
            );
            for k in 0..WIDTH {
                if self.in_use(c) & (1 << k) != 0 {
                    values[self.index[c * WIDTH + k]] = lane_of(total, k);
                }
            }
        }
        if scene.settings.max_depth > 0 {
            for lane in self.lanes().filter(|&lane| self.mirror[lane]) {
                let index = self.index[lane];
                let Some((ray, Some(hit))) = hits.get(index) else {
                    continue;
                };
                let material = self.material(lane);
                let surface = render::surface_point(scene, ray, hit);
                let terms = Terms {
                    diffuse: diffuse.get(lane),
                    specular: specular.get(lane),
                    mirror: render::mirror_term(scene, &surface, 0, stats),
                    ..Terms::unlit(&material, scene.ambient)
                };
                values[index] = terms.total();
            }
        }
    }

    /// The material of a lane, as `render::surface_point` makes it (`kr` aside: mirrors are
    /// traced from the hit itself).
    fn material(&self, lane: usize) -> Material {
        Material {
            ka: self.ka.get(lane),
            kd: self.kd.get(lane),
            ks: self.ks.get(lane),
            ns: self.ns[lane],
            kr: Color::ZERO,
            ke: self.ke.get(lane),
            illumination: self.illumination[lane],
        }
    }

    /// `L`, `f·c` and `N·L` of `light` at every lane, and which lanes it lights at all:
    /// `Light::incidence` and `render::faces_light` in lanes.
    fn incidence(&self, scene: &Scene, light: &Light, lanes: &mut LightLanes) {
        let zero = f64x4::ZERO;
        let (position, attenuation) = match light {
            Light::Directional(sun) => {
                let l = -sun.direction;
                let l = (f64x4::splat(l.x), f64x4::splat(l.y), f64x4::splat(l.z));
                for c in chunks(self.len) {
                    let n_dot_l = dot(self.normal.chunk(c), l);
                    lanes.to_light.set_chunk(c, l);
                    lanes.scale.0[c] = f64x4::ONE;
                    lanes.n_dot_l.0[c] = n_dot_l;
                    lanes.lit.0[c] = n_dot_l.simd_gt(zero) & self.takes_light.0[c];
                }
                return;
            }
            Light::Point(point) => (point.position, point.attenuation),
            Light::Spot(spot) => (spot.position, spot.attenuation),
        };
        let attenuated = attenuation != crate::light::Attenuation::default();
        let offset = f64x4::splat(scene.ray_offset());
        let constant = f64x4::splat(attenuation.constant);
        let linear = f64x4::splat(attenuation.linear);
        let quadratic = f64x4::splat(attenuation.quadratic);
        for c in chunks(self.len) {
            let p = self.point.chunk(c);
            let x = f64x4::splat(position.x) - p.0;
            let y = f64x4::splat(position.y) - p.1;
            let z = f64x4::splat(position.z) - p.2;
            let distance = (x * x + y * y + z * z).sqrt();
            let l = (x / distance, y / distance, z / distance);
            let factor = if attenuated {
                let denominator = constant + linear * distance + quadratic * distance * distance;
                min(f64x4::ONE / denominator, f64x4::ONE)
            } else {
                f64x4::ONE
            };
            let n_dot_l = dot(self.normal.chunk(c), l);
            let in_tangent_plane = distance.is_finite() & (distance * n_dot_l).simd_le(offset);
            lanes.to_light.set_chunk(c, l);
            lanes.scale.0[c] = factor;
            lanes.n_dot_l.0[c] = n_dot_l;
            lanes.lit.0[c] = distance.simd_gt(zero)
                & n_dot_l.simd_gt(zero)
                & !in_tangent_plane
                & self.takes_light.0[c];
        }
        if let Light::Spot(spot) = light {
            for i in self.lanes() {
                if lanes.lit.is_set(i) {
                    let scale = lanes.scale.get(i) * spot.cone(lanes.to_light.get(i));
                    lanes.scale.set(i, scale);
                }
            }
        }
    }

    /// `spec_l` at the lit lanes whose material has a specular term (`shading::phong_specular`
    /// or `shading::blinn_phong_specular`); 0 elsewhere.
    fn specular_factors(&self, scene: &Scene, lanes: &mut LightLanes) {
        let zero = f64x4::ZERO;
        let far_viewer = scene.far_viewer_direction();
        let far = (
            f64x4::splat(far_viewer.x),
            f64x4::splat(far_viewer.y),
            f64x4::splat(far_viewer.z),
        );
        for c in chunks(self.len) {
            let v = match scene.settings.viewer {
                Viewer::Local => self.to_eye.chunk(c),
                Viewer::Infinite => far,
            };
            let wanted = lanes.lit.0[c] & self.has_specular.0[c];
            // A chunk of the ground (`ks = 0`), or lit by no light: nothing to compute.
            if wanted.to_bitmask() == 0 {
                lanes.spec.0[c] = zero;
                continue;
            }
            let (n, l) = (self.normal.chunk(c), lanes.to_light.chunk(c));
            match scene.settings.model {
                SpecularModel::Phong => {
                    // `R = 2(N·L)N − L` and `V·R` in lanes, then the powers one by one.
                    let twice_n_dot_l = f64x4::splat(2.0) * lanes.n_dot_l.0[c];
                    let r = (
                        twice_n_dot_l * n.0 - l.0,
                        twice_n_dot_l * n.1 - l.1,
                        twice_n_dot_l * n.2 - l.2,
                    );
                    let v_dot_r = dot(v, r);
                    let wanted = wanted & v_dot_r.simd_gt(zero);
                    let mut spec = min(v_dot_r, f64x4::ONE).to_array();
                    for (k, spec) in spec.iter_mut().enumerate() {
                        *spec = if wanted.to_bitmask() & (1 << k) != 0 {
                            spec.powf(self.ns[c * WIDTH + k])
                        } else {
                            0.0
                        };
                    }
                    lanes.spec.0[c] = f64x4::from(spec);
                }
                SpecularModel::BlinnPhong => {
                    let mut spec = [0.0; WIDTH];
                    for (k, spec) in spec.iter_mut().enumerate() {
                        if wanted.to_bitmask() & (1 << k) != 0 {
                            let (n, l, v) = (lane_of(n, k), lane_of(l, k), lane_of(v, k));
                            *spec = blinn_phong_specular(n, l, v, self.ns[c * WIDTH + k]);
                        }
                    }
                    lanes.spec.0[c] = f64x4::from(spec);
                }
            }
        }
    }

    /// `f·c·Il·kd·max(N·L, 0)` and `f·c·Il·ks·spec` at every lane, saturated
    /// (`shading::light_terms` with `s = 1`); a lane whose terms are both 0 is not lit.
    fn light_terms(&self, light: &Light, saturating: bool, lanes: &mut LightLanes) {
        let saturate = |x: f64x4| if saturating { saturate(x) } else { x };
        let intensity = match light {
            Light::Point(point) => point.intensity,
            Light::Directional(sun) => sun.intensity,
            Light::Spot(spot) => spot.intensity,
        };
        let intensity = (
            f64x4::splat(intensity.x),
            f64x4::splat(intensity.y),
            f64x4::splat(intensity.z),
        );
        let zero = f64x4::ZERO;
        for c in chunks(self.len) {
            // `arriving = f·s·c·Il`, with `f·s = f` for `s = 1`.
            let scale = lanes.scale.0[c];
            let arriving = (
                scale * intensity.0,
                scale * intensity.1,
                scale * intensity.2,
            );
            let n_dot_l = lanes.n_dot_l.0[c];
            let (kd, ks) = (self.kd.chunk(c), self.ks.chunk(c));
            let diffuse = (
                saturate(arriving.0 * kd.0 * n_dot_l),
                saturate(arriving.1 * kd.1 * n_dot_l),
                saturate(arriving.2 * kd.2 * n_dot_l),
            );
            let spec = lanes.spec.0[c];
            let has_spec = spec.simd_gt(zero);
            let no_diffuse =
                diffuse.0.simd_eq(zero) & diffuse.1.simd_eq(zero) & diffuse.2.simd_eq(zero);
            // Where no lane has a specular factor (the ground, `ks = 0`), the term is 0.
            let (specular, adds_nothing) = if has_spec.to_bitmask() == 0 {
                ((zero, zero, zero), no_diffuse)
            } else {
                let specular = (
                    saturate(arriving.0 * ks.0 * spec) & has_spec,
                    saturate(arriving.1 * ks.1 * spec) & has_spec,
                    saturate(arriving.2 * ks.2 * spec) & has_spec,
                );
                let no_specular =
                    specular.0.simd_eq(zero) & specular.1.simd_eq(zero) & specular.2.simd_eq(zero);
                (specular, no_diffuse & no_specular)
            };
            lanes.diffuse.set_chunk(c, diffuse);
            lanes.specular.set_chunk(c, specular);
            lanes.lit.0[c] &= !adds_nothing;
        }
    }

    /// The active lanes of chunk `c`, as bits.
    fn in_use(&self, c: usize) -> u32 {
        ((self.active >> (c * WIDTH)) & 0xF) as u32
    }

    /// Casts a shadow ray from each lit lane towards `light`, testing `candidates`, and
    /// leaves the lanes it blocks unlit: `render::is_blocked_among` in lanes. Spheres and
    /// planes are tested in lanes, each mesh against all the rays at once
    /// ([`Mesh::occludes_lanes`], or one by one when they go different ways), and a
    /// scene-wide search one ray at a time.
    fn shadows(
        &self,
        scene: &Scene,
        light: &Light,
        candidates: &Candidates,
        stats: &mut RenderStats,
        lanes: &mut LightLanes,
    ) {
        let mut lit = 0u64;
        for c in chunks(self.len) {
            let bits = lanes.lit.0[c].to_bitmask() & self.in_use(c);
            stats.shadow_rays += u64::from(bits.count_ones());
            lit |= u64::from(bits) << (c * WIDTH);
        }
        if lit == 0 || !render::may_block(candidates, None) {
            return;
        }
        let Candidates::Only(objects) = candidates else {
            self.cast_shadows(scene, light, &Candidates::All, lanes);
            return;
        };
        // A tile of the ground, with no other object near the light's way: no ray to cast.
        let mut blockers = std::mem::take(&mut lanes.blockers);
        blockers.clear();
        blockers.extend(
            objects
                .iter()
                .copied()
                .filter(|&object| self.may_block_any(scene, object, lit)),
        );
        let blockers = Candidates::Only(blockers);
        if render::may_block(&blockers, None) {
            self.cast_shadows(scene, light, &blockers, lanes);
        }
        if let Candidates::Only(blockers) = blockers {
            lanes.blockers = blockers;
        }
    }

    /// The shadow rays of [`Surfaces::shadows`], cast from the lit lanes and tested against
    /// `candidates`.
    fn cast_shadows(
        &self,
        scene: &Scene,
        light: &Light,
        candidates: &Candidates,
        lanes: &mut LightLanes,
    ) {
        let zero = f64x4::ZERO;
        let offset = f64x4::splat(scene.ray_offset());
        let position = light.position();
        // The lanes still lit, as bits (bit `i`: lane `i`), once spheres and planes are done,
        // with their rays kept for the meshes among the candidates, if any.
        let mut open = 0u64;
        let meshes_block = match candidates {
            Candidates::Only(objects) => objects
                .iter()
                .any(|&object| matches!(scene.objects[object as usize].shape, Shape::Mesh(_))),
            Candidates::All => false,
        };
        for c in chunks(self.len) {
            let lit = lanes.lit.0[c].to_bitmask() & self.in_use(c);
            if lit == 0 {
                continue;
            }
            // `render::spawn_ray`: off the surface on the side the ray leaves by. Where
            // `N = N_g`, that is the side of `N` for a lit lane (`N·L > 0`): `+offset`.
            let (l, p) = (lanes.to_light.chunk(c), self.point.chunk(c));
            let (n, along) = if self.normals_agree {
                (self.normal.chunk(c), offset)
            } else {
                let n = self.geometric_normal.chunk(c);
                let side = dot(l, n).simd_ge(zero).select(f64x4::ONE, -f64x4::ONE);
                (n, side * offset)
            };
            let origin = (p.0 + along * n.0, p.1 + along * n.1, p.2 + along * n.2);
            let t_max = match position {
                Some(position) => {
                    let to = (
                        f64x4::splat(position.x) - origin.0,
                        f64x4::splat(position.y) - origin.1,
                        f64x4::splat(position.z) - origin.2,
                    );
                    dot(to, to).sqrt() - offset
                }
                None => f64x4::splat(f64::INFINITY),
            };
            let mut blocked = zero;
            match candidates {
                Candidates::Only(objects) => {
                    for &object in objects {
                        blocked |= match &scene.objects[object as usize].shape {
                            Shape::Sphere(sphere) => sphere_hits(sphere, origin, l, t_max).0,
                            Shape::Plane(plane) => {
                                // A point on the plane is never blocked by it: when every lit
                                // lane lies on it (a tile of the ground), there is no test.
                                let on_plane = self.lying_on(c, object);
                                if lit & !on_plane == 0 {
                                    zero
                                } else {
                                    plane_hits(plane, origin, l, t_max).0 & !mask_of(on_plane)
                                }
                            }
                            Shape::Mesh(_) => zero,
                        };
                    }
                }
                Candidates::All => {
                    blocked = one_by_one(lit, |k| {
                        let ray = Ray::new(lane_of(origin, k), lane_of(l, k));
                        scene.occluded(&ray, t_max.as_array()[k])
                    });
                }
            }
            let ahead = t_max.simd_gt(zero);
            lanes.lit.0[c] &= !(blocked & ahead);
            if !meshes_block {
                continue;
            }
            let still_open = (lanes.lit.0[c] & ahead).to_bitmask() & lit;
            lanes.shadow_origin.set_chunk(c, origin);
            for (k, &t_max) in t_max.as_array().iter().enumerate() {
                lanes.shadow_intervals[c * WIDTH + k] = Interval::new(0.0, t_max);
            }
            open |= u64::from(still_open) << (c * WIDTH);
        }
        let Candidates::Only(objects) = candidates else {
            return;
        };
        if !meshes_block {
            return;
        }
        for &object in objects {
            let Shape::Mesh(mesh) = &scene.objects[object as usize].shape else {
                continue;
            };
            if open == 0 {
                return;
            }
            let blocked = mesh_shadows(mesh, lanes, open);
            open &= !blocked;
            for c in chunks(self.len) {
                let bits = ((blocked >> (c * WIDTH)) & 0xF) as u32;
                lanes.lit.0[c] &= !mask_of(bits);
            }
        }
    }

    /// The lanes of chunk `c` whose point lies on the plane `object`, as bits.
    fn lying_on(&self, c: usize, object: u32) -> u32 {
        let planes = &self.own_plane[c * WIDTH..c * WIDTH + WIDTH];
        let on = |k: usize| u32::from(planes[k] == Some(object)) << k;
        (on(0) | on(1) | on(2) | on(3)) & self.in_use(c)
    }
}

/// The lanes among `open` (bits) whose shadow ray meets `mesh`: all their rays at once, or
/// one by one when they go different ways.
fn mesh_shadows(mesh: &Mesh, lanes: &LightLanes, open: u64) -> u64 {
    let rays = RayLanes {
        origin: lanes.shadow_origin.arrays(),
        direction: lanes.to_light.arrays(),
    };
    let intervals = &lanes.shadow_intervals;
    mesh.occludes_lanes(&rays, intervals, open)
        .unwrap_or_else(|| {
            let mut blocked = 0;
            let mut each = open;
            while each != 0 {
                let k = each.trailing_zeros() as usize;
                each &= each - 1;
                if mesh.occludes(&rays.ray(k), intervals[k]) {
                    blocked |= 1 << k;
                }
            }
            blocked
        })
}

/// The distinct values among four lanes' `values`, in order of their first lane, each with
/// the lanes that hold it as bits.
fn groups<T: Copy + PartialEq>(values: [T; WIDTH]) -> impl Iterator<Item = (T, u32)> {
    let mut rest = 0xFu32;
    std::iter::from_fn(move || {
        if rest == 0 {
            return None;
        }
        let value = values[rest.trailing_zeros() as usize];
        let same = (0..WIDTH).fold(0, |bits, k| bits | u32::from(values[k] == value) << k);
        rest &= !same;
        Some((value, same))
    })
}

/// Chunk `c` of `vectors` takes `value` in the lanes `same` (bits) and keeps its own in the
/// others.
fn blend(vectors: &mut Vectors, c: usize, same: u32, (x, y, z): (f64x4, f64x4, f64x4)) {
    let value = if same == 0xF {
        (x, y, z)
    } else {
        let mask = mask_of(same);
        let old = vectors.chunk(c);
        (
            mask.select(x, old.0),
            mask.select(y, old.1),
            mask.select(z, old.2),
        )
    };
    vectors.set_chunk(c, value);
}

/// The vector of lane `k` of three coordinates.
fn lane_of(v: (f64x4, f64x4, f64x4), k: usize) -> Vec3 {
    Vec3::new(v.0.as_array()[k], v.1.as_array()[k], v.2.as_array()[k])
}

/// A mask of the lanes among the bits `lanes` for which `test(lane)` holds.
fn one_by_one(lanes: u32, mut test: impl FnMut(usize) -> bool) -> f64x4 {
    let mut mask = [0.0; WIDTH];
    for (k, lane) in mask.iter_mut().enumerate() {
        if lanes & (1 << k) != 0 && test(k) {
            *lane = f64::from_bits(u64::MAX);
        }
    }
    f64x4::from(mask)
}
