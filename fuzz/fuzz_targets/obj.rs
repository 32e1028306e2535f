//! The OBJ reader. The input is OBJ text, then optionally a NUL byte and the text served as
//! every MTL file it names (`mtllib`); textures are served the same bytes, so they fail to
//! decode or decode whatever the fuzzer made.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use phong::io::parse_obj;

fuzz_target!(|data: &[u8]| {
    let (obj, side) = match data.iter().position(|&b| b == 0) {
        Some(nul) => (&data[..nul], &data[nul + 1..]),
        None => (data, &[][..]),
    };
    let text = String::from_utf8_lossy(obj);
    let side = side.to_vec();
    let read_file = move |_: &Path| -> std::io::Result<Vec<u8>> { Ok(side.clone()) };
    if let Ok(mesh) = parse_obj(&text, Path::new("/nonexistent-fuzz/m.obj"), &read_file) {
        check_mesh(&mesh);
    }
});

/// Every index a mesh holds points into its arrays (or is `NO_INDEX` where allowed).
fn check_mesh(mesh: &phong::mesh::MeshData) {
    use phong::mesh::NO_INDEX;
    let triangles = mesh.triangle_count();
    assert!(triangles > 0);
    for corners in &mesh.position_indices {
        assert!(corners.iter().all(|&i| (i as usize) < mesh.positions.len()));
    }
    let optional = |indices: &[[u32; 3]], len: usize| {
        assert!(indices.is_empty() || indices.len() == triangles);
        for corners in indices {
            assert!(corners.iter().all(|&i| i == NO_INDEX || (i as usize) < len));
        }
    };
    optional(&mesh.normal_indices, mesh.normals.len());
    optional(&mesh.texcoord_indices, mesh.texcoords.len());
    optional(&mesh.color_indices, mesh.colors.len());
    assert!(mesh.material_indices.is_empty() || mesh.material_indices.len() == triangles);
    for &m in &mesh.material_indices {
        assert!(m == NO_INDEX || (m as usize) < mesh.materials.len());
    }
}
