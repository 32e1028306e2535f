//! The PLY reader (ASCII and both binary byte orders): a mesh whose indices are in range,
//! or an error.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use phong::io::parse_ply;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = parse_ply(data, Path::new("/nonexistent-fuzz/m.ply")) {
        assert!(mesh.triangle_count() > 0);
        for corners in &mesh.position_indices {
            assert!(corners.iter().all(|&i| (i as usize) < mesh.positions.len()));
        }
        assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
    }
});
