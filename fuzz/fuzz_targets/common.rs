//! What the scene and render targets share: a mesh loader that reads no file.

use std::path::Path;

use phong::io::MeshError;
use phong::io::budget::MeshEstimate;
use phong::io::file_access::FileAccess;
use phong::material::Material;
use phong::mesh::{MeshData, MeshMaterial};
use phong::texture::Texture;
use phong::{Color, io::scene_file::SceneOptions, scene::Limits};

/// A unit quad in the z = 0 plane as two triangles, with normals, texture coordinates and a
/// 2 × 2 textured material for `.obj`, `.gltf` and `.glb`; vertex colours and no material for
/// `.ply` (the two shapes of mesh the renderer meets); any other extension is refused.
pub fn tiny_mesh(path: &Path, _access: &FileAccess) -> Result<MeshData, MeshError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mut mesh = MeshData {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        position_indices: vec![[0, 1, 2], [0, 2, 3]],
        ..MeshData::default()
    };
    match extension.as_str() {
        "obj" | "gltf" | "glb" => {
            mesh.normals = vec![[0.0, 0.0, 1.0], [0.0, 0.6, 0.8]];
            mesh.normal_indices = vec![[0, 0, 1], [0, 1, 1]];
            mesh.texcoords = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
            mesh.texcoord_indices = vec![[0, 1, 2], [0, 2, 3]];
            mesh.material_indices = vec![0, 0];
            mesh.materials = vec![MeshMaterial {
                name: "checker".into(),
                material: Material::diffuse(Color::new(0.8, 0.8, 0.8)),
                diffuse_texture: Some(Texture {
                    width: 2,
                    height: 2,
                    texels: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0; 3]],
                }),
                ka_from_file: false,
            }];
        }
        "ply" => {
            mesh.colors = vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0; 3]];
            mesh.color_indices = mesh.position_indices.clone();
        }
        _ => {
            return Err(MeshError::UnknownFormat {
                path: path.to_owned(),
                extension,
            });
        }
    }
    Ok(mesh)
}

/// The budget estimate of [`tiny_mesh`]: 4 vertices, 2 triangles, normals and texture
/// coordinates, no file.
pub fn tiny_estimate(
    _path: &Path,
    _access: &FileAccess,
    _max_file_bytes: u64,
) -> Result<(MeshEstimate, bool), MeshError> {
    let estimate = MeshEstimate {
        file_bytes: 0,
        triangles: 2,
        vertices: 4,
        attributes: 2,
        textures: Vec::new(),
    };
    Ok((estimate, false))
}

/// Scene options that serve [`tiny_mesh`] for every mesh file and read nothing from disk.
pub fn options(limits: Limits) -> SceneOptions<'static> {
    SceneOptions {
        base_dir: "/nonexistent-fuzz".into(),
        load_mesh: &tiny_mesh,
        estimate_mesh: &tiny_estimate,
        access: FileAccess::Anywhere,
        limits,
    }
}
