//! Rays per second, primary and shadow separately, on a scene file.
//!
//! `cargo run --release -p phong --example raybench -- SCENE.toml [--threads N] [--repeat K] [--export DIR]`
//!
//! Primary rays: one per pixel through its centre, closest hit only (no shading). Shadow
//! rays: from every primary hit towards every light (with the renderer's offset), occlusion
//! only. Each kind is traced twice: one ray at a time (`Scene::closest_hit`,
//! `Scene::occluded`), and in bundles of an 8 × 8 tile's rays, which walk a mesh's BVH
//! together as the renderer's do (`Mesh::intersect_lanes`, `Mesh::occludes_lanes`; other
//! shapes ray by ray). Each bundle's rays are copied into lanes (`RayArrays`), as the
//! renderer's packets hold them, inside the timed loop, as the Embree caster fills its
//! packets inside its own. All are traced on a rayon pool, each timed on its own; the best of `K`
//! repeats is printed, with the BVH's size.
//!
//! `--export DIR` also writes the scene's triangles and planes and both kinds of rays to
//! `DIR`, for the Embree caster in `bench/embree/` to trace the very same rays (see its
//! README for the format).

use std::time::Instant;

use arrayvec::ArrayVec;
use phong::accel::{BUNDLE, Entry, RayArrays};
use phong::geometry::Shape;
use phong::io::scene_file::load_scene;
use phong::math::{Interval, Ray};
use phong::render::{SurfacePoint, spawn_ray, surface_point};
use phong::scene::Scene;
use rayon::prelude::*;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: raybench SCENE.toml [--threads N] [--repeat K] [--export DIR]");
    let mut threads = 2;
    let mut repeat = 5;
    let mut export = None;
    while let Some(flag) = args.next() {
        if flag == "--export" {
            export = Some(std::path::PathBuf::from(args.next().expect("a folder")));
            continue;
        }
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
    pool.install(|| run(&path, repeat, export.as_deref()));
}

fn run(path: &str, repeat: usize, export: Option<&std::path::Path>) {
    let started = Instant::now();
    let scene = load_scene(path.as_ref()).expect("a valid scene");
    let load_seconds = started.elapsed().as_secs_f64();
    let (width, height) = (scene.settings.width, scene.settings.height);
    // Tile by tile, so that each run of `TILE` rays is one tile's.
    let primary: Vec<Ray> = (0..height.div_ceil(8))
        .flat_map(|ty| (0..width.div_ceil(8)).map(move |tx| (tx, ty)))
        .flat_map(|(tx, ty)| {
            let ys = 8 * ty..(8 * ty + 8).min(height);
            ys.flat_map(move |y| (8 * tx..(8 * tx + 8).min(width)).map(move |x| (x, y)))
        })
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

    let mut best_primary_bundles = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let met: usize = primary
            .par_chunks(TILE)
            .map(|rays| closest_in_bundles(&scene, rays))
            .sum();
        best_primary_bundles = best_primary_bundles.min(t0.elapsed().as_secs_f64());
        assert_eq!(
            met,
            hits.iter().flatten().count(),
            "bundles meet what single rays meet"
        );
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

    // The same shadow rays in bundles: a tile's towards one light.
    let mut bundles: Vec<Vec<(Ray, f64)>> = Vec::new();
    let mut from_tile = 0;
    for tile in primary.chunks(TILE).zip(hits.chunks(TILE)) {
        let tile_surfaces = tile.1.iter().filter(|hit| hit.is_some()).count();
        let points = &surfaces[from_tile..from_tile + tile_surfaces];
        from_tile += tile_surfaces;
        for light in &scene.lights {
            bundles.push(
                points
                    .iter()
                    .filter_map(|surface| {
                        let incidence = light.incidence(surface.point)?;
                        let ray = spawn_ray(scene, surface, incidence.to_light);
                        let t_max = light.position().map_or(f64::INFINITY, |p| {
                            (p - ray.origin).length() - scene.ray_offset()
                        });
                        Some((ray, t_max))
                    })
                    .collect(),
            );
        }
    }
    if let Some(folder) = export {
        write_rays(folder, scene, &primary, &bundles).expect("the export folder is writable");
    }
    let mut best_shadow_bundles = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let blocked_in_bundles: usize = bundles
            .par_iter()
            .map(|bundle| blocked_in_bundle(scene, bundle))
            .sum();
        best_shadow_bundles = best_shadow_bundles.min(t0.elapsed().as_secs_f64());
        assert_eq!(
            blocked_in_bundles, blocked,
            "bundles are blocked where single rays are"
        );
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
    println!(
        "primary, bundles of a tile's rays: {:.4} s, {:.1} M rays/s",
        best_primary_bundles,
        primary.len() as f64 / best_primary_bundles / 1e6
    );
    println!(
        "shadow, bundles of a tile's rays: {:.4} s, {:.1} M rays/s",
        best_shadow_bundles,
        shadow.len() as f64 / best_shadow_bundles / 1e6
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

/// The rays of one tile.
const TILE: usize = 64;

/// Writes what `bench/embree/caster` traces, all little-endian `f32` records:
/// `triangles.f32` (9 per triangle: its corners, world space), `planes.f32` (6 per plane:
/// a point and the normal), `primary.f32` (6 per ray: origin, direction; 64 per tile, tile
/// by tile, rows within a tile) and `shadow.f32` (7 per ray: origin, direction, `t_max`),
/// with `shadow_bundles.u32`, the number of rays of each bundle (a tile's towards one light).
fn write_rays(
    folder: &std::path::Path,
    scene: &Scene,
    primary: &[Ray],
    bundles: &[Vec<(Ray, f64)>],
) -> std::io::Result<()> {
    use std::io::Write;
    std::fs::create_dir_all(folder)?;
    // Each record field as its four little-endian bytes.
    let write = |name: &str, values: &mut dyn Iterator<Item = [u8; 4]>| -> std::io::Result<()> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(folder.join(name))?);
        for value in values {
            out.write_all(&value)?;
        }
        out.flush()
    };
    let bytes = |value: f32| value.to_le_bytes();
    let xyz = |v: phong::math::Vec3| [v.x as f32, v.y as f32, v.z as f32];
    let mut triangles = Vec::new();
    let mut planes = Vec::new();
    for object in &scene.objects {
        match &object.shape {
            Shape::Mesh(mesh) => {
                for t in 0..mesh.triangle_count() {
                    triangles.extend(mesh.corners(t).into_iter().flat_map(xyz));
                }
            }
            Shape::Plane(plane) => {
                planes.extend(xyz(plane.point).into_iter().chain(xyz(plane.normal)));
            }
            Shape::Sphere(_) => panic!("the Embree caster takes meshes and planes only"),
        }
    }
    write("triangles.f32", &mut triangles.into_iter().map(bytes))?;
    write("planes.f32", &mut planes.into_iter().map(bytes))?;
    write(
        "primary.f32",
        &mut primary
            .iter()
            .flat_map(|ray| xyz(ray.origin).into_iter().chain(xyz(ray.direction)))
            .map(bytes),
    )?;
    write(
        "shadow.f32",
        &mut bundles
            .iter()
            .flatten()
            .flat_map(|(ray, t_max)| {
                let end = [*t_max as f32];
                xyz(ray.origin)
                    .into_iter()
                    .chain(xyz(ray.direction))
                    .chain(end)
            })
            .map(bytes),
    )?;
    write(
        "shadow_bundles.u32",
        &mut bundles
            .iter()
            .map(|bundle| (bundle.len() as u32).to_le_bytes()),
    )
}

/// How many of `rays` (one tile's) meet something, meshes walked by the whole bundle.
fn closest_in_bundles(scene: &Scene, rays: &[Ray]) -> usize {
    // The rays in lanes, as the renderer's packets hold them.
    let lanes = RayArrays::of(rays);
    let mut intervals = [Interval::POSITIVE; BUNDLE];
    let intervals = &mut intervals[..rays.len().min(BUNDLE)];
    let mut hits = [None; BUNDLE];
    for object in &scene.objects {
        match &object.shape {
            Shape::Mesh(mesh)
                if mesh.intersect_lanes(
                    Entry::ROOT,
                    &lanes.lanes(),
                    rays.len(),
                    intervals,
                    &mut hits,
                ) =>
            {
                for (interval, hit) in intervals.iter_mut().zip(&hits) {
                    if let Some((_, hit)) = hit {
                        interval.max = hit.t;
                    }
                }
            }
            shape => {
                for (interval, ray) in intervals.iter_mut().zip(rays) {
                    if let Some(hit) = shape.intersect(ray, *interval) {
                        interval.max = hit.t;
                    }
                }
            }
        }
    }
    intervals
        .iter()
        .filter(|interval| interval.max.is_finite())
        .count()
}

/// How many of the shadow rays `bundle` (one tile's, towards one light) are blocked, meshes
/// tested by the whole bundle.
fn blocked_in_bundle(scene: &Scene, bundle: &[(Ray, f64)]) -> usize {
    let bundle = &bundle[..bundle.len().min(BUNDLE)];
    let rays: ArrayVec<Ray, BUNDLE> = bundle.iter().map(|(ray, _)| *ray).collect();
    // The rays in lanes, as the renderer's packets hold them.
    let lanes = RayArrays::of(&rays);
    let mut intervals = [Interval::new(0.0, 0.0); BUNDLE];
    for (interval, &(_, t_max)) in intervals.iter_mut().zip(bundle) {
        *interval = Interval::new(0.0, t_max);
    }
    let all = u64::MAX
        .checked_shr((BUNDLE - rays.len()) as u32)
        .unwrap_or(0);
    let mut blocked = 0u64;
    for object in &scene.objects {
        let met = match &object.shape {
            Shape::Mesh(mesh) => mesh.occludes_lanes(&lanes.lanes(), &intervals, all),
            _ => None,
        };
        blocked |= met.unwrap_or_else(|| {
            (0..rays.len())
                .filter(|&k| object.shape.occludes(&rays[k], intervals[k]))
                .fold(0, |bits, k| bits | 1 << k)
        });
    }
    blocked.count_ones() as usize
}
