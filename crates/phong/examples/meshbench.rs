//! The stages of loading a mesh file, timed one by one: reading and parsing the file, building
//! the mesh without and with vertex normals, and the BVH build on its own.
//!
//! `cargo run --release -p phong --example meshbench -- MESH [--threads N] [--repeat K]`
//!
//! (for the dragon: `/work/shared/data/meshes/stanford-dragon.obj`, 871k triangles). Each stage
//! runs `K` times (default 5) on a rayon pool of `N` threads (default 2); the median and the
//! spread (fastest, slowest) are printed, since a shared machine is noisy. "normals" is the
//! difference between the Phong and the flat mesh builds (the vertex normals and their
//! per-triangle data); "BVH" times `Bvh::build` over the triangles' boxes alone, in the file's
//! order (in the mesh's order, which is the BVH's, every partition would find its primitives
//! already in place).

use std::path::PathBuf;
use std::time::Instant;

use phong::accel::Bvh;
use phong::geometry::Transform;
use phong::geometry::mesh::{Mesh, MeshShading};
use phong::io::mesh_file::load_mesh;
use phong::math::{Aabb, Vec3};

fn main() {
    let mut args = std::env::args().skip(1);
    let mut path = None;
    let mut threads = 2;
    let mut repeat = 5;
    while let Some(arg) = args.next() {
        let mut value = || -> usize { args.next().and_then(|v| v.parse().ok()).expect("a number") };
        match arg.as_str() {
            "--threads" => threads = value(),
            "--repeat" => repeat = value(),
            other => path = Some(PathBuf::from(other)),
        }
    }
    let path = path.expect("usage: meshbench MESH [--threads N] [--repeat K]");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| run(&path, repeat.max(1)));
}

/// The median, fastest and slowest of `repeat` timed runs of `f`, and its last result.
fn timed<T>(repeat: usize, mut f: impl FnMut() -> T) -> (Spread, T) {
    let mut seconds = Vec::with_capacity(repeat);
    let mut result = None;
    for _ in 0..repeat {
        // The previous result is dropped before the next run, so that runs do not overlap
        // in memory.
        drop(result.take());
        let started = Instant::now();
        result = Some(f());
        seconds.push(started.elapsed().as_secs_f64());
    }
    seconds.sort_by(f64::total_cmp);
    let spread = Spread {
        median: seconds[seconds.len() / 2],
        fastest: seconds[0],
        slowest: seconds[seconds.len() - 1],
    };
    (spread, result.expect("at least one run"))
}

struct Spread {
    median: f64,
    fastest: f64,
    slowest: f64,
}

impl std::fmt::Display for Spread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:8.4} s  ({:.4} … {:.4})",
            self.median, self.fastest, self.slowest
        )
    }
}

fn run(path: &std::path::Path, repeat: usize) {
    let (load, data) = timed(repeat, || load_mesh(path).expect("a readable mesh"));
    let data = &data;
    let build = |shading| {
        move || {
            Mesh::build(data, &Transform::default(), shading, |_| 0, true)
                .expect("a valid mesh")
                .0
        }
    };
    let (flat, _) = timed(repeat, build(MeshShading::Flat));
    let (phong, mesh) = timed(repeat, build(MeshShading::Phong));
    // In the file's order: the mesh's own is the BVH's, whose partitions are already made.
    let corner = |i: u32| {
        let [x, y, z] = data.positions[i as usize].map(f64::from);
        Vec3::new(x, y, z)
    };
    let boxes: Vec<Aabb> = data
        .position_indices
        .iter()
        .map(|&[i0, i1, i2]| {
            Aabb::EMPTY
                .including(corner(i0))
                .including(corner(i1))
                .including(corner(i2))
        })
        .collect();
    let (bvh, _) = timed(repeat, || Bvh::build(&boxes));
    let triangles = mesh.triangle_count();
    let (arrays, bvh_bytes) = mesh.memory_bytes();
    println!(
        "{}: {triangles} triangles, {} threads, median of {repeat} (fastest … slowest)",
        path.display(),
        rayon::current_num_threads()
    );
    println!("load (read + parse)     {load}");
    println!("Mesh::build, flat       {flat}");
    println!("Mesh::build, phong      {phong}");
    println!(
        "  normals (phong − flat) {:8.4} s",
        phong.median - flat.median
    );
    println!("Bvh::build alone        {bvh}");
    println!(
        "memory: arrays {:.1} MB, BVH {:.1} MB ({:.1} B/triangle)",
        arrays as f64 / 1e6,
        bvh_bytes as f64 / 1e6,
        bvh_bytes as f64 / triangles as f64
    );
}
