//! What several of this folder's test files share: the proptest strategies of random scenes
//! ([`strategies`]), a builder of scene-file text ([`scene_text`]) and the render helper
//! below.
//!
//! Each test file is its own crate and uses only part of this module, so the parts another
//! file uses are dead code in this one: hence the `allow`.
#![allow(dead_code)]

pub mod scene_text;
pub mod strategies;

use phong::image::Framebuffer;
use phong::render::{RenderControl, render};
use phong::scene::Scene;

/// Renders `scene` with the default control (all threads, nothing to cancel it).
pub fn render_scene(scene: &Scene) -> Framebuffer {
    render(scene, RenderControl::default())
        .expect("nothing cancels this render")
        .0
}
