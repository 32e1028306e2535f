//! How render time grows with the triangle count: icospheres of 1,280 to 5.2 M triangles
//! at a fixed image (640×360, one point light, shadows on a ground plane).
//!
//! `cargo run --release -p phong --example scaling [-- MAX_LEVEL]` (default 9)

use std::time::Instant;

use phong::camera::{Camera, Projection};
use phong::geometry::mesh::{Mesh, MeshShading, icosphere};
use phong::geometry::{Plane, Shape, Transform};
use phong::light::{Attenuation, Light, PointLight};
use phong::material::Material;
use phong::math::Vec3;
use phong::render::{RenderControl, render};
use phong::scene::{NamedMaterial, Object, RenderSettings, Scene};
use phong::{Color, SpecularModel};

fn main() {
    let max_level: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(9);
    println!("| triangles | BVH build (s) | render 640×360 (s) | BVH bytes/triangle |");
    println!("|---:|---:|---:|---:|");
    for level in 3..=max_level {
        let data = icosphere(level);
        let triangles = data.triangle_count();
        let t0 = Instant::now();
        let transform = Transform {
            translate: Vec3::new(0.0, 1.0, 0.0),
            ..Transform::default()
        };
        let (mesh, _) = Mesh::build(&data, &transform, MeshShading::Phong, |_| 0, true)
            .expect("an icosphere is a valid mesh");
        let build = t0.elapsed().as_secs_f64();
        drop(data);
        let (_, bvh_bytes) = mesh.memory_bytes();
        let scene = scene_with(mesh);
        let t0 = Instant::now();
        let (_image, _stats) = render(&scene, RenderControl::default()).expect("not cancelled");
        let seconds = t0.elapsed().as_secs_f64();
        println!(
            "| {triangles} | {build:.3} | {seconds:.3} | {:.1} |",
            bvh_bytes as f64 / triangles as f64
        );
    }
}

fn scene_with(mesh: Mesh) -> Scene {
    let settings = RenderSettings {
        width: 640,
        height: 360,
        model: SpecularModel::Phong,
        ..RenderSettings::default()
    };
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.5, 4.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::Y,
        Projection::Perspective {
            fov_y_degrees: 40.0,
        },
    )
    .expect("a valid camera");
    let light = Light::Point(PointLight {
        position: Vec3::new(-3.0, 5.0, 4.0),
        intensity: Color::ONE,
        attenuation: Attenuation::default(),
        shadows: true,
    });
    let shiny = Material {
        ks: Color::splat(0.4),
        ns: 30.0,
        ..Material::diffuse(Color::new(0.6, 0.5, 0.4))
    };
    let materials = vec![
        NamedMaterial::new("shiny", shiny),
        NamedMaterial::new("floor", Material::diffuse(Color::splat(0.6))),
    ];
    let objects = vec![
        Object {
            shape: Shape::Mesh(Box::new(mesh)),
            material: 0,
        },
        Object {
            shape: Shape::Plane(Plane {
                point: Vec3::ZERO,
                normal: Vec3::Y,
            }),
            material: 1,
        },
    ];
    Scene::new(
        settings,
        camera,
        Color::splat(0.1),
        vec![light],
        materials,
        objects,
    )
}
