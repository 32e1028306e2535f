//! The scene: camera, lights, materials and objects, built and validated once, then shared
//! read-only by every thread of the renderer.
//!
//! Scene files are read by [`crate::io::scene_file`]; this module holds the model itself,
//! the render settings, the limits every scene must respect, and the two ray queries the
//! renderer asks of the scene: the closest hit and whether a segment is blocked.

use std::sync::Arc;

use crate::accel::Bvh;
use crate::camera::Camera;
use crate::color::{Color, Encoding};
use crate::cull::{BoundingSphere, Frustum, PatchSpheres, ShadowVolume};
use crate::geometry::{Plane, Shape};
use crate::light::Light;
use crate::material::Material;
use crate::math::{Aabb, Interval, Ray, Vec3};
use crate::shading::{SpecularModel, Viewer};
use crate::texture::Texture;

/// The `[render]` table: how the image is made.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Primary rays per pixel.
    pub samples: u32,
    /// Phong or Blinn-Phong specular.
    pub model: SpecularModel,
    /// Local or infinite viewer.
    pub viewer: Viewer,
    /// Whether any light casts shadows.
    pub shadows: bool,
    /// Mirror bounces: 0 means no mirror term.
    pub max_depth: u32,
    /// What a ray that hits nothing sees.
    pub background: Color,
    /// How the clamped intensity becomes an 8-bit value.
    pub encoding: Encoding,
}

impl Default for RenderSettings {
    /// The contract's defaults: 800×600, 1 sample, Phong, local viewer, shadows on, 4 bounces,
    /// black background, linear encoding.
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            samples: 1,
            model: SpecularModel::Phong,
            viewer: Viewer::Local,
            shadows: true,
            max_depth: 4,
            background: Color::ZERO,
            encoding: Encoding::Linear,
        }
    }
}

/// The largest scene the program accepts. Sizes over these are errors, not slow renders or
/// an exhausted machine; every message that reports one names the `phong` flag that raises
/// it (docs/limits.md has the table and the reasons for each default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest width or height in pixels (SPEC §3: 1..=16384). `--max-size`.
    pub max_dimension: u32,
    /// Largest `width × height`. `--max-pixels`.
    pub max_pixels: u64,
    /// Largest `samples`. `--max-samples`.
    pub max_samples: u32,
    /// Largest `max_depth`. `--max-depth`.
    pub max_depth: u32,
    /// The most triangles in all the scene's meshes together, counted (or bounded from
    /// above) from each file before it is parsed. `--max-triangles`.
    pub max_triangles: u64,
    /// The most memory the scene may need, estimated before anything large is allocated:
    /// the framebuffer, every mesh (its file, arrays and BVH) and every texture (from its
    /// header); see [`crate::io::budget`]. `--max-memory`.
    pub max_memory_bytes: u64,
    /// Largest texture width or height in texels, read from the image's header before it
    /// is decoded. At most [`crate::texture::MAX_TEXTURE_SIZE`]. `--max-texture`.
    pub max_texture_dimension: u32,
}

impl Default for Limits {
    /// 16384 pixels a side and 16384² in all (SPEC §3), 4096 samples, 64 bounces, 50 million
    /// triangles, 4 GiB of memory and 16384-texel textures. The memory budget is the
    /// smallest round size in which the largest default image fits (16384² pixels at 15
    /// bytes each is 3.75 GiB) and half of a common 8 GiB laptop or CI machine; the
    /// 871,414-triangle Stanford dragon needs about 0.2 GiB of it.
    fn default() -> Self {
        Self {
            max_dimension: 16384,
            max_pixels: 16384 * 16384,
            max_samples: 4096,
            max_depth: 64,
            max_triangles: 50_000_000,
            max_memory_bytes: 4 << 30,
            max_texture_dimension: crate::texture::MAX_TEXTURE_SIZE,
        }
    }
}

/// An object of the scene: a shape and the index of its material in [`Scene::materials`].
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A material with the name the scene file (or a mesh file) gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    /// The key under `[materials]`, or the mesh file's name for it.
    pub name: String,
    /// The coefficients.
    pub material: Material,
    /// A texture that multiplies `kd` (from a mesh file).
    pub diffuse_texture: Option<Arc<Texture>>,
    /// Whether `ka` follows `kd` (no `Ka` in the file), so the texture multiplies it too.
    pub ka_follows_kd: bool,
}

impl NamedMaterial {
    /// A scene-file material: no texture.
    pub fn new(name: impl Into<String>, material: Material) -> Self {
        Self {
            name: name.into(),
            material,
            diffuse_texture: None,
            ka_follows_kd: false,
        }
    }
}

/// A complete, validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The `[render]` settings.
    pub settings: RenderSettings,
    /// The camera.
    pub camera: Camera,
    /// `Ia`, the ambient intensity (0 when `[ambient]` is absent).
    pub ambient: Color,
    /// The lights, in file order.
    pub lights: Vec<Light>,
    /// The materials, in file order.
    pub materials: Vec<NamedMaterial>,
    /// The objects, in file order.
    pub objects: Vec<Object>,
    /// The BVH over the bounded objects, and the planes outside it.
    accel: SceneAccel,
    /// `1e-6` of the scene's size: how far spawned rays start off their surface.
    ray_offset: f64,
    /// What the user should know that is not an error (skipped triangles, missing MTL, …).
    pub warnings: Vec<String>,
    /// The estimated memory of the meshes and textures (bytes), as the scene-file reader
    /// counted it against [`Limits::max_memory_bytes`]; 0 for a scene built in code. The
    /// framebuffer is not included: it follows the render settings.
    pub resident_bytes: u64,
}

/// The scene's top-level acceleration: a BVH over objects with bounds (spheres, meshes),
/// and the unbounded planes, which every ray tests.
#[derive(Clone, Debug, Default, PartialEq)]
struct SceneAccel {
    bvh: Bvh,
    /// BVH primitive `i` is object `bounded[i]`.
    bounded: Vec<u32>,
    unbounded: Vec<u32>,
    /// What tile culling tests, in object order; `None` in a scene of many objects, where
    /// the BVH culls better than a list does.
    culling: Option<Vec<(u32, CullBound)>>,
    /// Slack of the culling tests for rounding: `1e-9` of the scene's size.
    cull_margin: f64,
}

/// Culling keeps a list only for scenes with at most this many bounded objects.
const MAX_CULLED_OBJECTS: usize = 64;

/// How culling sees an object.
#[derive(Clone, Debug, PartialEq)]
enum CullBound {
    Sphere(BoundingSphere),
    /// A mesh: one sphere around its box, tested first (most tiles' volumes miss it), then
    /// spheres around groups of patches of its surface and around the patches.
    Spheres(PatchSpheres),
    Plane(Plane),
}

/// How many spheres culling keeps around patches of a mesh: enough to follow a model's
/// shape (a tile's shadow capsule that passes beside the bunny misses them all, where it
/// meets the one sphere around its box), few enough to test per tile.
const MESH_CULL_PARTS: usize = 64;

/// The objects a bundle of rays may meet, as culling found them.
#[derive(Clone, Debug, PartialEq)]
pub enum Candidates {
    /// Any object: ask the BVH.
    All,
    /// Only these objects (indices into [`Scene::objects`], ascending).
    Only(Vec<u32>),
}

/// The closest surface a ray met: which object, where along the ray, and where on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intersection {
    /// The ray parameter of the hit.
    pub t: f64,
    /// Index into [`Scene::objects`].
    pub object: usize,
    /// The triangle, for a mesh.
    pub primitive: u32,
    /// Barycentric weights on that triangle.
    pub barycentric: [f64; 3],
}

/// Command-line values that replace the scene file's `[render]` keys.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderOverrides {
    /// `--width`.
    pub width: Option<u32>,
    /// `--height`.
    pub height: Option<u32>,
    /// `--samples`.
    pub samples: Option<u32>,
    /// `--model`.
    pub model: Option<SpecularModel>,
    /// `--viewer`.
    pub viewer: Option<Viewer>,
    /// `--no-shadows` gives `Some(false)`.
    pub shadows: Option<bool>,
}

/// A value that breaks one of the [`Limits`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    /// A render setting outside its range.
    #[error(
        "{what} = {value} is out of range; allowed: {allowed}{}",
        raise_hint(flag)
    )]
    OutOfRange {
        /// The setting, e.g. `width`.
        what: &'static str,
        /// The value given.
        value: u64,
        /// The accepted range, in words.
        allowed: String,
        /// The `phong` flag that raises the limit, e.g. `--max-size` (empty: none does).
        flag: &'static str,
    },
    /// The estimated memory of the render is over [`Limits::max_memory_bytes`].
    #[error(
        "the render needs an estimated {} ({}), over the memory budget of {}; raise it \
         with --max-memory",
        crate::io::budget::format_bytes(*needed),
        detail,
        crate::io::budget::format_bytes(*budget)
    )]
    Memory {
        /// The estimate, in bytes.
        needed: u64,
        /// [`Limits::max_memory_bytes`].
        budget: u64,
        /// What the estimate is made of, in words.
        detail: String,
    },
}

/// ` (raise the limit with --max-size)`, or nothing without a flag.
pub(crate) fn raise_hint(flag: &str) -> String {
    if flag.is_empty() {
        String::new()
    } else {
        format!(" (raise the limit with {flag})")
    }
}

impl Limits {
    /// Checks the render settings against these limits.
    ///
    /// # Errors
    /// The first setting out of range.
    pub fn check(&self, settings: &RenderSettings) -> Result<(), LimitError> {
        let range = |what, value: u32, max: u32, min: u32, flag| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(LimitError::OutOfRange {
                    what,
                    value: u64::from(value),
                    allowed: format!("{min}..={max}"),
                    flag: if value > max { flag } else { "" },
                })
            }
        };
        range("width", settings.width, self.max_dimension, 1, "--max-size")?;
        range(
            "height",
            settings.height,
            self.max_dimension,
            1,
            "--max-size",
        )?;
        range(
            "samples",
            settings.samples,
            self.max_samples,
            1,
            "--max-samples",
        )?;
        range(
            "max_depth",
            settings.max_depth,
            self.max_depth,
            0,
            "--max-depth",
        )?;
        let pixels = u64::from(settings.width) * u64::from(settings.height);
        if pixels > self.max_pixels {
            return Err(LimitError::OutOfRange {
                what: "width × height",
                value: pixels,
                allowed: format!("at most {} pixels", self.max_pixels),
                flag: "--max-pixels",
            });
        }
        Ok(())
    }

    /// Checks that the framebuffer of `settings` and `scene_bytes` (the estimate of the
    /// scene's meshes and textures) fit in [`Limits::max_memory_bytes`] together.
    ///
    /// # Errors
    /// [`LimitError::Memory`], with the estimate and what it is made of.
    pub fn check_memory(
        &self,
        settings: &RenderSettings,
        scene_bytes: u64,
    ) -> Result<(), LimitError> {
        use crate::io::budget::{format_bytes, framebuffer_bytes};
        let image = framebuffer_bytes(settings.width, settings.height);
        let needed = image.saturating_add(scene_bytes);
        if needed <= self.max_memory_bytes {
            return Ok(());
        }
        Err(LimitError::Memory {
            needed,
            budget: self.max_memory_bytes,
            detail: format!(
                "{} for the {} × {} image, {} for the meshes and textures",
                format_bytes(image),
                settings.width,
                settings.height,
                format_bytes(scene_bytes)
            ),
        })
    }
}

/// Every object as culling sees it, in object order.
fn culling_bounds(objects: &[Object]) -> Vec<(u32, CullBound)> {
    objects
        .iter()
        .enumerate()
        .map(|(index, object)| {
            let bound = match &object.shape {
                Shape::Sphere(sphere) => CullBound::Sphere(BoundingSphere {
                    center: sphere.center,
                    radius: sphere.radius,
                }),
                Shape::Plane(plane) => CullBound::Plane(plane.clone()),
                Shape::Mesh(mesh) => CullBound::Spheres(PatchSpheres::of(mesh, MESH_CULL_PARTS)),
            };
            (index as u32, bound)
        })
        .collect()
}

impl Scene {
    /// Assembles a scene and builds its acceleration structure. The parts must already be
    /// valid (the scene-file reader checks them): every object's material index is in range.
    pub fn new(
        settings: RenderSettings,
        camera: Camera,
        ambient: Color,
        lights: Vec<Light>,
        materials: Vec<NamedMaterial>,
        objects: Vec<Object>,
    ) -> Self {
        debug_assert!(objects.iter().all(|o| o.material < materials.len()));
        let mut bounded = Vec::new();
        let mut boxes = Vec::new();
        let mut unbounded = Vec::new();
        for (index, object) in objects.iter().enumerate() {
            match object.shape.bounds() {
                Some(bounds) => {
                    bounded.push(index as u32);
                    boxes.push(bounds);
                }
                None => unbounded.push(index as u32),
            }
        }
        let (bvh, order) = Bvh::build(&boxes);
        let culling = (bounded.len() <= MAX_CULLED_OBJECTS).then(|| culling_bounds(&objects));
        let bounded = order.iter().map(|&i| bounded[i as usize]).collect();
        let mut scene = Self {
            settings,
            camera,
            ambient,
            lights,
            materials,
            objects,
            accel: SceneAccel {
                bvh,
                bounded,
                unbounded,
                culling,
                cull_margin: 0.0,
            },
            ray_offset: 0.0,
            warnings: Vec::new(),
            resident_bytes: 0,
        };
        let size = scene.size();
        scene.ray_offset = 1e-6 * size;
        scene.accel.cull_margin = 1e-9 * size;
        scene
    }

    /// Replaces the render settings named in `overrides`, then checks the limits again,
    /// the memory budget included (a larger image needs a larger framebuffer).
    ///
    /// # Errors
    /// A [`LimitError`] when an override is out of range, or the image it asks for does
    /// not fit in the memory budget beside the scene; the scene is then unchanged.
    pub fn apply_overrides(
        &mut self,
        overrides: &RenderOverrides,
        limits: &Limits,
    ) -> Result<(), LimitError> {
        let mut settings = self.settings.clone();
        if let Some(width) = overrides.width {
            settings.width = width;
        }
        if let Some(height) = overrides.height {
            settings.height = height;
        }
        if let Some(samples) = overrides.samples {
            settings.samples = samples;
        }
        if let Some(model) = overrides.model {
            settings.model = model;
        }
        if let Some(viewer) = overrides.viewer {
            settings.viewer = viewer;
        }
        if let Some(shadows) = overrides.shadows {
            settings.shadows = shadows;
        }
        limits.check(&settings)?;
        limits.check_memory(&settings, self.resident_bytes)?;
        self.settings = settings;
        Ok(())
    }

    /// The material of an object as the scene assigns it (a mesh's triangles may carry
    /// their own materials from the mesh file; see [`crate::render::surface_point`]).
    pub fn material_of(&self, object: usize) -> &Material {
        &self.materials[self.objects[object].material].material
    }

    /// The closest object `ray` meets with `t` strictly inside `interval`; of objects met at
    /// the very same `t` (coincident surfaces), the first in the scene.
    pub fn closest_hit(&self, ray: &Ray, interval: Interval) -> Option<Intersection> {
        let mut closest: Option<Intersection> = None;
        let mut range = interval;
        // The search goes on up to just past the closest `t`, so that an object met at the
        // same `t` is still seen, and the tie goes to the lower index whatever the BVH's
        // order: the same answer as the object-order loops below.
        let mut consider = |object: u32, range: Interval| {
            let hit = self.objects[object as usize].shape.intersect(ray, range)?;
            if closest.is_some_and(|best| best.t == hit.t && best.object < object as usize) {
                return None;
            }
            closest = Some(Intersection {
                t: hit.t,
                object: object as usize,
                primitive: hit.primitive,
                barycentric: hit.barycentric,
            });
            Some(hit.t.next_up())
        };
        for &object in &self.accel.unbounded {
            if let Some(t) = consider(object, range) {
                range.max = t;
            }
        }
        match self.accel.bounded[..] {
            // One bounded object (a mesh on a ground plane): a mesh's own hierarchy starts
            // with the same box test, so the scene's would only add a traversal per ray.
            [object] => {
                consider(object, range);
            }
            _ => {
                self.accel.bvh.closest_hit(ray, range, |i, range| {
                    consider(self.accel.bounded[i], range)
                });
            }
        }
        closest
    }

    /// The closest hit found by testing every object: the twin of [`Scene::closest_hit`].
    pub fn closest_hit_brute_force(&self, ray: &Ray, interval: Interval) -> Option<Intersection> {
        let mut closest: Option<Intersection> = None;
        let mut range = interval;
        for (object, candidate) in self.objects.iter().enumerate() {
            if let Some(hit) = candidate.shape.intersect(ray, range) {
                range.max = hit.t;
                closest = Some(Intersection {
                    t: hit.t,
                    object,
                    primitive: hit.primitive,
                    barycentric: hit.barycentric,
                });
            }
        }
        closest
    }

    /// Whether any object meets `ray` with `0 < t < t_max`: the shadow query.
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        let range = Interval::new(0.0, t_max);
        let occludes = |object: u32| self.objects[object as usize].shape.occludes(ray, range);
        self.accel.unbounded.iter().any(|&object| occludes(object))
            || match self.accel.bounded[..] {
                // As in `closest_hit`: one bounded object needs no scene-level traversal.
                [object] => occludes(object),
                _ => self
                    .accel
                    .bvh
                    .any_hit(ray, range, |i, _| occludes(self.accel.bounded[i])),
            }
    }

    /// The objects whose bounds meet `frustum`: the only ones its rays need test.
    pub fn candidates_in_frustum(&self, frustum: &Frustum) -> Candidates {
        let mut candidates = Candidates::All;
        self.candidates_in_frustum_into(frustum, &mut candidates);
        candidates
    }

    /// [`Scene::candidates_in_frustum`], written over `out` (whose list, if it has one, is
    /// reused: the renderer asks for every tile).
    pub fn candidates_in_frustum_into(&self, frustum: &Frustum, out: &mut Candidates) {
        self.candidates_into(out, |bound| match bound {
            CullBound::Sphere(sphere) => frustum.may_meet(sphere),
            CullBound::Spheres(spheres) => spheres.any_may_meet(|sphere| frustum.may_meet(sphere)),
            CullBound::Plane(_) => true,
        });
    }

    /// The objects whose bounds meet `volume`: the only ones that can block its shadow rays.
    pub fn candidates_in_shadow_volume(&self, volume: &ShadowVolume) -> Candidates {
        let mut candidates = Candidates::All;
        self.candidates_in_shadow_volume_into(volume, &mut candidates);
        candidates
    }

    /// [`Scene::candidates_in_shadow_volume`], written over `out` (whose list, if it has one,
    /// is reused).
    pub fn candidates_in_shadow_volume_into(&self, volume: &ShadowVolume, out: &mut Candidates) {
        self.candidates_into(out, |bound| match bound {
            CullBound::Sphere(sphere) => volume.may_meet(sphere),
            CullBound::Spheres(spheres) => spheres.any_may_meet(|sphere| volume.may_meet(sphere)),
            CullBound::Plane(plane) => volume.may_meet_plane(plane),
        });
    }

    fn candidates_into(&self, out: &mut Candidates, may_meet: impl Fn(&CullBound) -> bool) {
        let Some(bounds) = &self.accel.culling else {
            *out = Candidates::All;
            return;
        };
        let objects = bounds
            .iter()
            .filter(|(_, bound)| may_meet(bound))
            .map(|&(object, _)| object);
        match out {
            Candidates::Only(list) => {
                list.clear();
                list.extend(objects);
            }
            Candidates::All => *out = Candidates::Only(objects.collect()),
        }
    }

    /// How much the culling volumes are widened for rounding: `1e-9` of the scene's size.
    pub fn cull_margin(&self) -> f64 {
        self.accel.cull_margin
    }

    /// [`Scene::closest_hit`] among `candidates` only (which must hold every object the ray
    /// can meet). The same answer, ties included.
    pub fn closest_hit_among(
        &self,
        ray: &Ray,
        interval: Interval,
        candidates: &Candidates,
    ) -> Option<Intersection> {
        let Candidates::Only(objects) = candidates else {
            return self.closest_hit(ray, interval);
        };
        let mut closest = None;
        let mut range = interval;
        for &object in objects {
            if let Some(hit) = self.objects[object as usize].shape.intersect(ray, range) {
                range.max = hit.t;
                closest = Some(Intersection {
                    t: hit.t,
                    object: object as usize,
                    primitive: hit.primitive,
                    barycentric: hit.barycentric,
                });
            }
        }
        closest
    }

    /// [`Scene::occluded`] among `candidates` only (which must hold every object the ray can
    /// meet), leaving out `except`, an object the caller knows the ray cannot meet.
    pub fn occluded_among(
        &self,
        ray: &Ray,
        t_max: f64,
        candidates: &Candidates,
        except: Option<u32>,
    ) -> bool {
        let Candidates::Only(objects) = candidates else {
            return self.occluded(ray, t_max);
        };
        let range = Interval::new(0.0, t_max);
        objects.iter().any(|&object| {
            Some(object) != except && self.objects[object as usize].shape.occludes(ray, range)
        })
    }

    /// The size of the scene: the diagonal of the box around its finite geometry, the camera
    /// and the positioned lights. Never below 1e-300, so offsets scaled by it stay positive.
    pub fn size(&self) -> f64 {
        let mut bounds = Aabb::EMPTY.including(self.camera.position);
        for object in &self.objects {
            bounds = bounds.union(object.shape.extent());
        }
        for light in &self.lights {
            if let Some(position) = light.position() {
                bounds = bounds.including(position);
            }
        }
        let largest_coordinate = bounds.min.abs().max(bounds.max.abs()).max_element();
        bounds.diagonal_length().max(largest_coordinate).max(1e-300)
    }

    /// How far shadow and mirror rays start off the surface: `1e-6` of the scene's size,
    /// well inside the contract's "at most 1e-4 of the scene's size".
    pub fn ray_offset(&self) -> f64 {
        self.ray_offset
    }

    /// `V` of the infinite viewer: `−forward` of the camera.
    pub fn far_viewer_direction(&self) -> Vec3 {
        -self.camera.forward
    }
}
