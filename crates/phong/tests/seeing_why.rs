//! `explain`, `aov` and `lint` against the renderer: the explanation of a pixel ends in the
//! rendered 8-bit value, the float term images add up exactly to the image, and each warning
//! fires on the scene made for it and on no clean scene.

use std::path::Path;

use phong::aov::{Gate, render_aovs, sum_of_f32_terms};
use phong::explain::explain_pixel;
use phong::geometry::mesh::icosphere;
use phong::io::file_access::FileAccess;
use phong::io::scene_file::{SceneOptions, parse_scene_with};
use phong::lint::lint;
use phong::render::{RenderControl, render};
use phong::scene::{Limits, Scene};

mod common;
use common::scene_text::{
    SPOT_OVERHEAD, camera, demo_camera, plane, point_light, render_table, sphere, sphere_on_floor,
};

/// A small scene with a mirror floor, a spot light, shadows, an icosphere mesh (read through a
/// loader that needs no file) and a sphere seen from inside-out for the two-sided flip.
fn test_scene(render_keys: &str, mesh_shading: &str) -> Scene {
    let text = format!(
        r#"
{render}{render_keys}

{camera}
[ambient]
intensity = 0.2

{key_light}attenuation = [1.0, 0.02, 0.01]

{SPOT_OVERHEAD}
[[lights]]
type = "directional"
direction = [-1.0, -1.0, -0.5]
intensity = 0.4

[materials.red]
kd = [0.7, 0.1, 0.1]
ks = 0.5
ns = 32.0

[materials.mirror]
kd = 0.05
ks = 0.4
ns = 200.0
kr = 0.5

[materials.blue]
kd = [0.1, 0.2, 0.6]
ks = 0.3
ns = 10.0

{objects}
[[objects]]
type = "mesh"
file = "ico.obj"
material = "blue"
shading = "{mesh_shading}"
translate = [1.3, 0.45, 0.5]
scale = 0.45
"#,
        render = render_table(40, 30),
        camera = demo_camera(),
        key_light = point_light([4.0, 6.0, 5.0]),
        objects = sphere_on_floor("red", "mirror"),
    );
    parse(&text)
}

fn parse(text: &str) -> Scene {
    let load_mesh = |_: &Path, _: &FileAccess| Ok(icosphere(1));
    let options = SceneOptions {
        base_dir: Default::default(),
        load_mesh: &load_mesh,
        estimate_mesh: &|_, _, _| Ok(Default::default()),
        access: FileAccess::Anywhere,
        limits: Limits::default(),
    };
    parse_scene_with(text, "test.toml", &options).unwrap()
}

/// The scenes every pixel test runs on: both models, both viewers, both encodings, shadows on
/// and off, mirrors to depth 0 and 2, flat, Phong and Gouraud meshes, an orthographic camera;
/// plus the repository's `examples/*.toml` where that folder exists.
fn scenes() -> Vec<(String, Scene)> {
    let variants = [
        ("", "phong"),
        ("model = \"blinn-phong\"", "flat"),
        ("viewer = \"infinite\"", "gouraud"),
        (
            "model = \"blinn-phong\"\nviewer = \"infinite\"\nencoding = \"srgb\"",
            "phong",
        ),
        ("shadows = false\nmax_depth = 0", "gouraud"),
        ("max_depth = 2\nbackground = [0.1, 0.2, 0.3]", "flat"),
    ];
    let mut all: Vec<(String, Scene)> = variants
        .iter()
        .map(|(table, shading)| (format!("[{table}] {shading}"), test_scene(table, shading)))
        .collect();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    if let Ok(entries) = std::fs::read_dir(&examples) {
        for entry in entries.flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "toml")
                && let Ok(mut scene) = phong::io::load_scene(&path)
            {
                // Keep the test quick: explain a 64-pixel-wide version of each example.
                let aspect = f64::from(scene.settings.height) / f64::from(scene.settings.width);
                let overrides = phong::scene::RenderOverrides {
                    width: Some(64),
                    height: Some(((64.0 * aspect).round() as u32).max(1)),
                    samples: Some(1),
                    ..Default::default()
                };
                scene
                    .apply_overrides(&overrides, &Limits::default())
                    .unwrap();
                all.push((path.display().to_string(), scene));
            }
        }
    }
    all
}

#[test]
fn the_explanation_ends_in_the_rendered_pixel_on_every_scene_at_every_pixel() {
    for (name, scene) in scenes() {
        let (image, _) = render(&scene, RenderControl::default()).unwrap();
        for y in 0..image.height() {
            for x in 0..image.width() {
                let explanation = explain_pixel(&scene, x, y).unwrap();
                assert_eq!(
                    explanation.encoded,
                    image.encoded(x, y),
                    "{name}: pixel ({x}, {y})"
                );
                let linear = explanation.linear.map(|c| c as f32);
                assert_eq!(linear, image.linear(x, y), "{name}: pixel ({x}, {y})");
            }
        }
    }
}

#[test]
fn with_several_samples_the_centre_ray_is_explained_and_the_mean_is_the_rendered_pixel() {
    let scene = test_scene("samples = 4", "phong");
    let (image, _) = render(&scene, RenderControl::default()).unwrap();
    for (x, y) in [(20, 15), (0, 0), (33, 22), (10, 25)] {
        let explanation = explain_pixel(&scene, x, y).unwrap();
        assert_eq!(explanation.explained_ray, "pixel-centre");
        let mean = explanation.pixel_mean.expect("samples > 1 gives the mean");
        assert_eq!(mean.samples, 4);
        assert_eq!(mean.encoded, image.encoded(x, y));
    }
    let single = test_scene("", "phong");
    assert!(explain_pixel(&single, 20, 15).unwrap().pixel_mean.is_none());
}

#[test]
fn a_pixel_outside_the_image_has_no_explanation() {
    let scene = test_scene("", "phong");
    assert!(explain_pixel(&scene, 40, 0).is_none());
    assert!(explain_pixel(&scene, 0, 30).is_none());
}

/// A plane at z = 0 facing +z, seen head-on from (0, 0, 5) and lit by a point light at the eye.
fn head_on(material: &str, extra: &str) -> Scene {
    parse(&format!(
        "{render}{camera}[ambient]\nintensity = 0.1\n{light}intensity = 0.5\n\
         [materials.m]\n{material}\n{plane}{extra}\n",
        render = render_table(3, 3),
        camera = camera(EYE, ORIGIN),
        light = point_light(EYE),
        plane = plane(ORIGIN, [0.0, 0.0, 1.0], "m"),
    ))
}

/// The eye of the 3×3 head-on views.
const EYE: [f64; 3] = [0.0, 0.0, 5.0];
const ORIGIN: [f64; 3] = [0.0, 0.0, 0.0];

/// A 3×3 view from [`EYE`] of a plane through the origin with normal `plane_normal`, lit by
/// a point light at `light`, and a sphere of `radius` at `center` that may shadow it; both of
/// `kd = 0.5`.
fn plane_and_sphere(
    light: [f64; 3],
    plane_normal: [f64; 3],
    center: [f64; 3],
    radius: f64,
) -> Scene {
    parse(
        &[
            render_table(3, 3),
            camera(EYE, ORIGIN),
            point_light(light),
            "[materials.m]\nkd = 0.5\n".to_owned(),
            plane(ORIGIN, plane_normal, "m"),
            sphere(center, radius, "m"),
        ]
        .concat(),
    )
}

#[test]
fn the_centre_pixel_of_a_plane_lit_head_on_has_the_hand_worked_numbers() {
    // The centre pixel's ray is d = (0, 0, −1): t = 5, p = 0, N = V = L = (0, 0, 1), d = 5.
    // N·L = 1; R = 2(N·L)N − L = N, V·R = 1, spec = 1^ns = 1.
    // ambient = ka·Ia = 0.4·0.1 = 0.04; diffuse = Il·kd·1 = 0.5·0.4 = 0.2;
    // specular = Il·ks·1 = 0.5·0.2 = 0.1; I = 0.34 → floor(255·0.34 + 0.5) = floor(87.2) = 87.
    let scene = head_on("kd = 0.4\nks = 0.2\nns = 8.0", "");
    let e = explain_pixel(&scene, 1, 1).unwrap();
    let hit = e.ray.hit.as_ref().unwrap();
    assert!((hit.t - 5.0).abs() < 1e-12);
    assert!(!hit.flipped);
    let light = &hit.lights[0];
    assert!((light.d.unwrap() - 5.0).abs() < 1e-12);
    assert!((light.n_dot_l.unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(light.n_dot_l_passes, Some(true));
    let geometry = light.specular_geometry.as_ref().unwrap();
    assert_eq!(geometry.vector_name, "R");
    assert!((geometry.spec - 1.0).abs() < 1e-12);
    assert!((hit.ambient[0] - 0.04).abs() < 1e-12);
    assert!((light.diffuse[0] - 0.2).abs() < 1e-12);
    assert!((light.specular[0] - 0.1).abs() < 1e-12);
    assert!((e.linear[0] - 0.34).abs() < 1e-12);
    assert_eq!(e.encoded, [87, 87, 87]);
}

#[test]
fn a_plane_seen_from_behind_is_flipped_and_a_blocked_light_names_its_blocker() {
    // The plane faces −z, away from the eye: N_g·V < 0, so N is flipped to (0, 0, 1).
    // A sphere between the plane and the light blocks the centre pixel: s = 0.
    let scene = plane_and_sphere(EYE, [0.0, 0.0, -1.0], [5.0, 0.0, 2.5], 0.2);
    let e = explain_pixel(&scene, 1, 1).unwrap();
    let hit = e.ray.hit.as_ref().unwrap();
    assert!(hit.flipped);
    assert_eq!(hit.n, [0.0, 0.0, 1.0]);
    assert_eq!(hit.lights[0].shadow.as_ref().unwrap().s, 1.0);

    let blocked = plane_and_sphere([0.0, 3.0, 5.0], [0.0, 0.0, 1.0], [0.0, 1.5, 2.5], 0.3);
    let e = explain_pixel(&blocked, 1, 1).unwrap();
    let shadow = e.ray.hit.as_ref().unwrap().lights[0]
        .shadow
        .clone()
        .unwrap();
    assert!(shadow.cast);
    assert_eq!(shadow.s, 0.0);
    assert_eq!(shadow.blocked_by.as_ref().unwrap().object, 1);
    assert_eq!(shadow.blocked_by.unwrap().kind, "sphere");
    assert_eq!(e.ray.hit.unwrap().lights[0].diffuse, [0.0; 3]);
}

#[test]
fn a_light_behind_the_surface_closes_the_first_gate_and_casts_no_shadow_ray() {
    // The light is at z = −5, behind the plane that faces the eye: N·L = −1 ≤ 0.
    let scene = head_on("kd = 0.4\nks = 0.2", "").clone();
    let mut scene = scene;
    if let phong::Light::Point(light) = &mut scene.lights[0] {
        light.position = phong::Vec3::new(0.0, 0.0, -5.0);
    }
    let e = explain_pixel(&scene, 1, 1).unwrap();
    let light = &e.ray.hit.as_ref().unwrap().lights[0];
    assert_eq!(light.n_dot_l_passes, Some(false));
    assert!(!light.shadow.as_ref().unwrap().cast);
    assert!(!light.specular_geometry.as_ref().unwrap().passes);
    // Ambient only: ka·Ia = 0.4·0.1 = 0.04 → floor(10.2 + 0.5) = 10.
    assert_eq!(e.encoded, [10, 10, 10]);
}

#[test]
fn the_json_has_the_documented_top_level_keys() {
    let scene = test_scene("max_depth = 2", "phong");
    let json = explain_pixel(&scene, 20, 25).unwrap().to_json();
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["schema"], "phong-explain/1");
    assert_eq!(value["pixel"], serde_json::json!([20, 25]));
    assert_eq!(value["linear"].as_array().unwrap().len(), 3);
    assert_eq!(value["encoded"].as_array().unwrap().len(), 3);
    for key in [
        "settings",
        "explained_ray",
        "ray",
        "clamped",
        "encoding",
        "curved",
    ] {
        assert!(value.get(key).is_some(), "missing {key}");
    }
    let hit = &value["ray"]["hit"];
    for key in [
        "object", "t", "p", "n", "flipped", "v", "lights", "mirror", "terms",
    ] {
        assert!(hit.get(key).is_some(), "missing ray.hit.{key}");
    }
    // Pixel (20, 25) looks at the mirror floor, so the mirror ray is there, recursively.
    assert_eq!(hit["mirror"]["traced"], true);
    assert_eq!(hit["mirror"]["ray"]["depth"], 1);
    // A directional light is infinitely far: d is null.
    assert!(hit["lights"][2]["d"].is_null());
}

#[test]
fn the_float_terms_add_up_exactly_to_the_float_image_and_the_png_is_the_render() {
    for (name, scene) in scenes().into_iter().take(6) {
        let (image, _) = render(&scene, RenderControl::default()).unwrap();
        let aovs = render_aovs(&scene);
        let beauty = aovs.beauty();
        let terms = ["emission", "ambient", "diffuse", "specular", "mirror"].map(|t| {
            aovs.images(phong::aov::Aov::from_name(t).unwrap())
                .remove(0)
                .1
        });
        for y in 0..image.height() {
            for x in 0..image.width() {
                assert_eq!(
                    beauty.encoded(x, y),
                    image.encoded(x, y),
                    "{name} ({x}, {y})"
                );
                let mut sum = [0.0f32; 3];
                for term in &terms {
                    for (s, v) in sum.iter_mut().zip(term.linear(x, y)) {
                        *s += v;
                    }
                }
                assert_eq!(sum, beauty.linear(x, y), "{name} ({x}, {y})");
                let i = (y * image.width() + x) as usize;
                assert_eq!(sum, sum_of_f32_terms(&aovs.terms[i]));
                // The f32 sum of the terms is the render's f32 value to within rounding.
                for (a, b) in sum.iter().zip(image.linear(x, y)) {
                    assert!((a - b).abs() <= 4.0 * f32::EPSILON * b.abs().max(1.0));
                }
            }
        }
    }
}

#[test]
fn the_lights_add_up_to_diffuse_plus_specular_and_the_gates_show_both_cases() {
    let scene = test_scene("", "phong");
    let aovs = render_aovs(&scene);
    for (i, terms) in aovs.terms.iter().enumerate() {
        let lights: phong::Color = aovs.lights.iter().map(|l| l[i]).sum();
        assert!((lights - (terms.diffuse + terms.specular)).length() < 1e-12);
    }
    // The key light lights the sphere's front (both gates open somewhere), and the sphere's
    // far side from the spot light faces away from it somewhere.
    let all: Vec<Gate> = aovs.gates.iter().flatten().copied().collect();
    for case in [Gate::Behind, Gate::NoHighlight, Gate::Both] {
        assert!(all.contains(&case), "{case:?} never happens");
    }
}

fn lint_of(text: &str) -> Vec<String> {
    let scene = parse(text);
    scene.warnings.iter().cloned().chain(lint(&scene)).collect()
}

const CLEAN: &str = r#"
[render]
width = 16
height = 12
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
[materials.m]
kd = 0.5
ks = 0.4
ns = 20.0
[[objects]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "m"
[[objects]]
type = "mesh"
file = "ico.obj"
material = "m"
scale = 0.5
"#;

#[test]
fn a_clean_scene_has_no_warnings() {
    assert_eq!(lint_of(CLEAN), Vec::<String>::new());
}

#[test]
fn ns_zero_warns_about_zero_to_the_zero() {
    let warnings = lint_of(&CLEAN.replace("ns = 20.0", "ns = 0.0"));
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].starts_with("materials.m.ns:"), "{warnings:?}");
    assert!(warnings[0].contains("0^0"));
}

#[test]
fn kd_plus_ks_over_one_warns() {
    // kd + ks = 0.5 + 0.6 = 1.1 > 1.
    let warnings = lint_of(&CLEAN.replace("ks = 0.4", "ks = 0.6"));
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("kd + ks = [1.1, 1.1, 1.1]"),
        "{warnings:?}"
    );
}

#[test]
fn a_light_below_every_visible_surface_warns() {
    // The floor alone (the mesh stands out of it and would catch the light on its sides),
    // lit from y = −4: N = (0, 1, 0) faces the eye, L points down, N·L < 0 everywhere.
    let floor_only = CLEAN[..CLEAN.find("[[objects]]\ntype = \"mesh\"").unwrap()]
        .replace("position = [2.0, 4.0, 3.0]", "position = [2.0, -4.0, 3.0]");
    let warnings = lint_of(&floor_only);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].starts_with("lights[0]: the point light is below"),
        "{warnings:?}"
    );
}

#[test]
fn non_uniform_scale_of_a_mesh_warns_about_its_normals() {
    let warnings = lint_of(&CLEAN.replace("scale = 0.5", "scale = [1.0, 0.3, 1.0]"));
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("non-uniform scale"), "{warnings:?}");
}

#[test]
fn zero_and_non_unit_mesh_normals_warn() {
    let mut data = icosphere(0);
    data.normals = vec![[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 1.0, 0.0]];
    let transform = phong::geometry::Transform {
        scale: phong::Vec3::ONE,
        rotate_degrees: phong::Vec3::ZERO,
        translate: phong::Vec3::ZERO,
    };
    let warnings = phong::lint::mesh_warnings(&data, &transform, "m.obj");
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].starts_with("m.obj: 1 vertex normal of length 0"));
    assert!(warnings[1].starts_with("m.obj: 1 vertex normal not of unit length"));
    data.normals = vec![[0.0, 1.0, 0.0]];
    assert!(phong::lint::mesh_warnings(&data, &transform, "m.obj").is_empty());
}
