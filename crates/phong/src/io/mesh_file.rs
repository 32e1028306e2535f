//! Mesh files by extension: `.obj` (with its `.mtl`), `.ply`, `.gltf` and `.glb`.

use std::path::Path;

use super::MeshError;
use crate::mesh::MeshData;

/// Reads the mesh file at `path`, choosing the loader by its extension.
///
/// # Errors
/// [`MeshError::UnknownFormat`] for other extensions, or the loader's error.
pub fn load_mesh(path: &Path) -> Result<MeshData, MeshError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match extension.as_str() {
        "obj" => super::obj::load_obj(path),
        "ply" => super::ply::load_ply(path),
        "gltf" | "glb" => super::gltf::load_gltf(path),
        _ => Err(MeshError::UnknownFormat {
            path: path.to_owned(),
            extension,
        }),
    }
}
