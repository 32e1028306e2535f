//! Reading scenes from files. Parsers work on `&str` (for tests, the web and Python);
//! the `load_*` wrappers open files.

pub mod location;
pub mod mesh_error;
pub mod mtl;
pub mod obj;
pub mod scene_file;

pub use location::Location;
pub use mesh_error::{MeshError, MeshPlace};
pub use mtl::{MtlLibrary, load_mtl, parse_mtl};
pub use obj::{load_obj, parse_obj};
pub use scene_file::{SceneError, SceneErrorKind, load_scene, parse_scene};
