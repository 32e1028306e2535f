//! Culling with meshes changes no pixel: the tile renderer keeps, for a mesh, spheres around
//! patches of its triangles and drops the mesh from a tile whose rays miss them all. Tracing
//! every ray on its own through the whole scene must give the very same image, bit for bit.

use phong::camera::{Camera, Projection};
use phong::color::Color;
use phong::geometry::mesh::{Mesh, MeshShading, icosphere};
use phong::geometry::{Plane, Shape, Transform};
use phong::light::{Attenuation, Light, PointLight};
use phong::material::Material;
use phong::math::Vec3;
use phong::render::{RenderStats, trace};
use phong::scene::{NamedMaterial, Object, RenderSettings, Scene};
use proptest::prelude::*;

mod common;
use common::render_scene;
use common::strategies::point_in;

/// An icosphere of 320 triangles (so that culling cuts it into many small patches) moved to
/// `center`, stretched by `scale` per axis and turned by `rotate` degrees.
fn ellipsoid(center: Vec3, scale: Vec3, rotate: Vec3, shading: MeshShading) -> Object {
    let transform = Transform {
        scale,
        rotate_degrees: rotate,
        translate: center,
    };
    let (mesh, _) = Mesh::build(&icosphere(2), &transform, shading, |_| 0, false)
        .expect("an icosphere is a valid mesh");
    Object {
        shape: Shape::Mesh(Box::new(mesh)),
        material: 0,
    }
}

fn scene_of(objects: Vec<Object>, lights: Vec<Vec3>, width: u32, height: u32) -> Scene {
    let settings = RenderSettings {
        width,
        height,
        ..RenderSettings::default()
    };
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.5, 6.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective {
            fov_y_degrees: 50.0,
        },
    )
    .expect("a valid camera");
    let material = Material {
        ks: Color::splat(0.4),
        ns: 20.0,
        ..Material::diffuse(Color::new(0.7, 0.5, 0.3))
    };
    let lights = lights
        .into_iter()
        .map(|position| {
            Light::Point(PointLight {
                position,
                intensity: Color::splat(0.6),
                attenuation: Attenuation::default(),
                shadows: true,
            })
        })
        .collect();
    Scene::new(
        settings,
        camera,
        Color::splat(0.1),
        lights,
        vec![NamedMaterial::new("m", material)],
        objects,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn culling_meshes_changes_no_pixel(
        meshes in prop::collection::vec(
            (point_in(2.0), (0.2..1.2f64, 0.2..1.2f64, 0.2..1.2f64), point_in(180.0), 0..3u8),
            1..4,
        ),
        lights in prop::collection::vec(point_in(5.0), 1..3),
        width in 8..=40u32,
        height in 8..=30u32,
    ) {
        let mut objects: Vec<Object> = meshes
            .into_iter()
            .map(|(center, (sx, sy, sz), rotate, shading)| {
                let shading = [MeshShading::Flat, MeshShading::Phong, MeshShading::Gouraud]
                    [usize::from(shading)];
                ellipsoid(center, Vec3::new(sx, sy, sz), rotate, shading)
            })
            .collect();
        objects.push(Object {
            shape: Shape::Plane(Plane { point: Vec3::new(0.0, -2.0, 0.0), normal: Vec3::Y }),
            material: 0,
        });
        let scene = scene_of(objects, lights, width, height);
        let image = render_scene(&scene);
        let mut stats = RenderStats::default();
        for y in 0..height {
            for x in 0..width {
                let ray = scene.camera.pixel_center_ray(x, y, width, height);
                let expected = trace(&scene, &ray, 0, &mut stats);
                let expected = phong::image::linear_f32(expected);
                prop_assert_eq!(image.linear(x, y), expected, "pixel ({}, {})", x, y);
            }
        }
    }
}
