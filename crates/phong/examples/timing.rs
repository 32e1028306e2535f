//! Times the stages of one render (parse, render, PNG encode) of a scene file.
//!
//! `cargo run --release -p phong --example timing -- SCENE.toml`

use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("usage: timing SCENE.toml");
    let started = Instant::now();
    let scene = phong::io::scene_file::load_scene(path.as_ref()).expect("a valid scene");
    let parsed = started.elapsed();
    let (image, stats) = phong::render::render(&scene, Default::default()).expect("not cancelled");
    let rendered = started.elapsed() - parsed;
    let mut png = Vec::new();
    image.write_png(&mut png).expect("encodes");
    let encoded = started.elapsed() - parsed - rendered;
    println!(
        "parse {:.1} ms, render {:.1} ms ({:.1} M rays/s), png {:.1} ms ({} KB)",
        parsed.as_secs_f64() * 1e3,
        rendered.as_secs_f64() * 1e3,
        stats.total_rays() as f64 / rendered.as_secs_f64() / 1e6,
        encoded.as_secs_f64() * 1e3,
        png.len() / 1024
    );
}
