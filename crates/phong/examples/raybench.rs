//! Rays per second, primary and shadow separately, on a scene file.
//!
//! `cargo run --release -p phong --example raybench -- SCENE.toml [--threads N] [--repeat K]`
//!
//! Primary rays: one per pixel through its centre, closest hit only (no shading). Shadow
//! rays: from every primary hit towards every light (with the renderer's offset), occlusion
//! only. Both are traced on a rayon pool, each timed on its own; the best of `K` repeats is
//! printed, with the BVH's size.

use std::time::Instant;

use phong::geometry::Shape;
use phong::io::scene_file::load_scene;
use phong::math::{Interval, Ray};
use phong::render::{SurfacePoint, spawn_ray, surface_point};
use rayon::prelude::*;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: raybench SCENE.toml [--threads N] [--repeat K]");
    let mut threads = 2;
    let mut repeat = 5;
    while let Some(flag) = args.next() {
        let value: usize = args.next().and_then(|v| v.parse().ok()).expect("a number");
        match flag.as_str() {
            "--threads" => threads = value,
            "--repeat" => repeat = value,
            other => panic!("unknown flag {other}"),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| run(&path, repeat));
}

fn run(path: &str, repeat: usize) {
    let started = Instant::now();
    let scene = load_scene(path.as_ref()).expect("a valid scene");
    let load_seconds = started.elapsed().as_secs_f64();
    let (width, height) = (scene.settings.width, scene.settings.height);
    let primary: Vec<Ray> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| scene.camera.pixel_center_ray(x, y, width, height))
        .collect();

    let mut best_primary = f64::INFINITY;
    let mut hits = Vec::new();
    for _ in 0..repeat {
        let t0 = Instant::now();
        hits = primary
            .par_iter()
            .map(|ray| scene.closest_hit(ray, Interval::POSITIVE))
            .collect::<Vec<_>>();
        best_primary = best_primary.min(t0.elapsed().as_secs_f64());
    }

    // Shadow rays from each hit towards each positioned or directional light.
    let surfaces: Vec<SurfacePoint> = primary
        .iter()
        .zip(&hits)
        .filter_map(|(ray, hit)| hit.as_ref().map(|hit| surface_point(&scene, ray, hit)))
        .collect();
    let scene = &scene;
    let shadow: Vec<(Ray, f64)> = surfaces
        .iter()
        .flat_map(|surface| {
            scene.lights.iter().filter_map(move |light| {
                let incidence = light.incidence(surface.point)?;
                let ray = spawn_ray(scene, surface, incidence.to_light);
                let t_max = light.position().map_or(f64::INFINITY, |p| {
                    (p - ray.origin).length() - scene.ray_offset()
                });
                Some((ray, t_max))
            })
        })
        .collect();
    let mut best_shadow = f64::INFINITY;
    let mut blocked = 0;
    for _ in 0..repeat {
        let t0 = Instant::now();
        blocked = shadow
            .par_iter()
            .filter(|(ray, t_max)| scene.occluded(ray, *t_max))
            .count();
        best_shadow = best_shadow.min(t0.elapsed().as_secs_f64());
    }

    let (triangles, arrays, bvh) = scene
        .objects
        .iter()
        .filter_map(|object| match &object.shape {
            Shape::Mesh(mesh) => Some((mesh.triangle_count(), mesh.memory_bytes())),
            _ => None,
        })
        .fold((0, 0, 0), |(t, a, b), (count, (arrays, bvh))| {
            (t + count, a + arrays, b + bvh)
        });
    println!(
        "scene: {path}, {width}×{height}, {} threads",
        rayon::current_num_threads()
    );
    println!("load (parse + BVH build): {:.3} s", load_seconds);
    println!(
        "primary: {} rays, {} hits, {:.4} s, {:.1} M rays/s",
        primary.len(),
        surfaces.len(),
        best_primary,
        primary.len() as f64 / best_primary / 1e6
    );
    println!(
        "shadow: {} rays, {} blocked, {:.4} s, {:.1} M rays/s",
        shadow.len(),
        blocked,
        best_shadow,
        shadow.len() as f64 / best_shadow / 1e6
    );
    if triangles > 0 {
        println!(
            "meshes: {triangles} triangles, vertex+index arrays {:.1} MB, BVH {:.1} MB ({:.1} bytes/triangle)",
            arrays as f64 / 1e6,
            bvh as f64 / 1e6,
            bvh as f64 / triangles as f64
        );
    }
}
