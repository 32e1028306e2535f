//! The mesh BVH on its own: build time, primary and shadow rays per second, bytes per
//! triangle, on an icosphere (level 8 = 1.3 M triangles, the stand-in for the 871k-triangle
//! dragon; level 6 = 82k, the bunny's size).
//!
//! `cargo run --release -p phong --example bvhbench -- [LEVEL] [--threads N] [--repeat K]`
//!
//! Primary rays: 1280×720 through the pixel centres of a camera that sees the whole sphere,
//! closest hit only. Shadow rays: from every hit (nudged off the surface along the outward
//! normal) towards a point light, occlusion only. Each is timed on a rayon pool; the best of
//! `K` repeats is printed.

use std::time::Instant;

use phong::accel::Bvh;
use phong::camera::{Camera, Projection};
use phong::geometry::Transform;
use phong::geometry::mesh::{Mesh, MeshShading, icosphere};
use phong::math::{Aabb, Interval, Ray, Vec3};
use rayon::prelude::*;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut level = 8;
    let mut threads = 2;
    let mut repeat = 3;
    while let Some(arg) = args.next() {
        let mut value = || -> usize { args.next().and_then(|v| v.parse().ok()).expect("a number") };
        match arg.as_str() {
            "--threads" => threads = value(),
            "--repeat" => repeat = value(),
            other => level = other.parse().expect("a level"),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| run(level, repeat));
}

fn best_of<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut result = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        result = Some(f());
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (best, result.expect("at least one run"))
}

fn run(level: u32, repeat: usize) {
    let data = icosphere(level);
    let triangles = data.triangle_count();
    let (mesh_seconds, mesh) = best_of(repeat, || {
        Mesh::build(&data, &Transform::default(), MeshShading::Flat, |_| 0, true)
            .expect("an icosphere is a valid mesh")
            .0
    });
    drop(data);
    let boxes: Vec<Aabb> = (0..mesh.triangle_count())
        .map(|t| {
            let [p0, p1, p2] = mesh.corners(t);
            Aabb::EMPTY.including(p0).including(p1).including(p2)
        })
        .collect();
    let (bvh_seconds, _) = best_of(repeat, || Bvh::build(&boxes));
    drop(boxes);

    let (width, height) = (1280, 720);
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.5, 3.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective {
            fov_y_degrees: 45.0,
        },
    )
    .expect("a valid camera");
    let primary: Vec<Ray> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| camera.pixel_center_ray(x, y, width, height))
        .collect();
    let (primary_seconds, hits) = best_of(repeat, || {
        primary
            .par_iter()
            .map(|ray| {
                mesh.intersect(ray, Interval::POSITIVE)
                    .map(|(t, hit)| (t, hit.t))
            })
            .collect::<Vec<_>>()
    });
    let light = Vec3::new(-3.0, 5.0, 4.0);
    let shadow: Vec<(Ray, f64)> = primary
        .iter()
        .zip(&hits)
        .filter_map(|(ray, hit)| {
            let (triangle, t) = (*hit)?;
            let point = ray.at(t);
            let mut normal = mesh.face_normal(triangle);
            if normal.dot(ray.direction) > 0.0 {
                normal = -normal;
            }
            let origin = point + 1e-6 * normal;
            let to_light = light - origin;
            let distance = to_light.length();
            Some((Ray::new(origin, to_light / distance), distance))
        })
        .collect();
    let (shadow_seconds, blocked) = best_of(repeat, || {
        shadow
            .par_iter()
            .filter(|(ray, t_max)| mesh.occludes(ray, Interval::new(0.0, *t_max)))
            .count()
    });
    let (arrays, bvh_bytes) = mesh.memory_bytes();
    println!(
        "icosphere({level}): {triangles} triangles, {} threads",
        rayon::current_num_threads()
    );
    println!("Mesh::build {mesh_seconds:.3} s, Bvh::build {bvh_seconds:.3} s");
    println!(
        "primary: {} rays, {} hits, {:.1} M rays/s",
        primary.len(),
        shadow.len(),
        primary.len() as f64 / primary_seconds / 1e6
    );
    println!(
        "shadow: {} rays, {blocked} blocked, {:.1} M rays/s",
        shadow.len(),
        shadow.len() as f64 / shadow_seconds / 1e6
    );
    println!(
        "memory: arrays {:.1} B/triangle, BVH {:.1} B/triangle",
        arrays as f64 / triangles as f64,
        bvh_bytes as f64 / triangles as f64
    );
}
