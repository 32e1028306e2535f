//! The ray caster: camera → closest hit → shading → pixel (SPEC §1 and §2).
//!
//! For each pixel the camera makes one primary ray (or `samples` of them, always in the same
//! pattern); [`trace`] finds what the ray sees and [`shade`] evaluates the illumination
//! equation there, casting one shadow ray per light and, for mirrors, one mirror ray per
//! bounce. The image is made in small tiles ([`render_tile`]), so that culling can leave each
//! tile only the few objects its rays may meet (see [`crate::cull`]). Tiles are independent,
//! so bands of them run on every core with the `parallel` feature, and the image is
//! bit-identical whatever the number of threads.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::color::Color;
use crate::cull::{Frustum, LightSource, ShadowVolume};
use crate::geometry::{MeshShading, Shape};
use crate::image::Framebuffer;
use crate::light::{Incidence, Light};
use crate::material::Material;
use crate::math::{Aabb, Interval, Ray, Vec3};
use crate::packet;
use crate::scene::{Candidates, Intersection, NamedMaterial, Scene};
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
    /// Called after each finished band of rows with the number of rows finished so far.
    pub progress: Option<&'a (dyn Fn(u32) + Sync)>,
    /// When it becomes true, the remaining bands are skipped and the render returns
    /// [`Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Keep only the 8-bit values (all a PNG needs): the linear `f32` buffer is left
    /// unwritten, and [`Framebuffer::has_linear`] is false. Its pages are then never touched:
    /// at 1080p that is 25 MB less memory and some 6,000 page faults fewer.
    pub eight_bit_only: bool,
    /// Called with the 8-bit RGB values of finished rows (row after row, three bytes a pixel),
    /// from the top of the image down, each row once, as soon as it and every row above it
    /// are done; never twice at the same time. So a PNG can be encoded while the rows below
    /// are still being rendered. On cancellation the calls stop.
    pub rows_in_order: Option<&'a RowsHook<'a>>,
}

/// What [`RenderControl::rows_in_order`] calls: the 8-bit RGB values of whole rows.
pub type RowsHook<'a> = dyn Fn(&[u8]) + Sync + 'a;

/// Hands finished bands of rows to [`RenderControl::rows_in_order`] in image order: a band
/// that finishes before the ones above it waits here until they are done too.
///
/// A thread that finishes a band leaves it in `waiting` and, if no other thread is handing
/// bands on at that moment, hands on every band that is next in turn; otherwise it goes
/// back to rendering at once, and the thread that is handing on takes its band too.
///
/// A band is held as `B`: the framebuffer's rows (`&[u8]`), or a buffer of its own
/// (`Vec<u8>`, [`render_rows`]) that is given back once handed on, for a later band.
struct RowsInOrder<'h, B> {
    hook: &'h RowsHook<'h>,
    waiting: Mutex<Waiting<B>>,
    /// Held by the one thread that calls `hook`, so that its calls are one at a time.
    handing_on: Mutex<()>,
}

/// The next band to hand on, and the finished bands below it.
struct Waiting<B> {
    next: usize,
    finished: Vec<Option<B>>,
}

impl<B> Waiting<B> {
    /// The next band in turn, if it is finished; it is then counted as handed on.
    fn take_next(&mut self) -> Option<B> {
        let rows = self.finished.get_mut(self.next)?.take()?;
        self.next += 1;
        Some(rows)
    }

    fn next_is_finished(&self) -> bool {
        self.finished.get(self.next).is_some_and(Option::is_some)
    }
}

impl<'h, B: AsRef<[u8]>> RowsInOrder<'h, B> {
    /// Nothing handed on yet, of `bands` bands.
    fn new(hook: &'h RowsHook<'h>, bands: usize) -> Self {
        Self {
            hook,
            waiting: Mutex::new(Waiting {
                next: 0,
                finished: (0..bands).map(|_| None).collect(),
            }),
            handing_on: Mutex::new(()),
        }
    }

    /// Leaves `rows`, band `band`, to be handed on in turn; each band this call hands on is
    /// then given to `handed_on`.
    fn band_finished(&self, band: usize, rows: B, mut handed_on: impl FnMut(B)) {
        self.waiting_state().finished[band] = Some(rows);
        // A band left after the handing-on thread looked for it, but before it let go, would
        // be missed: so look again after letting go.
        while let Ok(handing_on) = self.handing_on.try_lock() {
            while let Some(rows) = self.waiting_state().take_next() {
                (self.hook)(rows.as_ref());
                handed_on(rows);
            }
            drop(handing_on);
            if !self.waiting_state().next_is_finished() {
                return;
            }
        }
    }

    fn waiting_state(&self) -> std::sync::MutexGuard<'_, Waiting<B>> {
        self.waiting
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// Renders the scene with its own settings.
///
/// The image is made in square tiles (see [`render_tile`]), bands of tiles in parallel.
///
/// # Errors
/// [`Cancelled`] when `control.cancel` was set during the render.
pub fn render(
    scene: &Scene,
    control: RenderControl<'_>,
) -> Result<(Framebuffer, RenderStats), Cancelled> {
    let settings = &scene.settings;
    let side = tile_side(settings.samples);
    let mut framebuffer = Framebuffer::new(settings.width, settings.height);
    if control.eight_bit_only {
        framebuffer.drop_linear();
    }
    let bands = BandRenderer::new(scene, &control, !control.eight_bit_only);
    let (linear_bands, encoded_bands) = framebuffer.bands_mut(side);
    let rows_in_order = control
        .rows_in_order
        .map(|hook| RowsInOrder::new(hook, encoded_bands.len()));
    let band_stats = for_each_band(
        linear_bands.zip(encoded_bands).enumerate(),
        |(band, (linear, encoded))| {
            let stats = bands.render(band as u32, linear, encoded)?;
            if let Some(rows_in_order) = &rows_in_order {
                rows_in_order.band_finished(band, &*encoded, drop);
            }
            Some(stats)
        },
    );
    Ok((framebuffer, total_of(band_stats)?))
}

/// Renders the scene as [`render`] does, but keeps no image: the 8-bit values of each band
/// of rows go to `rows`, as to [`RenderControl::rows_in_order`] (row after row from the top,
/// each once, never two calls at once), and the band's memory then serves a later band. So a
/// PNG can be made with a few bands in memory instead of the whole image: at 1080p, 6 MB
/// less memory touched for the first time (some 1,500 page faults).
/// `control.eight_bit_only` and `control.rows_in_order` are not used.
///
/// # Errors
/// [`Cancelled`] when `control.cancel` was set during the render; the calls to `rows` then
/// stop.
pub fn render_rows(
    scene: &Scene,
    control: RenderControl<'_>,
    rows: &RowsHook<'_>,
) -> Result<RenderStats, Cancelled> {
    let settings = &scene.settings;
    let side = tile_side(settings.samples);
    let band_bytes = 3 * settings.width as usize * side as usize;
    let image_bytes = 3 * settings.width as usize * settings.height as usize;
    let band_count = image_bytes.div_ceil(band_bytes.max(1));
    let bands = BandRenderer::new(scene, &control, false);
    let rows_in_order = RowsInOrder::new(rows, band_count);
    // Bands handed on, whose memory waits for the next band a thread starts.
    let spare: Mutex<Vec<Vec<u8>>> = Mutex::new(Vec::new());
    let take_spare = || spare.lock().unwrap_or_else(|e| e.into_inner()).pop();
    let render_and_hand_on = |band: usize| {
        let bytes = band_bytes.min(image_bytes - band * band_bytes);
        let mut encoded = take_spare().unwrap_or_default();
        encoded.resize(bytes, 0);
        let stats = bands.render(band as u32, &mut [], &mut encoded)?;
        rows_in_order.band_finished(band, encoded, |spent| {
            spare.lock().unwrap_or_else(|e| e.into_inner()).push(spent);
        });
        Some(stats)
    };
    total_of(for_each_band(0..band_count, render_and_hand_on))
}

/// The sum of the bands' statistics, or [`Cancelled`] if a band was skipped.
fn total_of(band_stats: Vec<Option<RenderStats>>) -> Result<RenderStats, Cancelled> {
    let mut total = RenderStats::default();
    for stats in band_stats {
        total.add(&stats.ok_or(Cancelled)?);
    }
    Ok(total)
}

/// What every band of a render shares: the scene, its controls, and whether the linear
/// values are kept.
struct BandRenderer<'a> {
    scene: &'a Scene,
    control: &'a RenderControl<'a>,
    keep_linear: bool,
    rows_done: AtomicU64,
}

impl<'a> BandRenderer<'a> {
    fn new(scene: &'a Scene, control: &'a RenderControl<'a>, keep_linear: bool) -> Self {
        Self {
            scene,
            control,
            keep_linear,
            rows_done: AtomicU64::new(0),
        }
    }

    /// Renders band `band` (rows `band · side ..`, tile by tile) into `linear` (when the
    /// linear values are kept) and `encoded`, both the band's own pixels; `None` when the
    /// render is cancelled.
    fn render(
        &self,
        band: u32,
        linear: &mut [[f32; 3]],
        encoded: &mut [u8],
    ) -> Option<RenderStats> {
        let control = self.control;
        if control
            .cancel
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
        {
            return None;
        }
        let settings = &self.scene.settings;
        let (width, height) = (settings.width, settings.height);
        let side = tile_side(settings.samples);
        let mut stats = RenderStats::default();
        let mut scratch = TileScratch::default();
        let y0 = band * side;
        let rows = side.min(height - y0);
        for x0 in (0..width).step_by(side as usize) {
            let tile = Tile {
                x0,
                y0,
                width: side.min(width - x0),
                height: rows,
            };
            let values = render_tile_values(self.scene, &tile, &mut scratch, &mut stats);
            for (row, pixels) in values.chunks(tile.width as usize).enumerate() {
                let i = (row as u32 * width + x0) as usize;
                if self.keep_linear {
                    for (linear, &color) in linear[i..i + pixels.len()].iter_mut().zip(pixels) {
                        *linear = crate::image::linear_f32(color);
                    }
                }
                let bytes = &mut encoded[3 * i..3 * (i + pixels.len())];
                settings.encoding.encode_colors(pixels, bytes);
            }
        }
        let done = self.rows_done.fetch_add(u64::from(rows), Ordering::Relaxed) + u64::from(rows);
        if let Some(progress) = control.progress {
            progress(done as u32);
        }
        Some(stats)
    }
}

/// The side of the square tiles: 8 pixels, smaller when the pixels take many samples, so
/// that a tile's primary hits (kept until it is shaded) stay few.
fn tile_side(samples: u32) -> u32 {
    const MAX_RAYS_PER_TILE: u32 = 4096;
    let mut side = 8;
    while side > 1 && side * side * samples.max(1) > MAX_RAYS_PER_TILE {
        side /= 2;
    }
    side
}

/// Runs `render_and_hand_on` on every band, in parallel when the `parallel` feature is on,
/// and collects what it returns, in the bands' order.
///
/// In parallel the bands are handed out from the top down, one to each thread that is free
/// (`par_bridge`), so that they finish roughly in order and [`RenderControl::rows_in_order`]
/// seldom waits.
fn for_each_band<I, F>(bands: I, render_and_hand_on: F) -> Vec<Option<RenderStats>>
where
    I: Iterator + Send,
    I::Item: Send,
    F: Fn(I::Item) -> Option<RenderStats> + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        bands.par_bridge().map(render_and_hand_on).collect()
    }
    #[cfg(not(feature = "parallel"))]
    bands.map(render_and_hand_on).collect()
}

/// A rectangle of pixels rendered together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// The left column.
    pub x0: u32,
    /// The top row.
    pub y0: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Tile {
    /// Calls `visit(x, y)` for each pixel, row by row. (Two plain loops: a `flat_map`
    /// iterator cost 3 % of a render in index arithmetic.)
    #[inline(always)]
    fn for_each_pixel(&self, mut visit: impl FnMut(u32, u32)) {
        for y in self.y0..self.y0 + self.height {
            for x in self.x0..self.x0 + self.width {
                visit(x, y);
            }
        }
    }

    /// How many pixels it has.
    fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The volume the tile's primary rays pass through. Every sample of pixel `(x, y)` lies in
    /// `[x, x + 1) × [y, y + 1)`, so the tile's rectangle holds them all.
    fn frustum(&self, scene: &Scene) -> Frustum {
        let settings = &scene.settings;
        Frustum::of_pixels(
            &scene.camera,
            (f64::from(self.x0), f64::from(self.y0)),
            (
                f64::from(self.x0 + self.width),
                f64::from(self.y0 + self.height),
            ),
            (settings.width, settings.height),
            scene.cull_margin(),
        )
    }
}

/// A primary ray of a tile and what it hit.
pub(crate) type PrimaryHit = (Ray, Option<Intersection>);

/// What [`render_tile`] keeps from tile to tile, so that it allocates only for the first.
#[derive(Debug)]
pub struct TileScratch {
    /// The tile's primary rays and their hits.
    hits: Vec<PrimaryHit>,
    /// The value of each primary ray.
    values: Vec<Color>,
    /// The value of each pixel, where pixels take several rays.
    pixels: Vec<Color>,
    /// The arrays of the packets.
    packets: Box<packet::Workspace>,
    /// The objects the tile's frustum may meet.
    visible: Candidates,
    /// For each light, the objects that may block it in the tile.
    blockers: Vec<Candidates>,
}

impl Default for TileScratch {
    fn default() -> Self {
        Self {
            hits: Vec::new(),
            values: Vec::new(),
            pixels: Vec::new(),
            packets: packet::Workspace::new(),
            visible: Candidates::Only(Vec::new()),
            blockers: Vec::new(),
        }
    }
}

/// Renders the pixels of `tile`, handing each one's value to `emit(x, y, value)`.
///
/// Two passes. First every primary ray of the tile is traced, testing only the objects the
/// tile's frustum may meet. Then, knowing the box of the points the tile sees, the objects
/// that may block each light there are found once for the tile, and every hit is shaded
/// testing only those. The culling is conservative, so each pixel is exactly what
/// [`trace`] would give its rays one by one. Both passes take the rays in packets
/// ([`crate::packet`]), with the same result bit for bit.
pub fn render_tile(
    scene: &Scene,
    tile: &Tile,
    scratch: &mut TileScratch,
    stats: &mut RenderStats,
    mut emit: impl FnMut(u32, u32, Color),
) {
    let mut values = render_tile_values(scene, tile, scratch, stats).iter();
    tile.for_each_pixel(|x, y| emit(x, y, *values.next().expect("a value for every pixel")));
}

/// [`render_tile`]'s values, pixel by pixel in rows (the tile's `width` to a row), each the
/// mean of its pixel's rays.
pub fn render_tile_values<'s>(
    scene: &Scene,
    tile: &Tile,
    scratch: &'s mut TileScratch,
    stats: &mut RenderStats,
) -> &'s [Color] {
    let settings = &scene.settings;
    let samples = settings.samples.max(1);
    let frustum = tile.frustum(scene);
    let TileScratch {
        hits,
        values,
        pixels,
        packets: workspace,
        visible,
        blockers,
    } = scratch;
    values.clear();
    scene.candidates_in_frustum_into(&frustum, visible);
    match visible {
        // Only spheres and planes, in one packet: its lanes are shaded as they are.
        Candidates::Only(visible)
            if packet::fits_lanes(scene, tile.pixels() * samples as usize, visible) =>
        {
            let (rays, seen) = packet::trace_lanes(scene, tile, &frustum, visible, workspace);
            stats.primary_rays += rays as u64;
            shadow_candidates(scene, &seen, blockers);
            packet::shade_lanes(scene, blockers, workspace, stats, values);
        }
        candidates => {
            hits.clear();
            match candidates {
                Candidates::Only(visible) => {
                    packet::trace_primary(scene, tile, &frustum, visible, workspace, hits);
                }
                Candidates::All => tile.for_each_pixel(|x, y| {
                    for sample in 0..samples {
                        let ray = primary_ray(scene, x, y, sample);
                        let hit = scene.closest_hit(&ray, Interval::POSITIVE);
                        hits.push((ray, hit));
                    }
                }),
            }
            stats.primary_rays += hits.len() as u64;
            let seen = hits
                .iter()
                .filter_map(|(ray, hit)| hit.map(|hit| ray.at(hit.t)))
                .fold(Aabb::EMPTY, Aabb::including);
            shadow_candidates(scene, &seen, blockers);
            packet::shade(scene, hits, blockers, workspace, stats, values);
        }
    }
    if samples == 1 {
        return values;
    }
    pixels.clear();
    pixels.extend(values.chunks_exact(samples as usize).map(|rays| {
        let mut sum = Color::ZERO;
        for &value in rays {
            sum += value;
        }
        sum / f64::from(samples)
    }));
    pixels
}

/// Primary ray `sample` of pixel `(x, y)`: through the pixel's centre, then the pattern of
/// [`sample_offset`].
fn primary_ray(scene: &Scene, x: u32, y: u32, sample: u32) -> Ray {
    let settings = &scene.settings;
    if sample == 0 {
        return scene
            .camera
            .pixel_center_ray(x, y, settings.width, settings.height);
    }
    let (dx, dy) = sample_offset(sample);
    scene.camera.ray_through(
        f64::from(x) + dx,
        f64::from(y) + dy,
        settings.width,
        settings.height,
    )
}

/// For each light, the objects that may block it at the points of `seen`: those that meet
/// the [`ShadowVolume`] from `seen` towards the light. Written over `blockers`, one entry
/// per light, reusing its lists.
fn shadow_candidates(scene: &Scene, seen: &Aabb, blockers: &mut Vec<Candidates>) {
    // A shadow ray starts `ray_offset` off its point and ends within `2·ray_offset` of the
    // light (see `is_blocked`); twice that covers both, with the rounding margin on top.
    let slack = 4.0 * scene.ray_offset() + scene.cull_margin();
    blockers.resize_with(scene.lights.len(), || Candidates::Only(Vec::new()));
    for (light, candidates) in scene.lights.iter().zip(blockers.iter_mut()) {
        if seen.is_empty() || !(scene.settings.shadows && light.casts_shadows()) {
            match candidates {
                Candidates::Only(list) => list.clear(),
                Candidates::All => *candidates = Candidates::Only(Vec::new()),
            }
            continue;
        }
        // Hits so far away that the box's size overflows: no volume to cull with.
        if !seen.diagonal_length().is_finite() {
            *candidates = Candidates::All;
            continue;
        }
        let source = match light {
            Light::Directional(sun) => LightSource::Towards(-sun.direction),
            Light::Point(point) => LightSource::At(point.position),
            Light::Spot(spot) => LightSource::At(spot.position),
        };
        let volume = ShadowVolume::towards(seen, source, slack);
        scene.candidates_in_shadow_volume_into(&volume, candidates);
    }
}

/// The linear, unclamped value of pixel `(x, y)`: the mean of its primary rays' intensities.
///
/// The pixel is rendered as a tile of its own, so the value is the one [`render`] gives it.
pub fn render_pixel(scene: &Scene, x: u32, y: u32, stats: &mut RenderStats) -> Color {
    let tile = Tile {
        x0: x,
        y0: y,
        width: 1,
        height: 1,
    };
    let mut value = Color::ZERO;
    render_tile(
        scene,
        &tile,
        &mut TileScratch::default(),
        stats,
        |_, _, color| {
            value = color;
        },
    );
    value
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
    shade_among(scene, ray, hit, depth, stats, &[])
}

/// [`shade`], testing for each light `l` only the objects in `blockers[l]` (which must hold
/// every object that can block it here); an empty `blockers` means all objects.
pub(crate) fn shade_among(
    scene: &Scene,
    ray: &Ray,
    hit: &Intersection,
    depth: u32,
    stats: &mut RenderStats,
    blockers: &[Candidates],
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
    // A shadow ray leaves a plane on the light's side (`N·L > 0`, and it starts off the
    // surface on that side), so it cannot meet that plane again: no need to test it.
    let own_plane =
        matches!(scene.objects[hit.object].shape, Shape::Plane(_)).then_some(hit.object as u32);
    let mut terms = Terms::unlit(material, scene.ambient);
    for (index, light) in scene.lights.iter().enumerate() {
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
            let candidates = blockers.get(index).unwrap_or(&Candidates::All);
            let blocked = is_blocked_among(
                scene,
                &surface,
                &incidence,
                light.position(),
                candidates,
                own_plane,
            );
            if blocked {
                continue;
            }
        }
        terms.add_light(unshadowed);
    }
    if material.is_mirror() && depth < settings.max_depth {
        terms.mirror = mirror_term(scene, &surface, depth, stats);
    }
    terms
}

/// `kr·I_mirror`: what the mirror ray from `surface` sees, `depth` bounces deep, times `kr`.
pub(crate) fn mirror_term(
    scene: &Scene,
    surface: &SurfacePoint,
    depth: u32,
    stats: &mut RenderStats,
) -> Color {
    let direction = reflect(surface.to_eye, surface.normal);
    let mirror_ray = spawn_ray(scene, surface, direction);
    stats.mirror_rays += 1;
    surface.material.kr * trace(scene, &mirror_ray, depth + 1, stats)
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
    is_blocked_among(
        scene,
        surface,
        incidence,
        light_position,
        &Candidates::All,
        None,
    )
}

/// [`is_blocked`], testing only `candidates` (which must hold every object that can block
/// the segment) other than `except` (an object known not to block it).
fn is_blocked_among(
    scene: &Scene,
    surface: &SurfacePoint,
    incidence: &Incidence,
    light_position: Option<Vec3>,
    candidates: &Candidates,
    except: Option<u32>,
) -> bool {
    if !may_block(candidates, except) {
        return false;
    }
    let shadow_ray = spawn_ray(scene, surface, incidence.to_light);
    let t_max = match light_position {
        Some(position) => (position - shadow_ray.origin).length() - scene.ray_offset(),
        None => f64::INFINITY,
    };
    t_max > 0.0 && scene.occluded_among(&shadow_ray, t_max, candidates, except)
}

/// Whether `candidates` hold an object other than `except`. The list is ascending without
/// repeats, so only an empty list or `[except]` leaves nothing to test.
pub(crate) fn may_block(candidates: &Candidates, except: Option<u32>) -> bool {
    match candidates {
        Candidates::All => true,
        Candidates::Only(objects) => match objects.as_slice() {
            [] => false,
            [only] => Some(*only) != except,
            _ => true,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_finished_out_of_order_are_handed_on_in_order() {
        let handed_on = Mutex::new(Vec::new());
        let hook = |rows: &[u8]| handed_on.lock().unwrap().push(rows[0]);
        let rows_in_order = RowsInOrder::new(&hook, 4);
        let bands: [&[u8]; 4] = [&[0], &[1], &[2], &[3]];
        rows_in_order.band_finished(2, bands[2], drop);
        assert!(
            handed_on.lock().unwrap().is_empty(),
            "band 2 waits for 0 and 1"
        );
        rows_in_order.band_finished(0, bands[0], drop);
        assert_eq!(*handed_on.lock().unwrap(), [0]);
        rows_in_order.band_finished(3, bands[3], drop);
        assert_eq!(*handed_on.lock().unwrap(), [0]);
        rows_in_order.band_finished(1, bands[1], drop);
        assert_eq!(*handed_on.lock().unwrap(), [0, 1, 2, 3]);
    }
}
