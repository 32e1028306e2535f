//! The scene file: TOML parsing and validation must give a scene or a located error, never
//! a panic, whatever the text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use phong::io::scene_file::parse_scene_with;
use phong::scene::Limits;

mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_scene_with(text, "fuzz.toml", &common::options(Limits::default())) {
        Ok(scene) => {
            // A valid scene respects the limits it was read under.
            Limits::default()
                .check(&scene.settings)
                .expect("an accepted scene is within its limits");
        }
        Err(error) => {
            // Every error names a place inside the text.
            let location = &error.location;
            assert!(location.line >= 1 && location.column >= 1, "{error}");
            let _ = error.to_string();
        }
    }
});
