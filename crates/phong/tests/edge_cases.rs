//! Numerical edge cases (issue #5, "Hostile input", item 3): zero-area triangles, a light
//! exactly on the surface, `L + V = 0`, grazing rays, `ns = 0` and huge `ns`, scenes at 1e-6
//! and 1e6 scale, the camera inside an object, coincident surfaces, and the largest numbers
//! the scene validator accepts.
//!
//! Each case has a property test over random scenes or vectors of its kind and at least one
//! deterministic test whose expected value is worked out by hand from SPEC §1. Every rendered
//! pixel is checked: finite, non-negative, and at most what the equation allows.

use phong::camera::{Camera, Projection};
use phong::color::Color;
use phong::geometry::mesh::{Mesh, MeshBuildError, MeshShading, icosphere};
use phong::geometry::triangle::{ShearedRay, intersect_triangle};
use phong::geometry::{Plane, Shape, Sphere, Transform};
use phong::image::Framebuffer;
use phong::io::scene_file::parse_scene;
use phong::light::{Attenuation, DirectionalLight, Light, PointLight, SpotLight};
use phong::material::{Illumination, Material};
use phong::math::{Interval, Ray, Vec3};
use phong::mesh::MeshData;
use phong::render::{RenderStats, surface_point, trace};
use phong::scene::{NamedMaterial, Object, RenderSettings, Scene};
use phong::shading::{
    SpecularModel, SurfaceFrame, Terms, Viewer, blinn_phong_specular, halfway, light_terms,
    phong_specular, reflect,
};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

mod common;
use common::render_scene;
use common::scene_text::{demo_camera, sphere_on_floor};
use common::strategies::{self, color, point_in, random_material, random_projection, unit_vector};

// ---------------------------------------------------------------------------------------
// The bound and the pixel check
// ---------------------------------------------------------------------------------------

fn intensity_of(light: &Light) -> Color {
    match light {
        Light::Point(light) => light.intensity,
        Light::Directional(light) => light.intensity,
        Light::Spot(light) => light.intensity,
    }
}

/// `a·b` per channel, with `0·∞ = 0`: a zero coefficient takes nothing, however large
/// the rest (the bounds of scenes with huge numbers overflow to ∞).
fn times(a: Color, b: Color) -> Color {
    let product = a * b;
    Color::from_array(product.to_array().map(|p| if p.is_nan() { 0.0 } else { p }))
}

/// The most a surface of `material` can reflect without a mirror term:
/// `ke + ka·Ia + Σ_l Il·(kd + ks)`, because `f ≤ 1`, `s ≤ 1`, `c ≤ 1`, `max(N·L, 0) ≤ 1` and
/// `spec ≤ 1` (an `illum 0` material is `kd`).
fn local_bound(scene: &Scene, material: &Material) -> Color {
    if material.illumination == Illumination::ColorOnly {
        return material.kd;
    }
    let lights: Color = scene
        .lights
        .iter()
        .map(|light| times(intensity_of(light), material.kd + material.ks))
        .sum();
    material.ke + times(material.ka, scene.ambient) + lights
}

/// The most any primary ray can see. With `M` the largest local bound (or the background)
/// and `K` the largest `kr`, a ray at bounce `k` sees at most `M + K·(what bounce k + 1
/// sees)`, and the last bounce has no mirror term: `M·(1 + K + K² + … + K^max_depth)`.
fn image_bound(scene: &Scene) -> Color {
    let largest = scene
        .materials
        .iter()
        .fold(scene.settings.background, |bound, named| {
            bound.max(local_bound(scene, &named.material))
        });
    let mirror = scene
        .materials
        .iter()
        .filter(|named| named.material.is_mirror())
        .fold(Color::ZERO, |k, named| k.max(named.material.kr));
    let mut bound = largest;
    let mut power = Color::ONE;
    for _ in 0..scene.settings.max_depth {
        power = times(power, mirror);
        bound += times(largest, power);
    }
    bound
}

fn has_mirrors(scene: &Scene) -> bool {
    scene.settings.max_depth > 0 && scene.materials.iter().any(|m| m.material.is_mirror())
}

/// Every pixel is finite, non-negative and at most the bound: the local bound of the surface
/// its centre ray sees when that is the whole story (one sample, no mirrors), else
/// [`image_bound`].
fn check_pixels(scene: &Scene, image: &Framebuffer) -> Result<(), TestCaseError> {
    let settings = &scene.settings;
    let overall = image_bound(scene);
    let per_pixel = settings.samples == 1 && !has_mirrors(scene);
    for y in 0..settings.height {
        for x in 0..settings.width {
            let bound = if per_pixel {
                let ray = scene
                    .camera
                    .pixel_center_ray(x, y, settings.width, settings.height);
                match scene.closest_hit(&ray, Interval::POSITIVE) {
                    Some(hit) => local_bound(scene, scene.material_of(hit.object)),
                    None => settings.background,
                }
            } else {
                overall
            };
            let pixel = image.linear(x, y);
            for channel in 0..3 {
                let value = f64::from(pixel[channel]);
                prop_assert!(
                    value.is_finite() && value >= 0.0,
                    "pixel ({x}, {y}) = {pixel:?}"
                );
                // The f32 of the pixel may round up by one part in 2^24.
                prop_assert!(
                    value <= bound[channel] * (1.0 + 1e-6) + 1e-12,
                    "pixel ({x}, {y}) = {pixel:?} above {bound:?}"
                );
            }
        }
    }
    Ok(())
}

fn close(got: f64, want: f64, tolerance: f64) -> bool {
    (got - want).abs() <= tolerance * want.abs().max(1.0)
}

fn assert_every_pixel(image: &Framebuffer, want: Color, tolerance: f64) {
    for y in 0..image.height() {
        for x in 0..image.width() {
            let pixel = image.linear(x, y);
            for channel in 0..3 {
                assert!(
                    close(f64::from(pixel[channel]), want[channel], tolerance),
                    "pixel ({x}, {y}) = {pixel:?}, expected {want:?}"
                );
            }
        }
    }
}

/// `light` moved to `position`; a directional light, which has no position, is left as it is.
fn moved_to(light: Light, position: Vec3) -> Light {
    match light {
        Light::Point(mut light) => {
            light.position = position;
            Light::Point(light)
        }
        Light::Spot(mut light) => {
            light.position = position;
            Light::Spot(light)
        }
        other => other,
    }
}

/// Every pixel of `image` (one sample, so its centre ray is the only one) whose ray meets a
/// surface of `scene` is `unlit`, within 1e-6; every other pixel is the background.
fn check_unlit_wherever_hit(
    scene: &Scene,
    image: &Framebuffer,
    unlit: Color,
) -> Result<(), TestCaseError> {
    let (width, height) = (image.width(), image.height());
    for y in 0..height {
        for x in 0..width {
            let ray = scene.camera.pixel_center_ray(x, y, width, height);
            let want = match scene.closest_hit(&ray, Interval::POSITIVE) {
                Some(_) => unlit,
                None => scene.settings.background,
            };
            let pixel = image.linear(x, y);
            for channel in 0..3 {
                prop_assert!(
                    close(f64::from(pixel[channel]), want[channel], 1e-6),
                    "pixel ({x}, {y}) = {pixel:?}, expected {want:?}"
                );
            }
        }
    }
    Ok(())
}

fn one_material_scene(
    settings: RenderSettings,
    camera: Camera,
    ambient: Color,
    lights: Vec<Light>,
    material: Material,
    shapes: Vec<Shape>,
) -> Scene {
    let objects = shapes
        .into_iter()
        .map(|shape| Object { shape, material: 0 })
        .collect();
    Scene::new(
        settings,
        camera,
        ambient,
        lights,
        vec![NamedMaterial::new("m", material)],
        objects,
    )
}

fn small(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        ..RenderSettings::default()
    }
}

fn perspective(fov_y_degrees: f64) -> Projection {
    Projection::Perspective { fov_y_degrees }
}

fn ground() -> Shape {
    Shape::Plane(Plane {
        point: Vec3::ZERO,
        normal: Vec3::Y,
    })
}

fn directional(direction: Vec3, intensity: f64) -> Light {
    Light::Directional(DirectionalLight {
        direction,
        intensity: Color::splat(intensity),
        shadows: true,
    })
}

fn point_light(position: Vec3, intensity: f64) -> Light {
    Light::Point(PointLight {
        position,
        intensity: Color::splat(intensity),
        attenuation: Attenuation::default(),
        shadows: true,
    })
}

fn plastic(ka: f64, kd: f64, ks: f64, ns: f64, ke: f64) -> Material {
    Material {
        ka: Color::splat(ka),
        kd: Color::splat(kd),
        ks: Color::splat(ks),
        ns,
        kr: Color::ZERO,
        ke: Color::splat(ke),
        illumination: Illumination::Full,
    }
}

fn mesh_shape(
    data: &MeshData,
    transform: &Transform,
    shading: MeshShading,
    material: u32,
) -> Shape {
    let (mesh, _) =
        Mesh::build(data, transform, shading, |_| material, false).expect("the mesh has triangles");
    Shape::Mesh(Box::new(mesh))
}

// ---------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------

/// `10^e` for `e` uniform in `[low, high]`: magnitudes spread over many decades.
fn magnitude(low: f64, high: f64) -> impl Strategy<Value = f64> {
    (low..=high).prop_map(|e: f64| 10f64.powf(e).min(f64::MAX))
}

/// Any exponent the validator accepts (finite, ≥ 0), the extremes included.
fn any_ns() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.0..200.0f64,
        Just(0.0),
        Just(1e6),
        magnitude(0.0, 308.0),
        Just(f64::MAX),
    ]
}

/// A light placed by `position` (see [`strategies::light_at`]) whose spot exponent may be
/// any the validator accepts, up to 10^308.
fn light_at(position: impl Strategy<Value = Vec3> + Clone) -> impl Strategy<Value = Light> {
    strategies::light_at(position, prop_oneof![0.0..20.0f64, magnitude(0.0, 308.0)])
}

/// The settings of an image up to 8 × 8 with up to 2 samples a pixel.
fn random_settings(mirrors: bool) -> impl Strategy<Value = RenderSettings> {
    strategies::random_settings(1..=8, 1..=8, 1..=2, mirrors)
}

/// A shape before it is placed in a scene of some scale.
#[derive(Clone, Debug)]
enum ShapePlan {
    Sphere {
        center: Vec3,
        radius: f64,
    },
    Plane {
        point: Vec3,
        normal: Vec3,
    },
    /// A level-1 icosphere (80 triangles) under a transform.
    Mesh {
        transform: Transform,
        shading: MeshShading,
    },
}

fn random_shape() -> impl Strategy<Value = ShapePlan> {
    prop_oneof![
        3 => (point_in(3.0), 0.2..1.5f64)
            .prop_map(|(center, radius)| ShapePlan::Sphere { center, radius }),
        1 => (point_in(3.0), unit_vector())
            .prop_map(|(point, normal)| ShapePlan::Plane { point, normal }),
        1 => (
            point_in(2.0),
            0.3..1.2f64,
            prop::array::uniform3(0.0..360.0f64),
            prop::sample::select(vec![MeshShading::Flat, MeshShading::Gouraud, MeshShading::Phong]),
        )
            .prop_map(|(translate, scale, rotate, shading)| ShapePlan::Mesh {
                transform: Transform {
                    scale: Vec3::splat(scale),
                    rotate_degrees: Vec3::from_array(rotate),
                    translate,
                },
                shading,
            }),
    ]
}

/// A scene described at scale 1, to be built at any scale `s`: every position and length
/// times `s`, attenuation `[a0, a1/s, a2/s²]` so that `f` at the scaled distance is the same.
#[derive(Clone, Debug)]
struct ScenePlan {
    settings: RenderSettings,
    eye: Vec3,
    look_at: Vec3,
    projection: Projection,
    ambient: Color,
    lights: Vec<Light>,
    materials: Vec<Material>,
    shapes: Vec<(ShapePlan, usize)>,
}

fn scaled_attenuation(attenuation: Attenuation, s: f64) -> Attenuation {
    Attenuation {
        constant: attenuation.constant,
        linear: attenuation.linear / s,
        quadratic: attenuation.quadratic / (s * s),
    }
}

fn scaled_light(light: &Light, s: f64) -> Light {
    match light.clone() {
        Light::Point(mut light) => {
            light.position *= s;
            light.attenuation = scaled_attenuation(light.attenuation, s);
            Light::Point(light)
        }
        Light::Directional(light) => Light::Directional(light),
        Light::Spot(mut light) => {
            light.position *= s;
            light.attenuation = scaled_attenuation(light.attenuation, s);
            Light::Spot(light)
        }
    }
}

impl ScenePlan {
    fn build(&self, s: f64) -> Scene {
        let projection = match self.projection {
            Projection::Orthographic { ortho_height } => Projection::Orthographic {
                ortho_height: ortho_height * s,
            },
            perspective => perspective,
        };
        let camera = Camera::look_at(self.eye * s, self.look_at * s, Vec3::Y, projection)
            .expect("the camera looks mostly along −z");
        let sphere = icosphere(1);
        let objects = self
            .shapes
            .iter()
            .map(|(plan, index)| {
                let material = index % self.materials.len();
                let shape = match plan {
                    ShapePlan::Sphere { center, radius } => Shape::Sphere(Sphere {
                        center: *center * s,
                        radius: radius * s,
                    }),
                    ShapePlan::Plane { point, normal } => Shape::Plane(Plane {
                        point: *point * s,
                        normal: *normal,
                    }),
                    ShapePlan::Mesh { transform, shading } => {
                        let scaled = Transform {
                            scale: transform.scale * s,
                            rotate_degrees: transform.rotate_degrees,
                            translate: transform.translate * s,
                        };
                        mesh_shape(&sphere, &scaled, *shading, material as u32)
                    }
                };
                Object { shape, material }
            })
            .collect();
        let materials = self
            .materials
            .iter()
            .enumerate()
            .map(|(i, material)| NamedMaterial::new(format!("m{i}"), material.clone()))
            .collect();
        let lights = self.lights.iter().map(|l| scaled_light(l, s)).collect();
        Scene::new(
            self.settings.clone(),
            camera,
            self.ambient,
            lights,
            materials,
            objects,
        )
    }
}

/// A random scene of 1–4 objects (spheres, planes, icosphere meshes), 1–3 lights, 1–3
/// materials, seen by a camera 4 to 8 units along +z from the origin.
fn scene_plan(mirrors: bool, ns: fn() -> BoxedStrategy<f64>) -> impl Strategy<Value = ScenePlan> {
    (
        random_settings(mirrors),
        (-2.0..2.0f64, -2.0..2.0f64, 4.0..8.0f64),
        random_projection(),
        color(0.5),
        prop::collection::vec(light_at(point_in(6.0)), 1..=3),
        prop::collection::vec(random_material(mirrors, ns()), 1..=3),
        prop::collection::vec((random_shape(), 0..3usize), 1..=4),
    )
        .prop_map(
            |(settings, (x, y, z), projection, ambient, lights, materials, shapes)| ScenePlan {
                settings,
                eye: Vec3::new(x, y, z),
                look_at: Vec3::ZERO,
                projection,
                ambient,
                lights,
                materials,
                shapes,
            },
        )
}

fn ordinary_ns() -> BoxedStrategy<f64> {
    (0.0..200.0f64).boxed()
}

fn extreme_ns() -> BoxedStrategy<f64> {
    any_ns().boxed()
}

// ---------------------------------------------------------------------------------------
// Zero-area triangles
// ---------------------------------------------------------------------------------------

/// A zero-area triangle of one of four kinds, appended to `data`: a repeated index, three
/// corners at the same coordinates under different indices, three corners on one
/// axis-parallel line (exactly collinear in `f32`), or two coinciding corners.
fn push_degenerate(data: &mut MeshData, kind: usize, a: [f32; 3], b: [f32; 3]) {
    let first = data.positions.len() as u32;
    match kind {
        0 => {
            data.positions.extend([a, b]);
            data.position_indices.push([first, first, first + 1]);
        }
        1 => {
            data.positions.extend([a, a, a]);
            data.position_indices.push([first, first + 1, first + 2]);
        }
        2 => {
            let on_line = |x: f32| [x, a[1], a[2]];
            data.positions
                .extend([on_line(a[0]), on_line(b[0]), on_line(0.5 * (a[0] + b[0]))]);
            data.position_indices.push([first, first + 1, first + 2]);
        }
        _ => {
            data.positions.extend([a, b, a]);
            data.position_indices.push([first, first + 1, first + 2]);
        }
    }
}

/// Random triangles in [−1, 1]³ with zero-area ones mixed in: the mesh, the same mesh with
/// the zero-area triangles left out, and how many there were.
fn mesh_with_degenerates() -> impl Strategy<Value = (MeshData, MeshData, usize)> {
    (
        prop::collection::vec(prop::array::uniform9(-1.0f32..1.0), 1..24),
        prop::collection::vec(
            (
                0..4usize,
                prop::array::uniform3(-1.0f32..1.0),
                prop::array::uniform3(-1.0f32..1.0),
                any::<prop::sample::Index>(),
            ),
            1..8,
        ),
    )
        .prop_map(|(good, bad)| {
            let mut data = MeshData::default();
            for corners in &good {
                let first = data.positions.len() as u32;
                for c in 0..3 {
                    data.positions
                        .push([corners[3 * c], corners[3 * c + 1], corners[3 * c + 2]]);
                }
                data.position_indices.push([first, first + 1, first + 2]);
            }
            let mut degenerate = Vec::new();
            for (kind, a, b, at) in &bad {
                let before = data.position_indices.len();
                push_degenerate(&mut data, *kind, *a, *b);
                // Move it to a random place among the triangles.
                let triangle = data.position_indices.pop().expect("just pushed");
                let position = at.index(before + 1);
                data.position_indices.insert(position, triangle);
                degenerate.push(triangle);
            }
            let mut clean = data.clone();
            clean
                .position_indices
                .retain(|triangle| !degenerate.contains(triangle));
            (data, clean, bad.len())
        })
}

fn mesh_scene(data: &MeshData, shading: MeshShading, lights: Vec<Light>) -> Scene {
    let camera = Camera::look_at(
        Vec3::new(0.5, 1.0, 4.0),
        Vec3::ZERO,
        Vec3::Y,
        perspective(50.0),
    )
    .unwrap();
    one_material_scene(
        small(12, 12),
        camera,
        Color::splat(0.1),
        lights,
        plastic(0.5, 0.6, 0.4, 20.0, 0.0),
        vec![
            mesh_shape(data, &Transform::default(), shading, 0),
            ground(),
        ],
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn zero_area_triangles_are_skipped_counted_and_change_no_pixel(
        (data, clean, degenerate) in mesh_with_degenerates(),
        shading in prop::sample::select(vec![MeshShading::Flat, MeshShading::Gouraud, MeshShading::Phong]),
        lights in prop::collection::vec(light_at(point_in(4.0)), 1..=2),
    ) {
        let (mesh, skipped) =
            Mesh::build(&data, &Transform::default(), shading, |_| 0, false).unwrap();
        prop_assert_eq!(skipped, degenerate);
        prop_assert_eq!(mesh.triangle_count(), clean.triangle_count());
        let scene = mesh_scene(&data, shading, lights.clone());
        let image = render_scene(&scene);
        check_pixels(&scene, &image)?;
        // The skipped triangles leave no trace: the image is the one without them, bit for bit.
        prop_assert_eq!(image, render_scene(&mesh_scene(&clean, shading, lights)));
    }
}

#[test]
fn a_mesh_of_one_triangle_and_three_zero_area_ones_keeps_the_triangle() {
    let mut data = MeshData::default();
    data.positions
        .extend([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 0.0, 1.0]]);
    data.position_indices.push([0, 1, 2]);
    for kind in 0..3 {
        push_degenerate(&mut data, kind, [0.25, 0.5, 0.0], [0.75, 0.5, 0.0]);
    }
    let (mesh, skipped) = Mesh::build(
        &data,
        &Transform::default(),
        MeshShading::Phong,
        |_| 0,
        false,
    )
    .unwrap();
    assert_eq!((mesh.triangle_count(), skipped), (1, 3));
    // The kept triangle lies in y = 0 with (p1 − p0) × (p2 − p0) = (2,0,0) × (1,0,2) =
    // (0, −4, 0): face normal −y, flipped towards a viewer above. Straight down onto its
    // centroid (0, 0, −1/3) from y = 2: t = 2, and with a directional light from straight
    // above, N·L = 1: I = ka·Ia + Il·kd = 0.5·0.2 + 1·0.6 = 0.7.
    let scene = one_material_scene(
        small(1, 1),
        Camera::look_at(
            Vec3::new(0.0, 2.0, -1.0 / 3.0),
            Vec3::new(0.0, 0.0, -1.0 / 3.0),
            Vec3::Z,
            perspective(1.0),
        )
        .unwrap(),
        Color::splat(0.2),
        vec![directional(-Vec3::Y, 1.0)],
        plastic(0.5, 0.6, 0.0, 1.0, 0.0),
        vec![Shape::Mesh(Box::new(mesh))],
    );
    assert_every_pixel(&render_scene(&scene), Color::splat(0.7), 1e-6);
}

#[test]
fn a_mesh_of_zero_area_triangles_only_is_refused_with_their_count() {
    let mut data = MeshData::default();
    for kind in 0..4 {
        push_degenerate(&mut data, kind, [0.0, 1.0, 2.0], [3.0, 1.0, 2.0]);
    }
    let error = Mesh::build(
        &data,
        &Transform::default(),
        MeshShading::Flat,
        |_| 0,
        false,
    )
    .unwrap_err();
    assert_eq!(error, MeshBuildError::Empty { degenerate: 4 });
}

// ---------------------------------------------------------------------------------------
// A light exactly on the surface
// ---------------------------------------------------------------------------------------

/// The ground plane y = 0 lit only by a point light lying in it, seen from above.
fn light_on_the_ground(shadows: bool, model: SpecularModel) -> Scene {
    one_material_scene(
        RenderSettings {
            shadows,
            model,
            ..small(16, 16)
        },
        Camera::look_at(
            Vec3::new(0.3, 3.0, 2.0),
            Vec3::new(0.1, 0.0, -0.5),
            Vec3::Y,
            perspective(45.0),
        )
        .unwrap(),
        Color::splat(0.1),
        vec![point_light(Vec3::new(0.37, 0.0, -3.3), 1.0)],
        plastic(0.5, 0.5, 1.0, 1.0, 0.02),
        vec![ground()],
    )
}

#[test]
fn a_point_light_lying_in_a_plane_adds_nothing_to_it() {
    // Every point p of the plane y = 0 sees the light at (0.37, 0, −3.3) along L in the plane
    // itself: N·L = 0, and SPEC §1 says a light with N·L ≤ 0 adds nothing. Every pixel sees
    // the plane (the camera looks down 50° with a 22.5° half-angle), so every pixel is
    // ke + ka·Ia = 0.02 + 0.5·0.1 = 0.07, with shadows or without, in both models: no
    // specular speckle where the rounding of p would make N·L = ±1e-16.
    for shadows in [false, true] {
        for model in [SpecularModel::Phong, SpecularModel::BlinnPhong] {
            let image = render_scene(&light_on_the_ground(shadows, model));
            assert_every_pixel(&image, Color::splat(0.07), 1e-6);
        }
    }
}

#[test]
fn a_directional_light_along_a_plane_adds_nothing_to_it() {
    // direction (1, 0, 0) exactly: L = (−1, 0, 0), N·L = 0 at every point.
    let mut scene = light_on_the_ground(true, SpecularModel::Phong);
    scene.lights = vec![directional(Vec3::X, 1.0)];
    assert_every_pixel(&render_scene(&scene), Color::splat(0.07), 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_light_placed_in_a_tilted_plane_adds_nothing_to_it(
        point in point_in(2.0),
        normal in unit_vector().prop_filter("up must not be along the view", |n| n.y.abs() < 0.9),
        anywhere in point_in(5.0),
        light in light_at(Just(Vec3::ZERO)).prop_filter("a light with a position", |l| l.position().is_some()),
        material in random_material(false, ordinary_ns()),
        ambient in color(0.5),
        model in prop::sample::select(vec![SpecularModel::Phong, SpecularModel::BlinnPhong]),
        shadows in any::<bool>(),
    ) {
        // The light is `anywhere` projected onto the plane: q − ((q − p0)·n)·n. In exact
        // arithmetic N·L = 0 at every point of the plane; in floating point the light is
        // within about 1e-16 of it. Every pixel that sees the plane is ke + ka·Ia.
        let on_plane = anywhere - (anywhere - point).dot(normal) * normal;
        let light = moved_to(light, on_plane);
        let eye = point + 4.0 * normal + Vec3::new(0.3, -0.2, 0.1);
        let scene = one_material_scene(
            RenderSettings { shadows, model, ..small(8, 8) },
            Camera::look_at(eye, point, Vec3::Y, perspective(60.0)).unwrap(),
            ambient,
            vec![light],
            material.clone(),
            vec![Shape::Plane(Plane { point, normal })],
        );
        let image = render_scene(&scene);
        check_pixels(&scene, &image)?;
        check_unlit_wherever_hit(&scene, &image, material.ke + material.ka * ambient)?;
    }

    #[test]
    fn a_light_on_a_sphere_lights_none_of_its_outside(
        center in point_in(1.0),
        radius in 0.3..1.5f64,
        direction in unit_vector(),
        light in light_at(Just(Vec3::ZERO)).prop_filter("a light with a position", |l| l.position().is_some()),
        material in random_material(false, ordinary_ns()),
        ambient in color(0.5),
        shadows in any::<bool>(),
    ) {
        // For p and p_s both on the sphere, with θ the angle between them at the centre:
        // N·(p_s − p) = ((p − c)·(p_s − c) − r²)/r = r(cos θ − 1) and |p_s − p| = 2r·sin(θ/2),
        // so N·L = −sin(θ/2) ≤ 0: the light is behind every point of the outside. Every
        // pixel that sees the sphere is ke + ka·Ia.
        let on_sphere = center + radius * direction;
        let light = moved_to(light, on_sphere);
        let scene = one_material_scene(
            RenderSettings { shadows, ..small(8, 8) },
            Camera::look_at(Vec3::new(0.5, 0.5, 5.0), center, Vec3::Y, perspective(40.0)).unwrap(),
            ambient,
            vec![light],
            material.clone(),
            vec![Shape::Sphere(Sphere { center, radius })],
        );
        let image = render_scene(&scene);
        check_pixels(&scene, &image)?;
        check_unlit_wherever_hit(&scene, &image, material.ke + material.ka * ambient)?;
    }
}

// ---------------------------------------------------------------------------------------
// L + V = 0
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn blinn_phong_is_zero_when_l_is_exactly_opposite_v(
        n in unit_vector(),
        l in unit_vector(),
        ns in any_ns(),
    ) {
        // SPEC §1: spec = 0 when |L + V| = 0, whatever N·L.
        prop_assert_eq!(halfway(l, -l), None);
        prop_assert_eq!(blinn_phong_specular(n, l, -l, ns), 0.0);
    }

    #[test]
    fn the_halfway_vector_of_nearly_opposite_directions_is_unit_length(
        l in unit_vector(),
        exponent in -320.0..-1.0f64,
        sign in prop::sample::select(vec![-1.0, 1.0]),
        axis in 0..3usize,
        n in unit_vector(),
        ns in any_ns(),
    ) {
        // L with no component along `axis`, and V = −L but for 10^exponent along it (down
        // to the subnormals): L + V is exactly that tiny amount along the axis, so H is the
        // axis itself, unit length, however small |L + V|.
        let mut l = l;
        l[axis] = 0.0;
        let Some(l) = l.try_normalize() else {
            return Err(TestCaseError::reject("L along the axis"));
        };
        let mut v = -l;
        v[axis] = sign * 10f64.powf(exponent);
        let sum = l + v;
        match halfway(l, v) {
            None => prop_assert_eq!(sum, Vec3::ZERO),
            Some(h) => {
                prop_assert!((h.length() - 1.0).abs() < 1e-12, "|H| = {} for L + V = {sum:?}", h.length());
                prop_assert!(h.is_finite());
            }
        }
        let spec = blinn_phong_specular(n, l, v, ns);
        prop_assert!((0.0..=1.0).contains(&spec), "{spec}");
    }
}

#[test]
fn with_an_infinite_viewer_a_light_opposite_v_adds_no_blinn_phong_highlight() {
    // The infinite viewer uses V = −forward in the specular term. A directional light
    // travelling along −forward (towards the camera) has L = forward = −V exactly, so
    // |L + V| = 0 and spec = 0 (SPEC §1). Points of a sphere near the edge of a wide view
    // face away from forward (N·forward > 0, so N·L > 0) and are still seen: there the light
    // adds only its diffuse term. Expected, from the hit's own geometry:
    //     I = ka·Ia + Il·kd·max(N·L, 0) = 0.1·1 + 1·0.5·max(N·forward, 0).
    let camera = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, perspective(150.0)).unwrap();
    let forward = camera.forward;
    let sphere = Sphere {
        center: Vec3::new(3.0, 0.0, -1.0),
        radius: 1.5,
    };
    let scene = one_material_scene(
        RenderSettings {
            model: SpecularModel::BlinnPhong,
            viewer: Viewer::Infinite,
            ..small(16, 16)
        },
        camera,
        Color::ONE,
        vec![directional(-forward, 1.0)],
        plastic(0.1, 0.5, 1.0, 1.0, 0.0),
        vec![Shape::Sphere(sphere.clone())],
    );
    let image = render_scene(&scene);
    check_pixels(&scene, &image).unwrap();
    let mut lit = 0;
    for y in 0..16 {
        for x in 0..16 {
            let ray = scene.camera.pixel_center_ray(x, y, 16, 16);
            let Some(hit) = scene.closest_hit(&ray, Interval::POSITIVE) else {
                continue;
            };
            let n = sphere.normal_at(ray.at(hit.t));
            let n_dot_l = n.dot(forward).max(0.0);
            lit += usize::from(n_dot_l > 0.0);
            let want = 0.1 + 0.5 * n_dot_l;
            let got = f64::from(image.linear(x, y)[0]);
            assert!(
                close(got, want, 1e-6),
                "pixel ({x}, {y}) = {got}, expected {want}"
            );
        }
    }
    assert!(lit > 0, "no pixel sees a point that faces the light");
}

// ---------------------------------------------------------------------------------------
// Grazing rays
// ---------------------------------------------------------------------------------------

fn single_object_scene(shape: Shape, light: Light, material: Material) -> Scene {
    one_material_scene(
        small(1, 1),
        Camera::look_at(
            Vec3::new(0.0, 0.0, 10.0),
            Vec3::ZERO,
            Vec3::Y,
            perspective(45.0),
        )
        .unwrap(),
        Color::splat(0.2),
        vec![light],
        material,
        vec![shape],
    )
}

fn check_traced(scene: &Scene, ray: &Ray) -> Result<Color, TestCaseError> {
    let color = trace(scene, ray, 0, &mut RenderStats::default());
    let bound = match scene.closest_hit(ray, Interval::POSITIVE) {
        Some(hit) => local_bound(scene, scene.material_of(hit.object)),
        None => scene.settings.background,
    };
    for channel in 0..3 {
        prop_assert!(
            color[channel].is_finite() && color[channel] >= 0.0,
            "{color:?}"
        );
        prop_assert!(
            color[channel] <= bound[channel] * (1.0 + 1e-9),
            "{color:?} above {bound:?}"
        );
    }
    Ok(color)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_ray_tangent_to_a_sphere_touches_it_at_most_at_the_tangent_point(
        center in point_in(3.0),
        radius in magnitude(-3.0, 3.0),
        towards in unit_vector(),
        along in unit_vector(),
        back in 0.1..10.0f64,
        light in light_at(point_in(6.0)),
        material in random_material(false, extreme_ns()),
    ) {
        // The ray runs along d ⟂ u through the tangent point c + r·u, starting back·r before
        // it: if it hits, it is at t = back·r, up to the √ε that a zero discriminant costs.
        let Some(d) = (along - along.dot(towards) * towards).try_normalize() else {
            return Err(TestCaseError::reject("along is parallel to towards"));
        };
        let tangent_point = center + radius * towards;
        let ray = Ray::new(tangent_point - back * radius * d, d);
        let sphere = Sphere { center, radius };
        if let Some(t) = sphere.intersect(&ray, Interval::POSITIVE) {
            prop_assert!((t - back * radius).abs() <= 1e-6 * radius * (1.0 + back), "t = {t}");
        }
        let scene = single_object_scene(Shape::Sphere(sphere), light, material);
        check_traced(&scene, &ray)?;
    }

    #[test]
    fn a_ray_nearly_parallel_to_a_plane_is_shaded_finitely(
        normal in unit_vector(),
        height in 0.01..10.0f64,
        along in unit_vector(),
        tilt in prop_oneof![magnitude(-300.0, -1.0), Just(0.0)],
        light in light_at(point_in(6.0)),
        material in random_material(true, extreme_ns()),
    ) {
        // From `height` above the plane through the origin, heading along the plane and down
        // by `tilt` (as little as 1e-300, or not at all): the hit, if any, is up to 1e300 away.
        let Some(in_plane) = (along - along.dot(normal) * normal).try_normalize() else {
            return Err(TestCaseError::reject("along is parallel to the normal"));
        };
        let d = (in_plane - tilt * normal).normalize();
        let ray = Ray::new(height * normal, d);
        let plane = Plane { point: Vec3::ZERO, normal };
        if let Some(t) = plane.intersect(&ray, Interval::POSITIVE) {
            prop_assert!(t.is_finite() && t > 0.0);
        }
        let mut scene = single_object_scene(Shape::Plane(plane), light, material);
        scene.settings.max_depth = 2;
        let color = trace(&scene, &ray, 0, &mut RenderStats::default());
        let bound = image_bound(&scene);
        for channel in 0..3 {
            prop_assert!(color[channel].is_finite() && color[channel] >= 0.0, "{color:?}");
            prop_assert!(color[channel] <= bound[channel] * (1.0 + 1e-9), "{color:?} above {bound:?}");
        }
    }

    #[test]
    fn a_ray_in_the_plane_of_a_triangle_is_shaded_finitely(
        corners in prop::array::uniform9(-1.0f32..1.0),
        a in 0.0..1.0f64,
        b in 0.0..1.0f64,
        mix in -1.0..1.0f64,
        back in 0.0..3.0f64,
        light in light_at(point_in(6.0)),
        material in random_material(false, ordinary_ns()),
    ) {
        // The ray starts in the triangle's plane and runs in it: edge-on, the triangle has no
        // area to hit, so it is missed or hit at a finite t; shading stays finite either way.
        let p = |i: usize| Vec3::new(f64::from(corners[3 * i]), f64::from(corners[3 * i + 1]), f64::from(corners[3 * i + 2]));
        let (p0, p1, p2) = (p(0), p(1), p(2));
        prop_assume!((p1 - p0).cross(p2 - p0).length() > 1e-3);
        let Some(direction) = ((p1 - p0) + mix * (p2 - p0)).try_normalize() else {
            return Err(TestCaseError::reject("no direction"));
        };
        let origin = p0 + a * (p1 - p0) + b * (p2 - p0) - back * direction;
        let ray = Ray::new(origin, direction);
        if let Some(hit) = intersect_triangle(&ShearedRay::new(&ray), p0, p1, p2, Interval::POSITIVE) {
            prop_assert!(hit.t.is_finite() && hit.barycentric.iter().all(|w| w.is_finite()));
        }
        let mut data = MeshData::default();
        data.positions.extend([0, 1, 2].map(|i| [corners[3 * i], corners[3 * i + 1], corners[3 * i + 2]]));
        data.position_indices.push([0, 1, 2]);
        for shading in [MeshShading::Flat, MeshShading::Gouraud, MeshShading::Phong] {
            let shape = mesh_shape(&data, &Transform::default(), shading, 0);
            let scene = single_object_scene(shape, light.clone(), material.clone());
            check_traced(&scene, &ray)?;
        }
    }
}

#[test]
fn a_ray_tangent_to_a_sphere_sees_the_tangent_point_lit_from_above() {
    // Unit sphere at the origin; the ray y = 1 along +x from x = −5 touches it at (0, 1, 0):
    // oc = (−5, 1, 0), b = oc·d = −5, |oc − b·d|² = 1 = r², so the discriminant is exactly 0
    // and t = 5. There N = (0, 1, 0) and V = (−1, 0, 0): N_g·V = 0, no flip. The light
    // shines straight down: L = N, N·L = 1.
    //   Phong:       R = N, V·R = 0, so spec = 0:         I = ka·Ia + Il·kd = 0.1 + 0.8·0.5 = 0.5
    //   Blinn-Phong: H = (L + V)/|L + V| = (−1, 1, 0)/√2, N·H = 1/√2, spec = (1/√2)² = 0.5:
    //                I = 0.5 + Il·ks·0.5 = 0.5 + 0.8·1·0.5 = 0.9
    let sphere = Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    let ray = Ray::new(Vec3::new(-5.0, 1.0, 0.0), Vec3::X);
    assert_eq!(sphere.intersect(&ray, Interval::POSITIVE), Some(5.0));
    let mut scene = single_object_scene(
        Shape::Sphere(sphere),
        directional(-Vec3::Y, 0.8),
        plastic(0.2, 0.5, 1.0, 2.0, 0.0),
    );
    scene.ambient = Color::splat(0.5);
    let hit = scene.closest_hit(&ray, Interval::POSITIVE).unwrap();
    assert!(!surface_point(&scene, &ray, &hit).flipped);
    let phong = trace(&scene, &ray, 0, &mut RenderStats::default());
    assert!(
        (phong - Color::splat(0.5)).abs().max_element() < 1e-12,
        "{phong:?}"
    );
    scene.settings.model = SpecularModel::BlinnPhong;
    let blinn = trace(&scene, &ray, 0, &mut RenderStats::default());
    assert!(
        (blinn - Color::splat(0.9)).abs().max_element() < 1e-12,
        "{blinn:?}"
    );
}

#[test]
fn a_camera_in_the_plane_of_a_plane_or_a_flat_mesh_sees_only_the_background() {
    // The eye is in y = 0 and every primary ray of an even-height image has d.y ≠ 0 (sy ≠ 0
    // for every row): a ray meets the plane only at its own origin, t = 0, which is not
    // visible (SPEC §2: only t > 0). The flat quad in the same plane, x, z ∈ [−1, 1], is
    // met there too, outside its area. Every pixel is the background.
    let background = Color::new(0.25, 0.5, 0.75);
    let mut quad = MeshData::default();
    quad.positions.extend([
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ]);
    quad.position_indices.extend([[0, 1, 2], [0, 2, 3]]);
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::ZERO,
        Vec3::Y,
        perspective(60.0),
    )
    .unwrap();
    for shape in [
        ground(),
        mesh_shape(&quad, &Transform::default(), MeshShading::Phong, 0),
    ] {
        let scene = one_material_scene(
            RenderSettings {
                background,
                ..small(8, 8)
            },
            camera.clone(),
            Color::splat(0.3),
            vec![point_light(Vec3::new(0.0, 3.0, 0.0), 1.0)],
            plastic(0.5, 0.5, 0.5, 10.0, 0.1),
            vec![shape],
        );
        assert_every_pixel(&render_scene(&scene), background, 1e-7);
    }
}

// ---------------------------------------------------------------------------------------
// ns = 0 and huge ns
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn with_ns_zero_the_specular_factor_is_one_exactly_where_the_gates_pass(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
    ) {
        // x^0 = 1 for every x > 0, but a failed gate still gives 0 (never 0^0 = 1).
        let phong_gates = n.dot(l) > 0.0 && v.dot(reflect(l, n)) > 0.0;
        prop_assert_eq!(phong_specular(n, l, v, 0.0), if phong_gates { 1.0 } else { 0.0 });
        let blinn_gates = n.dot(l) > 0.0 && halfway(l, v).is_some_and(|h| n.dot(h) > 0.0);
        prop_assert_eq!(blinn_phong_specular(n, l, v, 0.0), if blinn_gates { 1.0 } else { 0.0 });
    }

    #[test]
    fn every_exponent_the_validator_allows_keeps_both_specular_factors_in_the_unit_interval(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
        ns in any_ns(),
    ) {
        for spec in [phong_specular(n, l, v, ns), blinn_phong_specular(n, l, v, ns)] {
            prop_assert!((0.0..=1.0).contains(&spec), "{spec}");
        }
        // At the peak V = R (and so H = N) rounding can leave V·R a few ulps above 1; a
        // huge ns must not amplify that past 1.
        if n.dot(l) > 1e-3 {
            let peak = reflect(l, n);
            for spec in [phong_specular(n, l, peak, ns), blinn_phong_specular(n, l, peak, ns)] {
                prop_assert!((0.0..=1.0).contains(&spec), "peak {spec} at ns = {ns}");
            }
            let spec = phong_specular(n, l, peak, 1e6);
            // (1 − δ)^1e6 with δ a few ulps (1e-15): 1 − 1e-9 or more.
            prop_assert!(spec >= 1.0 - 1e-8, "peak {spec} at ns = 1e6");
        }
    }

    #[test]
    fn random_scenes_with_extreme_exponents_stay_finite_and_bounded(
        plan in scene_plan(true, extreme_ns),
        ns in prop::sample::select(vec![0.0, 1e6, 1e16, 1e300, f64::MAX]),
    ) {
        let mut plan = plan;
        for material in &mut plan.materials {
            material.ns = ns;
        }
        let scene = plan.build(1.0);
        check_pixels(&scene, &render_scene(&scene))?;
    }
}

/// A plane under a directional light from straight above, seen from above.
fn lit_from_above(ns: f64, light_direction: Vec3, model: SpecularModel) -> Scene {
    one_material_scene(
        RenderSettings {
            model,
            ..small(8, 8)
        },
        Camera::look_at(
            Vec3::new(0.0, 3.0, 3.0),
            Vec3::ZERO,
            Vec3::Y,
            perspective(40.0),
        )
        .unwrap(),
        Color::splat(0.5),
        vec![directional(light_direction, 0.5)],
        plastic(0.2, 0.4, 0.6, ns, 0.0),
        vec![ground()],
    )
}

#[test]
fn with_ns_zero_a_light_above_a_plane_adds_kd_plus_ks_everywhere() {
    // L = N = (0, 1, 0), so R = N and V·R = V·N > 0 for a viewer above; H lies above too,
    // N·H > 0. The gates pass at every point and (·)^0 = 1:
    // I = ka·Ia + Il·(kd·1 + ks·1) = 0.2·0.5 + 0.5·(0.4 + 0.6) = 0.6.
    for model in [SpecularModel::Phong, SpecularModel::BlinnPhong] {
        let image = render_scene(&lit_from_above(0.0, -Vec3::Y, model));
        assert_every_pixel(&image, Color::splat(0.6), 1e-6);
    }
}

#[test]
fn with_ns_zero_a_light_below_a_plane_still_adds_nothing() {
    // L = −N: N·L = −1 fails the first gate; the specular factor is 0, not 0^0 = 1:
    // I = ka·Ia = 0.1.
    for model in [SpecularModel::Phong, SpecularModel::BlinnPhong] {
        let image = render_scene(&lit_from_above(0.0, Vec3::Y, model));
        assert_every_pixel(&image, Color::splat(0.1), 1e-6);
    }
}

#[test]
fn with_the_largest_exponents_a_head_on_highlight_is_exactly_one() {
    // Camera, light and normal all along y: the centre ray of a 1×1 image is (0, −1, 0)
    // exactly, V = L = N = R = H = (0, 1, 0), V·R = N·H = 1 exactly, and 1^ns = 1 for
    // ns = 1e6 and ns = f64::MAX alike: I = ka·Ia + Il·(kd + ks) = 0.1 + 0.5·1 = 0.6.
    for ns in [1e6, 1e300, f64::MAX] {
        for model in [SpecularModel::Phong, SpecularModel::BlinnPhong] {
            let mut scene = lit_from_above(ns, -Vec3::Y, model);
            scene.settings.width = 1;
            scene.settings.height = 1;
            scene.camera = Camera::look_at(
                Vec3::new(0.0, 5.0, 0.0),
                Vec3::ZERO,
                Vec3::Z,
                perspective(30.0),
            )
            .unwrap();
            // 1e-7: the pixel is stored as an f32.
            assert_every_pixel(&render_scene(&scene), Color::splat(0.6), 1e-7);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Scenes at 1e-6 and 1e6 scale
// ---------------------------------------------------------------------------------------

fn assert_images_close(
    reference: &Framebuffer,
    scaled: &Framebuffer,
    tolerance: f64,
) -> Result<(), TestCaseError> {
    for (i, (a, b)) in reference
        .linear_pixels()
        .iter()
        .zip(scaled.linear_pixels())
        .enumerate()
    {
        for channel in 0..3 {
            prop_assert!(
                close(f64::from(b[channel]), f64::from(a[channel]), tolerance),
                "pixel {i}: {b:?} at scale, {a:?} at scale 1"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_scene_scaled_by_a_power_of_two_renders_bit_for_bit_the_same(
        plan in scene_plan(true, ordinary_ns),
        exponent in prop::sample::select(vec![-20, 20]),
    ) {
        // Multiplying by 2^±20 is exact, and so is every step of the renderer on the scaled
        // numbers (the ray offset is 1e-6 of the scene's size, so it scales too): the images
        // are identical. A fixed offset would show up here as acne or lost contact shadows.
        let reference = render_scene(&plan.build(1.0));
        let scene = plan.build(2f64.powi(exponent));
        let scaled = render_scene(&scene);
        check_pixels(&scene, &scaled)?;
        prop_assert_eq!(reference, scaled);
    }

    #[test]
    fn a_scene_at_a_millionth_or_a_million_times_its_size_renders_the_same_within_1e_minus_6(
        plan in scene_plan(true, ordinary_ns),
        scale in prop::sample::select(vec![1e-6, 1e6]),
    ) {
        // 1e±6 is not a power of two: every coordinate picks up a rounding error of one part
        // in 2^53, which shading carries through, amplified at most by ns ≤ 200. 1e-6 of the
        // value is far above that and far below one step of an 8-bit pixel. (Meshes, whose
        // corners are f32, are left to the power-of-two test and the example below.)
        let mut plan = plan;
        for (shape, _) in &mut plan.shapes {
            if let ShapePlan::Mesh { transform, .. } = shape {
                *shape = ShapePlan::Sphere { center: transform.translate, radius: transform.scale.x };
            }
        }
        let reference = render_scene(&plan.build(1.0));
        let scene = plan.build(scale);
        let scaled = render_scene(&scene);
        check_pixels(&scene, &scaled)?;
        assert_images_close(&reference, &scaled, 1e-6)?;
    }
}

/// The SPEC example in miniature: a plastic sphere resting on a mirror floor, a mesh beside
/// it, a point light with distance fall-off and a spot light.
fn example_plan() -> ScenePlan {
    ScenePlan {
        settings: RenderSettings {
            max_depth: 2,
            ..small(16, 12)
        },
        eye: Vec3::new(0.0, 1.5, 6.0),
        look_at: Vec3::new(0.0, 0.5, 0.0),
        projection: perspective(45.0),
        ambient: Color::splat(0.2),
        lights: vec![
            Light::Point(PointLight {
                position: Vec3::new(4.0, 6.0, 5.0),
                intensity: Color::ONE,
                attenuation: Attenuation {
                    constant: 1.0,
                    linear: 0.05,
                    quadratic: 0.01,
                },
                shadows: true,
            }),
            Light::Spot(SpotLight {
                position: Vec3::new(0.0, 5.0, 0.0),
                direction: -Vec3::Y,
                cutoff_degrees: 25.0,
                exponent: 10.0,
                intensity: Color::splat(0.5),
                attenuation: Attenuation::default(),
                shadows: true,
            }),
        ],
        materials: vec![
            plastic(0.7, 0.7, 0.5, 32.0, 0.0),
            Material {
                kr: Color::splat(0.8),
                ..plastic(0.05, 0.05, 0.8, 200.0, 0.0)
            },
        ],
        shapes: vec![
            (
                ShapePlan::Sphere {
                    center: Vec3::new(0.0, 0.5, 0.0),
                    radius: 0.5,
                },
                0,
            ),
            (
                ShapePlan::Plane {
                    point: Vec3::ZERO,
                    normal: Vec3::Y,
                },
                1,
            ),
            (
                ShapePlan::Mesh {
                    transform: Transform {
                        scale: Vec3::splat(0.4),
                        rotate_degrees: Vec3::new(0.0, 30.0, 0.0),
                        translate: Vec3::new(1.2, 0.4, 0.5),
                    },
                    shading: MeshShading::Phong,
                },
                0,
            ),
        ],
    }
}

#[test]
fn the_example_scene_at_two_to_the_twenty_and_its_inverse_is_the_same_image() {
    let plan = example_plan();
    let reference = render_scene(&plan.build(1.0));
    for exponent in [-20, 20] {
        assert_eq!(
            reference,
            render_scene(&plan.build(2f64.powi(exponent))),
            "scale 2^{exponent}"
        );
    }
}

#[test]
fn the_example_scene_at_1e_minus_6_and_1e6_matches_scale_one_within_1e_minus_4() {
    // The mesh corners are stored as f32: at 1e±6 each moves by up to one part in 2^24 of
    // the scene's size against scale 1, which tilts a face normal of this small mesh by
    // about 1e-6 rad and, through (V·R)^32, changes a highlight by a few parts in 1e5.
    let plan = example_plan();
    let reference = render_scene(&plan.build(1.0));
    for scale in [1e-6, 1e6] {
        let scene = plan.build(scale);
        let image = render_scene(&scene);
        check_pixels(&scene, &image).unwrap();
        assert_images_close(&reference, &image, 1e-4).unwrap();
    }
}

// ---------------------------------------------------------------------------------------
// The camera inside an object
// ---------------------------------------------------------------------------------------

#[test]
fn from_the_centre_of_a_sphere_with_the_light_at_the_eye_every_pixel_is_fully_lit() {
    // Eye and point light at the centre of a sphere of radius 2. Every ray meets the inner
    // wall at p with outward normal (p − c)/r along d, so N_g·V = −1 < 0 and the normals
    // flip: N = −d = V = L, R = N, V·R = 1. No fall-off, nothing between p and the light:
    // I = ka·Ia + Il·(kd·1 + ks·1) = 0.2·0.5 + 0.5·(0.6 + 0.3) = 0.55, in every direction.
    let center = Vec3::new(1.0, -2.0, 0.5);
    let scene = one_material_scene(
        small(12, 9),
        Camera::look_at(
            center,
            center + Vec3::new(0.3, 0.1, -1.0),
            Vec3::Y,
            perspective(100.0),
        )
        .unwrap(),
        Color::splat(0.5),
        vec![point_light(center, 0.5)],
        plastic(0.2, 0.6, 0.3, 10.0, 0.0),
        vec![Shape::Sphere(Sphere {
            center,
            radius: 2.0,
        })],
    );
    assert_every_pixel(&render_scene(&scene), Color::splat(0.55), 1e-6);
}

#[test]
fn from_inside_a_sphere_a_light_outside_it_is_shadowed_by_the_wall() {
    // The light is outside: from a point of the inner wall it is either behind the wall
    // (N·L ≤ 0 for the inward N) or beyond the far side, which blocks the segment. With
    // shadows every pixel is ka·Ia = 0.1; without them the wall is lit where N·L > 0.
    let mut scene = one_material_scene(
        small(12, 9),
        Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, perspective(120.0)).unwrap(),
        Color::splat(0.5),
        vec![point_light(Vec3::new(0.5, 0.3, 4.0), 1.0)],
        plastic(0.2, 0.6, 0.3, 10.0, 0.0),
        vec![Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        })],
    );
    assert_every_pixel(&render_scene(&scene), Color::splat(0.1), 1e-6);
    scene.settings.shadows = false;
    let unshadowed = render_scene(&scene);
    check_pixels(&scene, &unshadowed).unwrap();
    assert!(
        unshadowed.linear_pixels().iter().any(|p| p[0] > 0.1 + 1e-3),
        "without shadows the light reaches the far wall"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn from_inside_a_sphere_or_a_closed_mesh_every_pixel_sees_the_inner_wall_flipped(
        center in point_in(2.0),
        radius in 0.5..3.0f64,
        offset in unit_vector(),
        depth in 0.0..0.5f64,
        view in unit_vector().prop_filter("up must not be along the view", |v| v.y.abs() < 0.95),
        mesh in any::<bool>(),
        lights in prop::collection::vec(light_at(point_in(4.0)), 1..=3),
        material in random_material(false, extreme_ns()),
        settings in random_settings(false),
    ) {
        // The eye is at most half the radius from the centre (the icosphere's faces are at
        // least 0.79 of its radius from it), so every ray meets the wall from inside: the
        // geometric normal faces away from the viewer and is flipped (SPEC §1).
        let eye = center + depth * radius * offset;
        let shape = if mesh {
            let transform = Transform {
                scale: Vec3::splat(radius),
                translate: center,
                ..Transform::default()
            };
            mesh_shape(&icosphere(1), &transform, MeshShading::Phong, 0)
        } else {
            Shape::Sphere(Sphere { center, radius })
        };
        let scene = one_material_scene(
            settings,
            Camera::look_at(eye, eye + view, Vec3::Y, perspective(90.0)).unwrap(),
            Color::splat(0.2),
            lights,
            material,
            vec![shape],
        );
        let image = render_scene(&scene);
        check_pixels(&scene, &image)?;
        let (width, height) = (scene.settings.width, scene.settings.height);
        for y in 0..height {
            for x in 0..width {
                let ray = scene.camera.pixel_center_ray(x, y, width, height);
                let hit = scene.closest_hit(&ray, Interval::POSITIVE);
                prop_assert!(hit.is_some(), "pixel ({x}, {y}) escaped");
                let surface = surface_point(&scene, &ray, &hit.unwrap());
                prop_assert!(surface.flipped, "pixel ({x}, {y}) not flipped");
                prop_assert!(surface.geometric_normal.dot(center - surface.point) > 0.0);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Coincident surfaces
// ---------------------------------------------------------------------------------------

/// A shape and its exact twin (for a plane, possibly with the opposite normal).
fn coincident_pair() -> impl Strategy<Value = (ShapePlan, ShapePlan)> {
    prop_oneof![
        (point_in(1.5), 0.3..1.5f64).prop_map(|(center, radius)| {
            let sphere = ShapePlan::Sphere { center, radius };
            (sphere.clone(), sphere)
        }),
        (point_in(1.5), unit_vector(), any::<bool>()).prop_map(|(point, normal, opposite)| {
            let twin = ShapePlan::Plane {
                point,
                normal: if opposite { -normal } else { normal },
            };
            (ShapePlan::Plane { point, normal }, twin)
        }),
        (
            point_in(1.0),
            0.5..1.5f64,
            prop::array::uniform3(0.0..360.0f64)
        )
            .prop_map(|(translate, scale, rotate)| {
                let mesh = ShapePlan::Mesh {
                    transform: Transform {
                        scale: Vec3::splat(scale),
                        rotate_degrees: Vec3::from_array(rotate),
                        translate,
                    },
                    shading: MeshShading::Phong,
                };
                (mesh.clone(), mesh)
            }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn of_two_coincident_surfaces_every_pixel_shows_one_of_the_two_materials(
        plan in scene_plan(false, ordinary_ns),
        (first, second) in coincident_pair(),
        materials in prop::collection::vec(random_material(false, ordinary_ns()), 2),
    ) {
        // The pair gets materials 3 and 4; the rest of the scene is the same in all three
        // renders. Twins meet a ray at the same t, so whichever is kept the hit point, its
        // normals after the flip and its shadow rays are the same: each pixel is exactly the
        // pixel of the scene with only one of the two (which one is not specified).
        let mut plan = plan;
        plan.settings.samples = 1;
        plan.materials.resize(3, plastic(0.3, 0.3, 0.0, 1.0, 0.0));
        plan.materials.extend(materials);
        let mut with_first = plan.clone();
        with_first.shapes.push((first.clone(), 3));
        let mut with_second = plan.clone();
        with_second.shapes.push((second.clone(), 4));
        let mut with_both = plan.clone();
        with_both.shapes.extend([(first, 3), (second, 4)]);
        let scene = with_both.build(1.0);
        let both = render_scene(&scene);
        check_pixels(&scene, &both)?;
        prop_assert_eq!(&both, &render_scene(&scene), "not deterministic");
        let first = render_scene(&with_first.build(1.0));
        let second = render_scene(&with_second.build(1.0));
        for (i, pixel) in both.linear_pixels().iter().enumerate() {
            prop_assert!(
                *pixel == first.linear_pixels()[i] || *pixel == second.linear_pixels()[i],
                "pixel {i}: {pixel:?} is neither {:?} nor {:?}",
                first.linear_pixels()[i],
                second.linear_pixels()[i]
            );
        }
    }
}

/// Two objects in a tie, `shapes[i]` of `materials[i]`, under a directional light of
/// intensity 1 along `light_direction` and ambient 0.125, seen from `eye` looking at the
/// origin with fov_y = 40°.
fn tie_scene(
    settings: RenderSettings,
    eye: Vec3,
    light_direction: Vec3,
    materials: [(&str, Material); 2],
    shapes: [Shape; 2],
) -> Scene {
    Scene::new(
        settings,
        Camera::look_at(eye, Vec3::ZERO, Vec3::Y, perspective(40.0)).unwrap(),
        Color::splat(0.125),
        vec![directional(light_direction, 1.0)],
        materials
            .into_iter()
            .map(|(name, material)| NamedMaterial::new(name, material))
            .collect(),
        shapes
            .into_iter()
            .enumerate()
            .map(|(material, shape)| Object { shape, material })
            .collect(),
    )
}

#[test]
fn of_two_coincident_planes_facing_opposite_ways_the_first_in_the_file_is_seen() {
    // y = 0 twice, normals +y and −y, red and blue, lit from straight above (N·L = 1 after
    // the flip for either). Both meet every ray at the same t, and among planes the one
    // written first wins the tie (docs/scene-format.md): every pixel is red,
    // ka·Ia + Il·kd with ka = kd = (0.8, 0, 0) and Ia = 0.125: (0.1 + 0.8, 0, 0) = (0.9, 0, 0).
    let red = Material::diffuse(Color::new(0.8, 0.0, 0.0));
    let blue = Material::diffuse(Color::new(0.0, 0.0, 0.8));
    let planes = [Vec3::Y, -Vec3::Y].map(|normal| {
        Shape::Plane(Plane {
            point: Vec3::ZERO,
            normal,
        })
    });
    let scene = tie_scene(
        small(8, 8),
        Vec3::new(0.0, 3.0, 3.0),
        -Vec3::Y,
        [("red", red), ("blue", blue)],
        planes,
    );
    let image = render_scene(&scene);
    assert_eq!(image, render_scene(&scene));
    assert_every_pixel(&image, Color::new(0.9, 0.0, 0.0), 1e-6);
}

#[test]
fn of_two_identical_spheres_the_first_in_the_file_is_seen_at_every_pixel() {
    // The same unit sphere twice, blue first, red second, seen from z = 4 and lit from the
    // eye by a directional light (L = +z). Every hit is a tie, and the first object wins it
    // on every path (BVH or culled list): the sphere is blue everywhere. At the centre pixel
    // N = L = V = +z: ka·Ia + Il·kd·(N·L) = 0.125·0.8 + 0.8 = 0.9 in blue.
    let blue = Material::diffuse(Color::new(0.0, 0.0, 0.8));
    let red = Material::diffuse(Color::new(0.8, 0.0, 0.0));
    let sphere = || {
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        })
    };
    let scene = tie_scene(
        small(15, 15),
        Vec3::new(0.0, 0.0, 4.0),
        -Vec3::Z,
        [("blue", blue), ("red", red)],
        [sphere(), sphere()],
    );
    let image = render_scene(&scene);
    let mut seen = 0;
    for pixel in image.linear_pixels() {
        assert_eq!(pixel[0], 0.0, "red shows through: {pixel:?}");
        if pixel[2] > 0.0 {
            seen += 1;
        }
    }
    assert!(seen > 20, "the sphere covers only {seen} pixels");
    let centre = image.linear(7, 7);
    assert!((f64::from(centre[2]) - 0.9).abs() < 1e-6, "{centre:?}");
    // The BVH path (what scenes of many objects use) breaks the tie the same way.
    for y in 0..15 {
        for x in 0..15 {
            let ray = scene.camera.pixel_center_ray(x, y, 15, 15);
            if let Some(hit) = scene.closest_hit(&ray, Interval::POSITIVE) {
                assert_eq!(hit.object, 0, "pixel ({x}, {y})");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// The largest numbers the validator accepts
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn light_terms_stay_finite_for_coefficients_and_intensities_up_to_f64_max(
        n in unit_vector(),
        l in unit_vector(),
        v in unit_vector(),
        kd in magnitude(-300.0, 308.3),
        ks in magnitude(-300.0, 308.3),
        intensity in magnitude(-300.0, 308.3),
        ns in any_ns(),
        model in prop::sample::select(vec![SpecularModel::Phong, SpecularModel::BlinnPhong]),
    ) {
        let material = Material {
            ks: Color::splat(ks),
            ns,
            ..Material::diffuse(Color::splat(kd))
        };
        let incidence = phong::light::Incidence {
            to_light: l,
            distance: 1.0,
            attenuation: 1.0,
            cone: 1.0,
            intensity: Color::splat(intensity),
        };
        let frame = SurfaceFrame { n, v_specular: v };
        let terms = light_terms(&material, &frame, &incidence, 1.0, model);
        for term in [terms.diffuse, terms.specular] {
            prop_assert!(term.is_finite() && term.min_element() >= 0.0, "{terms:?}");
        }
        if model.specular(n, l, v, ns) == 0.0 {
            prop_assert_eq!(terms.specular, Color::ZERO);
        }
    }

    #[test]
    fn a_spot_cone_and_the_attenuation_stay_in_the_unit_interval(
        axis in unit_vector(),
        l in unit_vector(),
        exponent in prop_oneof![Just(0.0), magnitude(-3.0, 308.3)],
        cutoff_degrees in prop_oneof![magnitude(-300.0, 1.9), Just(90.0)],
        a in prop::array::uniform3(prop_oneof![Just(0.0), magnitude(-300.0, 308.3)]),
        d in prop_oneof![magnitude(-300.0, 308.3), Just(0.0)],
    ) {
        let spot = SpotLight {
            position: Vec3::ZERO,
            direction: axis,
            cutoff_degrees: cutoff_degrees.min(90.0),
            exponent,
            intensity: Color::ONE,
            attenuation: Attenuation::default(),
            shadows: true,
        };
        // On the axis itself −L·D = D·D, which rounding may leave a few ulps above 1.
        for to_light in [l, -axis] {
            let cone = spot.cone(to_light);
            prop_assert!((0.0..=1.0).contains(&cone), "cone {cone}");
        }
        let attenuation = Attenuation { constant: a[0], linear: a[1], quadratic: a[2] };
        let f = attenuation.factor(d);
        prop_assert!((0.0..=1.0).contains(&f), "f = {f}");
    }

    #[test]
    fn random_scenes_with_huge_coefficients_never_give_nan_or_infinity(
        plan in scene_plan(true, extreme_ns),
        exponent in 100.0..=308.3f64,
    ) {
        // Coefficients, intensities and the background scaled up to f64::MAX, as the scene
        // file accepts: products overflow f64, and pixels overflow f32, yet every pixel stays
        // finite (saturated) and never NaN.
        let big = 10f64.powf(exponent).min(f64::MAX);
        let scale = |c: Color| (c * big).min(Color::splat(f64::MAX));
        let mut plan = plan;
        plan.ambient = scale(plan.ambient);
        plan.settings.background = scale(plan.settings.background);
        for material in &mut plan.materials {
            material.ka = scale(material.ka);
            material.kd = scale(material.kd);
            material.ks = scale(material.ks);
            material.kr = scale(material.kr);
            material.ke = scale(material.ke);
        }
        for light in &mut plan.lights {
            match light {
                Light::Point(light) => light.intensity = scale(light.intensity),
                Light::Directional(light) => light.intensity = scale(light.intensity),
                Light::Spot(light) => light.intensity = scale(light.intensity),
            }
        }
        let scene = plan.build(1.0);
        check_pixels(&scene, &render_scene(&scene))?;
    }
}

#[test]
fn the_sum_of_the_terms_saturates_instead_of_overflowing() {
    let max = Color::splat(f64::MAX);
    let terms = Terms {
        emission: max,
        ambient: max,
        diffuse: max,
        specular: max,
        mirror: max,
    };
    assert_eq!(terms.total(), max);
}

#[test]
fn a_scene_file_of_the_largest_accepted_numbers_renders_finite_pixels() {
    // 1.7976931348623157e308 is f64::MAX: finite, non-negative, so every key accepts it.
    // Il·ks overflows, the Phong gate gives spec = 0 for most pixels (where ∞·0 would be
    // NaN), kr has a zero channel facing an overflowing reflection, and a Gouraud mesh
    // weights overflowing corners. Every pixel is finite, and the 8-bit image is white
    // wherever a lit surface is seen.
    let max = "1.7976931348623157e308";
    let text = format!(
        r#"
[render]
width = 12
height = 12
max_depth = 3
background = [{max}, 0.0, {max}]
{camera}[ambient]
intensity = {max}
[[lights]]
type = "point"
position = [4.0, 6.0, 5.0]
intensity = {max}
attenuation = [0.0, 0.0, 0.0]
[[lights]]
type = "spot"
position = [0.0, 5.0, 0.0]
direction = [0.0, -1.0, 0.0]
cutoff = 90.0
exponent = {max}
intensity = {max}
[materials.shiny]
kd = {max}
ks = {max}
ns = {max}
ke = {max}
[materials.mirror]
kd = 0.0
ka = 0.0
ks = {max}
ns = 1.0
kr = [0.0, {max}, 1.0]
{objects}"#,
        camera = demo_camera(),
        objects = sphere_on_floor("shiny", "mirror"),
    );
    let scene = parse_scene(&text, "largest.toml").expect("every number is finite and ≥ 0");
    let image = render_scene(&scene);
    check_pixels(&scene, &image).unwrap();
    // The sphere's ke alone is f64::MAX: its pixels saturate at the largest f32.
    let centre_ray = scene.camera.pixel_center_ray(6, 6, 12, 12);
    let hit = scene.closest_hit(&centre_ray, Interval::POSITIVE).unwrap();
    assert_eq!(hit.object, 0, "the centre pixel sees the sphere");
    assert_eq!(image.linear(6, 6), [f32::MAX; 3]);
    assert_eq!(image.encoded(6, 6), [255; 3]);

    // The same with a Gouraud mesh and an overflowing light.
    let mesh = mesh_shape(
        &icosphere(1),
        &Transform {
            scale: Vec3::splat(0.5),
            translate: Vec3::new(0.0, 0.5, 0.0),
            ..Transform::default()
        },
        MeshShading::Gouraud,
        0,
    );
    let mut with_mesh = scene.clone();
    with_mesh.objects[0].shape = mesh;
    let with_mesh = Scene::new(
        with_mesh.settings,
        with_mesh.camera,
        with_mesh.ambient,
        with_mesh.lights,
        with_mesh.materials,
        with_mesh.objects,
    );
    check_pixels(&with_mesh, &render_scene(&with_mesh)).unwrap();
}

#[test]
fn an_obj_file_with_zero_area_faces_loads_with_a_warning_that_counts_them() {
    // Face 1 is a real triangle; face 2 repeats a corner, face 3 has three collinear
    // corners (v1, v2, v4 on the x-axis), face 4 is a quad whose fan (v1, v3, v5),
    // (v1, v5, v6) has one collinear triangle (v1, v5, v6, on the x-axis too). Three
    // zero-area triangles in all; two triangles are kept.
    let directory = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 4 0 0\n\
               f 1 2 3\nf 1 1 2\nf 1 2 4\nf 1 3 5 6\n";
    std::fs::write(directory.path().join("flat.obj"), obj).unwrap();
    let scene_text = r#"
[render]
width = 4
height = 4
[camera]
position = [0.3, 0.3, 5.0]
look_at = [0.3, 0.3, 0.0]
[[lights]]
type = "directional"
direction = [0.0, 0.0, -1.0]
[[objects]]
type = "mesh"
file = "flat.obj"
"#;
    let path = directory.path().join("scene.toml");
    std::fs::write(&path, scene_text).unwrap();
    let scene = phong::io::scene_file::load_scene(&path).expect("a valid scene");
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        panic!("the object is a mesh");
    };
    assert_eq!(mesh.triangle_count(), 2);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("skipped 3 degenerate (zero-area) triangles")),
        "{:?}",
        scene.warnings
    );
    let image = render_scene(&scene);
    check_pixels(&scene, &image).unwrap();
}
