//! A small builder of scene-file text: each function gives one table of TOML, ending in a
//! newline, and a scene is those tables joined. Numbers are written as Rust's `{:?}` writes
//! an `f64`, which TOML reads back as the same number (`0.5`, `5.0`, `-1.0`).

/// `[render]` of a `width × height` image; further keys of the table may follow it.
pub fn render_table(width: u32, height: u32) -> String {
    format!("[render]\nwidth = {width}\nheight = {height}\n")
}

/// `[camera]` at `position`, looking at `look_at`; further keys of the table may follow it.
pub fn camera(position: [f64; 3], look_at: [f64; 3]) -> String {
    format!("[camera]\nposition = {position:?}\nlook_at = {look_at:?}\n")
}

/// A point light at `position`; further keys of the light may follow it.
pub fn point_light(position: [f64; 3]) -> String {
    format!("[[lights]]\ntype = \"point\"\nposition = {position:?}\n")
}

/// The spot light of the demo scenes: 5 units above the origin, pointing straight down, a
/// 25° cone with exponent 10.
pub const SPOT_OVERHEAD: &str = "[[lights]]\ntype = \"spot\"\nposition = [0.0, 5.0, 0.0]\n\
                                 direction = [0.0, -1.0, 0.0]\ncutoff = 25.0\nexponent = 10.0\n";

/// A sphere of `material`.
pub fn sphere(center: [f64; 3], radius: f64, material: &str) -> String {
    format!(
        "[[objects]]\ntype = \"sphere\"\ncenter = {center:?}\nradius = {radius:?}\n\
         material = \"{material}\"\n"
    )
}

/// A plane of `material` through `point` with normal `normal`.
pub fn plane(point: [f64; 3], normal: [f64; 3], material: &str) -> String {
    format!(
        "[[objects]]\ntype = \"plane\"\npoint = {point:?}\nnormal = {normal:?}\n\
         material = \"{material}\"\n"
    )
}

/// The objects of the demo scenes: a sphere of radius 0.5 of `sphere_material` resting on
/// the floor `y = 0` of `floor_material`.
pub fn sphere_on_floor(sphere_material: &str, floor_material: &str) -> String {
    sphere([0.0, 0.5, 0.0], 0.5, sphere_material)
        + &plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], floor_material)
}

/// The camera of the demo scenes: at `(0, 1.5, 6)`, looking at the sphere's centre.
pub fn demo_camera() -> String {
    camera([0.0, 1.5, 6.0], [0.0, 0.5, 0.0])
}
