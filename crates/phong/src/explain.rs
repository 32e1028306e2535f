//! Why a pixel looks as it does: the whole computation of one pixel, in the lecture's symbols.
//!
//! [`explain_pixel`] re-traces the pixel-centre ray with the same public functions the renderer
//! uses ([`render::surface_point`], [`render::spawn_ray`], [`render::is_blocked`],
//! [`Light::incidence`], [`shading::light_terms`], [`Scene::closest_hit`]) and keeps every
//! intermediate value: the hit, `N`, `V`, and for each light `L`, `d`, `f`, `c`, the shadow ray,
//! `N·L`, `R` or `H`, `V·R` or `N·H`, and the terms; mirror bounces recursively; then the sum,
//! the clamp and the encoding. The result is a tree of plain structs that serialises to the JSON
//! of `docs/explain-json.md` ([`PixelExplanation::to_json`]) and prints as text
//! ([`PixelExplanation::to_text`]). It is not a second renderer: it adds nothing to the equation
//! and is tested to end in the same 8-bit value as [`render::render`].

use std::fmt::Write as _;

use serde::Serialize;

use crate::color::{Color, Encoding, clamp_unit, srgb_from_linear};
use crate::light::{Incidence, Light};
use crate::material::{Illumination, Material};
use crate::math::{Interval, Ray, Vec3};
use crate::render::{self, RenderStats, SurfacePoint};
use crate::scene::Scene;
use crate::shading::{self, LightTerms, SpecularModel, SurfaceFrame, Terms, Viewer};

/// The version of the JSON schema, the value of the top-level key `schema`.
pub const SCHEMA: &str = "phong-explain/1";

/// A vector or colour as JSON writes it: `[x, y, z]` or `[r, g, b]`.
pub type Triple = [f64; 3];

fn triple(v: Vec3) -> Triple {
    [v.x, v.y, v.z]
}

/// The whole computation of one pixel (the JSON document's top level).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PixelExplanation {
    /// Always [`SCHEMA`].
    pub schema: &'static str,
    /// `[x, y]`, `x` rightwards and `y` downwards from the top-left pixel.
    pub pixel: [u32; 2],
    /// The scene's settings that the computation depends on.
    pub settings: SettingsExplanation,
    /// Which ray is explained: always the pixel-centre ray; with `samples > 1` the rendered pixel
    /// is the mean of several rays, and `pixel_mean` gives it.
    pub explained_ray: &'static str,
    /// The primary ray and everything it led to.
    pub ray: RayExplanation,
    /// `I`, the unclamped RGB sum of the explained ray.
    pub linear: Triple,
    /// Each channel clamped to `[0, 1]`.
    pub clamped: Triple,
    /// `"linear"` or `"srgb"`.
    pub encoding: &'static str,
    /// The clamped value after the transfer curve (equal to `clamped` for `"linear"`).
    pub curved: Triple,
    /// `floor(255·curved + 0.5)`: the three 8-bit values.
    pub encoded: [u8; 3],
    /// With `samples > 1`: the rendered pixel, the mean of all its rays; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pixel_mean: Option<PixelMean>,
}

/// The settings of `[render]` that shape a pixel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettingsExplanation {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Primary rays per pixel.
    pub samples: u32,
    /// `"phong"` or `"blinn-phong"`.
    pub model: &'static str,
    /// `"local"` or `"infinite"`.
    pub viewer: &'static str,
    /// Whether shadows are on for the scene.
    pub shadows: bool,
    /// Mirror bounces allowed.
    pub max_depth: u32,
    /// `Ia`.
    pub ambient_intensity: Triple,
}

/// The rendered value of a pixel with several samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PixelMean {
    /// Number of rays averaged.
    pub samples: u32,
    /// The mean of their unclamped intensities.
    pub linear: Triple,
    /// Its 8-bit encoding: the rendered pixel.
    pub encoded: [u8; 3],
}

/// One ray (primary or mirror) and what it saw.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RayExplanation {
    /// Mirror bounces before this ray: 0 for the primary ray.
    pub depth: u32,
    /// Where the ray starts.
    pub origin: Triple,
    /// `d`, its unit direction.
    pub direction: Triple,
    /// The closest surface with `t > 0`, or `None` when the ray sees the background.
    pub hit: Option<HitExplanation>,
    /// What the ray sees: the sum at the hit, or the background.
    pub intensity: Triple,
}

/// The surface a ray found and the equation evaluated there.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HitExplanation {
    /// Index of the object in the scene's `[[objects]]`, from 0.
    pub object: usize,
    /// `"sphere"`, `"plane"` or `"mesh"`.
    pub kind: &'static str,
    /// The triangle of a mesh (0 for other shapes).
    pub primitive: u32,
    /// The material's name.
    pub material: String,
    /// The coefficients at the point (after textures and vertex colours).
    pub coefficients: Coefficients,
    /// The ray parameter of the hit.
    pub t: f64,
    /// `p = origin + t·d`.
    pub p: Triple,
    /// `N_g`, the geometric normal, after the two-sided flip.
    pub geometric_normal: Triple,
    /// `N`, the unit shading normal, after the two-sided flip.
    pub n: Triple,
    /// Whether the normals were negated because `N_g·V < 0`.
    pub flipped: bool,
    /// `V = −d`, towards where the ray came from.
    pub v: Triple,
    /// The `V` of the specular term: `V` itself (local viewer) or `−forward` (infinite viewer).
    pub v_specular: Triple,
    /// Whether the mesh is Gouraud shaded: then each light's terms are evaluated at the three
    /// corners and interpolated, and the per-light `n_dot_l` etc. below are those at `p`.
    pub gouraud: bool,
    /// `ke` (or `kd` for a colour-only `illum 0` material).
    pub emission: Triple,
    /// `ka·Ia`.
    pub ambient: Triple,
    /// One entry per light, in the scene's order.
    pub lights: Vec<LightExplanation>,
    /// The mirror term.
    pub mirror: MirrorExplanation,
    /// The five terms of the sum.
    pub terms: TermsExplanation,
}

/// The material's coefficients at a point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coefficients {
    /// `ka`.
    pub ka: Triple,
    /// `kd`.
    pub kd: Triple,
    /// `ks`.
    pub ks: Triple,
    /// `ns`.
    pub ns: f64,
    /// `kr`.
    pub kr: Triple,
    /// `ke`.
    pub ke: Triple,
    /// `"full"`, `"no-specular"` (`illum 1`) or `"color-only"` (`illum 0`).
    pub illumination: &'static str,
}

/// One light at one point: `f·s·c·Il·(kd·max(N·L, 0) + ks·spec)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LightExplanation {
    /// Index of the light in the scene's `[[lights]]`, from 0.
    pub light: usize,
    /// `"point"`, `"directional"` or `"spot"`.
    pub kind: &'static str,
    /// `false` when `p` is at the light's position: `L` is undefined and the light adds nothing.
    /// The fields from `l` on are then absent.
    pub defined: bool,
    /// `L`, unit, towards the light.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub l: Option<Triple>,
    /// `d`, the distance to the light; `null` for a directional light (infinitely far).
    pub d: Option<f64>,
    /// `Il`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Triple>,
    /// `f`, the distance attenuation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attenuation: Option<f64>,
    /// `c`, the spot cone factor (1 for point and directional lights).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cone: Option<f64>,
    /// `N·L`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_dot_l: Option<f64>,
    /// The first gate: `N·L > 0` (the light is in front of the surface; a positioned light
    /// within the ray offset of the tangent plane counts as in it, see [`render::faces_light`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_dot_l_passes: Option<bool>,
    /// The specular geometry.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_geometry: Option<SpecularGeometry>,
    /// The shadow test.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadow: Option<ShadowExplanation>,
    /// `f·s·c·Il·kd·max(N·L, 0)`, as added to the sum.
    pub diffuse: Triple,
    /// `f·s·c·Il·ks·spec`, as added to the sum.
    pub specular: Triple,
}

/// `R` and `V·R` (Phong) or `H` and `N·H` (Blinn-Phong), and `spec`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpecularGeometry {
    /// `"phong"` or `"blinn-phong"`.
    pub model: &'static str,
    /// `R = 2(N·L)N − L` (Phong) or `H = (L+V)/|L+V|` (Blinn-Phong; `null` when `L = −V`).
    pub vector: Option<Triple>,
    /// `"R"` or `"H"`.
    pub vector_name: &'static str,
    /// `V·R` or `N·H`.
    pub cosine: Option<f64>,
    /// `"V·R"` or `"N·H"`.
    pub cosine_name: &'static str,
    /// The second gate: the cosine is positive (and `N·L > 0`).
    pub passes: bool,
    /// `spec = cosine^ns` when both gates pass, else 0.
    pub spec: f64,
}

/// The shadow ray of one light.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShadowExplanation {
    /// Whether a shadow ray was cast: not when shadows are off for the scene or the light,
    /// nor when the light would add nothing anyway.
    pub cast: bool,
    /// Why no ray was cast (absent when one was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<&'static str>,
    /// The ray's origin, off the surface on the light's side.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<Triple>,
    /// Its direction, `L`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<Triple>,
    /// `s`: 1 lit, 0 blocked.
    pub s: f64,
    /// The closest surface between the point and the light, when one is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocked_by: Option<Blocker>,
}

/// What stops a shadow ray.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Blocker {
    /// Index of the object.
    pub object: usize,
    /// Its kind.
    pub kind: &'static str,
    /// The ray parameter where the shadow ray meets it.
    pub t: f64,
}

/// `kr·I_mirror`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MirrorExplanation {
    /// `kr`.
    pub kr: Triple,
    /// Whether a mirror ray was traced (`kr ≠ 0` and `depth < max_depth`).
    pub traced: bool,
    /// Why not, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<&'static str>,
    /// The mirror ray, along `2(N·V)N − V`, and what it saw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ray: Option<Box<RayExplanation>>,
    /// `kr·I_mirror`.
    pub term: Triple,
}

/// The five terms of the sum at a point, and their total.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TermsExplanation {
    /// `ke`.
    pub emission: Triple,
    /// `ka·Ia`.
    pub ambient: Triple,
    /// `Σ_l` diffuse.
    pub diffuse: Triple,
    /// `Σ_l` specular.
    pub specular: Triple,
    /// `kr·I_mirror`.
    pub mirror: Triple,
    /// `I`, their sum.
    pub total: Triple,
}

/// Explains pixel `(x, y)` of the scene: its pixel-centre ray, traced with the renderer's
/// functions, with every value kept. `None` when the pixel lies outside the image.
pub fn explain_pixel(scene: &Scene, x: u32, y: u32) -> Option<PixelExplanation> {
    let settings = &scene.settings;
    if x >= settings.width || y >= settings.height {
        return None;
    }
    let primary = scene
        .camera
        .pixel_center_ray(x, y, settings.width, settings.height);
    let ray = explain_ray(scene, &primary, 0);
    let linear = Color::from_array(ray.intensity);
    let clamped = linear.to_array().map(clamp_unit);
    let curved = match settings.encoding {
        Encoding::Linear => clamped,
        Encoding::Srgb => clamped.map(srgb_from_linear),
    };
    let pixel_mean = (settings.samples > 1).then(|| {
        let mean = render::render_pixel(scene, x, y, &mut RenderStats::default());
        PixelMean {
            samples: settings.samples,
            linear: triple(mean),
            encoded: settings.encoding.encode_color(mean),
        }
    });
    Some(PixelExplanation {
        schema: SCHEMA,
        pixel: [x, y],
        settings: SettingsExplanation {
            width: settings.width,
            height: settings.height,
            samples: settings.samples,
            model: model_name(settings.model),
            viewer: match settings.viewer {
                Viewer::Local => "local",
                Viewer::Infinite => "infinite",
            },
            shadows: settings.shadows,
            max_depth: settings.max_depth,
            ambient_intensity: triple(scene.ambient),
        },
        explained_ray: "pixel-centre",
        ray,
        linear: triple(linear),
        clamped,
        encoding: match settings.encoding {
            Encoding::Linear => "linear",
            Encoding::Srgb => "srgb",
        },
        curved,
        encoded: settings.encoding.encode_color(linear),
        pixel_mean,
    })
}

fn model_name(model: SpecularModel) -> &'static str {
    match model {
        SpecularModel::Phong => "phong",
        SpecularModel::BlinnPhong => "blinn-phong",
    }
}

/// What one ray sees, the way [`render::trace`] computes it, with every value kept.
fn explain_ray(scene: &Scene, ray: &Ray, depth: u32) -> RayExplanation {
    let hit = scene
        .closest_hit(ray, Interval::POSITIVE)
        .map(|hit| explain_hit(scene, ray, &hit, depth));
    let intensity = hit
        .as_ref()
        .map_or(triple(scene.settings.background), |hit| hit.terms.total);
    RayExplanation {
        depth,
        origin: triple(ray.origin),
        direction: triple(ray.direction),
        hit,
        intensity,
    }
}

/// The equation at a hit, step by step as [`render::shade`] takes them, in the same order, so
/// that the sum is the same to the last bit.
fn explain_hit(
    scene: &Scene,
    ray: &Ray,
    hit: &crate::scene::Intersection,
    depth: u32,
) -> HitExplanation {
    let settings = &scene.settings;
    let surface = render::surface_point(scene, ray, hit);
    let material = &surface.material;
    let frame = SurfaceFrame {
        n: surface.normal,
        v_specular: match settings.viewer {
            Viewer::Local => surface.to_eye,
            Viewer::Infinite => scene.far_viewer_direction(),
        },
    };
    let mut terms = Terms::unlit(material, scene.ambient);
    let mut lights = Vec::with_capacity(scene.lights.len());
    for (index, light) in scene.lights.iter().enumerate() {
        let explained = explain_light(scene, ray, &surface, &frame, light, index);
        terms.add_light(LightTerms {
            diffuse: Color::from_array(explained.diffuse),
            specular: Color::from_array(explained.specular),
        });
        lights.push(explained);
    }
    // The mirror ray, along 2(N·V)N − V, traced recursively with one bounce more.
    let mirror = if !material.is_mirror() {
        MirrorExplanation {
            kr: triple(material.kr),
            traced: false,
            reason: Some("kr = 0: not a mirror"),
            ray: None,
            term: [0.0; 3],
        }
    } else if depth >= settings.max_depth {
        MirrorExplanation {
            kr: triple(material.kr),
            traced: false,
            reason: Some("depth = max_depth: a bounce beyond it adds nothing"),
            ray: None,
            term: [0.0; 3],
        }
    } else {
        let direction = shading::reflect(surface.to_eye, surface.normal);
        let mirror_ray = render::spawn_ray(scene, &surface, direction);
        let seen = explain_ray(scene, &mirror_ray, depth + 1);
        terms.mirror = material.kr * Color::from_array(seen.intensity);
        MirrorExplanation {
            kr: triple(material.kr),
            traced: true,
            reason: None,
            ray: Some(Box::new(seen)),
            term: triple(terms.mirror),
        }
    };
    let object = &scene.objects[hit.object];
    let material_name = match &object.shape {
        crate::geometry::Shape::Mesh(mesh) => {
            &scene.materials[mesh
                .surface(hit.primitive as usize, hit.barycentric)
                .material]
                .name
        }
        _ => &scene.materials[object.material].name,
    };
    HitExplanation {
        object: hit.object,
        kind: object.shape.kind(),
        primitive: hit.primitive,
        material: material_name.clone(),
        coefficients: coefficients(material),
        t: hit.t,
        p: triple(surface.point),
        geometric_normal: triple(surface.geometric_normal),
        n: triple(surface.normal),
        flipped: surface.flipped,
        v: triple(surface.to_eye),
        v_specular: triple(frame.v_specular),
        gouraud: surface.gouraud.is_some(),
        emission: triple(terms.emission),
        ambient: triple(terms.ambient),
        lights,
        mirror,
        terms: TermsExplanation {
            emission: triple(terms.emission),
            ambient: triple(terms.ambient),
            diffuse: triple(terms.diffuse),
            specular: triple(terms.specular),
            mirror: triple(terms.mirror),
            total: triple(terms.total()),
        },
    }
}

fn coefficients(material: &Material) -> Coefficients {
    Coefficients {
        ka: triple(material.ka),
        kd: triple(material.kd),
        ks: triple(material.ks),
        ns: material.ns,
        kr: triple(material.kr),
        ke: triple(material.ke),
        illumination: match material.illumination {
            Illumination::Full => "full",
            Illumination::NoSpecular => "no-specular",
            Illumination::ColorOnly => "color-only",
        },
    }
}

/// One light at a surface point: the same decisions as [`render::shade`] makes, in the same
/// order (incidence, the `N·L` gate, the terms, the shadow ray only when the light would add
/// something), with every value kept.
pub fn explain_light(
    scene: &Scene,
    ray: &Ray,
    surface: &SurfacePoint,
    frame: &SurfaceFrame,
    light: &Light,
    index: usize,
) -> LightExplanation {
    let settings = &scene.settings;
    let material = &surface.material;
    let Some(incidence) = light.incidence(surface.point) else {
        return LightExplanation {
            light: index,
            kind: light.kind(),
            defined: false,
            l: None,
            d: Some(0.0),
            intensity: None,
            attenuation: None,
            cone: None,
            n_dot_l: None,
            n_dot_l_passes: None,
            specular_geometry: None,
            shadow: None,
            diffuse: [0.0; 3],
            specular: [0.0; 3],
        };
    };
    let n_dot_l = frame.n.dot(incidence.to_light);
    let geometry = specular_geometry(settings.model, frame, &incidence, material.ns);
    let unshadowed = match &surface.gouraud {
        Some(corners) => render::gouraud_light_terms(scene, ray, corners, material, light),
        None if render::faces_light(scene, frame.n, &incidence) => {
            shading::light_terms(material, frame, &incidence, 1.0, settings.model)
        }
        None => LightTerms::default(),
    };
    let not_cast = |reason| ShadowExplanation {
        cast: false,
        reason: Some(reason),
        origin: None,
        direction: None,
        s: 1.0,
        blocked_by: None,
    };
    let shadow = if unshadowed == LightTerms::default() {
        not_cast("the light adds nothing here, so nothing can block it")
    } else if !settings.shadows {
        not_cast("shadows are off for the scene")
    } else if !light.casts_shadows() {
        not_cast("shadows are off for this light")
    } else {
        let shadow_ray = render::spawn_ray(scene, surface, incidence.to_light);
        let blocked = render::is_blocked(scene, surface, &incidence, light.position());
        let blocked_by = blocked
            .then(|| blocker(scene, &shadow_ray, light))
            .flatten();
        ShadowExplanation {
            cast: true,
            reason: None,
            origin: Some(triple(shadow_ray.origin)),
            direction: Some(triple(shadow_ray.direction)),
            s: if blocked { 0.0 } else { 1.0 },
            blocked_by,
        }
    };
    let added = if shadow.s == 0.0 {
        LightTerms::default()
    } else {
        unshadowed
    };
    LightExplanation {
        light: index,
        kind: light.kind(),
        defined: true,
        l: Some(triple(incidence.to_light)),
        d: incidence.distance.is_finite().then_some(incidence.distance),
        intensity: Some(triple(incidence.intensity)),
        attenuation: Some(incidence.attenuation),
        cone: Some(incidence.cone),
        n_dot_l: Some(n_dot_l),
        n_dot_l_passes: Some(render::faces_light(scene, frame.n, &incidence)),
        specular_geometry: Some(geometry),
        shadow: Some(shadow),
        diffuse: triple(added.diffuse),
        specular: triple(added.specular),
    }
}

/// The closest surface on the shadow ray before the light.
fn blocker(scene: &Scene, shadow_ray: &Ray, light: &Light) -> Option<Blocker> {
    let t_max = match light.position() {
        Some(position) => (position - shadow_ray.origin).length() - scene.ray_offset(),
        None => f64::INFINITY,
    };
    scene
        .closest_hit(shadow_ray, Interval::new(0.0, t_max))
        .map(|hit| Blocker {
            object: hit.object,
            kind: scene.objects[hit.object].shape.kind(),
            t: hit.t,
        })
}

/// `R`, `V·R` (or `H`, `N·H`) and `spec` at a point, with the model's two gates.
pub fn specular_geometry(
    model: SpecularModel,
    frame: &SurfaceFrame,
    incidence: &Incidence,
    ns: f64,
) -> SpecularGeometry {
    let (n, l, v) = (frame.n, incidence.to_light, frame.v_specular);
    let spec = model.specular(n, l, v, ns);
    match model {
        SpecularModel::Phong => {
            let r = shading::reflect(l, n);
            let v_dot_r = v.dot(r);
            SpecularGeometry {
                model: "phong",
                vector: Some(triple(r)),
                vector_name: "R",
                cosine: Some(v_dot_r),
                cosine_name: "V·R",
                passes: n.dot(l) > 0.0 && v_dot_r > 0.0,
                spec,
            }
        }
        SpecularModel::BlinnPhong => {
            let h = shading::halfway(l, v);
            let n_dot_h = h.map(|h| n.dot(h));
            SpecularGeometry {
                model: "blinn-phong",
                vector: h.map(triple),
                vector_name: "H",
                cosine: n_dot_h,
                cosine_name: "N·H",
                passes: n.dot(l) > 0.0 && n_dot_h.is_some_and(|c| c > 0.0),
                spec,
            }
        }
    }
}

impl PixelExplanation {
    /// The explanation as the JSON document of `docs/explain-json.md`, pretty-printed.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an explanation holds only plain values")
    }

    /// The explanation as text, one step a line, in the lecture's symbols.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let s = &self.settings;
        let _ = writeln!(
            out,
            "pixel ({}, {}) of {}×{}; model = {}, viewer = {}, shadows = {}, max_depth = {}",
            self.pixel[0],
            self.pixel[1],
            s.width,
            s.height,
            s.model,
            s.viewer,
            if s.shadows { "on" } else { "off" },
            s.max_depth
        );
        if s.samples > 1 {
            let _ = writeln!(
                out,
                "samples = {}: this explains the pixel-centre ray only (see the mean at the end)",
                s.samples
            );
        }
        write_ray(&mut out, &self.ray, "primary ray", 0);
        let _ = writeln!(out, "I (unclamped sum)  = {}", rgb(self.linear));
        let _ = writeln!(out, "clamped to [0, 1]  = {}", rgb(self.clamped));
        if self.encoding == "srgb" {
            let _ = writeln!(out, "sRGB curve         = {}", rgb(self.curved));
        }
        let _ = writeln!(
            out,
            "8-bit ({}): floor(255·I + 0.5) = [{}, {}, {}]",
            self.encoding, self.encoded[0], self.encoded[1], self.encoded[2]
        );
        if let Some(mean) = &self.pixel_mean {
            let _ = writeln!(
                out,
                "rendered pixel = mean of {} rays = {} → [{}, {}, {}]",
                mean.samples,
                rgb(mean.linear),
                mean.encoded[0],
                mean.encoded[1],
                mean.encoded[2]
            );
        }
        out
    }
}

/// Six decimals, or three significant digits in exponent form for small non-zero values
/// (a highlight of `0.7^200` is not zero).
fn num(value: f64) -> String {
    if value != 0.0 && value.abs() < 1e-3 {
        format!("{value:.3e}")
    } else {
        format!("{value:.6}")
    }
}

fn rgb(value: Triple) -> String {
    format!("({}, {}, {})", num(value[0]), num(value[1]), num(value[2]))
}

fn write_ray(out: &mut String, ray: &RayExplanation, name: &str, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        out,
        "{pad}{name} (depth {}): origin {}, d = {}",
        ray.depth,
        rgb(ray.origin),
        rgb(ray.direction)
    );
    let Some(hit) = &ray.hit else {
        let _ = writeln!(
            out,
            "{pad}  hits nothing: background = {}",
            rgb(ray.intensity)
        );
        return;
    };
    let _ = writeln!(
        out,
        "{pad}  hit object {} ({}, material \"{}\") at t = {}, p = {}",
        hit.object,
        hit.kind,
        hit.material,
        num(hit.t),
        rgb(hit.p)
    );
    let _ = writeln!(
        out,
        "{pad}  N = {}{}",
        rgb(hit.n),
        if hit.flipped {
            " (flipped: N_g·V < 0, the back side faces the viewer)"
        } else {
            " (not flipped)"
        }
    );
    let viewer = if hit.v == hit.v_specular {
        "V = −d".to_owned()
    } else {
        format!("V = −d; specular V = −forward = {}", rgb(hit.v_specular))
    };
    let _ = writeln!(out, "{pad}  V = {} ({viewer})", rgb(hit.v));
    let c = &hit.coefficients;
    let _ = writeln!(
        out,
        "{pad}  ka = {}, kd = {}, ks = {}, ns = {}, kr = {}, ke = {}",
        rgb(c.ka),
        rgb(c.kd),
        rgb(c.ks),
        c.ns,
        rgb(c.kr),
        rgb(c.ke)
    );
    let _ = writeln!(out, "{pad}  emission ke = {}", rgb(hit.emission));
    let _ = writeln!(out, "{pad}  ambient ka·Ia = {}", rgb(hit.ambient));
    for light in &hit.lights {
        write_light(out, light, &pad, hit.gouraud);
    }
    match &hit.mirror.ray {
        Some(mirror_ray) => {
            let _ = writeln!(
                out,
                "{pad}  mirror: kr = {}, mirror ray along 2(N·V)N − V",
                rgb(hit.mirror.kr)
            );
            write_ray(out, mirror_ray, "mirror ray", indent + 2);
            let _ = writeln!(out, "{pad}  mirror kr·I_mirror = {}", rgb(hit.mirror.term));
        }
        None => {
            let _ = writeln!(
                out,
                "{pad}  mirror: none ({})",
                hit.mirror.reason.unwrap_or("")
            );
        }
    }
    let t = &hit.terms;
    let _ = writeln!(
        out,
        "{pad}  sum I = ke {} + ka·Ia {} + diffuse {} + specular {} + mirror {} = {}",
        rgb(t.emission),
        rgb(t.ambient),
        rgb(t.diffuse),
        rgb(t.specular),
        rgb(t.mirror),
        rgb(t.total)
    );
}

fn write_light(out: &mut String, light: &LightExplanation, pad: &str, gouraud: bool) {
    let _ = write!(out, "{pad}  light {} ({}): ", light.light, light.kind);
    let (Some(l), Some(n_dot_l)) = (light.l, light.n_dot_l) else {
        let _ = writeln!(out, "p is at the light: L undefined, adds nothing");
        return;
    };
    let distance = light.d.map_or("∞ (directional)".to_owned(), num);
    let _ = writeln!(
        out,
        "L = {}, d = {}, Il = {}, f = {}, c = {}",
        rgb(l),
        distance,
        rgb(light.intensity.unwrap_or_default()),
        num(light.attenuation.unwrap_or_default()),
        num(light.cone.unwrap_or_default())
    );
    let gate = if n_dot_l > 0.0 {
        "> 0: lit side"
    } else {
        "≤ 0: the light is behind the surface, it adds nothing"
    };
    let _ = writeln!(out, "{pad}    N·L = {} {gate}", num(n_dot_l));
    if let Some(g) = &light.specular_geometry {
        let vector = g.vector.map_or("undefined (L = −V)".to_owned(), rgb);
        let cosine = g.cosine.map_or("undefined".to_owned(), num);
        let gate = if g.passes {
            "> 0: highlight"
        } else {
            "gate closed: no specular"
        };
        let _ = writeln!(
            out,
            "{pad}    {} = {vector}, {} = {cosine} ({gate}), spec = {}",
            g.vector_name,
            g.cosine_name,
            num(g.spec)
        );
    }
    if gouraud {
        let _ = writeln!(
            out,
            "{pad}    Gouraud: the terms are evaluated at the three corners and interpolated"
        );
    }
    if let Some(shadow) = &light.shadow {
        match (shadow.cast, &shadow.blocked_by) {
            (false, _) => {
                let _ = writeln!(
                    out,
                    "{pad}    shadow ray: not cast ({})",
                    shadow.reason.unwrap_or("")
                );
            }
            (true, Some(blocker)) => {
                let _ = writeln!(
                    out,
                    "{pad}    shadow ray from {}: blocked by object {} ({}) at t = {}: s = 0",
                    rgb(shadow.origin.unwrap_or_default()),
                    blocker.object,
                    blocker.kind,
                    num(blocker.t)
                );
            }
            (true, None) => {
                let _ = writeln!(
                    out,
                    "{pad}    shadow ray from {}: {}",
                    rgb(shadow.origin.unwrap_or_default()),
                    if shadow.s == 0.0 {
                        "blocked: s = 0"
                    } else {
                        "reaches the light: s = 1"
                    }
                );
            }
        }
    }
    let _ = writeln!(
        out,
        "{pad}    diffuse f·s·c·Il·kd·max(N·L, 0) = {}, specular f·s·c·Il·ks·spec = {}",
        rgb(light.diffuse),
        rgb(light.specular)
    );
}
