//! Mesh files by extension: `.obj` (with its `.mtl`), `.ply`, `.gltf` and `.glb`, read under
//! a [`FileAccess`] policy that covers the mesh file and every file it names.

use std::path::Path;

use super::MeshError;
use super::file_access::FileAccess;
use crate::mesh::MeshData;

/// Reads the mesh file at `path` from anywhere, choosing the loader by its extension.
///
/// # Errors
/// [`MeshError::UnknownFormat`] for other extensions, or the loader's error.
pub fn load_mesh(path: &Path) -> Result<MeshData, MeshError> {
    load_mesh_with(path, &FileAccess::Anywhere)
}

/// Reads the mesh file at `path` and the files it names (MTL libraries, textures, glTF
/// buffers and images), each only if `access` allows it.
///
/// # Errors
/// [`MeshError::UnknownFormat`] for other extensions, [`MeshError::Read`] for a file the
/// policy refuses or the system cannot read, or the loader's error.
pub fn load_mesh_with(path: &Path, access: &FileAccess) -> Result<MeshData, MeshError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let read = |file: &Path| {
        access.read(file).map_err(|source| MeshError::Read {
            path: file.to_owned(),
            source,
        })
    };
    match extension.as_str() {
        "obj" => super::obj::parse_obj_bytes(read(path)?, path, &|file: &Path| access.read(file)),
        "ply" => super::ply::parse_ply(&read(path)?, path),
        "gltf" | "glb" => {
            let bytes = read(path)?;
            check_gltf_references(&bytes, path, access)?;
            super::gltf::parse_gltf(&bytes, path)
        }
        _ => Err(MeshError::UnknownFormat {
            path: path.to_owned(),
            extension,
        }),
    }
}

/// The glTF loader reads the external buffers and images a file names by itself, so under a
/// confining policy each such URI is checked before it runs. Embedded `data:` URIs and the
/// GLB's own binary chunk read no file.
fn check_gltf_references(bytes: &[u8], path: &Path, access: &FileAccess) -> Result<(), MeshError> {
    if *access == FileAccess::Anywhere {
        return Ok(());
    }
    // A document that does not parse is left for the loader to report.
    let Ok(gltf) = super::gltf::read_document(bytes) else {
        return Ok(());
    };
    let folder = path.parent().unwrap_or(Path::new(""));
    let buffer_uris = gltf
        .document
        .buffers()
        .filter_map(|buffer| match buffer.source() {
            ::gltf::buffer::Source::Uri(uri) => Some(uri.to_owned()),
            ::gltf::buffer::Source::Bin => None,
        });
    let image_uris = gltf
        .document
        .images()
        .filter_map(|image| match image.source() {
            ::gltf::image::Source::Uri { uri, .. } => Some(uri.to_owned()),
            ::gltf::image::Source::View { .. } => None,
        });
    for uri in buffer_uris.chain(image_uris) {
        if uri.starts_with("data:") {
            continue;
        }
        let file = folder.join(&uri);
        access.check(&file).map_err(|error| MeshError::Read {
            path: file.clone(),
            source: error.into(),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

    #[test]
    fn the_loader_follows_the_extension() {
        let folder = tempfile::tempdir().unwrap();
        let obj = folder.path().join("t.OBJ");
        fs::write(&obj, TRIANGLE_OBJ).unwrap();
        assert_eq!(load_mesh(&obj).unwrap().triangle_count(), 1);
        let error = load_mesh(&folder.path().join("t.stl")).unwrap_err();
        assert!(matches!(error, MeshError::UnknownFormat { .. }), "{error}");
    }

    #[test]
    fn a_confined_obj_may_not_reach_an_mtl_outside_the_root() {
        let top = tempfile::tempdir().unwrap();
        let root = top.path().join("root");
        fs::create_dir(&root).unwrap();
        fs::write(top.path().join("secret.mtl"), "newmtl stolen\nKd 1 0 0\n").unwrap();
        let obj = root.join("t.obj");
        fs::write(
            &obj,
            format!("mtllib ../secret.mtl\nusemtl stolen\n{TRIANGLE_OBJ}"),
        )
        .unwrap();
        // Anywhere: the MTL is read and its material used.
        let open = load_mesh(&obj).unwrap();
        assert_eq!(open.materials.len(), 1);
        // Confined to the root: the MTL is refused (a warning, as for a missing MTL), so no
        // material comes from outside.
        let confined = load_mesh_with(&obj, &FileAccess::Within(root.clone())).unwrap();
        assert!(confined.materials.is_empty());
        assert!(
            confined.warnings.iter().any(|w| w.contains("secret.mtl")),
            "{:?}",
            confined.warnings
        );
    }

    #[test]
    fn a_confined_gltf_may_not_name_a_buffer_outside_the_root() {
        let top = tempfile::tempdir().unwrap();
        let root = top.path().join("root");
        fs::create_dir(&root).unwrap();
        fs::write(top.path().join("data.bin"), [0u8; 36]).unwrap();
        let gltf = root.join("t.gltf");
        fs::write(
            &gltf,
            r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"../data.bin","byteLength":36}]}"#,
        )
        .unwrap();
        let error = load_mesh_with(&gltf, &FileAccess::Within(root)).unwrap_err();
        assert!(error.to_string().contains("refused"), "{error}");
    }
}
