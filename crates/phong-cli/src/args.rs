//! The command line: every command and flag, with its help text.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// Render scenes of the classic illumination model (ambient, Lambert diffuse, Phong and
/// Blinn-Phong specular) exactly, and check scene files.
#[derive(Debug, Parser)]
#[command(name = "phong", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene file (or, without one, the built-in lecture scene) to an image.
    ///
    /// The format follows the extension of OUT: .png (8-bit, the scene's encoding), .pfm or
    /// .exr (32-bit float, linear, unclamped). Flags override the scene file's `[render]` keys.
    Render(RenderArgs),
    /// Validate a scene file and summarise it, without rendering.
    Check(CheckArgs),
}

/// Flags of `phong render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML, see docs/scene-format.md). Without it, the built-in scene.
    pub scene: Option<PathBuf>,
    /// Output image: .png, .pfm or .exr [default: the scene's name with .png, or phong.png]
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Image width in pixels (1..=16384), instead of render.width.
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: Option<u32>,
    /// Image height in pixels (1..=16384), instead of render.height.
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: Option<u32>,
    /// Primary rays per pixel (1..=4096), instead of render.samples.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub samples: Option<u32>,
    /// Specular model, instead of render.model.
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Viewer for the specular term, instead of render.viewer.
    #[arg(long, value_enum)]
    pub viewer: Option<ViewerArg>,
    /// Turn every shadow off (render.shadows = false).
    #[arg(long)]
    pub no_shadows: bool,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Print nothing but errors: no progress bar, no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Flags of `phong check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The scene file to validate.
    pub scene: PathBuf,
}

/// `--model`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ModelArg {
    /// (V·R)^ns with R = 2(N·L)N − L.
    Phong,
    /// (N·H)^ns with H = (L + V)/|L + V|.
    BlinnPhong,
}

/// `--viewer`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ViewerArg {
    /// V = −d, the true direction to the eye.
    Local,
    /// V = −forward of the camera, the same at every point.
    Infinite,
}
