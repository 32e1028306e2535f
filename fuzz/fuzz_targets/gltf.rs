//! The glTF reader (JSON or GLB, embedded buffers and images only: no file is read): a mesh
//! whose indices are in range, or an error.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use phong::io::parse_gltf_embedded;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = parse_gltf_embedded(data, Path::new("/nonexistent-fuzz/m.gltf")) {
        assert!(mesh.triangle_count() > 0);
        for corners in &mesh.position_indices {
            assert!(corners.iter().all(|&i| (i as usize) < mesh.positions.len()));
        }
        assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
    }
});
