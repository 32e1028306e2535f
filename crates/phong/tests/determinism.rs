//! SPEC §2: "the same scene gives the same image, bit for bit, on any thread count".
//!
//! The scene has a bit of everything whose evaluation order could leak into the result:
//! three kinds of light, shadows, mirrors that see each other, and several samples per pixel.

use phong::image::{Framebuffer, PngStream};
use phong::io::parse_scene;
use phong::render::{Cancelled, RenderControl, render, render_rows};
use std::sync::atomic::Ordering;

mod common;
use common::scene_text::{SPOT_OVERHEAD, demo_camera, plane, point_light, render_table, sphere};

/// The scene, with `samples` rays per pixel.
fn scene_text(samples: u32) -> String {
    format!(
        r#"
{render}samples = {samples}
max_depth = 3
background = [0.1, 0.2, 0.3]

{camera}fov_y = 50.0

[ambient]
intensity = 0.15

{key_light}attenuation = [1.0, 0.05, 0.01]

[[lights]]
type = "directional"
direction = [-1.0, -1.0, -0.5]
intensity = [0.4, 0.3, 0.2]

{SPOT_OVERHEAD}
[materials.red_plastic]
kd = [0.7, 0.1, 0.1]
ks = 0.5
ns = 32.0

[materials.mirror]
kd = 0.05
ks = 0.8
ns = 200.0
kr = 0.8

{red}{mirror}{floor}"#,
        render = render_table(24, 16),
        camera = demo_camera(),
        key_light = point_light([4.0, 6.0, 5.0]),
        red = sphere([-0.7, 0.5, 0.0], 0.5, "red_plastic"),
        mirror = sphere([0.7, 0.5, 0.2], 0.5, "mirror"),
        floor = plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], "mirror"),
    )
}

/// Renders the scene with `samples` rays per pixel on a pool of `threads` threads.
fn render_on(threads: usize, samples: u32) -> Framebuffer {
    let scene = parse_scene(&scene_text(samples), "determinism.toml").unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| render(&scene, RenderControl::default()))
        .unwrap()
        .0
}

/// Asserts that two images are the same bit for bit, linear values and 8-bit values alike.
#[track_caller]
fn assert_bit_identical(one: &Framebuffer, other: &Framebuffer) {
    let bits = |image: &Framebuffer| -> Vec<u32> {
        image
            .linear_pixels()
            .iter()
            .flatten()
            .map(|channel| channel.to_bits())
            .collect()
    };
    assert_eq!(bits(one), bits(other), "linear values differ");
    assert_eq!(
        one.encoded_bytes(),
        other.encoded_bytes(),
        "8-bit values differ"
    );
}

#[test]
fn one_and_two_threads_give_the_same_image_with_one_sample() {
    let single = render_on(1, 1);
    assert_bit_identical(&single, &render_on(2, 1));
    // The scene is not trivially uniform: the test would mean little on a flat image.
    let first = single.encoded(0, 0);
    assert!((0..16).any(|y| (0..24).any(|x| single.encoded(x, y) != first)));
}

#[test]
fn one_and_two_threads_give_the_same_image_with_five_samples() {
    assert_bit_identical(&render_on(1, 5), &render_on(2, 5));
}

#[test]
fn many_threads_give_the_same_image_as_one() {
    // More threads than rows of work per thread: every row may land on another thread.
    assert_bit_identical(&render_on(1, 5), &render_on(7, 5));
}

#[test]
fn a_render_for_a_png_alone_has_the_same_eight_bit_values() {
    // `eight_bit_only` skips the linear buffer; the 8-bit values must not change, and the
    // image must say it has no linear values rather than hand out zeros as if it had.
    let scene = parse_scene(&scene_text(1), "determinism.toml").unwrap();
    let control = RenderControl {
        eight_bit_only: true,
        ..RenderControl::default()
    };
    let (png_only, _) = render(&scene, control).unwrap();
    let full = render_on(2, 1);
    assert_eq!(png_only.encoded_bytes(), full.encoded_bytes());
    assert!(full.has_linear());
    assert!(!png_only.has_linear());
    assert!(png_only.write_pfm(Vec::new()).is_err());
    assert!(
        png_only
            .write_exr(std::io::Cursor::new(Vec::new()))
            .is_err()
    );
    let mut png = Vec::new();
    png_only.write_png(&mut png).unwrap();
    let mut same = Vec::new();
    full.write_png(&mut same).unwrap();
    assert_eq!(png, same);
}

/// What a rows hook was handed: the bytes in order and the number of calls, checking that
/// no two calls overlap and that each hands whole rows of `width` pixels.
#[derive(Default)]
struct RowsReceived {
    bytes: std::sync::Mutex<Vec<u8>>,
    calls: std::sync::atomic::AtomicUsize,
    inside: std::sync::atomic::AtomicBool,
}

impl RowsReceived {
    fn take(&self, rows: &[u8], width: u32) {
        assert!(
            !self.inside.swap(true, Ordering::SeqCst),
            "two calls at once"
        );
        assert_eq!(rows.len() % (3 * width as usize), 0);
        self.bytes.lock().unwrap().extend_from_slice(rows);
        self.calls.fetch_add(1, Ordering::SeqCst);
        self.inside.store(false, Ordering::SeqCst);
    }

    fn into_parts(self) -> (Vec<u8>, usize) {
        (self.bytes.into_inner().unwrap(), self.calls.into_inner())
    }
}

#[test]
fn rows_in_order_hands_on_every_row_once_from_the_top_down() {
    let mut scene = parse_scene(&scene_text(1), "determinism.toml").unwrap();
    // Many bands of eight rows, so that threads finish them out of order.
    scene.settings.height = 203;
    for threads in [1, 2, 7] {
        let received = RowsReceived::default();
        let hook = |rows: &[u8]| received.take(rows, scene.settings.width);
        let control = RenderControl {
            rows_in_order: Some(&hook),
            ..RenderControl::default()
        };
        let (image, _) = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&scene, control))
            .unwrap();
        let (bytes, calls) = received.into_parts();
        assert_eq!(bytes, image.encoded_bytes());
        assert_eq!(calls, 203usize.div_ceil(8), "{threads} threads");
    }
}

#[test]
fn a_render_of_rows_alone_hands_on_the_rows_of_the_image() {
    let mut scene = parse_scene(&scene_text(1), "determinism.toml").unwrap();
    // Many bands of eight rows, the last one short, so that threads finish them out of
    // order and band buffers are handed back and used again.
    scene.settings.height = 203;
    let (image, image_stats) = render(&scene, RenderControl::default()).unwrap();
    for threads in [1, 2, 7] {
        let received = RowsReceived::default();
        let hook = |rows: &[u8]| received.take(rows, scene.settings.width);
        let stats = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_rows(&scene, RenderControl::default(), &hook))
            .unwrap();
        assert_eq!(stats, image_stats, "{threads} threads");
        let (bytes, calls) = received.into_parts();
        assert_eq!(bytes, image.encoded_bytes());
        assert_eq!(calls, 203usize.div_ceil(8));
    }
}

#[test]
fn a_cancelled_render_of_rows_stops_handing_them_on() {
    let mut scene = parse_scene(&scene_text(1), "determinism.toml").unwrap();
    scene.settings.height = 203;
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    // The first band handed on cancels the rest.
    let hook = |_: &[u8]| {
        calls.fetch_add(1, Ordering::SeqCst);
        cancel.store(true, Ordering::SeqCst);
    };
    let control = RenderControl {
        cancel: Some(&cancel),
        ..RenderControl::default()
    };
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let result = one_thread.install(|| render_rows(&scene, control, &hook));
    assert_eq!(result, Err(Cancelled));
    assert_eq!(calls.into_inner(), 1, "no band after the cancel");
}

#[test]
fn a_png_encoded_row_by_row_has_the_pixels_of_one_encoded_at_the_end() {
    let mut scene = parse_scene(&scene_text(1), "determinism.toml").unwrap();
    scene.settings.height = 61;
    let stream = std::sync::Mutex::new(PngStream::new(scene.settings.width, 61).unwrap());
    let hook = |rows: &[u8]| stream.lock().unwrap().write_rows(rows);
    let control = RenderControl {
        rows_in_order: Some(&hook),
        ..RenderControl::default()
    };
    let (image, _) = render(&scene, control).unwrap();
    let streamed = stream.into_inner().unwrap().finish().unwrap();
    let mut at_the_end = Vec::new();
    image.write_png(&mut at_the_end).unwrap();
    assert_eq!(decode_png(&streamed), decode_png(&at_the_end));
    assert_eq!(decode_png(&streamed).0, image.encoded_bytes());
}

#[test]
fn a_png_stream_missing_rows_is_an_error() {
    let mut stream = PngStream::new(4, 3).unwrap();
    stream.write_rows(&[0; 3 * 4 * 2]);
    assert!(stream.finish().is_err());
}

/// The 8-bit RGB values of a PNG, and its size.
fn decode_png(bytes: &[u8]) -> (Vec<u8>, u32, u32) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    (pixels, info.width, info.height)
}
