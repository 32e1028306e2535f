//! SPEC §2: "the same scene gives the same image, bit for bit, on any thread count".
//!
//! The scene has a bit of everything whose evaluation order could leak into the result:
//! three kinds of light, shadows, mirrors that see each other, and several samples per pixel.

use phong::image::Framebuffer;
use phong::io::parse_scene;
use phong::render::{RenderControl, render};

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
