//! How render time grows with the triangle count: icospheres of 1,280 to 5.2 M triangles
//! at a fixed image (640×360 unless told otherwise; one point light, shadows on a ground
//! plane).
//!
//! `cargo run --release -p phong --example scaling [-- LEVELS [REPEAT [WIDTH HEIGHT]]]`
//! (defaults 9, 5, 640 and 360): the icospheres of levels 3 to `LEVELS` (or of `FIRST-LAST`,
//! such as `7-7` for one level under callgrind), each built and rendered `REPEAT`
//! times (the renders in rounds of one render of each level); the medians are printed, with
//! the fastest and slowest render, since a single run on a shared machine can be off by a
//! third.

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
    let argument = |n: usize, default: u32| {
        std::env::args()
            .nth(n)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let levels_argument = std::env::args().nth(1).unwrap_or_else(|| "9".into());
    let (first_level, last_level) = match levels_argument.split_once('-') {
        Some((first, last)) => (first.parse().ok(), last.parse().ok()),
        None => (Some(3), levels_argument.parse().ok()),
    };
    let (first_level, last_level): (u32, u32) = (
        first_level.expect("LEVELS: a number, or FIRST-LAST"),
        last_level.expect("LEVELS: a number, or FIRST-LAST"),
    );
    let repeat = argument(2, 5).max(1);
    let (width, height) = (argument(3, 640).max(1), argument(4, 360).max(1));
    println!(
        "| triangles | `Mesh::build` (s, median) | render {width}×{height} (s, median) | \
         render, fastest … slowest (s) | BVH bytes/triangle |"
    );
    println!("|---:|---:|---:|---:|---:|");
    let transform = Transform {
        translate: Vec3::new(0.0, 1.0, 0.0),
        ..Transform::default()
    };
    // Every level is built first; then each round renders every level once, so that the
    // machine's changes of speed (often within seconds here) fall on all levels alike.
    let mut levels = Vec::new();
    for level in first_level..=last_level {
        let data = icosphere(level);
        let mut builds = Vec::new();
        let mut mesh = None;
        for _ in 0..repeat {
            let t0 = Instant::now();
            let (built, _) = Mesh::build(&data, &transform, MeshShading::Phong, |_| 0, true)
                .expect("an icosphere is a valid mesh");
            builds.push(t0.elapsed().as_secs_f64());
            mesh = Some(built);
        }
        let mesh = mesh.expect("at least one build");
        let bvh_bytes = mesh.memory_bytes().1;
        let scene = scene_with(mesh, width, height);
        levels.push((data.triangle_count(), median(&mut builds), bvh_bytes, scene));
    }
    let mut renders = vec![Vec::new(); levels.len()];
    for _ in 0..repeat {
        for ((_, _, _, scene), times) in levels.iter().zip(&mut renders) {
            let t0 = Instant::now();
            let (_image, _stats) = render(scene, RenderControl::default()).expect("not cancelled");
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    for ((triangles, build, bvh_bytes, _), times) in levels.iter().zip(&mut renders) {
        let seconds = median(times);
        let (fastest, slowest) = (times[0], times[times.len() - 1]);
        println!(
            "| {triangles} | {build:.4} | {seconds:.4} | {fastest:.4} … {slowest:.4} | {:.1} |",
            *bvh_bytes as f64 / *triangles as f64
        );
    }
}

/// The median of `times` (the mean of the middle two for an even count), leaving them
/// sorted.
fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    let middle = times.len() / 2;
    if times.len() % 2 == 1 {
        times[middle]
    } else {
        (times[middle - 1] + times[middle]) / 2.0
    }
}

fn scene_with(mesh: Mesh, width: u32, height: u32) -> Scene {
    let settings = RenderSettings {
        width,
        height,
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
