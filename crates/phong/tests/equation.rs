//! End-to-end checks of SPEC §1 (the illumination model) and §2 (camera and pixels).
//!
//! Every test parses a tiny TOML scene, renders it through the public API and compares the
//! linear value (`linear(x, y)`) and the 8-bit value (`encoded(x, y)`) with numbers worked
//! out by hand from the contract's equations; the working is in the comments.
//!
//! Most scenes share one set-up, "the facing plane": a 1×1 image seen from `(0, 0, 5)`
//! looking at the origin, so that the only ray is the camera's forward `d = (0, 0, −1)`.
//! It meets the plane `z = 0` (normal `N = (0, 0, 1)`) at `p = (0, 0, 0)`, with
//! `V = −d = (0, 0, 1)`. Values are chosen so that `255·I` never lies near `k + ½`,
//! where the rounding of `floor(255·I + 0.5)` would hang on the last bit.

use phong::image::Framebuffer;
use phong::io::parse_scene;
use phong::render::{RenderControl, RenderStats, render, sample_offset, trace};
use phong::scene::Scene;

/// Parses `text`, panicking with the scene error's message if it is invalid.
fn scene_from(text: &str) -> Scene {
    parse_scene(text, "test.toml").unwrap_or_else(|error| panic!("{error}\n{text}"))
}

fn render_text(text: &str) -> Framebuffer {
    render(&scene_from(text), RenderControl::default())
        .expect("nothing cancels this render")
        .0
}

/// The facing plane's scene: `[render]` of a 1×1 image with `render_keys` added, the camera
/// at `(0, 0, 5)` looking at the origin, then `rest` (lights, materials, objects).
fn facing(render_keys: &str, rest: &str) -> String {
    format!(
        "[render]\nwidth = 1\nheight = 1\n{render_keys}\n\
         [camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n{rest}"
    )
}

/// The `[ambient]` table with intensity `intensity` (a TOML scalar or triple).
fn ambient(intensity: &str) -> String {
    format!("[ambient]\nintensity = {intensity}")
}

/// The plane `z = 0` with normal `(0, 0, 1)` and material `m`.
const FACING_PLANE: &str = r#"
[[objects]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "m"
"#;

/// Renders the facing plane's scene with material `m` given by `material` (the body of
/// `[materials.m]`) and returns its only pixel.
fn facing_plane(render_keys: &str, lights: &str, material: &str) -> Framebuffer {
    render_text(&facing(
        render_keys,
        &format!("{lights}\n[materials.m]\n{material}\n{FACING_PLANE}"),
    ))
}

/// Asserts the linear value of pixel `(x, y)` within 1e-6 (it is stored as `f32`).
#[track_caller]
fn assert_linear(image: &Framebuffer, x: u32, y: u32, expected: [f64; 3]) {
    let actual = image.linear(x, y);
    for channel in 0..3 {
        assert!(
            (f64::from(actual[channel]) - expected[channel]).abs() < 1e-6,
            "pixel ({x}, {y}): linear {actual:?}, expected {expected:?}"
        );
    }
}

/// Asserts both the linear and the 8-bit value of pixel `(x, y)`.
#[track_caller]
fn assert_pixel(image: &Framebuffer, x: u32, y: u32, linear: [f64; 3], encoded: [u8; 3]) {
    assert_linear(image, x, y, linear);
    assert_eq!(image.encoded(x, y), encoded, "pixel ({x}, {y}): encoded");
}

/// Asserts a grey pixel: the same value in all three channels.
#[track_caller]
fn assert_grey(image: &Framebuffer, x: u32, y: u32, linear: f64, encoded: u8) {
    assert_pixel(image, x, y, [linear; 3], [encoded; 3]);
}

// ---------------------------------------------------------------------------------------
// Ambient, emission, coefficients
// ---------------------------------------------------------------------------------------

#[test]
fn ambient_reflectance_defaults_to_the_diffuse_coefficient() {
    // No lights: I = ka·Ia with ka = kd = (0.4, 0.8, 1.0) and Ia = 0.5 → (0.2, 0.4, 0.5).
    // 8-bit: floor(51.0 + 0.5) = 51, floor(102.0 + 0.5) = 102, floor(127.5 + 0.5) = 128.
    let image = facing_plane("", &ambient("0.5"), "kd = [0.4, 0.8, 1.0]");
    assert_pixel(&image, 0, 0, [0.2, 0.4, 0.5], [51, 102, 128]);
}

#[test]
fn an_explicit_ka_replaces_kd_in_the_ambient_term() {
    // I = ka·Ia = (0.5, 0.25, 0.0)·(0.8, 0.8, 0.4) = (0.4, 0.2, 0.0); kd = 0.9 plays no part.
    // 8-bit: floor(102.0 + 0.5) = 102, floor(51.0 + 0.5) = 51, 0.
    let image = facing_plane(
        "",
        &ambient("[0.8, 0.8, 0.4]"),
        "kd = 0.9\nka = [0.5, 0.25, 0.0]",
    );
    assert_pixel(&image, 0, 0, [0.4, 0.2, 0.0], [102, 51, 0]);
}

#[test]
fn no_ambient_table_means_no_ambient_light() {
    // [ambient] absent: Ia = 0, so with no lights I = ka·0 = 0.
    let image = facing_plane("", "", "kd = 0.8");
    assert_grey(&image, 0, 0, 0.0, 0);
}

#[test]
fn emission_is_added_whatever_the_lights() {
    // I = ke + ka·Ia = (0.2, 0.4, 0.0) + 0.2·1 = (0.4, 0.6, 0.2).
    // 8-bit: floor(102.0 + 0.5) = 102, floor(153.0 + 0.5) = 153, floor(51.0 + 0.5) = 51.
    let image = facing_plane("", &ambient("1.0"), "kd = 0.2\nke = [0.2, 0.4, 0.0]");
    assert_pixel(&image, 0, 0, [0.4, 0.6, 0.2], [102, 153, 51]);
}

/// A directional light straight down the view axis onto the facing plane:
/// `L = −direction = (0, 0, 1) = N = V`, so `N·L = 1` and `R = N`, `V·R = 1`.
const HEAD_ON_DIRECTIONAL: &str =
    "[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]";

#[test]
fn rgb_coefficients_and_intensities_multiply_per_channel() {
    // N·L = 1 and spec = (V·R)^1 = 1, so I = Il·(kd + ks):
    // Il = (1.0, 0.5, 0.25), kd = (0.4, 0.8, 0.8), ks = (0.2, 0.0, 0.8)
    // diffuse = (0.4, 0.4, 0.2), specular = (0.2, 0.0, 0.2), I = (0.6, 0.4, 0.4).
    // 8-bit: floor(153.0 + 0.5) = 153, floor(102.0 + 0.5) = 102.
    let light = format!("{HEAD_ON_DIRECTIONAL}\nintensity = [1.0, 0.5, 0.25]");
    let image = facing_plane(
        "",
        &light,
        "kd = [0.4, 0.8, 0.8]\nks = [0.2, 0.0, 0.8]\nns = 1.0",
    );
    assert_pixel(&image, 0, 0, [0.6, 0.4, 0.4], [153, 102, 102]);
}

#[test]
fn a_scalar_coefficient_or_intensity_means_the_same_for_all_three_channels() {
    // I = Ia·ka + Il·(kd + ks) = 0.5·0.4 + 0.5·(0.4 + 0.4) = 0.6 in every channel.
    let scalars = facing_plane(
        "",
        &format!("[ambient]\nintensity = 0.5\n{HEAD_ON_DIRECTIONAL}\nintensity = 0.5"),
        "kd = 0.4\nks = 0.4\nke = 0.0",
    );
    let triples = facing_plane(
        "",
        &format!(
            "[ambient]\nintensity = [0.5, 0.5, 0.5]\n{HEAD_ON_DIRECTIONAL}\n\
             intensity = [0.5, 0.5, 0.5]"
        ),
        "kd = [0.4, 0.4, 0.4]\nks = [0.4, 0.4, 0.4]\nke = [0.0, 0.0, 0.0]",
    );
    assert_grey(&scalars, 0, 0, 0.6, 153);
    assert_eq!(scalars, triples);
}

// ---------------------------------------------------------------------------------------
// Diffuse and specular
// ---------------------------------------------------------------------------------------

/// A point light at `(0, 3, 4)`: from `p = 0`, `L = (0, 3, 4)/5 = (0, 0.6, 0.8)`, `d = 5`,
/// `N·L = 0.8`, and `R = 2(N·L)N − L = (0, −0.6, 0.8)`.
const POINT_LIGHT_ABOVE: &str = "[[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 4.0]";

#[test]
fn diffuse_follows_lamberts_cosine_law() {
    // I = Il·kd·max(N·L, 0) = (0.5, 0.25, 1.0)·0.8 = (0.4, 0.2, 0.8); f = 1 (default [1, 0, 0]).
    // 8-bit: 102, 51, floor(204.0 + 0.5) = 204.
    let image = facing_plane("", POINT_LIGHT_ABOVE, "kd = [0.5, 0.25, 1.0]");
    assert_pixel(&image, 0, 0, [0.4, 0.2, 0.8], [102, 51, 204]);
}

#[test]
fn phong_specular_is_a_power_of_v_dot_r_added_to_the_diffuse_term() {
    // V = (0, 0, 1), R = (0, −0.6, 0.8): V·R = 0.8, spec = 0.8² = 0.64.
    // I = kd·N·L + ks·spec = 0.25·0.8 + 0.5·0.64 = 0.2 + 0.32 = 0.52.
    // 8-bit: floor(132.6 + 0.5) = 133.
    let image = facing_plane(
        "model = \"phong\"",
        POINT_LIGHT_ABOVE,
        "kd = 0.25\nks = 0.5\nns = 2.0",
    );
    assert_grey(&image, 0, 0, 0.52, 133);
}

#[test]
fn phong_is_the_default_model() {
    let default = facing_plane("", POINT_LIGHT_ABOVE, "kd = 0.25\nks = 0.5\nns = 2.0");
    assert_grey(&default, 0, 0, 0.52, 133);
}

#[test]
fn blinn_phong_specular_is_a_power_of_n_dot_h() {
    // H = (L + V)/|L + V| = (0, 0.6, 1.8)/√3.6, N·H = 1.8/√3.6, (N·H)² = 3.24/3.6 = 0.9.
    // I = 0.25·0.8 + 0.5·0.9 = 0.2 + 0.45 = 0.65. 8-bit: floor(165.75 + 0.5) = 166.
    let image = facing_plane(
        "model = \"blinn-phong\"",
        POINT_LIGHT_ABOVE,
        "kd = 0.25\nks = 0.5\nns = 2.0",
    );
    assert_grey(&image, 0, 0, 0.65, 166);
}

#[test]
fn ks_defaults_to_zero_and_ns_to_one() {
    // ks = 0: only the diffuse term, 0.25·0.8 = 0.2 → 51, even with ns left at its default.
    let image = facing_plane("", POINT_LIGHT_ABOVE, "kd = 0.25");
    assert_grey(&image, 0, 0, 0.2, 51);
    // ns = 1 by default: ks·(V·R)^1 = 0.5·0.8 = 0.4 → 102 (with kd = 0).
    let shiny = facing_plane("", POINT_LIGHT_ABOVE, "kd = 0.0\nks = 0.5");
    assert_grey(&shiny, 0, 0, 0.4, 102);
}

/// The oblique view: a 1×1 image from `(0, −3, 4)` looking at the origin. Its ray has
/// `d = forward = (0, 0.6, −0.8)`; it meets the plane `z = 0` at `p = 0` with
/// `V = (0, −0.6, 0.8)` and `N = (0, 0, 1)` (`N·V = 0.8 > 0`: no flip).
fn oblique(render_keys: &str, lights: &str, material: &str) -> Framebuffer {
    render_text(&format!(
        "[render]\nwidth = 1\nheight = 1\n{render_keys}\n\
         [camera]\nposition = [0.0, -3.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\n\
         {lights}\n[materials.m]\n{material}\n{FACING_PLANE}"
    ))
}

#[test]
fn phong_specular_is_zero_when_v_dot_r_is_negative() {
    // Light at (0, −24, 7): L = (0, −24, 7)/25 = (0, −0.96, 0.28), N·L = 0.28 > 0.
    // R = 2·0.28·N − L = (0, 0.96, 0.28); V·R = −0.576 + 0.224 = −0.352 < 0 → spec = 0
    // (without the gate, (−0.352)² = 0.124 would be added).
    // I = kd·N·L = 0.5·0.28 = 0.14. 8-bit: floor(35.7 + 0.5) = 36.
    let light = "[[lights]]\ntype = \"point\"\nposition = [0.0, -24.0, 7.0]";
    let material = "kd = 0.5\nks = 1.0\nns = 2.0";
    let image = oblique("model = \"phong\"", light, material);
    assert_grey(&image, 0, 0, 0.14, 36);
    // Blinn-Phong has no V·R gate: H ∝ L + V = (0, −1.56, 1.08), |L + V|² = 3.6,
    // (N·H)² = 1.08²/3.6 = 0.324. I = 0.14 + 0.324 = 0.464. 8-bit: floor(118.32 + 0.5) = 118.
    let image = oblique("model = \"blinn-phong\"", light, material);
    assert_grey(&image, 0, 0, 0.464, 118);
}

#[test]
fn specular_needs_the_light_in_front_of_the_surface_in_both_models() {
    // Light at (0, 24, −7), behind the plane: L = (0, 0.96, −0.28), N·L = −0.28 ≤ 0.
    // Phong: R = 2·(−0.28)·N − L = (0, −0.96, −0.28), V·R = 0.576 − 0.224 = 0.352 > 0.
    // Blinn-Phong: L + V = (0, 0.36, 0.52), N·H > 0. Only the N·L gate stops them.
    // I = ka·Ia = 0.4·0.5 = 0.2. 8-bit: floor(51.0 + 0.5) = 51.
    let lights = "[ambient]\nintensity = 0.5\n\
                  [[lights]]\ntype = \"point\"\nposition = [0.0, 24.0, -7.0]";
    let material = "ka = 0.4\nkd = 0.5\nks = 1.0\nns = 1.0";
    for model in ["phong", "blinn-phong"] {
        let image = oblique(&format!("model = \"{model}\""), lights, material);
        assert_grey(&image, 0, 0, 0.2, 51);
    }
}

#[test]
fn a_light_behind_the_surface_adds_nothing() {
    // Light at (0, 3, −4): L = (0, 0.6, −0.8), N·L = −0.8. Only the ambient term is left:
    // I = ka·Ia = kd·Ia = 0.5·0.5 = 0.25. 8-bit: floor(63.75 + 0.5) = 64.
    // With shadows off nothing could block it either: still nothing.
    let lights = "[ambient]\nintensity = 0.5\n\
                  [[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, -4.0]";
    for shadows in ["true", "false"] {
        let image = facing_plane(
            &format!("shadows = {shadows}"),
            lights,
            "kd = 0.5\nks = 0.5\nns = 1.0",
        );
        assert_grey(&image, 0, 0, 0.25, 64);
    }
}

// ---------------------------------------------------------------------------------------
// Local and infinite viewer
// ---------------------------------------------------------------------------------------

/// A 2×1 image from the origin looking down −z with `fov_y = 90°`: `tan 45° = 1`, `a = 2`,
/// `sy = 0`, and `sx = ∓0.5` for pixels 0 and 1, so their rays are
/// `normalize(forward ∓ 0.5·1·2·right) = (∓1, 0, −1)/√2`: pixel 0 looks 45° to the left,
/// pixel 1 45° to the right. `−forward = (0, 0, 1)`.
fn wide(render_keys: &str, rest: &str) -> Framebuffer {
    render_text(&format!(
        "[render]\nwidth = 2\nheight = 1\n{render_keys}\n\
         [camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov_y = 90.0\n{rest}"
    ))
}

#[test]
fn the_infinite_viewer_replaces_v_in_the_specular_term_only() {
    // The plane z = −1, N = (0, 0, 1); a point light at (1, 0, 0); kd = 0.25, ks = 0.5, ns = 2.
    // Pixel 1 meets p = (1, 0, −1): L = (0, 0, 1), d = 1, N·L = 1, R = N.
    //   diffuse = 0.25.
    //   local:    V = (−1, 0, 1)/√2, V·R = 1/√2, spec = ½ → I = 0.25 + 0.5·0.5 = 0.5 → 128.
    //   infinite: V = (0, 0, 1), V·R = 1, spec = 1 → I = 0.25 + 0.5 = 0.75 → floor(191.75) = 191.
    // Pixel 0 meets p = (−1, 0, −1): L = (2, 0, 1)/√5, N·L = 1/√5, R = (−2, 0, 1)/√5.
    //   diffuse = 0.25/√5 = 0.1118034 in both.
    //   local:    V = (1, 0, 1)/√2, V·R = −1/√10 < 0, spec = 0 → I = 0.1118034.
    //   infinite: V·R = 1/√5, spec = 1/5 → I = 0.1118034 + 0.5·0.2 = 0.2118034.
    let rest = r#"
        [[lights]]
        type = "point"
        position = [1.0, 0.0, 0.0]
        [materials.m]
        kd = 0.25
        ks = 0.5
        ns = 2.0
        [[objects]]
        type = "plane"
        point = [0.0, 0.0, -1.0]
        normal = [0.0, 0.0, 1.0]
        material = "m"
    "#;
    let diffuse_0 = 0.25 / 5f64.sqrt();
    let local = wide("viewer = \"local\"", rest);
    assert_grey(&local, 1, 0, 0.5, 128);
    assert_linear(&local, 0, 0, [diffuse_0; 3]);
    let infinite = wide("viewer = \"infinite\"", rest);
    assert_grey(&infinite, 1, 0, 0.75, 191);
    assert_linear(&infinite, 0, 0, [diffuse_0 + 0.1; 3]);
    // The default is the local viewer.
    assert_eq!(wide("", rest), local);
}

/// The slanted plane through `(1, 0, −1)` with `N_g = (−0.96, 0, −0.28)`, seen by pixel 1 of
/// [`wide`]: `V = (−1, 0, 1)/√2`, `N_g·V = 0.68/√2 > 0`, so no flip, although
/// `N_g·(−forward) = −0.28 < 0`.
const SLANTED_PLANE: &str = r#"
[materials.m]
kd = 0.5
ks = 1.0
ns = 2.0
[[objects]]
type = "plane"
point = [1.0, 0.0, -1.0]
normal = [-0.96, 0.0, -0.28]
material = "m"
"#;

#[test]
fn the_two_sided_flip_uses_the_true_v_and_blinn_phong_is_gated_by_n_dot_h() {
    // The light at p + 9·N + 40·(0, 1, 0) = (−7.64, 40, −3.52): d = 41, N·L = 9/41.
    // Infinite viewer, Blinn-Phong: V_s = (0, 0, 1), N·(L + V_s) = 9/41 − 0.28 = −0.0605 < 0,
    // so N·H < 0 and spec = 0 (without the gate, (N·H)² ≈ 0.002 would be added).
    // I = kd·N·L = 0.5·9/41 = 0.1097561. 8-bit: floor(27.99 + 0.5) = 28.
    // Had the flip used V_s (N·V_s < 0), N would turn to (0.96, 0, 0.28), N·L < 0, and I = 0.
    let rest =
        format!("[[lights]]\ntype = \"point\"\nposition = [-7.64, 40.0, -3.52]\n{SLANTED_PLANE}");
    let image = wide("viewer = \"infinite\"\nmodel = \"blinn-phong\"", &rest);
    assert_grey(&image, 1, 0, 4.5 / 41.0, 28);
}

#[test]
fn blinn_phong_is_zero_when_l_is_opposite_v() {
    // A directional light travelling along (0, 0, 1): L = (0, 0, −1) = −V_s for the infinite
    // viewer. N·L = 0.28 > 0, but L + V_s = 0: spec = 0 (and no NaN).
    // I = kd·N·L = 0.5·0.28 = 0.14. 8-bit: floor(35.7 + 0.5) = 36.
    let rest =
        format!("[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, 1.0]\n{SLANTED_PLANE}");
    let image = wide("viewer = \"infinite\"\nmodel = \"blinn-phong\"", &rest);
    assert_grey(&image, 1, 0, 0.14, 36);
    // Phong, same light and viewer: R = 2·0.28·N − L = (−0.5376, 0, 0.8432), V_s·R = 0.8432,
    // spec = 0.8432² = 0.71098624. I = 0.14 + 0.71098624 = 0.85098624.
    let image = wide("viewer = \"infinite\"\nmodel = \"phong\"", &rest);
    assert_linear(&image, 1, 0, [0.85098624; 3]);
}

#[test]
fn the_mirror_direction_keeps_the_true_v_under_the_infinite_viewer() {
    // Pixel 1 meets the mirror plane z = −1 at p = (1, 0, −1) with V = (−1, 0, 1)/√2:
    // mirror ray 2(N·V)N − V = (1, 0, 1)/√2. A glowing sphere (ke = 0.5) sits 3 along it, at
    // p + 3·(1, 0, 1)/√2 = (3.1213203, 0, 1.1213203); along −forward = (0, 0, 1) there is
    // nothing. I = kr·0.5 = 0.8·0.5 = 0.4 → 102 with either viewer.
    let rest = r#"
        [materials.mirror]
        kd = 0.0
        kr = 0.8
        [materials.glow]
        kd = 0.0
        ke = 0.5
        [[objects]]
        type = "plane"
        point = [0.0, 0.0, -1.0]
        normal = [0.0, 0.0, 1.0]
        material = "mirror"
        [[objects]]
        type = "sphere"
        center = [3.1213203435596424, 0.0, 1.1213203435596424]
        radius = 0.5
        material = "glow"
    "#;
    for viewer in ["local", "infinite"] {
        let image = wide(&format!("viewer = \"{viewer}\""), rest);
        assert_grey(&image, 1, 0, 0.4, 102);
    }
}

// ---------------------------------------------------------------------------------------
// Lights: directional, spot, attenuation
// ---------------------------------------------------------------------------------------

#[test]
fn a_directional_light_has_the_same_l_everywhere_and_no_fall_off() {
    // Light travelling along (0, −0.6, −0.8): L = (0, 0.6, 0.8) at both points of the wide
    // view's plane z = −1, so N·L = 0.8 and I = kd·0.8 = 0.5·0.8 = 0.4 → 102 in both pixels,
    // however far away they are.
    let rest = r#"
        [[lights]]
        type = "directional"
        direction = [0.0, -0.6, -0.8]
        [materials.m]
        kd = 0.5
        [[objects]]
        type = "plane"
        point = [0.0, 0.0, -1.0]
        normal = [0.0, 0.0, 1.0]
        material = "m"
    "#;
    let image = wide("", rest);
    assert_grey(&image, 0, 0, 0.4, 102);
    assert_grey(&image, 1, 0, 0.4, 102);
}

#[test]
fn a_directional_direction_need_not_be_unit() {
    // direction = (0, −3, −4) is normalised to (0, −0.6, −0.8): N·L = 0.8, I = 0.5·0.8 = 0.4.
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -3.0, -4.0]";
    let image = facing_plane("", light, "kd = 0.5");
    assert_grey(&image, 0, 0, 0.4, 102);
}

/// A spot light at `(0, 3, 4)` aimed along `D = (0, 0, −1)`: at `p = 0`, `L = (0, 0.6, 0.8)`
/// and `−L·D = 0.8`, i.e. `p` is `acos 0.8 = 36.87°` off the axis.
fn spot(keys: &str) -> String {
    format!(
        "[[lights]]\ntype = \"spot\"\nposition = [0.0, 3.0, 4.0]\n\
         direction = [0.0, 0.0, -1.0]\n{keys}"
    )
}

#[test]
fn a_spot_light_is_a_hard_cone_by_default() {
    // exponent = 0: c = 0.8^0 = 1 inside the cone. cutoff 37°: cos 37° = 0.7986 ≤ 0.8, inside:
    // I = kd·N·L = 0.5·0.8 = 0.4 → 102.
    let inside = facing_plane("", &spot("cutoff = 37.0"), "kd = 0.5");
    assert_grey(&inside, 0, 0, 0.4, 102);
    // cutoff 36°: cos 36° = 0.8090 > 0.8, outside: c = 0, I = 0.
    let outside = facing_plane("", &spot("cutoff = 36.0"), "kd = 0.5");
    assert_grey(&outside, 0, 0, 0.0, 0);
}

#[test]
fn a_spot_exponent_softens_the_cone() {
    // c = (−L·D)^2 = 0.8² = 0.64 inside a 40° cone: I = 0.5·0.8·0.64 = 0.256.
    // 8-bit: floor(65.28 + 0.5) = 65.
    let image = facing_plane("", &spot("cutoff = 40.0\nexponent = 2.0"), "kd = 0.5");
    assert_grey(&image, 0, 0, 0.256, 65);
}

#[test]
fn a_spot_light_attenuates_like_a_point_light() {
    // d = 5, attenuation [0, 0, 0.08]: f = min(1, 1/(0.08·25)) = 0.5; c = 0.64.
    // I = 0.5·0.8·0.64·0.5 = 0.128. 8-bit: floor(32.64 + 0.5) = 33.
    let light = spot("cutoff = 40.0\nexponent = 2.0\nattenuation = [0.0, 0.0, 0.08]");
    let image = facing_plane("", &light, "kd = 0.5");
    assert_grey(&image, 0, 0, 0.128, 33);
}

#[test]
fn point_light_attenuation_is_the_inverse_quadratic() {
    // d = 5, attenuation [1, 0.2, 0.04]: 1 + 0.2·5 + 0.04·25 = 3, f = 1/3.
    // I = f·kd·N·L = (1/3)·0.75·0.8 = 0.2. 8-bit: floor(51.0 + 0.5) = 51.
    let light = format!("{POINT_LIGHT_ABOVE}\nattenuation = [1.0, 0.2, 0.04]");
    let image = facing_plane("", &light, "kd = 0.75");
    assert_grey(&image, 0, 0, 0.2, 51);
}

#[test]
fn attenuation_never_brightens_a_light() {
    // attenuation [0.25, 0, 0]: 1/0.25 = 4, capped: f = min(1, 4) = 1.
    // I = 0.75·0.8 = 0.6 (not 2.4). 8-bit: floor(153.0 + 0.5) = 153.
    let light = format!("{POINT_LIGHT_ABOVE}\nattenuation = [0.25, 0.0, 0.0]");
    let image = facing_plane("", &light, "kd = 0.75");
    assert_grey(&image, 0, 0, 0.6, 153);
}

#[test]
fn the_default_attenuation_is_no_fall_off() {
    // [1, 0, 0]: f = 1 at d = 5. I = 0.75·0.8 = 0.6.
    let image = facing_plane("", POINT_LIGHT_ABOVE, "kd = 0.75");
    assert_grey(&image, 0, 0, 0.6, 153);
}

// ---------------------------------------------------------------------------------------
// Shadows
// ---------------------------------------------------------------------------------------

/// The facing plane lit by the point light at `(0, 3, 4)` with `light_keys`, `Ia = 0.4`,
/// `kd = 0.5`, and a sphere of radius 0.5 at `blocker` (the camera's ray, the z axis, passes
/// 1.5 or more from it). Lit: `I = 0.5·0.4 + 0.5·0.8 = 0.6 → 153`; blocked:
/// `I = ka·Ia = 0.2 → 51`.
fn shadow_scene(render_keys: &str, light_keys: &str, blocker: [f64; 3]) -> Framebuffer {
    let [x, y, z] = blocker;
    render_text(&facing(
        render_keys,
        &format!(
            "[ambient]\nintensity = 0.4\n{POINT_LIGHT_ABOVE}\n{light_keys}\n\
             [materials.m]\nkd = 0.5\n{FACING_PLANE}\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [{x:?}, {y:?}, {z:?}]\n\
             radius = 0.5\nmaterial = \"m\"\n"
        ),
    ))
}

/// The midpoint of the segment from `p = 0` to the light at `(0, 3, 4)`.
const BETWEEN: [f64; 3] = [0.0, 1.5, 2.0];

#[test]
fn a_blocked_light_leaves_the_ambient_term_only() {
    let image = shadow_scene("", "", BETWEEN);
    assert_grey(&image, 0, 0, 0.2, 51);
}

#[test]
fn shadows_can_be_turned_off_for_the_scene() {
    let image = shadow_scene("shadows = false", "", BETWEEN);
    assert_grey(&image, 0, 0, 0.6, 153);
}

#[test]
fn shadows_can_be_turned_off_for_one_light() {
    let image = shadow_scene("", "shadows = false", BETWEEN);
    assert_grey(&image, 0, 0, 0.6, 153);
}

#[test]
fn a_surface_beyond_the_light_casts_no_shadow() {
    // (0, 4.5, 6) = 1.5·(0, 3, 4): on the line from p through the light, but past it.
    let image = shadow_scene("", "", [0.0, 4.5, 6.0]);
    assert_grey(&image, 0, 0, 0.6, 153);
}

#[test]
fn a_directional_light_is_blocked_all_the_way_to_infinity() {
    // L = (0, 0.6, 0.8); a sphere of radius 1 at 100·L = (0, 60, 80) blocks it: I = 0.2 → 51.
    // Without the sphere: I = 0.2 + 0.5·0.8 = 0.6 → 153.
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -0.6, -0.8]";
    let far_sphere = r#"
        [[objects]]
        type = "sphere"
        center = [0.0, 60.0, 80.0]
        radius = 1.0
        material = "m"
    "#;
    let head = format!("[ambient]\nintensity = 0.4\n{light}\n[materials.m]\nkd = 0.5\n");
    let blocked = render_text(&facing("", &format!("{head}{FACING_PLANE}{far_sphere}")));
    assert_grey(&blocked, 0, 0, 0.2, 51);
    let lit = render_text(&facing("", &format!("{head}{FACING_PLANE}")));
    assert_grey(&lit, 0, 0, 0.6, 153);
}

// ---------------------------------------------------------------------------------------
// Mirrors
// ---------------------------------------------------------------------------------------

/// The facing plane as a mirror (`kd = 0`, `kr = 0.5`): its mirror ray from `p = 0` is
/// `2(N·V)N − V = (0, 0, 1)`, back past the camera. `rest` adds objects behind the camera.
fn mirror_scene(render_keys: &str, rest: &str) -> Framebuffer {
    render_text(&facing(
        render_keys,
        &format!(
            "[materials.m]\nkd = 0.0\nkr = 0.5\n[materials.glow]\nkd = 0.0\nke = 0.8\n\
             {FACING_PLANE}\n{rest}"
        ),
    ))
}

/// A glowing sphere (`ke = 0.8`) behind the camera, at `(0, 0, 10)`, radius 1: the camera's
/// ray (going −z) cannot see it, the mirror ray meets it at `(0, 0, 9)` and sees `I = 0.8`.
const GLOW_BEHIND_CAMERA: &str = r#"
[[objects]]
type = "sphere"
center = [0.0, 0.0, 10.0]
radius = 1.0
material = "glow"
"#;

#[test]
fn a_mirror_adds_kr_times_what_its_mirror_ray_sees() {
    // I = kr·0.8 = 0.4 → 102, with the default max_depth (4) and with max_depth 1.
    assert_grey(&mirror_scene("", GLOW_BEHIND_CAMERA), 0, 0, 0.4, 102);
    let one_bounce = mirror_scene("max_depth = 1", GLOW_BEHIND_CAMERA);
    assert_grey(&one_bounce, 0, 0, 0.4, 102);
}

#[test]
fn max_depth_zero_means_no_mirror_term() {
    // The mirror's own terms are all 0 (kd = ka = 0, no lights): I = 0.
    let image = mirror_scene("max_depth = 0", GLOW_BEHIND_CAMERA);
    assert_grey(&image, 0, 0, 0.0, 0);
}

#[test]
fn a_mirror_ray_that_hits_nothing_sees_the_background() {
    // The primary ray hits the mirror, so the background reaches the pixel only through it:
    // I = kr·background = 0.5·(0.4, 0.8, 1.0) = (0.2, 0.4, 0.5) → (51, 102, 128).
    let image = mirror_scene("background = [0.4, 0.8, 1.0]", "");
    assert_pixel(&image, 0, 0, [0.2, 0.4, 0.5], [51, 102, 128]);
}

#[test]
fn two_facing_mirrors_count_their_bounces() {
    // Mirrors at z = 0 (seen first) and z = 10 (behind the camera, seen from its back side and
    // so flipped), both ke = 0.2, kr = 0.75, no light. I_k is what the ray of depth k sees:
    // I_k = ke + kr·I_(k+1) while k < max_depth, and I_k = ke at k = max_depth.
    //   max_depth 0: I_0 = 0.2                         → floor(51.0 + 0.5)     = 51
    //   max_depth 1: I_0 = 0.2 + 0.75·0.2 = 0.35        → floor(89.25 + 0.5)   = 89
    //   max_depth 2: I_1 = 0.35, I_0 = 0.2 + 0.75·0.35 = 0.4625 → floor(117.94 + 0.5) = 118
    let rest = r#"
        [materials.m]
        kd = 0.0
        ke = 0.2
        kr = 0.75
        [[objects]]
        type = "plane"
        point = [0.0, 0.0, 0.0]
        normal = [0.0, 0.0, 1.0]
        material = "m"
        [[objects]]
        type = "plane"
        point = [0.0, 0.0, 10.0]
        normal = [0.0, 0.0, 1.0]
        material = "m"
    "#;
    let expected = [(0, 0.2, 51), (1, 0.35, 89), (2, 0.4625, 118)];
    for (max_depth, linear, encoded) in expected {
        let image = render_text(&facing(&format!("max_depth = {max_depth}"), rest));
        assert_grey(&image, 0, 0, linear, encoded);
    }
}

// ---------------------------------------------------------------------------------------
// Two-sided surfaces and misses
// ---------------------------------------------------------------------------------------

#[test]
fn a_camera_inside_a_sphere_sees_its_inner_side_lit() {
    // Camera and point light at the origin, inside a sphere of radius 2 about it. The ray
    // (0, 0, −1) meets p = (0, 0, −2): outward N_g = (0, 0, −1), V = (0, 0, 1), N_g·V = −1 < 0,
    // so N = (0, 0, 1). L = (0, 0, 1), N·L = 1, d = 2: I = kd = 0.5 → floor(127.5 + 0.5) = 128.
    // (Unflipped, N·L = −1 and the pixel would be black.)
    let image = render_text(
        r#"
        [render]
        width = 1
        height = 1
        [camera]
        position = [0.0, 0.0, 0.0]
        look_at = [0.0, 0.0, -1.0]
        [[lights]]
        type = "point"
        position = [0.0, 0.0, 0.0]
        [materials.m]
        kd = 0.5
        [[objects]]
        type = "sphere"
        center = [0.0, 0.0, 0.0]
        radius = 2.0
        material = "m"
        "#,
    );
    assert_grey(&image, 0, 0, 0.5, 128);
}

#[test]
fn the_back_of_a_plane_is_shaded_with_the_flipped_normal() {
    // Normal (0, 0, −1) faces away from the camera: N_g·V = −1, so N = (0, 0, 1).
    // With the light at (0, 3, 4): N·L = 0.8, I = 0.5·0.8 = 0.4 → 102.
    let back_facing = FACING_PLANE.replace("[0.0, 0.0, 1.0]", "[0.0, 0.0, -1.0]");
    let image = render_text(&facing(
        "",
        &format!("{POINT_LIGHT_ABOVE}\n[materials.m]\nkd = 0.5\n{back_facing}"),
    ));
    assert_grey(&image, 0, 0, 0.4, 102);
}

#[test]
fn a_ray_that_hits_nothing_gives_the_background() {
    // 0.2 → 51, 0.4 → 102, 0.8 → 204.
    let image = render_text(&facing("background = [0.2, 0.4, 0.8]", ""));
    assert_pixel(&image, 0, 0, [0.2, 0.4, 0.8], [51, 102, 204]);
    // A scalar background is grey.
    let image = render_text(&facing("background = 0.2", ""));
    assert_grey(&image, 0, 0, 0.2, 51);
}

#[test]
fn the_background_defaults_to_black() {
    let image = render_text(&facing("", ""));
    assert_grey(&image, 0, 0, 0.0, 0);
}

#[test]
fn only_what_is_in_front_of_the_camera_is_visible() {
    // A glowing sphere at (0, 0, 8), behind the camera at z = 5 that looks along −z: t < 0.
    let image = render_text(&facing(
        "",
        r#"
        [materials.glow]
        kd = 0.0
        ke = 1.0
        [[objects]]
        type = "sphere"
        center = [0.0, 0.0, 8.0]
        radius = 1.0
        material = "glow"
        "#,
    ));
    assert_grey(&image, 0, 0, 0.0, 0);
}

// ---------------------------------------------------------------------------------------
// Output: clamping and encoding
// ---------------------------------------------------------------------------------------

#[test]
fn the_linear_value_is_unclamped_and_the_encoded_value_clamped() {
    // I = ke = (1.5, 0.25, 0.0). Clamped: (1, 0.25, 0) → (255, floor(63.75 + 0.5) = 64, 0).
    let image = facing_plane("", "", "kd = 0.0\nke = [1.5, 0.25, 0.0]");
    assert_pixel(&image, 0, 0, [1.5, 0.25, 0.0], [255, 64, 0]);
}

#[test]
fn linear_encoding_rounds_255_times_the_intensity() {
    // I = ka·Ia = (0.5, 0.2, 0.001):
    // floor(127.5 + 0.5) = 128, floor(51.0 + 0.5) = 51, floor(0.255 + 0.5) = 0.
    let material = "kd = [0.5, 0.2, 0.001]";
    for render_keys in ["", "encoding = \"linear\""] {
        let image = facing_plane(render_keys, &ambient("1.0"), material);
        assert_pixel(&image, 0, 0, [0.5, 0.2, 0.001], [128, 51, 0]);
    }
}

#[test]
fn srgb_encoding_applies_the_transfer_curve_first() {
    // 0.5:   1.055·0.5^(1/2.4) − 0.055 = 0.7353570 → floor(187.516 + 0.5) = 188
    // 0.2:   1.055·0.2^(1/2.4) − 0.055 = 0.4845292 → floor(123.555 + 0.5) = 124
    // 0.001: below 0.0031308, 12.92·0.001 = 0.01292  → floor(3.2946 + 0.5)  = 3
    // The linear value is the same as with the linear encoding.
    let image = facing_plane(
        "encoding = \"srgb\"",
        &ambient("1.0"),
        "kd = [0.5, 0.2, 0.001]",
    );
    assert_pixel(&image, 0, 0, [0.5, 0.2, 0.001], [188, 124, 3]);
}

// ---------------------------------------------------------------------------------------
// Camera and pixels
// ---------------------------------------------------------------------------------------

/// The linear and 8-bit values of every pixel except `(lit_x, lit_y)` are 0; that one is 1.
#[track_caller]
fn assert_only_pixel_lit(image: &Framebuffer, lit_x: u32, lit_y: u32) {
    for y in 0..image.height() {
        for x in 0..image.width() {
            if (x, y) == (lit_x, lit_y) {
                assert_grey(image, x, y, 1.0, 255);
            } else {
                assert_grey(image, x, y, 0.0, 0);
            }
        }
    }
}

/// A 4×2 image with the camera at `camera` (TOML keys of `[camera]`) and one small glowing
/// sphere (`ke = 1`, radius 0.1) at `center`.
fn marker_scene(camera: &str, center: [f64; 3]) -> Framebuffer {
    let [x, y, z] = center;
    render_text(&format!(
        "[render]\nwidth = 4\nheight = 2\n[camera]\n{camera}\n\
         [materials.glow]\nkd = 0.0\nke = 1.0\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [{x:?}, {y:?}, {z:?}]\nradius = 0.1\n\
         material = \"glow\"\n"
    ))
}

const PERSPECTIVE_90: &str =
    "position = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, -1.0]\nfov_y = 90.0\nup = [0.0, 1.0, 0.0]";

#[test]
fn a_perspective_pixel_centre_ray_follows_the_contract() {
    // 4×2, fov_y = 90°: tan 45° = 1, a = 2. Pixel (3, 1): sx = 2·3.5/4 − 1 = 0.75,
    // sy = 1 − 2·1.5/2 = −0.5, direction ∝ (0, 0, −1) + 0.75·1·2·(1, 0, 0) − 0.5·(0, 1, 0)
    // = (1.5, −0.5, −1). The sphere at 2·(1.5, −0.5, −1) = (3, −1, −2) is on that ray; the
    // other pixels' rays pass it at distance ≥ 2 at that depth. So x grows rightwards, y
    // downwards, and row 0 is the top.
    let image = marker_scene(PERSPECTIVE_90, [3.0, -1.0, -2.0]);
    assert_only_pixel_lit(&image, 3, 1);
    // The top-left pixel (0, 0): sx = −0.75, sy = 0.5, direction ∝ (−1.5, 0.5, −1).
    let image = marker_scene(PERSPECTIVE_90, [-3.0, 1.0, -2.0]);
    assert_only_pixel_lit(&image, 0, 0);
}

#[test]
fn up_need_not_be_unit_or_perpendicular_to_the_view() {
    // up = (0, 5, 3): right = normalize((0, 0, −1) × (0, 5, 3)) = normalize(5, 0, 0) = (1, 0, 0),
    // true_up = right × forward = (0, 1, 0): the same frame, so the same image, bit for bit.
    let skewed = PERSPECTIVE_90.replace("up = [0.0, 1.0, 0.0]", "up = [0.0, 5.0, 3.0]");
    let image = marker_scene(&skewed, [3.0, -1.0, -2.0]);
    assert_only_pixel_lit(&image, 3, 1);
    assert_eq!(image, marker_scene(PERSPECTIVE_90, [3.0, -1.0, -2.0]));
    // up defaults to (0, 1, 0).
    let default_up = PERSPECTIVE_90.replace("up = [0.0, 1.0, 0.0]", "");
    assert_eq!(image, marker_scene(&default_up, [3.0, -1.0, -2.0]));
}

#[test]
fn an_orthographic_pixel_centre_ray_starts_on_the_image_plane() {
    // 4×2, ortho_height = 2 (half height 1), a = 2, camera at (0, 0, 5) looking along −z.
    // Pixel (3, 1): sx = 0.75, sy = −0.5; origin = (0, 0, 5) + 0.75·1·2·(1, 0, 0)
    // − 0.5·1·(0, 1, 0) = (1.5, −0.5, 5), direction (0, 0, −1). It meets the sphere at
    // (1.5, −0.5, 0); the other rays start at x ∈ {−1.5, −0.5, 0.5}, y = 0.5: 1 or more away.
    let camera = "position = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                  projection = \"orthographic\"\northo_height = 2.0";
    let image = marker_scene(camera, [1.5, -0.5, 0.0]);
    assert_only_pixel_lit(&image, 3, 1);
}

#[test]
fn a_perspective_camera_with_a_narrow_view_misses_what_an_orthographic_one_sees() {
    // The same camera with fov_y = 45°: tan 22.5° = 0.4142, a = 2, so pixel (x, y)'s ray
    // ∝ (0.8284·sx, 0.4142·sy, −1) meets z = 0 at 5·(0.8284·sx, 0.4142·sy) with
    // sx ∈ {±0.25, ±0.75}, sy = ±0.5: x ∈ {±1.04, ±3.11}, y = ±1.04. The nearest,
    // (1.04, −1.04), is 0.71 from the sphere at (1.5, −0.5, 0), of radius 0.1: all black.
    let camera = "position = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 45.0";
    let image = marker_scene(camera, [1.5, -0.5, 0.0]);
    assert!(image.encoded_bytes().iter().all(|&byte| byte == 0));
}

/// A 1×1 orthographic view (ortho_height 2: the pixel covers `[−1, 1]²` of the plane z = 0)
/// of a huge glowing sphere whose rim crosses the pixel at about `x = 0.25`.
const HALF_COVERED: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
projection = "orthographic"
ortho_height = 2.0
[materials.glow]
kd = 0.0
ke = 1.0
[[objects]]
type = "sphere"
center = [1000.25, 0.0, 0.0]
radius = 1000.0
material = "glow"
"#;

#[test]
fn with_several_samples_a_pixel_is_the_mean_of_its_rays() {
    // samples = 5. Each ray sees 1 (the sphere) or 0 (the background), so the pixel is k/5;
    // the rays are spread over the pixel, so some see each: 0 < k < 5.
    let text = format!("[render]\nwidth = 1\nheight = 1\nsamples = 5\n{HALF_COVERED}");
    let scene = scene_from(&text);
    let image = render(&scene, RenderControl::default()).unwrap().0;
    let value = f64::from(image.linear(0, 0)[0]);
    let k = (value * 5.0).round();
    assert!(
        (value - k / 5.0).abs() < 1e-6,
        "{value} is not a multiple of 1/5"
    );
    assert!(0.0 < k && k < 5.0, "all 5 rays saw the same thing: {value}");
    // And the mean is that of the samples' own rays, traced one by one.
    let mut stats = RenderStats::default();
    let mean = (0..5)
        .map(|i| {
            let (dx, dy) = sample_offset(i);
            assert!((0.0..1.0).contains(&dx) && (0.0..1.0).contains(&dy));
            let ray = scene.camera.ray_through(dx, dy, 1, 1);
            trace(&scene, &ray, 0, &mut stats).x
        })
        .sum::<f64>()
        / 5.0;
    assert!((value - mean).abs() < 1e-6, "{value} against {mean}");
}

#[test]
fn with_several_samples_a_uniform_pixel_keeps_its_value() {
    // Every one of the 5 rays sees I = ka·Ia = 0.8·0.5 = 0.4; their mean is 0.4 (not 5·0.4).
    let image = facing_plane("samples = 5", &ambient("0.5"), "kd = 0.8");
    assert_grey(&image, 0, 0, 0.4, 102);
}

#[test]
fn several_samples_give_the_same_image_every_time() {
    let text = format!("[render]\nwidth = 3\nheight = 2\nsamples = 7\n{HALF_COVERED}");
    assert_eq!(render_text(&text), render_text(&text));
}

// ---------------------------------------------------------------------------------------
// Floating-point files
// ---------------------------------------------------------------------------------------

/// A 1×2 orthographic image: the top pixel sees a sphere glowing `ke = (1.5, 0.25, 0)`,
/// the bottom pixel the background `(0.2, 0.4, 0.8)`; sRGB encoding, which the float files
/// must ignore. (a = 0.5, ortho_height 2: pixel (0, 0) starts at y = 0.5, (0, 1) at −0.5.)
fn two_rows() -> Framebuffer {
    render_text(
        r#"
        [render]
        width = 1
        height = 2
        background = [0.2, 0.4, 0.8]
        encoding = "srgb"
        [camera]
        position = [0.0, 0.0, 5.0]
        look_at = [0.0, 0.0, 0.0]
        projection = "orthographic"
        ortho_height = 2.0
        [materials.glow]
        kd = 0.0
        ke = [1.5, 0.25, 0.0]
        [[objects]]
        type = "sphere"
        center = [0.0, 0.5, 0.0]
        radius = 0.25
        material = "glow"
        "#,
    )
}

#[test]
fn a_pfm_file_stores_unclamped_linear_values_bottom_row_first() {
    let image = two_rows();
    // The PNG value is clamped and sRGB-encoded: 1 → 255; 0.25: 1.055·0.25^(1/2.4) − 0.055
    // = 0.537099, floor(136.96 + 0.5) = 137.
    assert_eq!(image.encoded(0, 0), [255, 137, 0]);
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("out.pfm");
    phong::output::save(&image, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let header = b"PF\n1 2\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    let floats: Vec<f32> = bytes[header.len()..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    // Bottom row (the background) first, then the top row (the glow, above 1).
    assert_eq!(floats, [0.2, 0.4, 0.8, 1.5, 0.25, 0.0]);
}

#[test]
fn an_exr_file_stores_unclamped_linear_values() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("out.exr");
    phong::output::save(&two_rows(), &path).unwrap();
    let read = exr::prelude::read_first_rgba_layer_from_file(
        &path,
        |resolution, _| vec![[0f32; 3]; resolution.width() * resolution.height()],
        |pixels: &mut Vec<[f32; 3]>, position, (r, g, b, _a): (f32, f32, f32, f32)| {
            // One pixel per row: the row number is the index.
            pixels[position.y() + position.x()] = [r, g, b];
        },
    )
    .unwrap();
    let pixels = read.layer_data.channel_data.pixels;
    assert_eq!(pixels, [[1.5, 0.25, 0.0], [0.2, 0.4, 0.8]]);
}
