//! The `--max-*` flags (docs/limits.md): a scene over a limit fails with exit status 2, a
//! message that names the limit, the estimate where there is one, and the flag that raises
//! it, and writes nothing; the same scene with the flag raised renders.
//!
//! The limits are lowered to fit tiny scenes, so every test renders in milliseconds. Error
//! locations are `line:column`, both 1-based, counted by hand from the scene text.

use std::fs;

use predicates::prelude::*;

mod common;
use common::Workspace;

impl Workspace {
    /// `phong render` with `flags` exits 2 with `error: MESSAGE…` on stderr and writes
    /// nothing; `phong check` with the same flags refuses the scene too.
    #[track_caller]
    fn assert_refused(&self, flags: &[&str], message: &str) {
        let expected = format!("error: {message}");
        let mut render = vec!["render", "scene.toml", "-o", "out/image.png", "--quiet"];
        render.extend_from_slice(flags);
        self.phong(&render)
            .assert()
            .code(2)
            .stdout("")
            .stderr(predicate::str::starts_with(&expected));
        assert_eq!(self.outputs(), Vec::<String>::new());
        if flags.iter().all(|f| !matches!(*f, "--width" | "--height")) {
            let mut check = vec!["check", "scene.toml"];
            check.extend_from_slice(flags);
            self.phong(&check)
                .assert()
                .code(2)
                .stderr(predicate::str::starts_with(&expected));
        }
    }

    /// `phong render` with `flags` succeeds and writes the image.
    #[track_caller]
    fn assert_renders(&self, flags: &[&str]) {
        let mut render = vec!["render", "scene.toml", "-o", "out/image.png", "--quiet"];
        render.extend_from_slice(flags);
        self.phong(&render).assert().success();
        assert_eq!(self.outputs(), ["image.png"]);
        fs::remove_file(self.path("out/image.png")).unwrap();
    }
}

/// A 16 × 8 scene (lines 1–3), with `more` after the camera (line 4 on).
fn scene(render: &str, more: &str) -> String {
    format!(
        "[render]\nwidth = 16\nheight = 8\n{render}[camera]\nposition = [0.0, 0.0, 5.0]\n\
         look_at = [0.0, 0.0, 0.0]\n[[lights]]\ntype = \"point\"\nposition = [0.0, 2.0, 5.0]\n\
         {more}"
    )
}

/// A mesh object: `[[objects]]` on line 10 and `file = "NAME"` on line 12 when the render
/// table has no extra line.
fn mesh_object(file: &str) -> String {
    format!("[[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\n")
}

/// A binary PLY of 4 vertices and `faces` quads (each `4 − 2 = 2` triangles).
fn quads_ply(faces: usize) -> Vec<u8> {
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
         property float y\nproperty float z\nelement face {faces}\n\
         property list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for [x, y] in [[-1.0f32, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]] {
        for c in [x, y, 0.0] {
            bytes.extend(c.to_le_bytes());
        }
    }
    // Each face: the count 4, then the indices 0, 1, 2, 3.
    let face: Vec<u8> = std::iter::once(4u8)
        .chain([0i32, 1, 2, 3].iter().flat_map(|index| index.to_le_bytes()))
        .collect();
    for _ in 0..faces {
        bytes.extend_from_slice(&face);
    }
    bytes
}

#[test]
fn an_image_wider_than_max_size_is_refused_until_the_flag_allows_it() {
    // Line 2, `width = 16`: the value at column 9.
    let workspace = Workspace::new(&scene("", ""));
    workspace.assert_refused(
        &["--max-size", "10"],
        "scene.toml:2:9: render.width: 16 is outside 1..=10 (raise the limit with --max-size)",
    );
    workspace.assert_renders(&["--max-size", "16"]);
}

#[test]
fn a_width_flag_over_max_size_is_refused_and_a_larger_max_size_lets_it_through() {
    let workspace = Workspace::new(&scene("", ""));
    // 16385 is one more than the default limit of 16384.
    workspace.assert_refused(
        &["--width", "16385"],
        "a command-line flag is out of range: width = 16385 is out of range; allowed: \
         1..=16384 (raise the limit with --max-size)",
    );
    workspace.assert_refused(
        &["--width", "20", "--max-size", "18"],
        "a command-line flag is out of range: width = 20 is out of range; allowed: 1..=18",
    );
    workspace.assert_renders(&["--width", "20", "--max-size", "20"]);
}

#[test]
fn an_image_over_max_pixels_is_refused_until_the_flag_allows_it() {
    // 16 × 8 = 128 pixels.
    let workspace = Workspace::new(&scene("", ""));
    workspace.assert_refused(
        &["--max-pixels", "127"],
        "scene.toml:2:9: render.width: width × height = 128 is out of range; allowed: at \
         most 127 pixels (raise the limit with --max-pixels)",
    );
    workspace.assert_renders(&["--max-pixels", "128"]);
}

#[test]
fn samples_over_max_samples_are_refused_until_the_flag_allows_them() {
    // Line 4, `samples = 4`: the value at column 11.
    let workspace = Workspace::new(&scene("samples = 4\n", ""));
    workspace.assert_refused(
        &["--max-samples", "3"],
        "scene.toml:4:11: render.samples: 4 is outside 1..=3 (raise the limit with \
         --max-samples)",
    );
    workspace.assert_renders(&["--max-samples", "4"]);
}

#[test]
fn a_max_depth_over_the_flag_is_refused_until_the_flag_allows_it() {
    // Line 4, `max_depth = 70`: the value at column 13. The default limit is 64.
    let workspace = Workspace::new(&scene("max_depth = 70\n", ""));
    workspace.assert_refused(
        &[],
        "scene.toml:4:13: render.max_depth: 70 is outside 0..=64 (raise the limit with \
         --max-depth)",
    );
    workspace.assert_renders(&["--max-depth", "70"]);
}

#[test]
fn a_mesh_over_max_triangles_is_refused_before_it_is_read() {
    // Line 12, `file = "quads.ply"`: the value at column 8. 3 quads = 6 triangles.
    let workspace = Workspace::new(&scene("", &mesh_object("quads.ply")));
    workspace.write("quads.ply", &quads_ply(3));
    workspace.assert_refused(
        &["--max-triangles", "5"],
        "scene.toml:12:8: objects[0].file: quads.ply has 6 triangles, over the limit of 5; \
         raise it with --max-triangles",
    );
    workspace.assert_renders(&["--max-triangles", "6"]);
}

#[test]
fn an_obj_s_triangle_count_is_an_upper_bound_from_its_face_lines() {
    // Two quads: 2 · (4 − 2) = 4 triangles.
    let workspace = Workspace::new(&scene("", &mesh_object("quads.obj")));
    workspace.write(
        "quads.obj",
        b"v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\nf 4 3 2 1\n",
    );
    workspace.assert_refused(
        &["--max-triangles", "3"],
        "scene.toml:12:8: objects[0].file: quads.obj has up to 4 triangles, over the limit \
         of 3; raise it with --max-triangles",
    );
    workspace.assert_renders(&["--max-triangles", "4"]);
}

#[test]
fn a_mesh_over_the_memory_budget_is_refused_with_the_estimate() {
    // 1000 quads: 2000 triangles and 4 vertices in a file of 172 + 48 + 17,000 = 17,220
    // bytes (header, 4 · 12 bytes of vertices, 1000 · (1 + 4 · 4) bytes of faces).
    // Estimate: 17,220 + 180 · 2000 + 48 · 4 = 377,412 bytes = 368.6 KiB; with the 16 × 8
    // image (128 · 15 = 1920 bytes): 379,332 bytes = 370.4 KiB, over 256 KiB and under
    // 512 KiB.
    let workspace = Workspace::new(&scene("", &mesh_object("quads.ply")));
    let ply = quads_ply(1000);
    assert_eq!(ply.len(), 17_220);
    workspace.write("quads.ply", &ply);
    workspace.assert_refused(
        &["--max-memory", "256K"],
        "scene.toml:12:8: objects[0].file: quads.ply needs an estimated 370.4 KiB (2,000 \
         triangles, 4 vertices: 368.6 KiB; the image and the rest of the scene: 1.9 KiB), \
         over the memory budget of 256 KiB; raise it with --max-memory",
    );
    workspace.assert_renders(&["--max-memory", "512K"]);
}

#[test]
fn an_image_over_the_memory_budget_is_refused_before_any_mesh_is_read() {
    // 16 × 8 pixels · 15 bytes = 1920 bytes, over a budget of 1000 bytes; the mesh file
    // does not exist, so reaching it would be a different error.
    let workspace = Workspace::new(&scene("", &mesh_object("missing.obj")));
    workspace.assert_refused(
        &["--max-memory", "1000"],
        "scene.toml:2:9: render.width: the render needs an estimated 1.9 KiB (1.9 KiB for \
         the 16 × 8 image, 0 B for the meshes and textures), over the memory budget of \
         1000 B; raise it with --max-memory",
    );
}

#[test]
fn a_larger_image_asked_on_the_command_line_must_fit_the_memory_budget_too() {
    // 4000 × 4000 pixels · 15 bytes = 240,000,000 bytes = 228.9 MiB, over 100 MiB.
    let workspace = Workspace::new(&scene("", ""));
    workspace.assert_refused(
        &[
            "--width",
            "4000",
            "--height",
            "4000",
            "--max-memory",
            "100M",
        ],
        "a command-line flag is out of range: the render needs an estimated 228.9 MiB",
    );
}

#[test]
fn a_texture_over_max_texture_is_refused_from_its_header() {
    // A 4 × 2 PNG as map_Kd of the OBJ's material.
    let workspace = Workspace::new(&scene("", &mesh_object("box.obj")));
    workspace.write(
        "box.obj",
        b"mtllib box.mtl\nusemtl wood\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n\
          f 1/1 2/2 3/3\n",
    );
    workspace.write("box.mtl", b"newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n");
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, 4, 2);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&[200; 4 * 2 * 3]).unwrap();
    }
    workspace.write("wood.png", &png_bytes);
    workspace.assert_refused(
        &["--max-texture", "3"],
        "scene.toml:12:8: objects[0].file: box.obj: the texture wood.png is 4 × 2 texels, \
         over the limit of 3 × 3; raise it with --max-texture (at most 16384)",
    );
    workspace.assert_renders(&["--max-texture", "4"]);
}

#[test]
fn max_memory_takes_sizes_with_units_and_refuses_other_words() {
    let workspace = Workspace::new(&scene("", ""));
    workspace
        .phong(&["check", "scene.toml", "--max-memory", "lots"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("\"lots\" is not a size"));
    for size in ["4096", "512M", "4G", "4GiB", "1.5G"] {
        workspace
            .phong(&["check", "scene.toml", "--max-memory", size])
            .assert()
            .success();
    }
}

#[test]
fn max_texture_cannot_go_past_what_the_decoder_accepts() {
    let workspace = Workspace::new(&scene("", ""));
    workspace
        .phong(&["check", "scene.toml", "--max-texture", "16385"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("16385"));
}

#[test]
fn every_command_that_loads_a_scene_documents_the_limit_flags() {
    let workspace = Workspace::new("");
    for command in [
        &["render", "--help"][..],
        &["check", "--help"],
        &["explain", "--help"],
        &["sweep", "--help"],
        &["plot", "row", "--help"],
    ] {
        let assert = workspace.phong(command).assert().success();
        let help = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
        for flag in [
            "--max-size",
            "--max-pixels",
            "--max-samples",
            "--max-depth",
            "--max-triangles",
            "--max-memory",
            "--max-texture",
        ] {
            assert!(help.contains(flag), "no {flag} in {command:?}:\n{help}");
        }
    }
}

#[test]
fn explain_and_plot_row_honour_the_limits_too() {
    let workspace = Workspace::new(&scene("", ""));
    workspace
        .phong(&[
            "explain",
            "scene.toml",
            "--pixel",
            "1,1",
            "--max-size",
            "10",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("raise the limit with --max-size"));
    workspace
        .phong(&[
            "plot",
            "row",
            "scene.toml",
            "--y",
            "1",
            "-o",
            "out/row.svg",
            "--max-pixels",
            "10",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--max-pixels"));
    assert!(workspace.outputs().is_empty());
}

#[test]
fn a_ply_header_that_promises_billions_of_faces_is_refused_before_room_is_reserved() {
    // The header says 4,000,000,000 faces and the data holds none: the parser would reserve
    // room for the promise (48 GB of indices), so the count takes it at its word.
    let workspace = Workspace::new(&scene("", &mesh_object("huge.ply")));
    workspace.write(
        "huge.ply",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n\
          property float y\nproperty float z\nelement face 4000000000\n\
          property list uchar int vertex_indices\nend_header\n",
    );
    workspace.assert_refused(
        &[],
        "scene.toml:12:8: objects[0].file: huge.ply has 4,000,000,000 triangles, over the \
         limit of 50,000,000; raise it with --max-triangles",
    );
}
