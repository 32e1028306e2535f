//! The whole path: parse a scene, shrink it to at most 8 × 8 pixels, 2 samples and depth 3,
//! render it, and check every linear pixel is finite and not negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use phong::io::scene_file::parse_scene_with;
use phong::render::{RenderControl, render};
use phong::scene::{Limits, RenderOverrides};

mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let limits = Limits::default();
    let Ok(mut scene) = parse_scene_with(text, "fuzz.toml", &common::options(limits)) else {
        return;
    };
    let settings = &scene.settings;
    let overrides = RenderOverrides {
        width: Some(settings.width.min(8)),
        height: Some(settings.height.min(8)),
        samples: Some(settings.samples.min(2)),
        ..RenderOverrides::default()
    };
    scene
        .apply_overrides(&overrides, &limits)
        .expect("smaller settings are within the limits");
    scene.settings.max_depth = scene.settings.max_depth.min(3);
    let (image, _stats) = render(&scene, RenderControl::default()).expect("nothing cancels");
    for (i, pixel) in image.linear_pixels().iter().enumerate() {
        assert!(
            pixel.iter().all(|c| c.is_finite() && *c >= 0.0),
            "pixel {i} is {pixel:?}"
        );
    }
});
