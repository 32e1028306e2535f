//! Golden images: every scene under `examples/`, and the CLI's built-in scene, rendered small
//! and compared with a reference PNG under `tests/golden/`.
//!
//! The references were rendered by this code, looked at by a person, and committed. A change
//! to any part of the renderer that moves a pixel by more than one 8-bit level shows up
//! here, with the scene's name, the largest error, where it is, and how many pixels moved.
//!
//! - `cargo test --test golden` compares. On a mismatch it writes
//!   `target/golden/<name>.actual.png` (what the code renders now) and
//!   `target/golden/<name>.diff.png` (the reference dimmed, with every pixel over the
//!   tolerance in red), so that the change can be looked at.
//! - `PHONG_BLESS=1 cargo test --test golden` (re)writes the references from the current
//!   code. Look at them before committing them.
//!
//! Each scene renders at 64×48 whatever its `[render]` table says (the other settings,
//! samples included, are the file's), so the references stay a few kilobytes each.

use std::fs;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use phong::Framebuffer;
use phong::io::scene_file::parse_scene;
use phong::render::{RenderControl, render};
use phong::scene::Scene;

/// The size every golden image is rendered at.
const WIDTH: u32 = 64;
const HEIGHT: u32 = 48;

/// The largest difference, in 8-bit levels per channel, that still counts as equal: one
/// level absorbs the last-bit differences of `powf`, `tan` and `sqrt` between platforms.
const TOLERANCE: u8 = 1;

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The root of the workspace, two folders above `crates/phong`.
fn workspace_dir() -> PathBuf {
    let manifest = manifest_dir();
    manifest
        .parent()
        .and_then(Path::parent)
        .expect("crates/phong sits two folders below the workspace root")
        .to_owned()
}

/// `examples/` at the root of the workspace.
fn examples_dir() -> PathBuf {
    workspace_dir().join("examples")
}

fn references_dir() -> PathBuf {
    manifest_dir().join("tests/golden")
}

/// Where the actual and diff images of a failed comparison go: `target/golden/`.
fn failures_dir() -> PathBuf {
    let target = option_env!("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_dir().join("target"));
    target.join("golden")
}

fn blessing() -> bool {
    std::env::var_os("PHONG_BLESS").is_some_and(|value| value != "0" && !value.is_empty())
}

/// The scene files of `examples/`, by name, sorted. Hidden files (the render script's
/// temporary copies) are skipped.
fn example_scenes() -> Vec<(String, PathBuf)> {
    let dir = examples_dir();
    let mut scenes: Vec<(String, PathBuf)> = fs::read_dir(&dir)
        .unwrap_or_else(|error| panic!("cannot list {}: {error}", dir.display()))
        .map(|entry| entry.expect("a readable folder entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .filter_map(|path| {
            let name = path.file_stem()?.to_str()?.to_owned();
            (!name.starts_with('.')).then_some((name, path))
        })
        .collect();
    scenes.sort();
    scenes
}

/// The scene of `text`, rendered at [`WIDTH`]×[`HEIGHT`].
fn render_small(text: &str, file: &str) -> Framebuffer {
    let mut scene: Scene = parse_scene(text, file).unwrap_or_else(|error| panic!("{error}"));
    scene.settings.width = WIDTH;
    scene.settings.height = HEIGHT;
    let (image, _stats) = render(&scene, RenderControl::default()).expect("nothing cancels it");
    image
}

/// An 8-bit RGB image: width, height and the bytes, row by row from the top.
struct Rgb8 {
    width: u32,
    height: u32,
    bytes: Vec<u8>,
}

fn read_png(path: &Path) -> Result<Rgb8, String> {
    let bytes =
        fs::read(path).map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    let decoder = png::Decoder::new(Cursor::new(bytes));
    let mut reader = decoder
        .read_info()
        .map_err(|error| format!("{}: not a PNG: {error}", path.display()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| format!("{}: image too large", path.display()))?;
    let mut pixels = vec![0; size];
    let info = reader
        .next_frame(&mut pixels)
        .map_err(|error| format!("{}: cannot decode: {error}", path.display()))?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return Err(format!(
            "{}: expected 8-bit RGB, found {:?} {:?}",
            path.display(),
            info.color_type,
            info.bit_depth
        ));
    }
    pixels.truncate(info.buffer_size());
    Ok(Rgb8 {
        width: info.width,
        height: info.height,
        bytes: pixels,
    })
}

fn write_png(path: &Path, width: u32, height: u32, bytes: &[u8]) {
    let file = fs::File::create(path)
        .unwrap_or_else(|error| panic!("cannot create {}: {error}", path.display()));
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().expect("a valid PNG header");
    writer.write_image_data(bytes).expect("the PNG is written");
    writer.finish().expect("the PNG is finished");
}

/// How an actual image differs from its reference.
#[derive(Debug, Default, PartialEq)]
struct Difference {
    /// The largest difference of one channel, in 8-bit levels.
    max_error: u8,
    /// The pixel `(x, y)` where it was first found.
    max_at: (u32, u32),
    /// Pixels where some channel differs at all.
    differing: usize,
    /// Pixels where some channel differs by more than [`TOLERANCE`].
    over_tolerance: usize,
}

/// Compares two images of the same size, pixel by pixel.
fn compare(actual: &[u8], reference: &[u8], width: u32) -> Difference {
    let mut difference = Difference::default();
    for (i, (a, r)) in actual
        .chunks_exact(3)
        .zip(reference.chunks_exact(3))
        .enumerate()
    {
        let error = a
            .iter()
            .zip(r)
            .map(|(a, r)| a.abs_diff(*r))
            .max()
            .unwrap_or(0);
        if error > 0 {
            difference.differing += 1;
        }
        if error > TOLERANCE {
            difference.over_tolerance += 1;
        }
        if error > difference.max_error {
            difference.max_error = error;
            difference.max_at = (i as u32 % width, i as u32 / width);
        }
    }
    difference
}

/// The diff image: the reference at a quarter of its brightness, and in pure red every
/// pixel whose error is over the tolerance.
fn diff_image(actual: &[u8], reference: &[u8]) -> Vec<u8> {
    actual
        .chunks_exact(3)
        .zip(reference.chunks_exact(3))
        .flat_map(|(a, r)| {
            let over = a.iter().zip(r).any(|(a, r)| a.abs_diff(*r) > TOLERANCE);
            if over {
                [255, 0, 0]
            } else {
                [r[0] / 4, r[1] / 4, r[2] / 4]
            }
        })
        .collect()
}

/// Renders the scene `text` small and checks it against `tests/golden/<name>.png`, or
/// blesses it. Returns a description of the failure, if any.
fn check_golden(name: &str, text: &str, file: &str) -> Result<(), String> {
    let image = render_small(text, file);
    let reference_path = references_dir().join(format!("{name}.png"));
    if blessing() {
        fs::create_dir_all(references_dir()).expect("tests/golden can be created");
        phong::output::save(&image, &reference_path)
            .unwrap_or_else(|error| panic!("cannot bless {name}: {error}"));
        return Ok(());
    }
    let reference = read_png(&reference_path).map_err(|error| {
        format!("{name}: {error}\n  (new scene? run `PHONG_BLESS=1 cargo test --test golden`)")
    })?;
    if (reference.width, reference.height) != (WIDTH, HEIGHT) {
        return Err(format!(
            "{name}: the reference is {}×{}, the render {WIDTH}×{HEIGHT}",
            reference.width, reference.height
        ));
    }
    let actual = image.encoded_bytes();
    let difference = compare(actual, &reference.bytes, WIDTH);
    let failures = failures_dir();
    let actual_path = failures.join(format!("{name}.actual.png"));
    let diff_path = failures.join(format!("{name}.diff.png"));
    if difference.over_tolerance == 0 {
        // Images of an earlier failure would only mislead now.
        let _ = fs::remove_file(&actual_path);
        let _ = fs::remove_file(&diff_path);
        return Ok(());
    }
    fs::create_dir_all(&failures).expect("target/golden can be created");
    write_png(&actual_path, WIDTH, HEIGHT, actual);
    write_png(
        &diff_path,
        WIDTH,
        HEIGHT,
        &diff_image(actual, &reference.bytes),
    );
    let (x, y) = difference.max_at;
    Err(format!(
        "{name}: differs from {reference}\n  \
         max error {max} levels (tolerance {TOLERANCE}) at pixel ({x}, {y})\n  \
         {over} of {total} pixels over the tolerance, {differing} differ at all\n  \
         actual: {actual}\n  diff:   {diff}",
        reference = reference_path.display(),
        max = difference.max_error,
        over = difference.over_tolerance,
        total = WIDTH * HEIGHT,
        differing = difference.differing,
        actual = actual_path.display(),
        diff = diff_path.display(),
    ))
}

#[test]
fn every_example_scene_matches_its_golden_image() {
    let scenes = example_scenes();
    // The README promises at least these; a missing folder must not pass as "nothing differs".
    assert!(
        scenes.len() >= 6,
        "expected at least six scenes in {}, found {}",
        examples_dir().display(),
        scenes.len()
    );
    let failures: Vec<String> = scenes
        .iter()
        .filter_map(|(name, path)| {
            let text = fs::read_to_string(path)
                .unwrap_or_else(|error| panic!("cannot read {}: {error}", path.display()));
            check_golden(name, &text, &path.display().to_string()).err()
        })
        .collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn the_built_in_scene_matches_its_golden_image() {
    let path = workspace_dir().join("crates/phong-cli/src/builtin.toml");
    let text = fs::read_to_string(&path)
        .unwrap_or_else(|error| panic!("cannot read {}: {error}", path.display()));
    if let Err(failure) = check_golden("builtin", &text, "<built-in scene>") {
        panic!("\n{failure}");
    }
}

#[test]
fn every_golden_image_belongs_to_a_scene() {
    // A reference whose scene was renamed or removed would otherwise linger unchecked.
    let mut names: Vec<String> = example_scenes().into_iter().map(|(name, _)| name).collect();
    names.push("builtin".into());
    // No folder means no references, hence no orphans (the other tests report them missing).
    let Ok(entries) = fs::read_dir(references_dir()) else {
        return;
    };
    let orphans: Vec<String> = entries
        .map(|entry| entry.expect("a readable folder entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "png"))
        .filter_map(|path| path.file_stem()?.to_str().map(str::to_owned))
        .filter(|name| !names.contains(name))
        .collect();
    assert!(
        orphans.is_empty(),
        "golden images without a scene: {orphans:?}"
    );
}

#[test]
fn the_comparison_counts_pixels_and_finds_the_largest_error() {
    // Three pixels: equal; off by 1 in green (within tolerance); off by 5 in blue.
    let reference = [10, 20, 30, 10, 20, 30, 10, 20, 30];
    let actual = [10, 20, 30, 10, 21, 30, 10, 20, 25];
    let difference = compare(&actual, &reference, 3);
    assert_eq!(
        difference,
        Difference {
            max_error: 5,
            max_at: (2, 0),
            differing: 2,
            over_tolerance: 1,
        }
    );
    // The diff image: dimmed reference (10/4 = 2, 20/4 = 5, 30/4 = 7) except the red pixel.
    assert_eq!(
        diff_image(&actual, &reference),
        [2, 5, 7, 2, 5, 7, 255, 0, 0]
    );
}

#[cfg(feature = "parallel")]
#[test]
fn the_thread_count_does_not_change_a_single_bit() {
    // The render is deterministic per pixel, so one thread and four threads must agree
    // exactly, in the linear values and in the bytes.
    let path = examples_dir().join("shadows-and-mirror.toml");
    let text = fs::read_to_string(&path).expect("the mirror example exists");
    let on_threads = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
            .install(|| render_small(&text, "shadows-and-mirror.toml"))
    };
    let one = on_threads(1);
    let four = on_threads(4);
    assert_eq!(one.encoded_bytes(), four.encoded_bytes());
    let bits = |image: &Framebuffer| -> Vec<u32> {
        image
            .linear_pixels()
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&one), bits(&four));
}
