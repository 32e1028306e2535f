//! The `phong` command: scene-file validation errors (SPEC §3), flags, output formats and
//! what the program prints.
//!
//! Each test works in its own temporary folder holding `scene.toml` and an empty `out/`
//! folder for the image, and runs the program from there, so messages name `scene.toml`.
//! Error locations are `line:column`, both 1-based, counted by hand from the scene text.

use std::fs;
use std::path::Path;
use std::time::Duration;

use predicates::prelude::*;

mod common;
use common::{Workspace, demo_scene};

impl Workspace {
    /// Renders `scene.toml` with `flags` to `out/image.png` and returns its pixels.
    fn render_png(&self, flags: &[&str]) -> Png {
        let mut args = vec!["render", "scene.toml", "-o", "out/image.png", "--quiet"];
        args.extend_from_slice(flags);
        self.phong(&args).assert().success();
        read_png(&self.path("out/image.png"))
    }
}

/// A decoded 8-bit RGB PNG.
struct Png {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Png {
    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * self.width + x) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

fn read_png(path: &Path) -> Png {
    let file = std::io::BufReader::new(fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    rgb.truncate(info.buffer_size());
    Png {
        width: info.width,
        height: info.height,
        rgb,
    }
}

/// Lines 1–3 of most scenes: a valid camera.
const CAMERA: &str = "\
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
";

/// The plane `z = 0` facing the camera of [`CAMERA`], of material `m`: every ray of a small
/// image meets it, the centre one at `p = 0` with `N = V = (0, 0, 1)`.
const FACING_PLANE: &str = "\
[[objects]]
type = \"plane\"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = \"m\"
";

/// Asserts that both `phong render` and `phong check` refuse `scene` with exit status 2 and
/// `error: scene.toml:LINE:COLUMN: KEY: MESSAGE…` on stderr (`location_and_key` is
/// `scene.toml:LINE:COLUMN: KEY`), and that `render` left nothing in `out/`, not even a
/// temporary file.
#[track_caller]
fn assert_scene_error(scene: &str, location_and_key: &str, message: &str) {
    let workspace = Workspace::new(scene);
    let expected = format!("error: {location_and_key}: {message}");
    for args in [
        &["render", "scene.toml", "-o", "out/image.png"][..],
        &["check", "scene.toml"][..],
    ] {
        workspace
            .phong(args)
            .assert()
            .code(2)
            .stdout("")
            .stderr(predicate::str::starts_with(&expected));
    }
    assert_eq!(workspace.outputs(), Vec::<String>::new());
}

// ---------------------------------------------------------------------------------------
// One test per class of scene-file error
// ---------------------------------------------------------------------------------------

#[test]
fn fails_with_a_toml_syntax_error() {
    // Line 1, "[render" has 7 characters: the missing "]" is expected at column 8. A syntax
    // error names no key.
    assert_scene_error("[render\nwidth = 4\n", "scene.toml:1:8", "invalid TOML: ");
}

#[test]
fn fails_with_an_unknown_key() {
    // Line 2, column 1: the key itself.
    assert_scene_error(
        &format!("[render]\nwidht = 4\n{CAMERA}"),
        "scene.toml:2:1: render.widht",
        "unknown key \"widht\" (did you mean \"width\"?); accepted here: width, height",
    );
}

#[test]
fn fails_with_a_key_that_belongs_to_another_type_of_light() {
    // Lines 4–7: [[lights]], type, position, cutoff (only spot lights have one).
    let scene = format!(
        "{CAMERA}[[lights]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\ncutoff = 30.0\n"
    );
    assert_scene_error(
        &scene,
        "scene.toml:7:1: lights[0].cutoff",
        "unknown key \"cutoff\"; accepted here: type, position, intensity, attenuation, shadows",
    );
}

#[test]
fn fails_with_a_key_that_belongs_to_another_type_of_object() {
    // Lines 4–8: [[objects]], type, center, radius, normal (only planes have one).
    let scene = format!(
        "{CAMERA}[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
         normal = [0.0, 1.0, 0.0]\n"
    );
    assert_scene_error(
        &scene,
        "scene.toml:8:1: objects[0].normal",
        "unknown key \"normal\"",
    );
}

#[test]
fn fails_with_a_value_of_the_wrong_type() {
    // Line 2, `width = "800"`: the value starts at column 9.
    assert_scene_error(
        &format!("[render]\nwidth = \"800\"\n{CAMERA}"),
        "scene.toml:2:9: render.width",
        "expected an integer, found the string \"800\"",
    );
    // Line 5, `m = 1` under [materials]: the value at column 5.
    assert_scene_error(
        &format!("{CAMERA}[materials]\nm = 1\n"),
        "scene.toml:5:5: materials.m",
        "expected a table of material coefficients, found the integer 1",
    );
}

#[test]
fn fails_with_a_missing_required_key() {
    // Reported where the table is named: `[camera]` on line 1, its name at column 2.
    assert_scene_error(
        "[camera]\nlook_at = [0.0, 0.0, 0.0]\n",
        "scene.toml:1:2: camera.position",
        "missing required key \"position\"",
    );
    // A spot light without cutoff: its [[lights]] header on line 4, column 1.
    let spot = format!(
        "{CAMERA}[[lights]]\ntype = \"spot\"\nposition = [0.0, 5.0, 0.0]\n\
         direction = [0.0, -1.0, 0.0]\n"
    );
    assert_scene_error(
        &spot,
        "scene.toml:4:1: lights[0].cutoff",
        "missing required key \"cutoff\" (a spot light needs it)",
    );
    // A material without kd: `[materials.m]` on line 4, the name m at column 12.
    assert_scene_error(
        &format!("{CAMERA}[materials.m]\nks = 0.5\n"),
        "scene.toml:4:12: materials.m.kd",
        "missing required key \"kd\"",
    );
}

#[test]
fn fails_with_an_unknown_choice() {
    // Line 2, `model = "phong2"`: the value at column 9.
    assert_scene_error(
        &format!("[render]\nmodel = \"phong2\"\n{CAMERA}"),
        "scene.toml:2:9: render.model",
        "\"phong2\" is not one of \"phong\", \"blinn-phong\"",
    );
    // Line 5, `type = "sun"`: the value at column 8.
    assert_scene_error(
        &format!("{CAMERA}[[lights]]\ntype = \"sun\"\n"),
        "scene.toml:5:8: lights[0].type",
        "\"sun\" is not one of \"point\", \"directional\", \"spot\"",
    );
}

#[test]
fn fails_with_an_undefined_material() {
    // Lines 4–10; line 10 is `material = "glas"`, the value at column 12.
    let scene = format!(
        "{CAMERA}[materials.glass]\nkd = 0.5\n[[objects]]\ntype = \"sphere\"\n\
         center = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"glas\"\n"
    );
    assert_scene_error(
        &scene,
        "scene.toml:10:12: objects[0].material",
        "material \"glas\" is not defined (did you mean \"glass\"?); defined: glass",
    );
}

#[test]
fn fails_with_a_number_that_is_not_finite() {
    // Line 2, `position = [nan, …`: the element nan at column 13.
    assert_scene_error(
        "[camera]\nposition = [nan, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n",
        "scene.toml:2:13: camera.position",
        "NaN is not a finite number",
    );
    // Line 5, `intensity = inf`: the value at column 13.
    assert_scene_error(
        &format!("{CAMERA}[ambient]\nintensity = inf\n"),
        "scene.toml:5:13: ambient.intensity",
        "inf is not a finite number",
    );
}

#[test]
fn fails_with_a_zero_length_vector() {
    // Line 7, `normal = [0.0, 0.0, 0.0]`: the value at column 10.
    let scene = format!(
        "{CAMERA}[[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\n\
         normal = [0.0, 0.0, 0.0]\n"
    );
    assert_scene_error(
        &scene,
        "scene.toml:7:10: objects[0].normal",
        "[0, 0, 0] has zero length",
    );
}

#[test]
fn fails_when_up_is_parallel_to_the_view() {
    // The view is along −z; up = (0, 0, 2) is parallel to it. Line 4, value at column 6.
    assert_scene_error(
        &format!("{CAMERA}up = [0.0, 0.0, 2.0]\n"),
        "scene.toml:4:6: camera.up",
        "up is parallel to the view direction",
    );
}

#[test]
fn fails_when_look_at_is_the_camera_position() {
    // Line 3, `look_at = [1.0, 2.0, 3.0]`: the value at column 11.
    assert_scene_error(
        "[camera]\nposition = [1.0, 2.0, 3.0]\nlook_at = [1.0, 2.0, 3.0]\n",
        "scene.toml:3:11: camera.look_at",
        "look_at is the same point as position",
    );
}

#[test]
fn fails_with_a_field_of_view_outside_0_to_180_degrees() {
    // Line 4, `fov_y = …`: the value at column 9. Both ends of (0, 180) are excluded.
    for (value, shown) in [("180.0", "180"), ("0.0", "0"), ("-10.0", "-10")] {
        assert_scene_error(
            &format!("{CAMERA}fov_y = {value}\n"),
            "scene.toml:4:9: camera.fov_y",
            &format!("{shown} is outside (0, 180) degrees"),
        );
    }
}

#[test]
fn fails_with_a_negative_coefficient() {
    // Line 5, `kd = -0.5`: the value at column 6.
    assert_scene_error(
        &format!("{CAMERA}[materials.m]\nkd = -0.5\n"),
        "scene.toml:5:6: materials.m.kd",
        "-0.5 is negative; it must be 0 or more",
    );
    // One negative channel is enough.
    assert_scene_error(
        &format!("{CAMERA}[materials.m]\nkd = 0.5\nks = [0.5, -0.25, 0.0]\n"),
        "scene.toml:6:6: materials.m.ks",
        "-0.25 is negative",
    );
    // Attenuation too. Line 7, `attenuation = [1.0, -0.1, 0.0]`: the value at column 15.
    assert_scene_error(
        &format!(
            "{CAMERA}[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\n\
             attenuation = [1.0, -0.1, 0.0]\n"
        ),
        "scene.toml:7:15: lights[0].attenuation",
        "-0.1 is negative",
    );
}

#[test]
fn fails_with_a_radius_that_is_not_positive() {
    // Line 7, `radius = …`: the value at column 10.
    for (value, shown) in [("0.0", "0"), ("-1.0", "-1")] {
        let scene = format!(
            "{CAMERA}[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\n\
             radius = {value}\n"
        );
        assert_scene_error(
            &scene,
            "scene.toml:7:10: objects[0].radius",
            &format!("{shown} is not positive; it must be greater than 0"),
        );
    }
}

#[test]
fn fails_with_sizes_over_the_limits() {
    // Line 2: `width = ` is 8 characters, `samples = ` 10, `max_depth = ` 12.
    assert_scene_error(
        &format!("[render]\nwidth = 20000\n{CAMERA}"),
        "scene.toml:2:9: render.width",
        "20000 is outside 1..=16384",
    );
    assert_scene_error(
        &format!("[render]\nsamples = 5000\n{CAMERA}"),
        "scene.toml:2:11: render.samples",
        "5000 is outside 1..=4096",
    );
    assert_scene_error(
        &format!("[render]\nmax_depth = 100\n{CAMERA}"),
        "scene.toml:2:13: render.max_depth",
        "100 is outside 0..=64",
    );
}

#[test]
fn fails_with_a_mesh_file_in_a_format_phong_does_not_read() {
    // Line 6, `file = "bunny.stl"`: the value at column 8; the mesh error names the path
    // joined to the scene's folder.
    assert_scene_error(
        &format!("{CAMERA}[[objects]]\ntype = \"mesh\"\nfile = \"bunny.stl\"\n"),
        "scene.toml:6:8: objects[0].file",
        "bunny.stl: unknown mesh format \"stl\"; use .obj, .ply, .gltf or .glb",
    );
}

#[test]
fn fails_with_a_scene_file_that_does_not_exist() {
    let workspace = Workspace::new(CAMERA);
    for args in [
        &["render", "missing.toml", "-o", "out/image.png"][..],
        &["check", "missing.toml"][..],
    ] {
        let assert = workspace
            .phong(args)
            .assert()
            .code(2)
            .stderr(predicate::str::starts_with(
                "error: missing.toml: cannot read the scene file: ",
            ));
        // The system's reason is given once, not repeated by the cause chain.
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
        assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");
    }
    assert!(workspace.outputs().is_empty());
}

#[test]
fn fails_with_a_scene_file_that_cannot_be_read() {
    // A folder is no file.
    let workspace = Workspace::new(CAMERA);
    workspace
        .phong(&["render", "out", "-o", "out/image.png"])
        .assert()
        .code(2)
        .stderr(predicate::str::starts_with(
            "error: out: cannot read the scene file: ",
        ));
    assert!(workspace.outputs().is_empty());
    workspace
        .phong(&["check", "out"])
        .assert()
        .code(2)
        .stderr(predicate::str::starts_with(
            "error: out: cannot read the scene file: ",
        ));
}

#[test]
fn fails_with_a_flag_out_of_range_and_writes_nothing() {
    let workspace = Workspace::new(CAMERA);
    workspace
        .phong(&[
            "render",
            "scene.toml",
            "-o",
            "out/image.png",
            "--width",
            "0",
        ])
        .assert()
        .code(2);
    assert!(workspace.outputs().is_empty());
}

// ---------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------

#[test]
fn render_without_a_scene_writes_the_built_in_scene_as_a_png() {
    let workspace = Workspace::new("");
    workspace
        .phong(&["render", "--width", "12", "--height", "5", "--samples", "1"])
        .assert()
        .success();
    // Without -o: phong.png in the current folder.
    let image = read_png(&workspace.path("phong.png"));
    assert_eq!((image.width, image.height), (12, 5));
    // The lecture scene is not blank: spheres and floor against a black background.
    assert!(image.rgb.iter().any(|&byte| byte != image.rgb[0]));
}

/// A 4×4 image of the facing plane (1×1 pixel values are the same everywhere on it).
fn four_by_four() -> String {
    format!(
        "[render]\nwidth = 4\nheight = 4\n{CAMERA}[ambient]\nintensity = 0.5\n\
         [materials.m]\nkd = 0.4\n{FACING_PLANE}"
    )
}

#[test]
fn width_and_height_flags_override_the_scene_file() {
    let workspace = Workspace::new(&four_by_four());
    let image = workspace.render_png(&["--width", "7", "--height", "5"]);
    assert_eq!((image.width, image.height), (7, 5));
    // I = ka·Ia = 0.4·0.5 = 0.2 everywhere: floor(51.0 + 0.5) = 51.
    assert!(image.rgb.iter().all(|&byte| byte == 51));
    let unchanged = workspace.render_png(&[]);
    assert_eq!((unchanged.width, unchanged.height), (4, 4));
}

/// A 1×1 image from (0, 0, 5) of the plane z = 0 at p = 0, lit by a point light at (0, 3, 4)
/// (L = (0, 0.6, 0.8), N·L = 0.8), with a sphere of radius 0.5 halfway to the light.
/// Ia = 0.4, kd = 0.5: shadowed I = 0.2 → 51; lit I = 0.2 + 0.5·0.8 = 0.6 → 153.
fn shadowed() -> String {
    format!(
        "[render]\nwidth = 1\nheight = 1\n{CAMERA}[ambient]\nintensity = 0.4\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 4.0]\n[materials.m]\nkd = 0.5\n\
         {FACING_PLANE}[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 1.5, 2.0]\nradius = 0.5\n\
         material = \"m\"\n"
    )
}

#[test]
fn no_shadows_flag_lights_a_shadowed_point() {
    let workspace = Workspace::new(&shadowed());
    assert_eq!(workspace.render_png(&[]).pixel(0, 0), [51; 3]);
    assert_eq!(
        workspace.render_png(&["--no-shadows"]).pixel(0, 0),
        [153; 3]
    );
}

/// The plane z = 0 seen head-on at p = 0 (V = (0, 0, 1)) under a point light at (0, 3, 4):
/// L = (0, 0.6, 0.8), kd = 0, ks = 0.5, ns = 2, and `model_line` in `[render]`.
/// Phong: R = (0, −0.6, 0.8), V·R = 0.8, I = 0.5·0.64 = 0.32 → floor(81.6 + 0.5) = 82.
/// Blinn-Phong: H = (0, 0.6, 1.8)/√3.6, (N·H)² = 0.9, I = 0.45 → floor(114.75 + 0.5) = 115.
fn specular_scene(model_line: &str) -> String {
    format!(
        "[render]\nwidth = 1\nheight = 1\n{model_line}\n{CAMERA}\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 4.0]\n\
         [materials.m]\nkd = 0.0\nks = 0.5\nns = 2.0\n{FACING_PLANE}"
    )
}

#[test]
fn model_flag_chooses_the_specular_term() {
    let workspace = Workspace::new(&specular_scene(""));
    assert_eq!(workspace.render_png(&[]).pixel(0, 0), [82; 3]);
    let blinn = workspace.render_png(&["--model", "blinn-phong"]);
    assert_eq!(blinn.pixel(0, 0), [115; 3]);
    // The flag wins over the file.
    let workspace = Workspace::new(&specular_scene("model = \"blinn-phong\""));
    assert_eq!(workspace.render_png(&[]).pixel(0, 0), [115; 3]);
    let phong = workspace.render_png(&["--model", "phong"]);
    assert_eq!(phong.pixel(0, 0), [82; 3]);
}

/// A 2×1 image from the origin along −z with fov_y = 90°: pixel 1 looks along
/// (1, 0, −1)/√2 and meets the plane z = −1 at p = (1, 0, −1), lit from (1, 0, 0):
/// L = N = R = (0, 0, 1). kd = 0.25, ks = 0.5, ns = 2.
/// local V = (−1, 0, 1)/√2: V·R = 1/√2, I = 0.25 + 0.5·½ = 0.5 → floor(127.5 + 0.5) = 128.
/// infinite V = (0, 0, 1): V·R = 1, I = 0.25 + 0.5 = 0.75 → floor(191.25 + 0.5) = 191.
const WIDE: &str = "\
[render]
width = 2
height = 1
[camera]
position = [0.0, 0.0, 0.0]
look_at = [0.0, 0.0, -1.0]
fov_y = 90.0
[[lights]]
type = \"point\"
position = [1.0, 0.0, 0.0]
[materials.m]
kd = 0.25
ks = 0.5
ns = 2.0
[[objects]]
type = \"plane\"
point = [0.0, 0.0, -1.0]
normal = [0.0, 0.0, 1.0]
material = \"m\"
";

#[test]
fn viewer_flag_chooses_the_v_of_the_specular_term() {
    let workspace = Workspace::new(WIDE);
    assert_eq!(workspace.render_png(&[]).pixel(1, 0), [128; 3]);
    let local = workspace.render_png(&["--viewer", "local"]);
    assert_eq!(local.pixel(1, 0), [128; 3]);
    let infinite = workspace.render_png(&["--viewer", "infinite"]);
    assert_eq!(infinite.pixel(1, 0), [191; 3]);
}

/// A 1×1 image of a surface glowing `ke = (1.5, 0.25, 0)`, brighter than 1 in red.
fn glowing() -> String {
    format!(
        "[render]\nwidth = 1\nheight = 1\nencoding = \"srgb\"\n{CAMERA}\
         [materials.m]\nkd = 0.0\nke = [1.5, 0.25, 0.0]\n{FACING_PLANE}"
    )
}

#[test]
fn a_pfm_output_holds_the_unclamped_linear_values() {
    let workspace = Workspace::new(&glowing());
    workspace
        .phong(&["render", "scene.toml", "-o", "out/image.pfm", "--quiet"])
        .assert()
        .success();
    let bytes = fs::read(workspace.path("out/image.pfm")).unwrap();
    let header = b"PF\n1 1\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    let floats: Vec<f32> = bytes[header.len()..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    // Linear and unclamped, whatever the scene's encoding (sRGB here).
    assert_eq!(floats, [1.5, 0.25, 0.0]);
    assert_eq!(workspace.outputs(), ["image.pfm"]);
}

#[test]
fn an_exr_output_is_an_openexr_file() {
    let workspace = Workspace::new(&glowing());
    workspace
        .phong(&["render", "scene.toml", "-o", "out/image.exr", "--quiet"])
        .assert()
        .success();
    let bytes = fs::read(workspace.path("out/image.exr")).unwrap();
    // The OpenEXR magic number, 20000630 little-endian.
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01]);
    assert_eq!(workspace.outputs(), ["image.exr"]);
}

/// A scene that would take hours to render: 2048×2048 pixels, 4096 samples each. A command
/// that fails on it within seconds has failed before rendering.
const ENDLESS: &str = "\
[render]
width = 2048
height = 2048
samples = 4096
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
[[objects]]
type = \"sphere\"
center = [0.0, 0.0, 0.0]
radius = 1.0
";

#[test]
fn an_unknown_output_extension_is_an_error_before_rendering() {
    let workspace = Workspace::new(ENDLESS);
    workspace
        .phong(&["render", "scene.toml", "-o", "out/image.jpg"])
        .timeout(Duration::from_secs(60))
        .assert()
        .code(2)
        .stderr(predicate::str::starts_with(
            "error: out/image.jpg: unknown image format \"jpg\"; use .png, .pfm or .exr",
        ));
    assert!(workspace.outputs().is_empty());
}

#[test]
fn a_missing_output_folder_is_an_error_before_rendering() {
    let workspace = Workspace::new(ENDLESS);
    workspace
        .phong(&["render", "scene.toml", "-o", "out/missing/image.png"])
        .timeout(Duration::from_secs(60))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("does not exist"));
    assert!(workspace.outputs().is_empty());
}

#[test]
fn thread_count_does_not_change_a_single_byte() {
    let scene = demo_scene(
        "width = 24\nheight = 16\nsamples = 3",
        0.15,
        r#"
        [materials.plastic]
        kd = [0.7, 0.1, 0.1]
        ks = 0.5
        ns = 32.0
        [materials.mirror]
        kd = 0.05
        kr = 0.8
        "#,
        "plastic",
        "mirror",
    );
    let workspace = Workspace::new(&scene);
    for (threads, name) in [("1", "out/one.png"), ("2", "out/two.png")] {
        workspace
            .phong(&["render", "scene.toml", "-o", name, "--threads", threads])
            .assert()
            .success();
    }
    let one = fs::read(workspace.path("out/one.png")).unwrap();
    let two = fs::read(workspace.path("out/two.png")).unwrap();
    assert_eq!(one, two);
}

// ---------------------------------------------------------------------------------------
// What the program prints
// ---------------------------------------------------------------------------------------

#[test]
fn check_prints_a_summary_of_a_valid_scene() {
    let scene = format!(
        "[render]\nwidth = 4\nheight = 3\n{CAMERA}\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 4.0]\n\
         [[lights]]\ntype = \"spot\"\nposition = [0.0, 5.0, 0.0]\n\
         direction = [0.0, -1.0, 0.0]\ncutoff = 25.0\n\
         [materials.clay]\nkd = 0.5\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
         material = \"clay\"\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n\
         material = \"clay\"\n"
    );
    let workspace = Workspace::new(&scene);
    workspace
        .phong(&["check", "scene.toml"])
        .assert()
        .success()
        .stderr("")
        .stdout(
            predicate::str::starts_with("scene.toml: ok\n")
                .and(predicate::str::contains("render: 4×3"))
                .and(predicate::str::contains("lights: 1 point, 1 spot"))
                .and(predicate::str::contains("materials: clay"))
                .and(predicate::str::contains("objects: 1 sphere, 1 plane")),
        );
    assert!(workspace.outputs().is_empty());
}

#[test]
fn render_help_mentions_every_flag() {
    let workspace = Workspace::new("");
    let assert = workspace.phong(&["render", "--help"]).assert().success();
    let help = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    for flag in [
        "--output",
        "--width",
        "--height",
        "--samples",
        "--model",
        "--viewer",
        "--no-shadows",
        "--threads",
        "--quiet",
        "blinn-phong",
        "infinite",
    ] {
        assert!(help.contains(flag), "no {flag} in:\n{help}");
    }
}

#[test]
fn quiet_prints_nothing() {
    let workspace = Workspace::new(&four_by_four());
    workspace
        .phong(&["render", "scene.toml", "-o", "out/image.png", "--quiet"])
        .assert()
        .success()
        .stdout("")
        .stderr("");
    assert_eq!(workspace.outputs(), ["image.png"]);
}

#[test]
fn without_a_terminal_there_is_no_progress_bar_only_the_summary() {
    // assert_cmd connects stderr to a pipe, not a terminal.
    let workspace = Workspace::new(&four_by_four());
    let assert = workspace
        .phong(&["render", "scene.toml", "-o", "out/image.png"])
        .assert()
        .success()
        .stdout("");
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(
        stderr.starts_with("wrote out/image.png: 4×4, 1 sample,"),
        "{stderr:?}"
    );
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}'),
        "{stderr:?}"
    );
}

// ---------------------------------------------------------------------------------------
// Interruption
// ---------------------------------------------------------------------------------------

#[test]
fn an_interrupted_render_leaves_neither_the_image_nor_a_temporary_file() {
    // A render that takes minutes: 1024×1024 pixels at 512 samples.
    let workspace = Workspace::new(&format!(
        "[render]\nwidth = 1024\nheight = 1024\nsamples = 512\n{CAMERA}\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 5.0]\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n"
    ));
    fs::write(workspace.path("out/image.png"), b"the old image").unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_phong"))
        .current_dir(workspace.root())
        .args(["render", "scene.toml", "-o", "out/image.png"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough for the program to have installed its handler and started rendering.
    std::thread::sleep(Duration::from_millis(1500));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("interrupted; no image was written"),
        "{stderr}"
    );
    // The old file is untouched and nothing else was left beside it.
    assert_eq!(
        fs::read(workspace.path("out/image.png")).unwrap(),
        b"the old image"
    );
    assert_eq!(workspace.outputs(), vec!["image.png".to_owned()]);
}
