//! Criterion benchmarks of the whole render and of the PNG encoder, on the "spheres" scene of
//! the project's benchmark set (shared/bench/README.md): 3×3 spheres on a plane, 3 point
//! lights, hard shadows, 1920×1080 at one sample per pixel.
//!
//! `bench/compare.sh` times the `phong` process against POV-Ray; these benches split that
//! time into its parts: `render/*` is the ray casting alone (no parsing, no file), and
//! `png/encode_1080p` is what `write_png` adds on top of it for a 1080p image.
//!
//! Run with `cargo bench -p phong --bench render`; add `-- render/spheres_270p` for a quick
//! look. Sized for a 2-core machine: ten samples per bench.

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_main};
use phong::Scene;
use phong::io::parse_scene;
use phong::render::{RenderControl, render};

/// As many render threads as `bench/compare.sh` gives both renderers (`--threads 2`, `+WT2`),
/// so that these numbers and the whole-process ones describe the same work.
const THREADS: usize = 2;

/// The copy of `shared/bench/spheres.toml` kept beside this file, for checkouts without
/// the shared folder.
const BUILT_IN_SPHERES: &str = include_str!("spheres.toml");

/// The "spheres" scene: the shared benchmark file when the checkout has `../shared` beside
/// it, else the built-in copy (the same text when this file was written).
fn spheres_scene() -> Scene {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/bench/spheres.toml");
    match std::fs::read_to_string(&shared) {
        Ok(text) => parse_scene(&text, &shared.display().to_string()),
        Err(_) => parse_scene(BUILT_IN_SPHERES, "benches/spheres.toml"),
    }
    .expect("the spheres benchmark scene is valid")
}

/// The same scene at another image size; the camera keeps its field of view, so 480×270
/// (the same 16:9 aspect) shows the same picture with a sixteenth of the pixels.
fn resized(mut scene: Scene, width: u32, height: u32) -> Scene {
    scene.settings.width = width;
    scene.settings.height = height;
    scene
}

fn pixels(scene: &Scene) -> u64 {
    u64::from(scene.settings.width) * u64::from(scene.settings.height)
}

fn benches(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .expect("the render threads start");
    let full_hd = spheres_scene();
    let quarter = resized(full_hd.clone(), 480, 270);

    // The whole render, as `phong render` runs it between parsing and writing.
    // Flat sampling: one render per sample, ten in all. Criterion's default (linear) sampling
    // would run 1 + 2 + … + 10 = 55 renders of the 1080p image, over half a minute on 2 cores.
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(pixels(&full_hd)));
    group.bench_function("spheres_1080p", |b| {
        b.iter(|| pool.install(|| render(&full_hd, RenderControl::default())))
    });
    group.throughput(Throughput::Elements(pixels(&quarter)));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("spheres_270p", |b| {
        b.iter(|| pool.install(|| render(&quarter, RenderControl::default())))
    });
    group.finish();

    // PNG encoding of a real render (a uniform image would deflate unrealistically well),
    // into memory so that the disk is not measured. The buffer is reused: its growth is
    // not part of encoding.
    let (image, _stats) = pool
        .install(|| render(&full_hd, RenderControl::default()))
        .expect("nothing cancels the render");
    let mut png = Vec::with_capacity(image.encoded_bytes().len());
    let mut group = c.benchmark_group("png");
    group.sample_size(10);
    group.throughput(Throughput::Elements(pixels(&full_hd)));
    group.bench_function("encode_1080p", |b| {
        b.iter(|| {
            png.clear();
            image
                .write_png(&mut png)
                .expect("writing to memory succeeds");
        })
    });
    group.finish();
}

/// Criterion's entry point. The macro makes a `pub fn` without docs; inside this private
/// module it is not part of any public interface, so the crate's `missing_docs` stays quiet.
mod harness {
    criterion::criterion_group!(render_benches, super::benches);
}

criterion_main!(harness::render_benches);
