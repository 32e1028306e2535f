//! OBJ loading: phong's parser against `tobj` 4 on the same bytes in memory.
//!
//! `cargo bench -p phong --bench obj` measures the parallel parser (the default `parallel`
//! feature); add `--no-default-features` for the sequential one. The Stanford bunny and
//! dragon are read from the shared data folder next to the repository
//! (`../shared/data/meshes/`) and skipped with a message when absent; a generated grid
//! always runs.

// criterion's macros define undocumented functions.
#![allow(missing_docs)]

use std::hint::black_box;
use std::io::Cursor;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

/// Where the shared meshes live: `../shared/data/meshes/` from the repository root.
const SHARED_MESHES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/meshes");

/// A `size × size` grid of quads with texture coordinates and normals, as `v/vt/vn` faces.
fn grid(size: usize) -> String {
    let mut text = String::with_capacity(size * size * 80);
    for j in 0..=size {
        for i in 0..=size {
            let (u, v) = (i as f64 / size as f64, j as f64 / size as f64);
            text += &format!("v {u:.6} {:.6} {v:.6}\nvt {u:.6} {v:.6}\nvn 0 1 0\n", u * v);
        }
    }
    let corner = |i: usize, j: usize| j * (size + 1) + i + 1;
    for j in 0..size {
        for i in 0..size {
            let [a, b, c, d] = [
                corner(i, j),
                corner(i + 1, j),
                corner(i + 1, j + 1),
                corner(i, j + 1),
            ];
            text += &format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c} {d}/{d}/{d}\n");
        }
    }
    text
}

fn no_files(_: &Path) -> std::io::Result<Vec<u8>> {
    Err(std::io::ErrorKind::NotFound.into())
}

fn phong_parse(bytes: &[u8]) -> usize {
    let text = std::str::from_utf8(bytes).expect("the test meshes are UTF-8");
    phong::io::parse_obj(text, Path::new("mesh.obj"), &no_files)
        .expect("the test meshes are valid")
        .triangle_count()
}

fn tobj_parse(bytes: &[u8]) -> usize {
    // Separate index arrays per attribute and fans, as phong's loader delivers them.
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .expect("the test meshes are valid");
    models
        .iter()
        .map(|model| model.mesh.indices.len() / 3)
        .sum()
}

fn compare(c: &mut Criterion, name: &str, bytes: &[u8], triangles: usize) {
    assert_eq!(phong_parse(bytes), triangles);
    assert_eq!(tobj_parse(bytes), triangles);
    let mut group = c.benchmark_group(format!("obj/{name}"));
    group.sample_size(10);
    group.throughput(criterion::Throughput::Bytes(bytes.len() as u64));
    group.bench_function("phong", |b| b.iter(|| phong_parse(black_box(bytes))));
    group.bench_function("tobj", |b| b.iter(|| tobj_parse(black_box(bytes))));
    group.finish();
}

fn obj_loading(c: &mut Criterion) {
    let generated = grid(300);
    compare(c, "grid-300", generated.as_bytes(), 2 * 300 * 300);
    for (name, triangles) in [("stanford-bunny", 69_451), ("stanford-dragon", 871_414)] {
        let path = Path::new(SHARED_MESHES).join(format!("{name}.obj"));
        match std::fs::read(&path) {
            Ok(bytes) => compare(c, name, &bytes, triangles),
            Err(error) => println!("skipping {name}: cannot read {} ({error})", path.display()),
        }
    }
}

criterion_group!(benches, obj_loading);
criterion_main!(benches);
