//! The ray caster: camera → closest hit → shading → pixel (SPEC §1 and §2).
//!
//! For each pixel the camera makes one primary ray (or `samples` of them, always in the same
//! pattern); [`trace`] finds what the ray sees and [`shade`] evaluates the illumination
//! equation there, casting one shadow ray per light and, for mirrors, one mirror ray per
//! bounce. Rows are independent, so they run on every core with the `parallel` feature, and
//! the image is bit-identical whatever the number of threads.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::color::Color;
use crate::geometry::{MeshShading, Shape};
use crate::image::Framebuffer;
use crate::light::{Incidence, Light};
use crate::material::Material;
use crate::math::{Interval, Ray, Vec3};
use crate::scene::{Intersection, NamedMaterial, Scene};
use crate::shading::{LightTerms, SurfaceFrame, Terms, Viewer, light_terms, reflect};

/// How many rays of each kind a render cast.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Rays from the camera.
    pub primary_rays: u64,
    /// Rays towards lights.
    pub shadow_rays: u64,
    /// Rays from mirrors.
    pub mirror_rays: u64,
}

impl RenderStats {
    /// All rays together.
    pub fn total_rays(&self) -> u64 {
        self.primary_rays + self.shadow_rays + self.mirror_rays
    }

    fn add(&mut self, other: &RenderStats) {
        self.primary_rays += other.primary_rays;
        self.shadow_rays += other.shadow_rays;
        self.mirror_rays += other.mirror_rays;
    }
}

/// The render was stopped through [`RenderControl::cancel`] before it finished.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the render was cancelled")]
pub struct Cancelled;

/// Hooks into a running render: progress reports and cancellation. Both are optional.
#[derive(Default, Clone, Copy)]
pub struct RenderControl<'a> {
    /// Called after each finished row with the number of rows finished so far.
    pub progress: Option<&'a (dyn Fn(u32) + Sync)>,
    /// When it becomes true, the remaining rows are skipped and the render returns
    /// [`Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
}

/// Renders the scene with its own settings.
///
/// # Errors
/// [`Cancelled`] when `control.cancel` was set during the render.
pub fn render(
    scene: &Scene,
    control: RenderControl<'_>,
) -> Result<(Framebuffer, RenderStats), Cancelled> {
    let settings = &scene.settings;
    let mut framebuffer = Framebuffer::new(settings.width, settings.height);
    let rows_done = AtomicU64::new(0);
    let render_row = |y: u32, row: &mut [[f32; 3]], encoded: &mut [u8]| -> Option<RenderStats> {
        if control
            .cancel
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
        {
            return None;
        }
        let mut stats = RenderStats::default();
        for (x, (linear, bytes)) in row.iter_mut().zip(encoded.chunks_exact_mut(3)).enumerate() {
            let color = render_pixel(scene, x as u32, y, &mut stats);
            *linear = crate::image::linear_f32(color);
            bytes.copy_from_slice(&settings.encoding.encode_color(color));
        }
        let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(progress) = control.progress {
            progress(done as u32);
        }
        Some(stats)
    };
    let (linear_rows, encoded_rows) = framebuffer.rows_mut();
    let row_stats = for_each_row(linear_rows, encoded_rows, &render_row);
    let mut total = RenderStats::default();
    for stats in row_stats {
        total.add(&stats.ok_or(Cancelled)?);
    }
    Ok((framebuffer, total))
}

/// Runs `render_row` on every row, in parallel when the `parallel` feature is on.
#[cfg(feature = "parallel")]
fn for_each_row<'a, F>(
    linear_rows: std::slice::ChunksExactMut<'a, [f32; 3]>,
    encoded_rows: std::slice::ChunksExactMut<'a, u8>,
    render_row: &F,
) -> Vec<Option<RenderStats>>
where
    F: Fn(u32, &mut [[f32; 3]], &mut [u8]) -> Option<RenderStats> + Sync,
{
    use rayon::prelude::*;
    let rows: Vec<_> = linear_rows.zip(encoded_rows).collect();
    rows.into_par_iter()
        .enumerate()
        .map(|(y, (linear, encoded))| render_row(y as u32, linear, encoded))
        .collect()
}

/// Runs `render_row` on every row, one after the other.
#[cfg(not(feature = "parallel"))]
fn for_each_row<'a, F>(
    linear_rows: std::slice::ChunksExactMut<'a, [f32; 3]>,
    encoded_rows: std::slice::ChunksExactMut<'a, u8>,
    render_row: &F,
) -> Vec<Option<RenderStats>>
where
    F: Fn(u32, &mut [[f32; 3]], &mut [u8]) -> Option<RenderStats>,
{
    linear_rows
        .zip(encoded_rows)
        .enumerate()
        .map(|(y, (linear, encoded))| render_row(y as u32, linear, encoded))
        .collect()
}

/// The linear, unclamped value of pixel `(x, y)`: the mean of its primary rays' intensities.
pub fn render_pixel(scene: &Scene, x: u32, y: u32, stats: &mut RenderStats) -> Color {
    let settings = &scene.settings;
    let samples = settings.samples.max(1);
    if samples == 1 {
        let ray = scene
            .camera
            .pixel_center_ray(x, y, settings.width, settings.height);
        stats.primary_rays += 1;
        return trace(scene, &ray, 0, stats);
    }
    let mut sum = Color::ZERO;
    for sample in 0..samples {
        let (dx, dy) = sample_offset(sample);
        let ray = scene.camera.ray_through(
            f64::from(x) + dx,
            f64::from(y) + dy,
            settings.width,
            settings.height,
        );
        stats.primary_rays += 1;
        sum += trace(scene, &ray, 0, stats);
    }
    sum / f64::from(samples)
}

/// Where sample `i` of a pixel falls, as an offset from its top-left corner in `[0, 1)²`.
///
/// Sample 0 is the pixel centre `(0.5, 0.5)`; the others follow the R2 low-discrepancy
/// sequence (Roberts, 2018) from there, `frac(0.5 + i·α)` with `α = (1/g, 1/g²)` and `g` the
/// plastic number. The pattern is the same for every pixel and needs no random numbers, so
/// an image is reproducible bit for bit.
pub fn sample_offset(i: u32) -> (f64, f64) {
    const G: f64 = 1.324_717_957_244_746;
    let i = f64::from(i);
    let fract = |value: f64| value - value.floor();
    (fract(0.5 + i / G), fract(0.5 + i / (G * G)))
}

/// What a ray sees: the shaded intensity of the closest surface, or the background.
///
/// `depth` is the number of mirror bounces that led to this ray (0 for a primary ray).
pub fn trace(scene: &Scene, ray: &Ray, depth: u32, stats: &mut RenderStats) -> Color {
    match scene.closest_hit(ray, Interval::POSITIVE) {
        Some(hit) => shade(scene, ray, &hit, depth, stats).total(),
        None => scene.settings.background,
    }
}

/// The geometry and material of a hit that shading needs, after the two-sided flip.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfacePoint {
    /// `p`, the hit point.
    pub point: Vec3,
    /// `N_g`, the geometric normal, facing the viewer.
    pub geometric_normal: Vec3,
    /// `N`, the shading normal, facing the viewer.
    pub normal: Vec3,
    /// `V = −d`, towards where the ray came from.
    pub to_eye: Vec3,
    /// Whether the normals were negated because `N_g·V < 0`.
    pub flipped: bool,
    /// The material at the point: the object's, with `kd` from a texture or vertex colours.
    pub material: Material,
    /// For Gouraud-shaded meshes: the triangle's corners, their (flipped) normals and the
    /// barycentric weights of the hit.
    pub gouraud: Option<GouraudCorners>,
}

/// What Gouraud shading needs: the lighting is evaluated at the corners and interpolated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GouraudCorners {
    /// The corners `p0, p1, p2`.
    pub positions: [Vec3; 3],
    /// Their unit normals, facing the viewer.
    pub normals: [Vec3; 3],
    /// The weights of the hit point.
    pub barycentric: [f64; 3],
}

/// The point, normals, `V` and material of a hit. Surfaces are two-sided: if the geometric
/// normal faces away from the viewer (`N_g·V < 0`), both normals are negated before anything
/// else (`N_g·V = 0`: no flip).
pub fn surface_point(scene: &Scene, ray: &Ray, hit: &Intersection) -> SurfacePoint {
    let point = ray.at(hit.t);
    let object = &scene.objects[hit.object];
    let to_eye = -ray.direction;
    let (outward, shading_normal, named, texcoord, color, corners) = match &object.shape {
        Shape::Sphere(sphere) => {
            let n = sphere.normal_at(point);
            (n, n, &scene.materials[object.material], None, None, None)
        }
        Shape::Plane(plane) => (
            plane.normal,
            plane.normal,
            &scene.materials[object.material],
            None,
            None,
            None,
        ),
        Shape::Mesh(mesh) => {
            let triangle = hit.primitive as usize;
            let surface = mesh.surface(triangle, hit.barycentric);
            let corners = (mesh.shading() == MeshShading::Gouraud)
                .then(|| (mesh.corners(triangle), mesh.corner_normals(triangle)));
            (
                surface.face_normal,
                surface.shading_normal,
                &scene.materials[surface.material],
                surface.texcoord,
                surface.color,
                corners,
            )
        }
    };
    let flipped = outward.dot(to_eye) < 0.0;
    let sign = if flipped { -1.0 } else { 1.0 };
    SurfacePoint {
        point,
        geometric_normal: sign * outward,
        normal: sign * shading_normal,
        to_eye,
        flipped,
        material: material_at(named, texcoord, color),
        gouraud: corners.map(|(positions, normals)| GouraudCorners {
            positions,
            normals: normals.map(|n| sign * n),
            barycentric: hit.barycentric,
        }),
    }
}

/// The material at a point: vertex colours replace `kd`, a texture multiplies it, and `ka`
/// follows `kd` when the file gave no `ka`.
fn material_at(
    named: &NamedMaterial,
    texcoord: Option<(f64, f64)>,
    color: Option<Color>,
) -> Material {
    let mut material = named.material.clone();
    if let Some(color) = color {
        material.kd = color;
    }
    if let (Some(texture), Some((u, v))) = (&named.diffuse_texture, texcoord) {
        material.kd *= texture.sample(u, v);
    }
    if named.ka_follows_kd {
        material.ka = material.kd;
    }
    material
}

/// A ray leaving the surface at `point` in `direction`, started a small offset off the
/// surface on the side it leaves by, so that it cannot hit the surface it starts on.
pub fn spawn_ray(scene: &Scene, surface: &SurfacePoint, direction: Vec3) -> Ray {
    let side = if direction.dot(surface.geometric_normal) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let origin = surface.point + side * scene.ray_offset() * surface.geometric_normal;
    Ray::new(origin, direction)
}

/// The terms of the equation at a hit:
///
/// ```text
/// I = ke + ka·Ia + Σ_l f_l·s_l·c_l·Il·( kd·max(N·L, 0) + ks·spec_l ) + kr·I_mirror
/// ```
///
/// Shadow rays are cast only for lights that add something (`N·L > 0`): behind the surface
/// the light adds nothing whatever blocks it.
pub fn shade(
    scene: &Scene,
    ray: &Ray,
    hit: &Intersection,
    depth: u32,
    stats: &mut RenderStats,
) -> Terms {
    let settings = &scene.settings;
    let surface = surface_point(scene, ray, hit);
    let material = &surface.material;
    let frame = SurfaceFrame {
        n: surface.normal,
        v_specular: match settings.viewer {
            Viewer::Local => surface.to_eye,
            Viewer::Infinite => scene.far_viewer_direction(),
        },
    };
    let mut terms = Terms::unlit(material, scene.ambient);
    for light in &scene.lights {
        let Some(incidence) = light.incidence(surface.point) else {
            continue;
        };
        let unshadowed = match &surface.gouraud {
            Some(corners) => gouraud_light_terms(scene, ray, corners, material, light),
            None if faces_light(scene, surface.normal, &incidence) => {
                light_terms(material, &frame, &incidence, 1.0, settings.model)
            }
            None => continue,
        };
        if unshadowed == LightTerms::default() {
            continue;
        }
        if settings.shadows && light.casts_shadows() {
            stats.shadow_rays += 1;
            if is_blocked(scene, &surface, &incidence, light.position()) {
                continue;
            }
        }
        terms.add_light(unshadowed);
    }
    if material.is_mirror() && depth < settings.max_depth {
        let direction = reflect(surface.to_eye, surface.normal);
        let mirror_ray = spawn_ray(scene, &surface, direction);
        stats.mirror_rays += 1;
        terms.mirror = material.kr * trace(scene, &mirror_ray, depth + 1, stats);
    }
    terms
}

/// Whether the light is in front of the surface, `N·L > 0`, where a light with a position
/// that lies within the ray offset of the tangent plane (`d·(N·L) ≤ offset`) counts as lying
/// in it: `N·L = 0`, and the light adds nothing.
///
/// For a light placed exactly on a surface, the `N·L` computed at a hit point is rounding
/// noise of that point (about 1e-16), positive at some pixels and negative at others; Phong's
/// specular term does not vanish as `N·L → 0⁺`, so the noise would light random pixels with
/// a full highlight. The tolerance is the one the shadow rays already use: nearer the
/// surface than the offset, the renderer cannot tell which side a point is on.
pub fn faces_light(scene: &Scene, normal: Vec3, incidence: &Incidence) -> bool {
    let n_dot_l = normal.dot(incidence.to_light);
    let in_tangent_plane =
        incidence.distance.is_finite() && incidence.distance * n_dot_l <= scene.ray_offset();
    n_dot_l > 0.0 && !in_tangent_plane
}

/// Gouraud shading of one light: `f·c·Il·(kd·max(N·L, 0) + ks·spec)` evaluated at the three
/// corners with their own `N`, `L` and `V`, then interpolated with the hit's barycentric
/// weights. Shadows are not part of it: the caller tests them at the hit point.
pub fn gouraud_light_terms(
    scene: &Scene,
    ray: &Ray,
    corners: &GouraudCorners,
    material: &Material,
    light: &Light,
) -> LightTerms {
    let mut sum = LightTerms::default();
    for ((position, normal), weight) in corners
        .positions
        .iter()
        .zip(corners.normals)
        .zip(corners.barycentric)
    {
        let Some(incidence) = light.incidence(*position) else {
            continue;
        };
        if !faces_light(scene, normal, &incidence) {
            continue;
        }
        let v_specular = match scene.settings.viewer {
            Viewer::Local => (ray.origin - *position).normalize_or_zero(),
            Viewer::Infinite => scene.far_viewer_direction(),
        };
        let frame = SurfaceFrame {
            n: normal,
            v_specular,
        };
        let corner = light_terms(material, &frame, &incidence, 1.0, scene.settings.model);
        sum.diffuse += weight * corner.diffuse;
        sum.specular += weight * corner.specular;
    }
    sum
}

/// `s_l = 0`: whether a surface lies strictly between the point and the light (towards
/// infinity for a light without a position).
pub fn is_blocked(
    scene: &Scene,
    surface: &SurfacePoint,
    incidence: &Incidence,
    light_position: Option<Vec3>,
) -> bool {
    let shadow_ray = spawn_ray(scene, surface, incidence.to_light);
    let t_max = match light_position {
        Some(position) => (position - shadow_ray.origin).length() - scene.ray_offset(),
        None => f64::INFINITY,
    };
    t_max > 0.0 && scene.occluded(&shadow_ray, t_max)
}
