//! The tile renderer traces and shades its rays in packets (`phong::packet`), several lanes
//! at once; `render::trace` follows one ray from the camera to its value. The two must agree
//! to the last bit of every `f64` channel, and cast the same rays, on any valid scene: every
//! kind of light, both specular models and viewers, `illum` 0, 1 and 2, mirrors, shadows on
//! and off, both projections, several samples a pixel, meshes among the spheres and planes.

use phong::Light;
use phong::color::Color;
use phong::geometry::mesh::{Mesh, MeshShading, icosphere};
use phong::geometry::{Plane, Shape, Sphere, Transform};
use phong::io::scene_file::parse_scene;
use phong::material::{Illumination, Material};
use phong::math::Vec3;
use phong::render::{RenderStats, Tile, TileScratch, render_tile, sample_offset, trace};
use phong::scene::{NamedMaterial, Object, Scene};
use proptest::prelude::*;

mod common;

use common::scene_text;
use common::strategies::{self, color, point_in, unit_vector};

fn illumination() -> impl Strategy<Value = Illumination> {
    prop_oneof![
        1 => Just(Illumination::ColorOnly),
        1 => Just(Illumination::NoSpecular),
        4 => Just(Illumination::Full),
    ]
}

/// A material of any `illum`, `ns` up to 1000, mirrors among them, some with `ks = 0`.
fn material() -> impl Strategy<Value = (Material, bool)> {
    (
        strategies::random_material(true, 0.0..1000.0f64),
        illumination(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(mut material, illumination, dull, follows)| {
            material.illumination = illumination;
            if dull {
                material.ks = Color::ZERO;
            }
            (material, follows)
        })
}

/// A sphere, a plane or (rarely) a mesh: an icosphere of 80 triangles in any of the three
/// shading modes, whose hits and shadows take the one-ray path inside the packets.
fn shape() -> impl Strategy<Value = Shape> {
    let shading = prop_oneof![
        Just(MeshShading::Flat),
        Just(MeshShading::Phong),
        Just(MeshShading::Gouraud),
    ];
    prop_oneof![
        6 => (point_in(3.0), 0.05..1.5f64)
            .prop_map(|(center, radius)| Shape::Sphere(Sphere { center, radius })),
        2 => (point_in(3.0), unit_vector())
            .prop_map(|(point, normal)| Shape::Plane(Plane { point, normal })),
        1 => (point_in(3.0), 0.2..1.5f64, shading).prop_map(|(center, size, shading)| {
            let transform = Transform {
                scale: Vec3::splat(size),
                rotate_degrees: Vec3::new(10.0, 20.0, 30.0),
                translate: center,
            };
            let (mesh, _) = Mesh::build(&icosphere(1), &transform, shading, |_| 0, false)
                .expect("an icosphere is a valid mesh");
            Shape::Mesh(Box::new(mesh))
        }),
    ]
}

/// The unusual cases a random scene may have, each now and then.
#[derive(Clone, Debug)]
struct Extras {
    /// A light exactly on the first object, if it is a sphere or a plane.
    light_on_surface: bool,
    /// A sphere of this radius around everything, camera and lights included.
    room: Option<(f64, prop::sample::Index)>,
    /// Seventy small spheres: more objects than culling keeps lists for.
    crowd: bool,
    /// Every light's intensity and the ambient intensity at the largest finite `f64`, or
    /// every light's times `1e300`: terms and sums that saturate there.
    huge: Option<bool>,
}

fn extras() -> impl Strategy<Value = Extras> {
    (
        any::<bool>(),
        prop::option::of((10.0..30.0f64, any::<prop::sample::Index>())),
        prop::bool::weighted(0.1),
        prop::option::weighted(0.15, any::<bool>()),
    )
        .prop_map(|(light_on_surface, room, crowd, huge)| Extras {
            light_on_surface,
            room,
            crowd,
            huge,
        })
}

/// A scene of up to 14 spheres, planes and meshes and up to 4 lights of any kind, with up to
/// 4 materials, and now and then one of the [`Extras`].
fn scene() -> impl Strategy<Value = Scene> {
    (
        strategies::random_settings(1..=19, 1..=17, 1..=3, true),
        strategies::camera_towards_origin(),
        color(0.5),
        prop::collection::vec(strategies::light_at(point_in(6.0), 0.0..20.0f64), 0..=4),
        prop::collection::vec(material(), 1..=4),
        prop::collection::vec((shape(), any::<prop::sample::Index>()), 1..=14),
        extras(),
    )
        .prop_map(
            |(settings, camera, mut ambient, mut lights, materials, mut shapes, extras)| {
                if let Some(largest) = extras.huge {
                    let brighter = |intensity: &mut Color| {
                        *intensity = if largest {
                            Color::splat(f64::MAX)
                        } else {
                            *intensity * 1e300
                        };
                    };
                    for light in &mut lights {
                        match light {
                            Light::Point(point) => brighter(&mut point.intensity),
                            Light::Directional(sun) => brighter(&mut sun.intensity),
                            Light::Spot(spot) => brighter(&mut spot.intensity),
                        }
                    }
                    if largest {
                        ambient = Color::splat(f64::MAX);
                    }
                }
                // A light exactly on a sphere or a plane: `L` undefined at it, and the rule for
                // lights in the tangent plane (for a plane, at every point of it).
                let on_surface = match shapes.first() {
                    Some((Shape::Sphere(sphere), _)) => {
                        Some(sphere.center + Vec3::new(sphere.radius, 0.0, 0.0))
                    }
                    Some((Shape::Plane(plane), _)) => Some(plane.point),
                    _ => None,
                };
                if let (true, Some(position)) = (extras.light_on_surface, on_surface) {
                    lights.push(Light::Point(phong::light::PointLight {
                        position,
                        intensity: Color::ONE,
                        attenuation: Default::default(),
                        shadows: true,
                    }));
                }
                if extras.crowd {
                    let material = shapes[0].1;
                    for i in 0..70 {
                        let (x, z) = (f64::from(i % 10) - 4.5, f64::from(i / 10) - 3.0);
                        let sphere = Sphere {
                            center: Vec3::new(0.6 * x, -1.0, 0.6 * z),
                            radius: 0.2,
                        };
                        shapes.push((Shape::Sphere(sphere), material));
                    }
                }
                // Seen from inside, where the far root of the quadratic is the hit.
                if let Some((radius, material)) = extras.room {
                    let sphere = Sphere {
                        center: Vec3::new(0.5, -0.25, 1.0),
                        radius,
                    };
                    shapes.push((Shape::Sphere(sphere), material));
                }
                let objects = strategies::objects_of(shapes, materials.len());
                let materials = materials
                    .into_iter()
                    .enumerate()
                    .map(|(i, (material, follows))| NamedMaterial {
                        ka_follows_kd: follows,
                        ..NamedMaterial::new(format!("m{i}"), material)
                    })
                    .collect();
                Scene::new(settings, camera, ambient, lights, materials, objects)
            },
        )
}

/// What `render::trace` gives pixel `(x, y)`, ray by ray, and the rays it cast.
fn traced_pixel(scene: &Scene, x: u32, y: u32, stats: &mut RenderStats) -> Color {
    let settings = &scene.settings;
    let mut ray_value = |(dx, dy): (f64, f64)| {
        let ray = scene.camera.ray_through(
            f64::from(x) + dx,
            f64::from(y) + dy,
            settings.width,
            settings.height,
        );
        stats.primary_rays += 1;
        trace(scene, &ray, 0, stats)
    };
    let samples = settings.samples.max(1);
    if samples == 1 {
        return ray_value((0.5, 0.5));
    }
    let mut sum = Color::ZERO;
    for i in 0..samples {
        sum += ray_value(sample_offset(i));
    }
    sum / f64::from(samples)
}

fn same_bits(a: Color, b: Color) -> bool {
    a.to_array()
        .iter()
        .zip(b.to_array())
        .all(|(a, b)| a.to_bits() == b.to_bits())
}

/// The first pixel where the packets and `render::trace` disagree, or a difference in the
/// rays they cast; `None` when they agree.
fn mismatch(scene: &Scene) -> Option<String> {
    let settings = &scene.settings;
    let mut scratch = TileScratch::default();
    let mut packet_stats = RenderStats::default();
    let mut traced_stats = RenderStats::default();
    // Tiles of 8 × 8 as the renderer makes them, and one odd tile that is not square.
    let mut tiles = Vec::new();
    for y0 in (0..settings.height).step_by(8) {
        for x0 in (0..settings.width).step_by(8) {
            tiles.push(Tile {
                x0,
                y0,
                width: 8.min(settings.width - x0),
                height: 8.min(settings.height - y0),
            });
        }
    }
    tiles.push(Tile {
        x0: 0,
        y0: 0,
        width: settings.width,
        height: 1,
    });
    for tile in &tiles {
        let mut failure = None;
        render_tile(
            scene,
            tile,
            &mut scratch,
            &mut packet_stats,
            |x, y, value| {
                let expected = traced_pixel(scene, x, y, &mut traced_stats);
                if failure.is_none() && !same_bits(value, expected) {
                    failure = Some(format!("pixel ({x}, {y}): {value:?} against {expected:?}"));
                }
            },
        );
        if failure.is_some() {
            return failure;
        }
    }
    (packet_stats != traced_stats)
        .then(|| format!("rays {packet_stats:?} against {traced_stats:?}"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn packets_give_every_pixel_of_one_ray_at_a_time(scene in scene()) {
        let failure = mismatch(&scene);
        prop_assert!(failure.is_none(), "{}", failure.unwrap_or_default());
    }
}

/// A mesh over a floor under two lights, shadowing itself and the floor: its tiles' primary
/// and shadow rays walk its BVH in bundles, and still give what one ray at a time gives.
#[test]
fn packets_agree_on_a_mesh_that_casts_shadows() {
    let text = [
        scene_text::render_table(64, 48),
        scene_text::camera([0.5, 1.5, 4.0], [0.0, 0.3, 0.0]),
        "[ambient]\nintensity = [0.1, 0.1, 0.1]\n".to_owned(),
        scene_text::point_light([-3.0, 5.0, 2.0]),
        scene_text::point_light([2.0, 4.0, -1.0]),
        "[materials.m]\nkd = [0.8, 0.6, 0.4]\nks = 0.5\nns = 20.0\n".to_owned(),
        "[materials.n]\nkd = [0.2, 0.7, 0.3]\nks = 0.9\nns = 5.0\n".to_owned(),
        scene_text::plane([0.0, -1.0, 0.0], [0.0, 1.0, 0.0], "m"),
    ]
    .concat();
    let floor = parse_scene(&text, "mesh-shadows.toml").expect("a valid scene");
    // Two materials in turn on the triangles make the four hits of a chunk of lanes differ in
    // material. One sample a pixel shades a tile from its ray packet's lanes as they are;
    // two samples a pixel go through the tile's list of hits, four at a time.
    let cases = [
        (MeshShading::Flat, false, 1),
        (MeshShading::Phong, false, 1),
        (MeshShading::Phong, true, 1),
        (MeshShading::Phong, false, 2),
        (MeshShading::Phong, true, 2),
    ];
    for (shading, two_materials, samples) in cases {
        let mut data = icosphere(2);
        if two_materials {
            let triangles = data.triangle_count();
            data.material_indices = (0..triangles).map(|t| (t % 2) as u32).collect();
            data.materials = vec![
                phong::mesh::MeshMaterial {
                    name: "from the file".to_owned(),
                    material: Material::mesh_default(),
                    diffuse_texture: None,
                    ka_from_file: true,
                };
                2
            ];
        }
        let (mesh, _) = Mesh::build(
            &data,
            &Transform::default(),
            shading,
            |m| m.unwrap_or(0),
            false,
        )
        .expect("an icosphere is a valid mesh");
        let mut objects = floor.objects.clone();
        objects.push(Object {
            shape: Shape::Mesh(Box::new(mesh)),
            material: 0,
        });
        let mut settings = floor.settings.clone();
        settings.samples = samples;
        let scene = Scene::new(
            settings,
            floor.camera.clone(),
            floor.ambient,
            floor.lights.clone(),
            floor.materials.clone(),
            objects,
        );
        assert_eq!(
            mismatch(&scene),
            None,
            "{shading:?}, two materials: {two_materials}, {samples} samples"
        );
    }
}
