//! What the command line prints: the progress bar, the one-line summary and the scene
//! description of `phong check`.

use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use phong::geometry::Shape;
use phong::render::RenderStats;
use phong::scene::Scene;
use phong::{Encoding, SpecularModel, Viewer};

/// A progress bar over the image's rows, or nothing when stderr is not a terminal.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar for `rows` rows, shown only when `visible`.
    pub fn new(visible: bool, rows: u32) -> Self {
        let bar = visible.then(|| {
            let bar = ProgressBar::new(u64::from(rows));
            bar.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} rows, {eta} left")
                    .expect("the progress template is valid"),
            );
            bar
        });
        Self { bar }
    }

    /// `rows` rows are finished.
    pub fn rows_done(&self, rows: u32) {
        if let Some(bar) = &self.bar {
            bar.set_position(u64::from(rows));
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// `wrote out.png: 1920×1080, 1 sample, 0.071 s, 112.4 M rays/s (…)`.
pub fn summary(scene: &Scene, stats: &RenderStats, seconds: f64, output: &Path) -> String {
    let settings = &scene.settings;
    let rays_per_second = stats.total_rays() as f64 / seconds.max(1e-9);
    format!(
        "wrote {}: {}×{}, {} sample{}, {:.3} s, {:.1} M rays/s ({} primary, {} shadow, {} mirror)",
        output.display(),
        settings.width,
        settings.height,
        settings.samples,
        if settings.samples == 1 { "" } else { "s" },
        seconds,
        rays_per_second / 1e6,
        stats.primary_rays,
        stats.shadow_rays,
        stats.mirror_rays,
    )
}

/// The summary `phong check` prints for a valid scene.
pub fn describe(path: &Path, scene: &Scene) -> String {
    let settings = &scene.settings;
    let mut lines = vec![format!("{}: ok", path.display())];
    lines.push(format!(
        "  render: {}×{}, {} sample(s), {}, {} viewer, shadows {}, max_depth {}, {} encoding",
        settings.width,
        settings.height,
        settings.samples,
        match settings.model {
            SpecularModel::Phong => "phong",
            SpecularModel::BlinnPhong => "blinn-phong",
        },
        match settings.viewer {
            Viewer::Local => "local",
            Viewer::Infinite => "infinite",
        },
        if settings.shadows { "on" } else { "off" },
        settings.max_depth,
        match settings.encoding {
            Encoding::Linear => "linear",
            Encoding::Srgb => "srgb",
        },
    ));
    let camera = &scene.camera;
    lines.push(format!(
        "  camera: at {:?} looking along {:?}, {:?}",
        camera.position.to_array(),
        camera.forward.to_array(),
        camera.projection
    ));
    lines.push(format!("  ambient: Ia = {:?}", scene.ambient.to_array()));
    lines.push(format!(
        "  lights: {}",
        count_kinds(scene.lights.iter().map(|light| light.kind()))
    ));
    lines.push(format!(
        "  materials: {}",
        if scene.materials.is_empty() {
            "none".to_owned()
        } else {
            scene
                .materials
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
    lines.push(format!(
        "  objects: {}",
        count_kinds(scene.objects.iter().map(|object| object.shape.kind()))
    ));
    let triangles: usize = scene
        .objects
        .iter()
        .map(|object| match &object.shape {
            Shape::Mesh(mesh) => mesh.triangle_count(),
            _ => 0,
        })
        .sum();
    if triangles > 0 {
        lines.push(format!("  triangles: {triangles}"));
    }
    lines.join("\n")
}

/// `2 point, 1 spot` from a list of kinds, in first-seen order; `none` when empty.
fn count_kinds<'a>(kinds: impl Iterator<Item = &'a str>) -> String {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for kind in kinds {
        match counts.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => counts.push((kind, 1)),
        }
    }
    if counts.is_empty() {
        return "none".into();
    }
    counts
        .iter()
        .map(|(kind, n)| format!("{n} {kind}"))
        .collect::<Vec<_>>()
        .join(", ")
}
