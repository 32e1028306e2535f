//! What several of this folder's test files share: a temporary folder to run `phong` in and
//! the text of the demo scene (a sphere on a mirror floor under a point and a spot light).
//!
//! Each test file is its own crate and uses only part of this module, so the parts another
//! file uses are dead code in this one: hence the `allow`.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use tempfile::TempDir;

/// A temporary folder with `scene.toml`, the files a test adds, and an empty `out/`.
pub struct Workspace {
    folder: TempDir,
}

impl Workspace {
    /// A new folder whose `scene.toml` holds `scene`.
    pub fn new(scene: &str) -> Self {
        let folder = tempfile::tempdir().unwrap();
        fs::write(folder.path().join("scene.toml"), scene).unwrap();
        fs::create_dir(folder.path().join("out")).unwrap();
        Self { folder }
    }

    /// The folder itself.
    pub fn root(&self) -> &Path {
        self.folder.path()
    }

    /// The path of `relative` in this folder.
    pub fn path(&self, relative: &str) -> PathBuf {
        self.folder.path().join(relative)
    }

    /// Writes `bytes` to `relative` in this folder.
    pub fn write(&self, relative: &str, bytes: &[u8]) {
        fs::write(self.path(relative), bytes).unwrap();
    }

    /// `phong ARGS…`, run in this folder.
    pub fn phong(&self, args: &[&str]) -> Command {
        let mut command = Command::new(env!("CARGO_BIN_EXE_phong"));
        command.current_dir(self.folder.path()).args(args);
        command
    }

    /// The names of everything in `out/`, temporary files included.
    pub fn outputs(&self) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(self.path("out"))
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

/// The demo scene: `render_keys` in `[render]`, the camera at `(0, 1.5, 6)` looking at
/// `(0, 0.5, 0)`, ambient intensity `ambient`, a point light at `(4, 6, 5)`, a spot 5 units
/// above the origin pointing down (25° cone, exponent 10), the tables of `materials`, and a
/// sphere of radius 0.5 of `sphere_material` resting on the floor `y = 0` of `floor_material`.
pub fn demo_scene(
    render_keys: &str,
    ambient: f64,
    materials: &str,
    sphere_material: &str,
    floor_material: &str,
) -> String {
    format!(
        r#"
[render]
{render_keys}

[camera]
position = [0.0, 1.5, 6.0]
look_at = [0.0, 0.5, 0.0]

[ambient]
intensity = {ambient:?}

[[lights]]
type = "point"
position = [4.0, 6.0, 5.0]

[[lights]]
type = "spot"
position = [0.0, 5.0, 0.0]
direction = [0.0, -1.0, 0.0]
cutoff = 25.0
exponent = 10.0
{materials}
[[objects]]
type = "sphere"
center = [0.0, 0.5, 0.0]
radius = 0.5
material = "{sphere_material}"

[[objects]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "{floor_material}"
"#
    )
}
