//! Per-term images ("arbitrary output variables"): each term of the equation as an image of
//! its own, and the geometry behind them (normal, depth, shadows, the two gates).
//!
//! [`render_aovs`] traces every primary ray of the image as [`render::render_pixel`] does and
//! keeps, per pixel, the mean of each term of [`render::shade`] over the pixel's rays. The
//! terms are stored as `f64`; for float outputs the image is defined from them so that the
//! terms add up exactly: `image = (((emission + ambient) + diffuse) + specular) + mirror`,
//! summed in `f32` in that order from the `f32` value of each term (the written files hold
//! exactly those `f32` values). The 8-bit image is encoded from the `f64` sum, so it is the
//! rendered PNG bit for bit.
//!
//! What a ray that hits nothing sees, `background`, is counted in the emission term: it is
//! light that reaches the eye without being reflected.

use crate::color::{Color, Encoding};
use crate::explain::explain_light;
use crate::image::Framebuffer;
use crate::math::{Interval, Vec3};
use crate::render::{self, RenderStats};
use crate::scene::Scene;
use crate::shading::{SurfaceFrame, Terms, Viewer};

/// One kind of per-term image, as `--aov` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aov {
    /// `ka·Ia`.
    Ambient,
    /// `Σ_l f·s·c·Il·kd·max(N·L, 0)`.
    Diffuse,
    /// `Σ_l f·s·c·Il·ks·spec`.
    Specular,
    /// `kr·I_mirror`.
    Mirror,
    /// `ke` (and the background where the ray hits nothing).
    Emission,
    /// `N` of the primary hit, shown as `(N + 1)/2`.
    Normal,
    /// `t` of the primary hit, shown from white (nearest) to black (farthest).
    Depth,
    /// The share of the lights that would light the point but are blocked.
    Shadow,
    /// One image per light: its `diffuse + specular`.
    Lights,
    /// One image per light: where `N·L ≤ 0` (red) and where `V·R ≤ 0` or `N·H ≤ 0` (blue).
    Gates,
}

impl Aov {
    /// Every kind, in the order of the documentation.
    pub const ALL: [Aov; 10] = [
        Aov::Ambient,
        Aov::Diffuse,
        Aov::Specular,
        Aov::Mirror,
        Aov::Emission,
        Aov::Normal,
        Aov::Depth,
        Aov::Shadow,
        Aov::Lights,
        Aov::Gates,
    ];

    /// The name on the command line and in file names (`out.ambient.png`).
    pub fn name(self) -> &'static str {
        match self {
            Aov::Ambient => "ambient",
            Aov::Diffuse => "diffuse",
            Aov::Specular => "specular",
            Aov::Mirror => "mirror",
            Aov::Emission => "emission",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
            Aov::Shadow => "shadow",
            Aov::Lights => "lights",
            Aov::Gates => "gates",
        }
    }

    /// The kind with this name, if any.
    pub fn from_name(name: &str) -> Option<Aov> {
        Aov::ALL.into_iter().find(|aov| aov.name() == name)
    }
}

/// Which of the lecture's two cases a light is in at the primary hit of a pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Gate {
    /// The ray hits nothing, or `L` is undefined there.
    #[default]
    None,
    /// `N·L ≤ 0`: the light is behind the surface; no diffuse, no specular.
    Behind,
    /// `N·L > 0` but `V·R ≤ 0` (or `N·H ≤ 0`): diffuse only, no highlight.
    NoHighlight,
    /// Both positive: diffuse and specular.
    Both,
}

impl Gate {
    /// The colour that shows the case: black, red, blue, light grey.
    pub fn color(self) -> Color {
        match self {
            Gate::None => Color::ZERO,
            Gate::Behind => Color::new(0.85, 0.1, 0.1),
            Gate::NoHighlight => Color::new(0.15, 0.35, 0.9),
            Gate::Both => Color::splat(0.85),
        }
    }
}

/// Every per-term buffer of an image, in `f64`, row by row from the top.
#[derive(Clone, Debug)]
pub struct Aovs {
    width: u32,
    height: u32,
    encoding: Encoding,
    /// Per pixel, the mean of each term over the pixel's rays.
    pub terms: Vec<Terms>,
    /// Per pixel, the value the renderer computes: the mean of its rays' sums.
    pub rendered: Vec<Color>,
    /// Per light, per pixel: the mean of its `diffuse + specular`.
    pub lights: Vec<Vec<Color>>,
    /// Per pixel: `N` at the pixel-centre ray's hit (zero where it hits nothing).
    pub normal: Vec<Vec3>,
    /// Per pixel: `t` of the pixel-centre ray's hit (`None` where it hits nothing).
    pub depth: Vec<Option<f64>>,
    /// Per pixel: blocked lights / lights that would add light, at the pixel-centre hit.
    pub shadow: Vec<f64>,
    /// Per light, per pixel: the gate case at the pixel-centre hit.
    pub gates: Vec<Vec<Gate>>,
}

/// Traces every pixel of the scene and keeps the terms apart.
pub fn render_aovs(scene: &Scene) -> Aovs {
    let settings = &scene.settings;
    let pixels = settings.width as usize * settings.height as usize;
    let light_count = scene.lights.len();
    let mut aovs = Aovs {
        width: settings.width,
        height: settings.height,
        encoding: settings.encoding,
        terms: Vec::with_capacity(pixels),
        rendered: Vec::with_capacity(pixels),
        lights: vec![Vec::with_capacity(pixels); light_count],
        normal: Vec::with_capacity(pixels),
        depth: Vec::with_capacity(pixels),
        shadow: Vec::with_capacity(pixels),
        gates: vec![Vec::with_capacity(pixels); light_count],
    };
    let samples = settings.samples.max(1);
    for y in 0..settings.height {
        for x in 0..settings.width {
            let mut terms_sum = Terms::default();
            let mut total_sum = Color::ZERO;
            let mut light_sums = vec![Color::ZERO; light_count];
            for sample in 0..samples {
                // The same rays as render::render_pixel: the centre alone, or the R2 pattern
                // whose first sample is the centre.
                let ray = if samples == 1 {
                    scene
                        .camera
                        .pixel_center_ray(x, y, settings.width, settings.height)
                } else {
                    let (dx, dy) = render::sample_offset(sample);
                    scene.camera.ray_through(
                        f64::from(x) + dx,
                        f64::from(y) + dy,
                        settings.width,
                        settings.height,
                    )
                };
                let Some(hit) = scene.closest_hit(&ray, Interval::POSITIVE) else {
                    terms_sum.emission += settings.background;
                    total_sum += settings.background;
                    if sample == 0 {
                        aovs.normal.push(Vec3::ZERO);
                        aovs.depth.push(None);
                        aovs.shadow.push(0.0);
                        for gates in &mut aovs.gates {
                            gates.push(Gate::None);
                        }
                    }
                    continue;
                };
                let terms = render::shade(scene, &ray, &hit, 0, &mut RenderStats::default());
                total_sum += terms.total();
                terms_sum.emission += terms.emission;
                terms_sum.ambient += terms.ambient;
                terms_sum.diffuse += terms.diffuse;
                terms_sum.specular += terms.specular;
                terms_sum.mirror += terms.mirror;

                let surface = render::surface_point(scene, &ray, &hit);
                let frame = SurfaceFrame {
                    n: surface.normal,
                    v_specular: match settings.viewer {
                        Viewer::Local => surface.to_eye,
                        Viewer::Infinite => scene.far_viewer_direction(),
                    },
                };
                let mut would_light = 0usize;
                let mut blocked = 0usize;
                for (index, light) in scene.lights.iter().enumerate() {
                    let explained = explain_light(scene, &ray, &surface, &frame, light, index);
                    light_sums[index] += Color::from_array(explained.diffuse)
                        + Color::from_array(explained.specular);
                    if sample != 0 {
                        continue;
                    }
                    if let Some(shadow) = &explained.shadow
                        && shadow.cast
                    {
                        would_light += 1;
                        if shadow.s == 0.0 {
                            blocked += 1;
                        }
                    }
                    let gate = match (explained.n_dot_l_passes, &explained.specular_geometry) {
                        (Some(false), _) => Gate::Behind,
                        (Some(true), Some(geometry)) if !geometry.passes => Gate::NoHighlight,
                        (Some(true), _) => Gate::Both,
                        _ => Gate::None,
                    };
                    aovs.gates[index].push(gate);
                }
                if sample == 0 {
                    aovs.normal.push(surface.normal);
                    aovs.depth.push(Some(hit.t));
                    aovs.shadow.push(if would_light == 0 {
                        0.0
                    } else {
                        blocked as f64 / would_light as f64
                    });
                }
            }
            let n = f64::from(samples);
            aovs.terms.push(Terms {
                emission: terms_sum.emission / n,
                ambient: terms_sum.ambient / n,
                diffuse: terms_sum.diffuse / n,
                specular: terms_sum.specular / n,
                mirror: terms_sum.mirror / n,
            });
            // The renderer's value, computed the way render_pixel computes it.
            aovs.rendered.push(if samples == 1 {
                total_sum
            } else {
                total_sum / n
            });
            for (lights, sum) in aovs.lights.iter_mut().zip(&light_sums) {
                lights.push(*sum / n);
            }
        }
    }
    aovs
}

/// The `f32` value a term is stored as.
fn to_f32(color: Color) -> [f32; 3] {
    crate::image::linear_f32(color)
}

/// `(((emission + ambient) + diffuse) + specular) + mirror`, in `f32`, from the `f32` terms.
pub fn sum_of_f32_terms(terms: &Terms) -> [f32; 3] {
    let parts = [
        to_f32(terms.emission),
        to_f32(terms.ambient),
        to_f32(terms.diffuse),
        to_f32(terms.specular),
        to_f32(terms.mirror),
    ];
    let mut sum = [0.0f32; 3];
    for part in parts {
        for channel in 0..3 {
            sum[channel] += part[channel];
        }
    }
    sum
}

impl Aovs {
    fn image(&self, value: impl Fn(usize) -> ([f32; 3], Color)) -> Framebuffer {
        let mut image = Framebuffer::new(self.width, self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                let i = y as usize * self.width as usize + x as usize;
                let (linear, shown) = value(i);
                image.set(x, y, linear, self.encoding.encode_color(shown));
            }
        }
        image
    }

    /// The image itself: the 8-bit values are the renderer's; the float values are the `f32`
    /// sum of the `f32` terms ([`sum_of_f32_terms`]), so that the term files add up exactly.
    pub fn beauty(&self) -> Framebuffer {
        self.image(|i| (sum_of_f32_terms(&self.terms[i]), self.rendered[i]))
    }

    /// One term as an image (`ambient`, `diffuse`, `specular`, `mirror`, `emission`).
    pub fn term(&self, term: impl Fn(&Terms) -> Color) -> Framebuffer {
        self.image(|i| {
            let value = term(&self.terms[i]);
            (to_f32(value), value)
        })
    }

    /// The images of one kind, each with the suffix of its file name (`ambient`, `light0`…).
    pub fn images(&self, aov: Aov) -> Vec<(String, Framebuffer)> {
        let one = |image| vec![(aov.name().to_owned(), image)];
        match aov {
            Aov::Ambient => one(self.term(|t| t.ambient)),
            Aov::Diffuse => one(self.term(|t| t.diffuse)),
            Aov::Specular => one(self.term(|t| t.specular)),
            Aov::Mirror => one(self.term(|t| t.mirror)),
            Aov::Emission => one(self.term(|t| t.emission)),
            Aov::Normal => one(self.image(|i| {
                let n = self.normal[i];
                let shown = if n == Vec3::ZERO {
                    Color::ZERO
                } else {
                    (n + Vec3::ONE) / 2.0
                };
                (to_f32(n), shown)
            })),
            Aov::Depth => {
                let far = self.depth.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
                one(self.image(|i| match self.depth[i] {
                    Some(t) => ([t as f32; 3], Color::splat(1.0 - 0.9 * t / far.max(1e-300))),
                    None => ([0.0; 3], Color::ZERO),
                }))
            }
            Aov::Shadow => one(self.image(|i| {
                let s = self.shadow[i];
                ([s as f32; 3], Color::splat(s))
            })),
            Aov::Lights => (0..self.lights.len())
                .map(|l| {
                    let image = self.image(|i| (to_f32(self.lights[l][i]), self.lights[l][i]));
                    (format!("light{l}"), image)
                })
                .collect(),
            Aov::Gates => (0..self.gates.len())
                .map(|l| {
                    let image = self.image(|i| {
                        let color = self.gates[l][i].color();
                        (to_f32(color), color)
                    });
                    (format!("gates{l}"), image)
                })
                .collect(),
        }
    }
}

/// The terms of pixel `(x, y)`: the mean over the pixel's rays of each term of
/// [`render::shade`] (the background of a ray that hits nothing counted as emission).
pub fn pixel_terms(scene: &Scene, x: u32, y: u32) -> Terms {
    let settings = &scene.settings;
    let samples = settings.samples.max(1);
    let mut sum = Terms::default();
    for sample in 0..samples {
        let ray = if samples == 1 {
            scene
                .camera
                .pixel_center_ray(x, y, settings.width, settings.height)
        } else {
            let (dx, dy) = render::sample_offset(sample);
            scene.camera.ray_through(
                f64::from(x) + dx,
                f64::from(y) + dy,
                settings.width,
                settings.height,
            )
        };
        match scene.closest_hit(&ray, Interval::POSITIVE) {
            Some(hit) => {
                let terms = render::shade(scene, &ray, &hit, 0, &mut RenderStats::default());
                sum.emission += terms.emission;
                sum.ambient += terms.ambient;
                sum.diffuse += terms.diffuse;
                sum.specular += terms.specular;
                sum.mirror += terms.mirror;
            }
            None => sum.emission += settings.background,
        }
    }
    let n = f64::from(samples);
    Terms {
        emission: sum.emission / n,
        ambient: sum.ambient / n,
        diffuse: sum.diffuse / n,
        specular: sum.specular / n,
        mirror: sum.mirror / n,
    }
}
