//! Reading scenes and meshes from files. Parsers work on `&str` or bytes (for tests, the web
//! and Python); the `load_*` wrappers open files.

pub mod budget;
pub mod file_access;
pub mod gltf;
pub mod location;
pub mod mesh_error;
pub mod mesh_file;
pub mod mtl;
pub mod obj;
pub mod ply;
pub mod scene_file;

pub use self::gltf::{load_gltf, parse_gltf, parse_gltf_embedded};
pub use location::Location;
pub use mesh_error::{MeshError, MeshPlace};
pub use mtl::{MtlLibrary, load_mtl, parse_mtl};
pub use obj::{load_obj, parse_obj};
pub use ply::{load_ply, parse_ply};
pub use scene_file::{SceneError, SceneErrorKind, load_scene, parse_scene};
