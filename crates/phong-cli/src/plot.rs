//! `phong plot`: the lecture's figures drawn from the equation. `lobe` is the specular factor
//! against φ, the angle between `V` and `R` ("shiny against dull"); `row` is the ambient,
//! diffuse and specular terms along one image row of a scene.
//!
//! Drawing goes through `plotters` into an RGB buffer (or an SVG string) with the embedded
//! DejaVu Sans font, so no system font is needed; files are written atomically.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::args::{LobeArgs, ModelArg, RowArgs};
use phong::aov::pixel_terms;
use phong::image::{EncodeError, Framebuffer};
use phong::io::scene_file::load_scene_with_limits;
use phong::output;

/// DejaVu Sans (licence: assets/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name the embedded font is registered under.
pub const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters, once per process.
pub fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The font is compiled in and known to be valid.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// Saves an RGB8 buffer as a PNG, atomically, through phong's writer.
pub fn save_rgb(rgb: &[u8], width: u32, height: u32, path: &Path) -> Result<()> {
    let mut image = Framebuffer::new(width, height);
    for (i, pixel) in rgb.chunks_exact(3).enumerate() {
        let (x, y) = (i as u32 % width, i as u32 / width);
        let encoded = [pixel[0], pixel[1], pixel[2]];
        image.set(x, y, encoded.map(|v| f32::from(v) / 255.0), encoded);
    }
    output::save(&image, path)?;
    Ok(())
}

/// The output kind of a plot.
#[derive(Clone, Copy, PartialEq, Eq)]
enum PlotFormat {
    Png,
    Svg,
}

fn plot_format(path: &Path) -> Result<PlotFormat> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("png") => Ok(PlotFormat::Png),
        Some("svg") => Ok(PlotFormat::Svg),
        _ => bail!(
            "{}: a plot is written as .png or .svg, not \"{}\"",
            path.display(),
            extension.unwrap_or_default()
        ),
    }
}

/// Renders a figure into the file: `figure` is called with a PNG or an SVG drawing area.
macro_rules! write_figure {
    ($path:expr, $size:expr, $figure:ident, $($arg:expr),*) => {{
        let path: &Path = $path;
        let (width, height): (u32, u32) = $size;
        register_font();
        match plot_format(path)? {
            PlotFormat::Png => {
                let mut rgb = vec![255u8; width as usize * height as usize * 3];
                {
                    let root = BitMapBackend::with_buffer(&mut rgb, (width, height))
                        .into_drawing_area();
                    $figure(&root, $($arg),*)?;
                    root.present().map_err(|e| anyhow!("cannot draw the plot: {e}"))?;
                }
                save_rgb(&rgb, width, height, path)
            }
            PlotFormat::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, (width, height))
                        .into_drawing_area();
                    $figure(&root, $($arg),*)?;
                    root.present().map_err(|e| anyhow!("cannot draw the plot: {e}"))?;
                }
                output::write_atomically(path, |out| {
                    use std::io::Write as _;
                    out.write_all(svg.as_bytes()).map_err(EncodeError::Io)
                })?;
                Ok(())
            }
        }
    }};
}

/// The colours of the curves, one per exponent or term.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// The specular factor at angle `phi` (radians) between `V` and `R`, for `V` in the plane of
/// `N` and `L`:
///
/// ```text
/// Phong:        spec = cos(φ)^ns           (V·R = cos φ), 0 beyond ±90°
/// Blinn-Phong:  spec = cos(φ/2)^ns         (H lies halfway, so the angle N–H is φ/2)
/// ```
///
/// The second line: with `N` at angle 0, `L` at `+θ` and `R` at `−θ`, a `V` at `−θ + φ` has
/// `H` at `(θ + (−θ + φ))/2 = φ/2`, whatever θ.
pub fn lobe_spec(model: ModelArg, phi: f64, ns: f64) -> f64 {
    let cosine = match model {
        ModelArg::Phong => phi.cos(),
        ModelArg::BlinnPhong => (phi / 2.0).cos(),
    };
    if cosine > 0.0 { cosine.powf(ns) } else { 0.0 }
}

fn model_label(model: ModelArg) -> (&'static str, &'static str) {
    match model {
        ModelArg::Phong => ("Phong", "(V·R)^ns = cos(φ)^ns"),
        ModelArg::BlinnPhong => ("Blinn-Phong", "(N·H)^ns = cos(φ/2)^ns"),
    }
}

fn drawing<E: std::error::Error + Send + Sync>(error: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("cannot draw the plot: {error}")
}

/// A chart with `f64` axes, as both figures draw them.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the chart's grid and its two axis descriptions.
fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .draw()
        .map_err(drawing)
}

/// Draws curve number `i` (its colour is the palette's `i`-th, round again past the end) with
/// a legend entry `label`.
fn draw_curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    i: usize,
    label: impl Into<String>,
    points: impl IntoIterator<Item = (f64, f64)>,
) -> Result<()> {
    let color = PALETTE[i % PALETTE.len()];
    chart
        .draw_series(LineSeries::new(points, color.stroke_width(2)))
        .map_err(drawing)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(())
}

/// Draws the legend of the chart's curves at `position`, over a pale background.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .label_font((FAMILY, 14))
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(drawing)
}

/// The lobe figure: polar on the left, cartesian on the right, one curve per `ns`.
fn lobe_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    model: ModelArg,
    exponents: &[f64],
) -> Result<()> {
    root.fill(&WHITE).map_err(drawing)?;
    let (name, formula) = model_label(model);
    let root = root
        .titled(
            &format!("{name} specular lobe: shiny against dull ({formula})"),
            (FAMILY, 22),
        )
        .map_err(drawing)?;
    let (width, _) = root.dim_in_pixel();
    let (polar, cartesian) = root.split_horizontally(width * 9 / 20);
    let angles: Vec<f64> = (-900..=900).map(|i| f64::from(i) / 10.0).collect();

    // Polar: the distance from the surface point is spec, the direction is φ from R. The
    // ranges (1.3 wide, 1.2 high) match the panel's shape, so Phong's ns = 1 draws a true
    // circle; a wider lobe (Blinn-Phong's cos(φ/2)) widens the x range so nothing is cut off.
    let widest = exponents
        .iter()
        .flat_map(|&ns| {
            angles.iter().map(move |&degrees| {
                let phi = f64::to_radians(degrees);
                (lobe_spec(model, phi, ns) * phi.sin()).abs()
            })
        })
        .fold(0.0f64, f64::max);
    let half_width = (widest * 1.08).max(0.65);
    let mut chart = ChartBuilder::on(&polar)
        .caption("polar: distance = spec, angle = φ from R", (FAMILY, 16))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(-half_width..half_width, -0.05f64..1.15f64)
        .map_err(drawing)?;
    draw_axes(&mut chart, "spec · sin φ", "spec · cos φ  (along R)")?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (0.0, 1.1)],
            BLACK.mix(0.4).stroke_width(1),
        ))
        .map_err(drawing)?;
    chart
        .draw_series(std::iter::once(Text::new(
            "R",
            (0.03, 1.12),
            (FAMILY, 16).into_font(),
        )))
        .map_err(drawing)?;
    for (i, &ns) in exponents.iter().enumerate() {
        let points = angles.iter().map(|&degrees| {
            let phi = degrees.to_radians();
            let spec = lobe_spec(model, phi, ns);
            (spec * phi.sin(), spec * phi.cos())
        });
        draw_curve(&mut chart, i, format!("ns = {ns}"), points)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;

    // Cartesian: spec against φ in degrees.
    let mut chart = ChartBuilder::on(&cartesian)
        .caption("cartesian: spec against φ", (FAMILY, 16))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(-90f64..90f64, 0f64..1.05f64)
        .map_err(drawing)?;
    draw_axes(
        &mut chart,
        "φ, the angle between V and R (degrees)",
        "specular factor spec",
    )?;
    for (i, &ns) in exponents.iter().enumerate() {
        let points = angles
            .iter()
            .map(|&degrees| (degrees, lobe_spec(model, degrees.to_radians(), ns)));
        draw_curve(&mut chart, i, format!("ns = {ns}"), points)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// `phong plot lobe`.
pub fn run_lobe(args: &LobeArgs) -> Result<()> {
    if args.ns.is_empty() || args.ns.iter().any(|ns| !ns.is_finite() || *ns < 0.0) {
        bail!("--ns: every exponent must be a finite number ≥ 0");
    }
    write_figure!(&args.output, (1200, 560), lobe_figure, args.model, &args.ns)
}

/// The row figure: the three terms, as the mean of R, G and B, against x.
fn row_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[(&str, Vec<f64>)],
) -> Result<()> {
    root.fill(&WHITE).map_err(drawing)?;
    let width = series.first().map_or(1, |(_, values)| values.len());
    let top = series
        .iter()
        .flat_map(|(_, values)| values.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.08;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 20))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..width as f64, 0f64..top)
        .map_err(drawing)?;
    draw_axes(&mut chart, "pixel x", "term, mean of R, G, B (linear)")?;
    for (i, (name, values)) in series.iter().enumerate() {
        let points = values.iter().enumerate().map(|(x, &v)| (x as f64 + 0.5, v));
        draw_curve(&mut chart, i, *name, points)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// `phong plot row`.
pub fn run_row(args: &RowArgs) -> Result<()> {
    let scene = load_scene_with_limits(&args.scene, args.limits.limits())?;
    let settings = &scene.settings;
    if args.y >= settings.height {
        bail!(
            "--y {} is outside the image: rows are 0..{}",
            args.y,
            settings.height
        );
    }
    let mean = |c: phong::Color| (c.x + c.y + c.z) / 3.0;
    let terms: Vec<_> = (0..settings.width)
        .map(|x| pixel_terms(&scene, x, args.y))
        .collect();
    let series = [
        (
            "ambient ka·Ia",
            terms.iter().map(|t| mean(t.ambient)).collect(),
        ),
        (
            "diffuse Σ kd·max(N·L, 0)…",
            terms.iter().map(|t| mean(t.diffuse)).collect(),
        ),
        (
            "specular Σ ks·spec…",
            terms.iter().map(|t| mean(t.specular)).collect(),
        ),
    ];
    let name = args
        .scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("{name}: the terms along row y = {}", args.y);
    write_figure!(&args.output, (1000, 480), row_figure, &title, &series)
        .with_context(|| format!("cannot write {}", args.output.display()))
}
