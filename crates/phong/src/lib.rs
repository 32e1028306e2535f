//! # phong
//!
//! The classic illumination model of computer graphics, rendered exactly: ambient, Lambert
//! diffuse and Phong / Blinn-Phong specular reflection from point, directional and spot
//! lights, with shadows and mirrors, as the contract (`SPEC.md`) states it.
//!
//! The path of a ray: [`camera`] makes it, [`scene`] finds what it hits, [`shading`]
//! evaluates the equation there, [`render`] gathers the pixels and [`image`] encodes them.
//!
//! ```
//! let scene = phong::io::parse_scene(r#"
//!     [render]
//!     width = 4
//!     height = 3
//!     [camera]
//!     position = [0.0, 0.0, 5.0]
//!     look_at = [0.0, 0.0, 0.0]
//!     [[lights]]
//!     type = "point"
//!     position = [0.0, 0.0, 5.0]
//!     [materials.white]
//!     kd = 1.0
//!     [[objects]]
//!     type = "sphere"
//!     center = [0.0, 0.0, 0.0]
//!     radius = 1.0
//!     material = "white"
//! "#, "example.toml").unwrap();
//! let (image, _stats) = phong::render::render(&scene, Default::default()).unwrap();
//! assert_eq!(image.width(), 4);
//! ```
//!
//! ## Conventions
//!
//! - Right-handed world coordinates; the camera's frame follows SPEC §2.
//! - Colours are **linear** RGB in `[0, ∞)` until a pixel is encoded.
//! - Every direction handed to [`shading`] is unit length and points *away* from the
//!   surface: `N` (normal), `L` (to the light), `V` (to the eye).
//! - Angles are degrees in scene files and in the public settings (`fov_y_degrees`,
//!   `cutoff_degrees`), radians inside computations.
//! - The library prints nothing, reads no environment variables and does no timing.

pub mod accel;
pub mod aov;
pub mod camera;
pub mod color;
pub mod cpu;
pub mod cull;
pub mod explain;
pub mod geometry;
pub mod image;
pub mod io;
pub mod light;
pub mod lint;
pub mod material;
pub mod math;
pub mod mesh;
pub mod output;
pub mod packet;
pub mod render;
pub mod scene;
pub mod shading;
pub mod texture;

pub use camera::Camera;
pub use color::{Color, Encoding};
pub use image::Framebuffer;
pub use light::Light;
pub use material::Material;
pub use math::{Ray, Vec3};
pub use scene::Scene;
pub use shading::{SpecularModel, Viewer};
