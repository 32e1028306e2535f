//! Invariants of the illumination model that must hold for every valid scene (SPEC §1),
//! checked on random scenes and random directions with proptest.
//!
//! Scenes are built from the library's public types rather than from TOML text, so that
//! every generated scene is valid by construction: positive radii, unit normals and
//! directions, non-negative coefficients, a camera whose `up` is not along its view.

use phong::camera::{Camera, Projection};
use phong::color::Color;
use phong::geometry::{Plane, Shape, Sphere};
use phong::light::{DirectionalLight, Light, PointLight};
use phong::material::Material;
use phong::math::{Interval, Vec3};
use phong::render::{RenderStats, sample_offset, trace};
use phong::scene::{NamedMaterial, Object, RenderSettings, Scene};
use phong::shading::{
    SpecularModel, Viewer, blinn_phong_specular, lambert, phong_specular, reflect,
};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

mod common;
use common::render_scene;
use common::strategies::{self, color, point_in, random_attenuation, unit_vector};

// ---------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------

/// A material with `ns` below 200; `kr` is zero unless `mirrors`.
fn random_material(mirrors: bool) -> impl Strategy<Value = Material> {
    strategies::random_material(mirrors, 0.0..200.0f64)
}

/// A point, directional or spot light within 6 units of the origin, a spot's exponent
/// below 20.
fn random_light() -> impl Strategy<Value = Light> {
    strategies::light_at(point_in(6.0), 0.0..20.0f64)
}

fn random_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        3 => (point_in(3.0), 0.2..1.5f64)
            .prop_map(|(center, radius)| Shape::Sphere(Sphere { center, radius })),
        1 => (point_in(3.0), unit_vector())
            .prop_map(|(point, normal)| Shape::Plane(Plane { point, normal })),
    ]
}

/// The settings of an image up to 5 × 4 with up to 3 samples a pixel and mirrors to depth 3.
fn random_settings() -> impl Strategy<Value = RenderSettings> {
    strategies::random_settings(1..=5, 1..=4, 1..=3, true)
}

/// A random valid scene: 1–4 objects, 1–3 lights of any kinds, 1–3 materials.
fn random_scene(mirrors: bool) -> impl Strategy<Value = Scene> {
    (
        random_settings(),
        strategies::camera_towards_origin(),
        color(0.5),
        prop::collection::vec(random_light(), 1..=3),
        prop::collection::vec(random_material(mirrors), 1..=3),
        prop::collection::vec((random_shape(), any::<prop::sample::Index>()), 1..=4),
    )
        .prop_map(|(settings, camera, ambient, lights, materials, shapes)| {
            let objects = strategies::objects_of(shapes, materials.len());
            let materials = materials
                .into_iter()
                .enumerate()
                .map(|(i, material)| NamedMaterial::new(format!("m{i}"), material))
                .collect();
            Scene::new(settings, camera, ambient, lights, materials, objects)
        })
}

// ---------------------------------------------------------------------------------------
// Whole renders
// ---------------------------------------------------------------------------------------

/// The most a surface of `material` can reflect when no mirror adds to it:
/// `ke + ka·Ia + Σ_l Il·(kd + ks)`, because `f ≤ 1`, `s ≤ 1`, `c ≤ 1`, `max(N·L, 0) ≤ 1`
/// and `spec ≤ 1`.
fn brightest(scene: &Scene, material: &Material) -> Color {
    let lights: Color = scene
        .lights
        .iter()
        .map(|light| {
            let intensity = match light {
                Light::Point(light) => light.intensity,
                Light::Directional(light) => light.intensity,
                Light::Spot(light) => light.intensity,
            };
            intensity * (material.kd + material.ks)
        })
        .sum();
    material.ke + material.ka * scene.ambient + lights
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn no_pixel_is_nan_or_negative(scene in random_scene(true)) {
        let image = render_scene(&scene);
        for (i, pixel) in image.linear_pixels().iter().enumerate() {
            for channel in pixel {
                prop_assert!(channel.is_finite() && *channel >= 0.0, "pixel {i}: {pixel:?}");
            }
        }
    }

    #[test]
    fn without_mirrors_no_pixel_exceeds_emission_ambient_and_every_light_at_full_strength(
        scene in random_scene(false)
    ) {
        // One ray per pixel, through its centre, so the surface it sees is known.
        let mut scene = scene;
        scene.settings.samples = 1;
        let image = render_scene(&scene);
        let settings = &scene.settings;
        for y in 0..settings.height {
            for x in 0..settings.width {
                let ray = scene.camera.pixel_center_ray(x, y, settings.width, settings.height);
                let bound = match scene.closest_hit(&ray, Interval::POSITIVE) {
                    Some(hit) => brightest(&scene, scene.material_of(hit.object)),
                    None => settings.background,
                };
                let pixel = image.linear(x, y);
                for channel in 0..3 {
                    // The f32 of the pixel may round up by one part in 2^24.
                    prop_assert!(
                        f64::from(pixel[channel]) <= bound[channel] * (1.0 + 1e-6) + 1e-12,
                        "pixel ({x}, {y}) = {pixel:?} above {bound:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn culling_changes_no_pixel(
        scene in random_scene(true),
        width in 1..=40u32,
        height in 1..=30u32,
        samples in 1..=3u32,
        spheres in prop::collection::vec((point_in(3.0), 0.05..0.6f64), 0..12),
    ) {
        // The tile renderer tests only the objects each tile's frustum and shadow volumes
        // may meet; tracing every ray on its own through the whole scene (BVH and all) must
        // give the very same value, bit for bit. Images of several tiles, small spheres
        // among the random objects so that culling has something to drop.
        let mut objects = scene.objects.clone();
        objects.extend(spheres.into_iter().map(|(center, radius)| Object {
            shape: Shape::Sphere(Sphere { center, radius }),
            material: 0,
        }));
        let settings = RenderSettings { width, height, samples, ..scene.settings.clone() };
        let scene = Scene::new(
            settings,
            scene.camera.clone(),
            scene.ambient,
            scene.lights.clone(),
            scene.materials.clone(),
            objects,
        );
        let image = render_scene(&scene);
        let mut stats = RenderStats::default();
        for y in 0..height {
            for x in 0..width {
                let mut ray_value = |(dx, dy): (f64, f64)| {
                    let ray = scene.camera.ray_through(
                        f64::from(x) + dx, f64::from(y) + dy, width, height,
                    );
                    trace(&scene, &ray, 0, &mut stats)
                };
                let expected = if samples == 1 {
                    ray_value((0.5, 0.5))
                } else {
                    (0..samples).map(|i| ray_value(sample_offset(i))).sum::<Color>()
                        / f64::from(samples)
                };
                let expected = [expected.x as f32, expected.y as f32, expected.z as f32];
                prop_assert_eq!(image.linear(x, y), expected, "pixel ({}, {})", x, y);
            }
        }
    }

    #[test]
    fn phong_and_blinn_phong_agree_without_specular_reflection(scene in random_scene(true)) {
        // ks = 0 everywhere: ks·spec = 0 whatever spec is, so the model cannot matter.
        let mut scene = scene;
        for named in &mut scene.materials {
            named.material.ks = Color::ZERO;
        }
        scene.settings.model = SpecularModel::Phong;
        let phong = render_scene(&scene);
        scene.settings.model = SpecularModel::BlinnPhong;
        prop_assert_eq!(phong, render_scene(&scene));
    }

    #[test]
    fn phong_and_blinn_phong_agree_when_light_and_viewer_lie_along_the_normal(
        normal in unit_vector().prop_filter("up must not be along the view", |n| n.y.abs() < 0.9),
        distance in 0.5..10.0f64,
        material in random_material(false),
        ambient in color(0.5),
        intensity in color(1.5),
        attenuation in random_attenuation(),
        directional in any::<bool>(),
        infinite in any::<bool>(),
    ) {
        // The camera looks head-on at a plane through the origin from `distance` along N, and
        // the light is at the camera (or shines along −N): L = V = N, so R = N and H = N,
        // V·R = N·H = 1, and both models give spec = 1:
        // I = ke + ka·Ia + f·Il·(kd·1 + ks·1), with f = 1 for the directional light.
        let eye = distance * normal;
        let (light, f) = if directional {
            let light = DirectionalLight { direction: -normal, intensity, shadows: true };
            (Light::Directional(light), 1.0)
        } else {
            let light = PointLight { position: eye, intensity, attenuation, shadows: true };
            // f = min(1, 1/(a0 + a1·d + a2·d²)), worked out here from SPEC §1.
            let denominator = attenuation.constant
                + attenuation.linear * distance
                + attenuation.quadratic * distance * distance;
            (Light::Point(light), (1.0 / denominator).min(1.0))
        };
        let projection = Projection::Perspective { fov_y_degrees: 45.0 };
        let mut scene = Scene::new(
            RenderSettings {
                width: 1,
                height: 1,
                viewer: if infinite { Viewer::Infinite } else { Viewer::Local },
                ..RenderSettings::default()
            },
            Camera::look_at(eye, Vec3::ZERO, Vec3::Y, projection).unwrap(),
            ambient,
            vec![light],
            vec![NamedMaterial::new("m", material.clone())],
            vec![Object {
                shape: Shape::Plane(Plane { point: Vec3::ZERO, normal }),
                material: 0,
            }],
        );
        let expected = material.ke + material.ka * ambient
            + f * intensity * (material.kd + material.ks);
        for model in [SpecularModel::Phong, SpecularModel::BlinnPhong] {
            scene.settings.model = model;
            let pixel = render_scene(&scene).linear(0, 0);
            for channel in 0..3 {
                let difference = (f64::from(pixel[channel]) - expected[channel]).abs();
                prop_assert!(
                    difference <= 1e-6 * expected[channel].max(1.0),
                    "{model:?}: {pixel:?} against {expected:?}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// The shading functions
// ---------------------------------------------------------------------------------------

/// `w` turned into the hemisphere about `n` (mirrored through the plane ⟂ `n` if needed).
fn above(n: Vec3, w: Vec3) -> Vec3 {
    if n.dot(w) < 0.0 {
        w - 2.0 * n.dot(w) * n
    } else {
        w
    }
}

/// With `l` turned to the side of `n`, `specular(N, L, V, ns)` is 1 at `V = reflect(L, N)`
/// and between 0 and that peak at `v`.
fn check_peak_at_the_mirror_image(
    specular: fn(Vec3, Vec3, Vec3, f64) -> f64,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    ns: f64,
) -> Result<(), TestCaseError> {
    let l = above(n, l);
    prop_assume!(n.dot(l) > 1e-3);
    let peak = specular(n, l, reflect(l, n), ns);
    prop_assert!((peak - 1.0).abs() < 1e-9, "peak {peak}");
    let elsewhere = specular(n, l, v, ns);
    prop_assert!(
        (0.0..=peak + 1e-9).contains(&elsewhere),
        "{elsewhere} above {peak}"
    );
    Ok(())
}

proptest! {
    #[test]
    fn the_diffuse_factor_is_in_the_unit_interval_and_zero_behind(
        n in unit_vector(),
        l in unit_vector(),
    ) {
        let diffuse = lambert(n, l);
        prop_assert!((0.0..=1.0 + 1e-12).contains(&diffuse), "{diffuse}");
        if n.dot(l) <= 0.0 {
            prop_assert_eq!(diffuse, 0.0);
        } else {
            prop_assert_eq!(diffuse, n.dot(l));
        }
    }

    #[test]
    fn phong_specular_peaks_where_v_is_the_mirror_image_of_l(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
        ns in 0.0..500.0f64,
    ) {
        check_peak_at_the_mirror_image(phong_specular, n, l, v, ns)?;
    }

    #[test]
    fn blinn_phong_specular_peaks_where_the_halfway_vector_is_the_normal(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
        ns in 0.0..500.0f64,
    ) {
        // V = reflect(L, N) makes L + V = 2(N·L)N, so H = N and N·H = 1.
        check_peak_at_the_mirror_image(blinn_phong_specular, n, l, v, ns)?;
    }

    #[test]
    fn both_specular_factors_vanish_for_a_light_behind_the_surface(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
        ns in 0.0..500.0f64,
    ) {
        let l = -above(n, l);
        prop_assert_eq!(phong_specular(n, l, v, ns), 0.0);
        prop_assert_eq!(blinn_phong_specular(n, l, v, ns), 0.0);
    }

    #[test]
    fn with_ns_zero_both_models_give_one_wherever_their_gates_pass(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
    ) {
        // With N·L > 0 and N·V > 0, N·(L + V) > 0, so Blinn-Phong's gates pass; Phong's pass
        // when also V·R > 0. Then x^0 = 1 for both.
        let (l, v) = (above(n, l), above(n, v));
        prop_assume!(n.dot(l) > 0.0 && n.dot(v) > 0.0 && v.dot(reflect(l, n)) > 0.0);
        prop_assert_eq!(phong_specular(n, l, v, 0.0), 1.0);
        prop_assert_eq!(blinn_phong_specular(n, l, v, 0.0), 1.0);
    }
}
