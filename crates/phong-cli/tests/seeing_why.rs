//! The commands that show why a pixel looks as it does: `explain`, `render --aov`, `plot`,
//! `sweep`, and the warnings of `check` and `render`.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;

mod common;

/// The demo scene, 32 × 24, with a red sphere and mirrors to depth 2.
fn scene_text() -> String {
    common::demo_scene(
        "width = 32\nheight = 24\nmax_depth = 2",
        0.2,
        r#"
[materials.red]
kd = [0.6, 0.1, 0.1]
ks = 0.4
ns = 32.0

[materials.mirror]
kd = 0.05
ks = 0.4
ns = 200.0
kr = 0.5
"#,
        "red",
        "mirror",
    )
}

fn phong() -> Command {
    Command::cargo_bin("phong").unwrap()
}

fn scene_in(folder: &Path, text: &str) -> PathBuf {
    let path = folder.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Width, height and RGB8 pixels of a PNG file.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    pixels.truncate(info.buffer_size());
    (info.width, info.height, pixels)
}

/// Width, height and the f32 values of a PFM file, rows from the top.
fn read_pfm(path: &Path) -> (u32, u32, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    let mut lines = bytes.splitn(4, |&b| b == b'\n');
    assert_eq!(lines.next().unwrap(), b"PF");
    let size = String::from_utf8(lines.next().unwrap().to_vec()).unwrap();
    let (w, h) = size.split_once(' ').unwrap();
    let (w, h): (u32, u32) = (w.parse().unwrap(), h.parse().unwrap());
    assert_eq!(lines.next().unwrap(), b"-1.0");
    let data: Vec<f32> = lines
        .next()
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // PFM rows go bottom to top.
    let row = w as usize * 3;
    let top_down = data.chunks_exact(row).rev().flatten().copied().collect();
    (w, h, top_down)
}

#[test]
fn explain_prints_the_computation_and_the_value_of_the_rendered_pixel() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    let image = folder.path().join("out.png");
    phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&image)
        .arg("-q")
        .assert()
        .success();
    let (width, _, pixels) = read_png(&image);
    for (x, y) in [(16, 12), (16, 20), (2, 2), (25, 18)] {
        let output = phong()
            .args(["explain"])
            .arg(&scene)
            .args(["--pixel", &format!("{x},{y}"), "--json"])
            .output()
            .unwrap();
        assert!(output.status.success());
        let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        assert_eq!(json["pixel"], serde_json::json!([x, y]));
        let at = (y as usize * width as usize + x as usize) * 3;
        assert_eq!(
            json["encoded"],
            serde_json::json!(pixels[at..at + 3]),
            "({x}, {y})"
        );
    }
    phong()
        .arg("explain")
        .arg(&scene)
        .args(["--pixel", "16,20"])
        .assert()
        .success()
        .stdout(predicate::str::contains("N·L = "))
        .stdout(predicate::str::contains("V·R = "))
        .stdout(predicate::str::contains("mirror ray (depth 1)"))
        .stdout(predicate::str::contains(
            "8-bit (linear): floor(255·I + 0.5) = [",
        ));
}

#[test]
fn explain_refuses_a_pixel_outside_the_image_and_a_malformed_pixel() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    phong()
        .arg("explain")
        .arg(&scene)
        .args(["--pixel", "32,0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("outside the 32×24 image"));
    phong()
        .arg("explain")
        .arg(&scene)
        .args(["--pixel", "a,b"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("is not X,Y"));
}

#[test]
fn float_aovs_are_written_beside_the_image_and_add_up_exactly_to_it() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    let out = folder.path().join("out.pfm");
    phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args([
            "-q",
            "--aov",
            "ambient,diffuse,specular,mirror,emission,normal,depth,shadow,lights,gates",
        ])
        .assert()
        .success();
    let (w, h, image) = read_pfm(&out);
    assert_eq!((w, h), (32, 24));
    let terms: Vec<Vec<f32>> = ["emission", "ambient", "diffuse", "specular", "mirror"]
        .iter()
        .map(|t| read_pfm(&folder.path().join(format!("out.{t}.pfm"))).2)
        .collect();
    for (i, &value) in image.iter().enumerate() {
        let sum = terms.iter().fold(0.0f32, |sum, term| sum + term[i]);
        assert_eq!(sum, value, "value {i}");
    }
    for name in [
        "normal", "depth", "shadow", "light0", "light1", "gates0", "gates1",
    ] {
        assert!(
            folder.path().join(format!("out.{name}.pfm")).exists(),
            "{name}"
        );
    }
}

#[test]
fn png_aovs_have_the_image_size_and_the_image_is_the_plain_render() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    let plain = folder.path().join("plain.png");
    let out = folder.path().join("out.png");
    phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&plain)
        .arg("-q")
        .assert()
        .success();
    phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(["-q", "--aov", "diffuse,gates"])
        .assert()
        .success();
    assert_eq!(read_png(&plain), read_png(&out));
    for name in ["diffuse", "gates0", "gates1"] {
        let (w, h, _) = read_png(&folder.path().join(format!("out.{name}.png")));
        assert_eq!((w, h), (32, 24));
    }
    phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(folder.path().join("bad.png"))
        .args(["--aov", "glow"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown term \"glow\""));
    assert!(!folder.path().join("bad.png").exists());
}

#[test]
fn plot_lobe_writes_a_png_and_an_svg() {
    let folder = tempfile::tempdir().unwrap();
    let png_path = folder.path().join("lobe.png");
    phong()
        .args(["plot", "lobe", "--ns", "1,10,50,200", "-o"])
        .arg(&png_path)
        .assert()
        .success();
    let (w, h, pixels) = read_png(&png_path);
    assert_eq!((w, h), (1200, 560));
    // Not blank: curves and text leave non-white pixels.
    assert!(pixels.iter().filter(|&&v| v < 128).count() > 1000);
    let svg = folder.path().join("lobe.svg");
    phong()
        .args(["plot", "lobe", "--model", "blinn-phong", "-o"])
        .arg(&svg)
        .assert()
        .success();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("ns = 200"));
}

#[test]
fn plot_row_writes_the_terms_of_one_row() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    let out = folder.path().join("row.png");
    phong()
        .args(["plot", "row"])
        .arg(&scene)
        .args(["--y", "12", "-o"])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(read_png(&out).0, 1000);
    phong()
        .args(["plot", "row"])
        .arg(&scene)
        .args(["--y", "24", "-o"])
        .arg(folder.path().join("no.png"))
        .assert()
        .code(2);
}

#[test]
fn sweep_writes_a_sheet_with_one_cell_per_combination() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(folder.path(), &scene_text());
    let out = folder.path().join("sheet.png");
    phong()
        .arg("sweep")
        .arg(&scene)
        .args([
            "--set",
            "materials.red.ns=1,10,100,1000",
            "--set",
            "render.model=phong,blinn-phong",
            "-o",
        ])
        .arg(&out)
        .assert()
        .success();
    let (w, h, _) = read_png(&out);
    // 4 columns and 2 rows of 32×24 images (cells widened to their labels), with gaps of 8
    // and two 20-pixel label lines under each image.
    assert!(w >= 4 * (32 + 8) + 8, "{w}");
    assert_eq!(h, 2 * (24 + 2 * 20 + 8 + 8) + 8);
    // A vector key, and a bad value that the scene parser rejects with its location.
    phong()
        .arg("sweep")
        .arg(&scene)
        .args(["--set", "lights.0.intensity=[1, 0, 0],[0, 0, 1]", "-o"])
        .arg(folder.path().join("lights.png"))
        .assert()
        .success();
    phong()
        .arg("sweep")
        .arg(&scene)
        .args(["--set", "materials.red.ns=-1", "-o"])
        .arg(folder.path().join("bad.png"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("materials.red.ns"));
}

#[test]
fn check_and_render_warn_once_about_pitfalls() {
    let folder = tempfile::tempdir().unwrap();
    let scene = scene_in(
        folder.path(),
        &scene_text().replace("ns = 32.0", "ns = 0.0"),
    );
    phong()
        .arg("check")
        .arg(&scene)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "warning: materials.red.ns: ns = 0",
        ));
    let output = phong()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(folder.path().join("o.png"))
        .arg("-q")
        .output()
        .unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(
        stderr.matches("materials.red.ns: ns = 0").count(),
        1,
        "{stderr}"
    );
    let clean = scene_in(folder.path(), &scene_text());
    phong()
        .arg("check")
        .arg(&clean)
        .assert()
        .success()
        .stderr(predicate::str::contains("warning").not());
}
