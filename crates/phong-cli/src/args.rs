//! The command line: every command and flag, with its help text.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use phong::io::budget::parse_byte_size;
use phong::scene::Limits;
use phong::texture::MAX_TEXTURE_SIZE;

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
    /// Show the whole computation of one pixel, in the lecture's symbols, with its numbers.
    Explain(ExplainArgs),
    /// Plot the specular lobe against the angle φ, or the terms along one image row.
    Plot(PlotArgs),
    /// Render every combination of swept scene keys into one labelled contact sheet.
    Sweep(SweepArgs),
}

/// Flags of `phong render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML, see docs/scene-format.md). Without it, the built-in scene.
    pub scene: Option<PathBuf>,
    /// Output image: .png, .pfm or .exr [default: the scene's name with .png, or phong.png]
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Image width in pixels (1..=16384, or up to --max-size), instead of render.width.
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..))]
    pub width: Option<u32>,
    /// Image height in pixels (1..=16384, or up to --max-size), instead of render.height.
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..))]
    pub height: Option<u32>,
    /// Primary rays per pixel (1..=4096, or up to --max-samples), instead of render.samples.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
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
    /// Worker threads, for loading the meshes and for the render [default: one per core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Print nothing but errors: no progress bar, no summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Also write per-term images beside OUT (out.ambient.png, …): any of ambient, diffuse,
    /// specular, mirror, emission, normal, depth, shadow, lights, gates, comma-separated.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub aov: Vec<String>,
    /// The largest scene accepted.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The `--max-*` flags: the largest scene a command accepts (docs/limits.md). A scene over
/// one of them fails before it is loaded or rendered, and the message names the flag.
#[derive(Debug, clap::Args)]
#[command(next_help_heading = "Limits (docs/limits.md)")]
pub struct LimitArgs {
    /// Largest image width or height, in pixels.
    #[arg(long, value_name = "PIXELS", default_value_t = Limits::default().max_dimension,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub max_size: u32,
    /// Largest width × height, in pixels.
    #[arg(long, value_name = "PIXELS", default_value_t = Limits::default().max_pixels,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub max_pixels: u64,
    /// Largest render.samples.
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_samples,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub max_samples: u32,
    /// Largest render.max_depth (mirror bounces).
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_depth)]
    pub max_depth: u32,
    /// Most triangles in all the scene's meshes together, counted from each file before it
    /// is read.
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_triangles)]
    pub max_triangles: u64,
    /// Memory budget: the estimated framebuffer, meshes (file, arrays, BVH) and textures
    /// together, checked before loading. Bytes, or with K, M, G, T (powers of 1024): 512M,
    /// 4G, 4GiB.
    #[arg(long, value_name = "SIZE", default_value = "4GiB",
          value_parser = parse_memory)]
    pub max_memory: u64,
    /// Largest texture width or height, in texels, read from its header before decoding
    /// (at most 16384).
    #[arg(long, value_name = "TEXELS", default_value_t = Limits::default().max_texture_dimension,
          value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_TEXTURE_SIZE)))]
    pub max_texture: u32,
}

impl LimitArgs {
    /// The library's [`Limits`] these flags give.
    pub fn limits(&self) -> Limits {
        Limits {
            max_dimension: self.max_size,
            max_pixels: self.max_pixels,
            max_samples: self.max_samples,
            max_depth: self.max_depth,
            max_triangles: self.max_triangles,
            max_memory_bytes: self.max_memory,
            max_texture_dimension: self.max_texture,
        }
    }
}

/// `--max-memory`: a byte size (`phong::io::budget::parse_byte_size`).
fn parse_memory(text: &str) -> Result<u64, String> {
    parse_byte_size(text).map_err(|error| error.to_string())
}

/// Flags of `phong explain`.
#[derive(Debug, clap::Args)]
pub struct ExplainArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The pixel, `X,Y` (x rightwards, y downwards from the top-left pixel).
    #[arg(long, value_name = "X,Y")]
    pub pixel: String,
    /// Print the explanation as JSON (schema: docs/explain-json.md).
    #[arg(long)]
    pub json: bool,
    /// The largest scene accepted.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Flags of `phong plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// What to plot.
    #[command(subcommand)]
    pub plot: PlotCommand,
}

/// The plots.
#[derive(Debug, Subcommand)]
pub enum PlotCommand {
    /// The specular factor against φ, the angle between V and R: polar and cartesian.
    Lobe(LobeArgs),
    /// The ambient, diffuse and specular terms along one image row of a scene.
    Row(RowArgs),
}

/// Flags of `phong plot lobe`.
#[derive(Debug, clap::Args)]
pub struct LobeArgs {
    /// The exponents to draw, comma-separated.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "1,10,50,200"
    )]
    pub ns: Vec<f64>,
    /// Specular model.
    #[arg(long, value_enum, default_value = "phong")]
    pub model: ModelArg,
    /// Output: .png or .svg.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
}

/// Flags of `phong plot row`.
#[derive(Debug, clap::Args)]
pub struct RowArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The image row, from 0 at the top.
    #[arg(long, value_name = "Y")]
    pub y: u32,
    /// Output: .png or .svg.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// The largest scene accepted.
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Flags of `phong sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// A key and its values, `KEY=V1,V2,…` (e.g. materials.red.ns=1,10,100); repeat the flag
    /// to sweep several keys: every combination is rendered. Vectors are written [x, y, z].
    #[arg(long = "set", value_name = "KEY=V1,V2", required = true)]
    pub sets: Vec<String>,
    /// Width of each image in the sheet, in pixels [default: the scene's width]; the height
    /// keeps the scene's aspect ratio.
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub width: Option<u32>,
    /// The contact sheet: .png.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// The largest scene accepted (by each image of the sheet).
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Flags of `phong check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The scene file to validate.
    pub scene: PathBuf,
    /// The largest scene accepted.
    #[command(flatten)]
    pub limits: LimitArgs,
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
