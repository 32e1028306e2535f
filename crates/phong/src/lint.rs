//! Warnings for the pitfalls that users of other tools run into: scenes that are valid, but
//! whose picture is probably not what was meant.
//!
//! [`lint`] looks at a built scene (`ns = 0`, `kd + ks > 1`, a light below every visible
//! surface); [`mesh_warnings`] looks at a mesh file's data before it is transformed (zero or
//! non-unit normals, normals under a non-uniform scale). Neither changes anything: the scene
//! renders exactly as the contract says, and the warnings say why it may surprise.

use crate::geometry::transform::Transform;
use crate::math::{Interval, Vec3};
use crate::mesh::MeshData;
use crate::render;
use crate::scene::Scene;

/// How many primary rays across the image [`lint`] casts, at most, to find the visible
/// surfaces (a grid of this many columns and rows).
pub const PROBE_GRID: u32 = 64;

/// The warnings of a scene, one sentence each, starting with the key they are about.
pub fn lint(scene: &Scene) -> Vec<String> {
    let mut warnings = Vec::new();
    for named in &scene.materials {
        let m = &named.material;
        // (V·R)^0 = 1 wherever both gates pass: the highlight is a flat disc of ks, not a lobe.
        if m.ns == 0.0 && m.ks.max_element() > 0.0 {
            warnings.push(format!(
                "materials.{}.ns: ns = 0 makes spec = (V·R)^0 = 1 on the whole lit side \
                 (0^0 = 1 at the gate), a flat sheet of ks instead of a highlight; use ns ≥ 1",
                named.name
            ));
        }
        let sum = m.kd + m.ks;
        if sum.max_element() > 1.0 {
            warnings.push(format!(
                "materials.{}: kd + ks = [{}, {}, {}] exceeds 1, so the surface reflects more \
                 light than it receives and a light of intensity 1 over-exposes it",
                named.name, sum.x, sum.y, sum.z
            ));
        }
    }
    warnings.extend(lights_below_every_surface(scene));
    warnings
}

/// Each light for which `N·L ≤ 0` at every surface point the camera sees (probed on a grid
/// of pixel-centre rays): such a light adds nothing to the picture.
///
/// With the `parallel` feature the grid's rows are probed in parallel: the probe runs
/// between loading and rendering, where it would otherwise leave all threads but one idle.
fn lights_below_every_surface(scene: &Scene) -> Vec<String> {
    let rows = scene.settings.height.min(PROBE_GRID);
    let nothing = || Probe::nothing(scene.lights.len());
    #[cfg(feature = "parallel")]
    let Probe {
        any_hit,
        lights_something,
    } = {
        use rayon::prelude::*;
        (0..rows)
            .into_par_iter()
            .map(|row| probe_row(scene, row, rows))
            .reduce(nothing, Probe::join)
    };
    #[cfg(not(feature = "parallel"))]
    let Probe {
        any_hit,
        lights_something,
    } = (0..rows)
        .map(|row| probe_row(scene, row, rows))
        .fold(nothing(), Probe::join);
    if !any_hit {
        return Vec::new();
    }
    lights_something
        .iter()
        .enumerate()
        .filter(|(_, lit)| !**lit)
        .map(|(index, _)| {
            format!(
                "lights[{index}]: the {} light is below every visible surface (N·L ≤ 0 \
                 wherever the camera looks), so it adds nothing to the picture",
                scene.lights[index].kind()
            )
        })
        .collect()
}

/// What a row of the lint's probes found: whether any ray hit something, and for each light
/// whether it lights some point hit (`N·L > 0`).
struct Probe {
    any_hit: bool,
    lights_something: Vec<bool>,
}

impl Probe {
    /// No probe yet, for `lights` lights.
    fn nothing(lights: usize) -> Self {
        Self {
            any_hit: false,
            lights_something: vec![false; lights],
        }
    }

    /// What two sets of probes found together.
    fn join(mut self, other: Self) -> Self {
        self.any_hit |= other.any_hit;
        for (lit, other_lit) in self.lights_something.iter_mut().zip(other.lights_something) {
            *lit |= other_lit;
        }
        self
    }
}

/// The probes of row `row` of the `rows` rows of the lint's grid.
fn probe_row(scene: &Scene, row: u32, rows: u32) -> Probe {
    let settings = &scene.settings;
    let columns = settings.width.min(PROBE_GRID);
    let mut probe = Probe::nothing(scene.lights.len());
    for column in 0..columns {
        // Spread the probes evenly over the image, each through a pixel centre.
        let x = (u64::from(column) * u64::from(settings.width) / u64::from(columns)) as u32;
        let y = (u64::from(row) * u64::from(settings.height) / u64::from(rows)) as u32;
        let ray = scene
            .camera
            .pixel_center_ray(x, y, settings.width, settings.height);
        let Some(hit) = scene.closest_hit(&ray, Interval::POSITIVE) else {
            continue;
        };
        probe.any_hit = true;
        let surface = render::surface_point(scene, &ray, &hit);
        for (lit, light) in probe.lights_something.iter_mut().zip(&scene.lights) {
            if let Some(incidence) = light.incidence(surface.point)
                && surface.normal.dot(incidence.to_light) > 0.0
            {
                *lit = true;
            }
        }
    }
    probe
}

/// The warnings of one mesh file's data and the transform the scene gives it. `file` names
/// the mesh in the messages.
pub fn mesh_warnings(data: &MeshData, transform: &Transform, file: &str) -> Vec<String> {
    let mut warnings = Vec::new();
    let lengths = data
        .normals
        .iter()
        .map(|n| Vec3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2])).length());
    let (mut zero, mut non_unit) = (0usize, 0usize);
    for length in lengths {
        if length == 0.0 {
            zero += 1;
        } else if (length - 1.0).abs() > 1e-3 {
            non_unit += 1;
        }
    }
    if zero > 0 {
        warnings.push(format!(
            "{file}: {zero} vertex normal{} of length 0: N is undefined there (those corners \
             fall back to the face normal)",
            plural(zero)
        ));
    }
    if non_unit > 0 {
        warnings.push(format!(
            "{file}: {non_unit} vertex normal{} not of unit length: they are normalised, so \
             a tool that uses them as they are shades differently",
            plural(non_unit)
        ));
    }
    let scale = transform.scale;
    if scale.max_element() != scale.min_element() {
        warnings.push(format!(
            "{file}: non-uniform scale [{}, {}, {}]: normals are transformed by the inverse \
             transpose (N' ∝ R·(N/S)), not like positions; tools that scale normals like \
             positions show different shading",
            scale.x, scale.y, scale.z
        ));
    }
    warnings
}

fn plural(count: usize) -> &'static str {
    if count == 1 { "" } else { "s" }
}
