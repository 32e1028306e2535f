//! `phong`: the command-line front end. Thin over the library: parse flags, load the scene,
//! render, write the image, report.

mod args;
mod plot;
mod report;
mod sweep;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;

use args::{CheckArgs, Cli, Command, ExplainArgs, ModelArg, PlotCommand, RenderArgs, ViewerArg};
use phong::aov::{Aov, render_aovs};
use phong::image::PngStream;
use phong::io::scene_file::{SceneOptions, load_scene_with_limits, parse_scene_with};
use phong::render::{RenderControl, render, render_rows};
use phong::scene::{RenderOverrides, Scene};
use phong::{SpecularModel, Viewer, output};

/// The scene rendered when no scene file is given: a row of spheres from dull to shiny.
const BUILTIN_SCENE: &str = include_str!("builtin.toml");

fn main() -> ExitCode {
    // First, before any code that may use the instructions in question: one static message,
    // as formatting one may already move values through AVX registers.
    if !phong::cpu::can_run_this_build() {
        let _ = std::io::stderr().write_all(
            b"error: this phong was built for CPUs with instructions that this one lacks \
              (x86-64-v3: AVX2, FMA, BMI2, ...); build it for any x86-64 with \
              RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release\n",
        );
        return ExitCode::from(2);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(&args),
        Command::Check(args) => run_check(&args),
        Command::Explain(args) => run_explain(&args),
        Command::Plot(args) => match &args.plot {
            PlotCommand::Lobe(lobe) => plot::run_lobe(lobe),
            PlotCommand::Row(row) => plot::run_row(row),
        },
        Command::Sweep(args) => sweep::run_sweep(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", error_chain(&error));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, `message: cause: …`, as `{:#}` prints them, but without a cause
/// that the message before it already ends with: several library errors quote their source
/// in their own message (`scene.toml: cannot read the scene file: No such file…`), and
/// `{:#}` would print it twice.
fn error_chain(error: &anyhow::Error) -> String {
    let mut text = error.to_string();
    for cause in error.chain().skip(1) {
        let cause = cause.to_string();
        if !text.ends_with(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

fn run_render(args: &RenderArgs) -> Result<()> {
    let limits = args.limits.limits();
    // One pool for the whole job: `--threads` counts for loading the meshes (parsing,
    // normals, the BVH) as for the render, and no second pool is started in between.
    let threads = args.threads.map_or(0, |n| n as usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the render threads")?;
    let mut scene = pool.install(|| -> Result<Scene> {
        Ok(match &args.scene {
            Some(path) => load_scene_with_limits(path, limits)?,
            None => parse_scene_with(
                BUILTIN_SCENE,
                "<built-in scene>",
                &SceneOptions::from_files("").with_limits(limits),
            )?,
        })
    })?;
    scene
        .apply_overrides(&overrides(args), &limits)
        .context("a command-line flag is out of range")?;
    // In the pool, whose threads would otherwise wait: the lint probes the image in parallel.
    pool.install(|| print_warnings(&scene));
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(args.scene.as_deref()));
    let format = output::check_output_path(&output)?;
    let aovs = parse_aovs(&args.aov)?;

    // Ctrl-C stops the render between rows; nothing is written, and no temporary file
    // exists yet. (An interrupt during the atomic save lets the save finish.)
    let cancel = Arc::new(AtomicBool::new(false));
    let on_interrupt = cancel.clone();
    // If a handler cannot be installed (another one exists), Ctrl-C keeps its default
    // meaning: the process ends before any file is renamed into place.
    let _ = ctrlc::set_handler(move || on_interrupt.store(true, Ordering::Relaxed));

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let progress = report::Progress::new(show_progress, scene.settings.height);
    let on_row = |rows: u32| progress.rows_done(rows);
    let started = Instant::now();
    if !aovs.is_empty() {
        return write_with_aovs(&scene, &aovs, &output, args.quiet, started);
    }
    let control = RenderControl {
        progress: Some(&on_row),
        cancel: Some(&cancel),
        ..RenderControl::default()
    };
    // A PNG is encoded while the rows below are rendered, into memory, and written when
    // the render is complete, without an image in memory; the float formats are written
    // from the finished image.
    let stats = if format == output::ImageFormat::Png {
        let (width, height) = (scene.settings.width, scene.settings.height);
        let png = PngStream::new(width, height).context("cannot start the PNG encoder")?;
        let png = Mutex::new(png);
        let encode_rows = |rows: &[u8]| {
            let mut png = png.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            png.write_rows(rows);
        };
        let rendered = pool.install(|| render_rows(&scene, control, &encode_rows));
        progress.finish();
        let stats = rendered.context("interrupted; no image was written")?;
        let png = png
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let encoded = png.finish();
        output::write_atomically(&output, |out| Ok(out.write_all(&encoded?)?))?;
        stats
    } else {
        let rendered = pool.install(|| render(&scene, control));
        progress.finish();
        let (image, stats) = rendered.context("interrupted; no image was written")?;
        output::save(&image, &output)?;
        // The process ends soon, and the system takes its memory back at once.
        std::mem::forget(image);
        stats
    };
    let seconds = started.elapsed().as_secs_f64();
    if !args.quiet {
        eprintln!("{}", report::summary(&scene, &stats, seconds, &output));
    }
    // The process ends here, and the system takes its memory back at once; freeing the
    // scene piece by piece first took ~20 ms of the dragon's 0.85 s.
    std::mem::forget(scene);
    Ok(())
}

/// The AOV kinds named by `--aov`, in order, without repeats.
fn parse_aovs(names: &[String]) -> Result<Vec<Aov>> {
    let mut aovs = Vec::new();
    for name in names {
        let aov = Aov::from_name(name.trim()).with_context(|| {
            let known: Vec<_> = Aov::ALL.iter().map(|aov| aov.name()).collect();
            format!(
                "--aov: unknown term \"{name}\"; expected some of {}",
                known.join(", ")
            )
        })?;
        if !aovs.contains(&aov) {
            aovs.push(aov);
        }
    }
    Ok(aovs)
}

/// `out.png` with `ambient` → `out.ambient.png` (the same folder and extension).
fn aov_path(output: &Path, suffix: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|stem| stem.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match output.extension() {
        Some(extension) => format!("{stem}.{suffix}.{}", extension.to_string_lossy()),
        None => format!("{stem}.{suffix}"),
    };
    output.with_file_name(name)
}

/// Renders the image and its per-term images; in float formats the terms add up exactly to
/// the image (see `phong::aov`).
fn write_with_aovs(
    scene: &Scene,
    aovs: &[Aov],
    output: &Path,
    quiet: bool,
    started: Instant,
) -> Result<()> {
    let buffers = render_aovs(scene);
    output::save(&buffers.beauty(), output)?;
    let mut written = vec![output.display().to_string()];
    for &aov in aovs {
        for (suffix, image) in buffers.images(aov) {
            let path = aov_path(output, &suffix);
            output::save(&image, &path)?;
            written.push(path.display().to_string());
        }
    }
    if !quiet {
        eprintln!(
            "wrote {} in {:.3} s",
            written.join(", "),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run_explain(args: &ExplainArgs) -> Result<()> {
    let scene = load_scene_with_limits(&args.scene, args.limits.limits())?;
    let (x, y) = parse_pixel(&args.pixel)?;
    let settings = &scene.settings;
    let explanation = phong::explain::explain_pixel(&scene, x, y).with_context(|| {
        format!(
            "--pixel {x},{y} is outside the {}×{} image (x in 0..{}, y in 0..{})",
            settings.width, settings.height, settings.width, settings.height
        )
    })?;
    if args.json {
        println!("{}", explanation.to_json());
    } else {
        print!("{}", explanation.to_text());
    }
    Ok(())
}

/// `X,Y` as two pixel coordinates.
fn parse_pixel(text: &str) -> Result<(u32, u32)> {
    let parsed = text
        .split_once(',')
        .and_then(|(x, y)| Some((x.trim().parse().ok()?, y.trim().parse().ok()?)));
    parsed
        .with_context(|| format!("--pixel: \"{text}\" is not X,Y (two whole numbers, e.g. 12,40)"))
}

fn run_check(args: &CheckArgs) -> Result<()> {
    let scene: Scene = load_scene_with_limits(&args.scene, args.limits.limits())?;
    print_warnings(&scene);
    println!("{}", report::describe(&args.scene, &scene));
    Ok(())
}

/// Each warning of the scene (from its files and from `phong::lint`), once, on stderr.
fn print_warnings(scene: &Scene) {
    for warning in scene.warnings.iter().chain(&phong::lint::lint(scene)) {
        eprintln!("warning: {warning}");
    }
}

fn overrides(args: &RenderArgs) -> RenderOverrides {
    RenderOverrides {
        width: args.width,
        height: args.height,
        samples: args.samples,
        model: args.model.map(|model| match model {
            ModelArg::Phong => SpecularModel::Phong,
            ModelArg::BlinnPhong => SpecularModel::BlinnPhong,
        }),
        viewer: args.viewer.map(|viewer| match viewer {
            ViewerArg::Local => Viewer::Local,
            ViewerArg::Infinite => Viewer::Infinite,
        }),
        shadows: args.no_shadows.then_some(false),
    }
}

/// `scene.toml` renders to `scene.png` in the current folder; the built-in scene to
/// `phong.png`.
fn default_output(scene: Option<&Path>) -> PathBuf {
    let stem = scene.and_then(|path| path.file_stem()).map_or_else(
        || "phong".into(),
        |stem| stem.to_string_lossy().into_owned(),
    );
    PathBuf::from(format!("{stem}.png"))
}
