//! Triangle meshes as the file loaders deliver them: positions, optional normals, texture
//! coordinates and vertex colours, each indexed per triangle corner, and the file's materials.
//!
//! This is the meeting point of the loaders (`io::obj`, `io::ply`, `io::gltf`) and the
//! renderer: a loader fills a [`MeshData`] in the file's own coordinates, and the scene
//! transforms it and builds the triangles the renderer intersects. Vertices are shared by
//! index and never merged by position.

use crate::material::Material;
use crate::texture::Texture;

/// The index meaning "this corner has no such attribute".
pub const NO_INDEX: u32 = u32::MAX;

/// A triangle mesh in the coordinates of its file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals as the file gives them (may be empty; need not be unit length).
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates `(u, v)`, with `v` upwards as in OBJ and PLY (may be empty).
    pub texcoords: Vec<[f32; 2]>,
    /// Linear RGB vertex colours, used as `kd` when present (may be empty).
    pub colors: Vec<[f32; 3]>,
    /// Per triangle, the three corners' indices into `positions`, in winding order.
    pub position_indices: Vec<[u32; 3]>,
    /// Per triangle, indices into `normals` ([`NO_INDEX`] where a corner has none). Empty
    /// when no triangle has normals.
    pub normal_indices: Vec<[u32; 3]>,
    /// Per triangle, indices into `texcoords` ([`NO_INDEX`] where a corner has none). Empty
    /// when no triangle has texture coordinates.
    pub texcoord_indices: Vec<[u32; 3]>,
    /// Per triangle, indices into `colors` (colours follow the positions in PLY files, so
    /// this is usually `position_indices`). Empty when there are no colours.
    pub color_indices: Vec<[u32; 3]>,
    /// Per triangle, an index into `materials` ([`NO_INDEX`]: the file gave none, or named
    /// one it does not define). Empty when no face names a material (OBJ: no `usemtl`).
    pub material_indices: Vec<u32>,
    /// The file's materials, in the order the file defines them.
    pub materials: Vec<MeshMaterial>,
    /// Things the loader fixed or ignored, for the user (degenerate triangles skipped, a
    /// missing MTL replaced by the default material, …).
    pub warnings: Vec<String>,
}

/// A material that came with a mesh file.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshMaterial {
    /// Its name in the file.
    pub name: String,
    /// The coefficients (OBJ `Ka Kd Ks Ns Ke` and `illum`; glTF's base colour as `kd`).
    pub material: Material,
    /// A texture that multiplies `kd` (OBJ `map_Kd`, glTF's base colour texture).
    pub diffuse_texture: Option<Texture>,
    /// Whether `ka` was given by the file; when not, `ka` follows `kd` and the texture too.
    pub ka_from_file: bool,
}

impl MeshData {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.position_indices.len()
    }
}
