//! `phong sweep`: render every combination of swept scene keys and lay the images out on one
//! contact sheet, each labelled with its values.
//!
//! Each `--set KEY=V1,V2,…` edits the scene's TOML text (with `toml_edit`, so comments and
//! layout stay) and the edited text is parsed again with `parse_scene_with`, so every key of
//! the scene format can be swept and every value is validated as in a scene file.

use std::path::Path;

use anyhow::{Context, Result, bail};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use toml_edit::{DocumentMut, Item, Table, TableLike, Value};

use crate::args::SweepArgs;
use crate::plot::{FAMILY, register_font, save_rgb};
use phong::io::scene_file::{SceneOptions, parse_scene_with};
use phong::render::{RenderControl, render};
use phong::scene::RenderOverrides;

/// One `--set`: a dotted key and the values it takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// `materials.red.ns`, `lights.0.intensity`, `render.model`, …
    pub key: String,
    /// The values, as TOML text (`10`, `[1.0, 0.5, 0.0]`, `blinn-phong`).
    pub values: Vec<String>,
}

/// Parses `KEY=V1,V2,…`; commas inside `[…]` belong to a vector value.
pub fn parse_sweep(text: &str) -> Result<Sweep> {
    let Some((key, values)) = text.split_once('=') else {
        bail!("--set: \"{text}\" is not KEY=V1,V2,…");
    };
    let key = key.trim();
    if key.is_empty() {
        bail!("--set: \"{text}\" has no key before '='");
    }
    let mut parts = Vec::new();
    let (mut depth, mut current) = (0i32, String::new());
    for c in values.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut current).trim().to_owned());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current.trim().to_owned());
    if parts.iter().any(String::is_empty) {
        bail!("--set {key}: an empty value in \"{values}\"");
    }
    Ok(Sweep {
        key: key.to_owned(),
        values: parts,
    })
}

/// A TOML value from the text of a `--set` value: a number, boolean or array as TOML reads it,
/// anything else as a string (`phong`, `blinn-phong`).
fn toml_value(text: &str) -> Value {
    text.parse::<Value>().unwrap_or_else(|_| Value::from(text))
}

/// One step of a dotted key: a table key, or an index into an array of tables.
enum Segment<'k> {
    Name(&'k str),
    Index(usize),
}

fn segments(key: &str) -> Vec<Segment<'_>> {
    key.split('.')
        .flat_map(|part| {
            // `lights[1]` is the same as `lights.1`.
            let (name, index) = match part.split_once('[') {
                Some((name, rest)) => (name, rest.strip_suffix(']')),
                None => (part, None),
            };
            let first = match name.parse::<usize>() {
                Ok(i) => Segment::Index(i),
                Err(_) => Segment::Name(name),
            };
            std::iter::once(first).chain(index.and_then(|i| i.parse().ok()).map(Segment::Index))
        })
        .collect()
}

/// Sets `key` (dotted) to `value` in the document; missing tables are created, so the scene
/// parser is the one that says whether the key exists.
pub fn set_key(document: &mut DocumentMut, key: &str, value: Value) -> Result<()> {
    set_in(document.as_table_mut(), &segments(key), value, key)
}

fn set_in(table: &mut dyn TableLike, path: &[Segment<'_>], value: Value, key: &str) -> Result<()> {
    let Some((Segment::Name(name), rest)) = path.split_first() else {
        bail!("--set {key}: a key must start with a name, not an index");
    };
    if rest.is_empty() {
        table.insert(name, Item::Value(value));
        return Ok(());
    }
    if table.get(name).is_none() {
        table.insert(name, Item::Table(Table::new()));
    }
    let item = table.get_mut(name).expect("just inserted");
    match rest.split_first() {
        Some((Segment::Index(i), after)) => {
            let element: &mut dyn TableLike = match item {
                Item::ArrayOfTables(array) => array
                    .get_mut(*i)
                    .map(|t| t as &mut dyn TableLike)
                    .with_context(|| format!("--set {key}: there is no {name}[{i}]"))?,
                Item::Value(Value::Array(array)) => array
                    .get_mut(*i)
                    .and_then(Value::as_inline_table_mut)
                    .map(|t| t as &mut dyn TableLike)
                    .with_context(|| format!("--set {key}: there is no table {name}[{i}]"))?,
                _ => bail!("--set {key}: {name} is not an array of tables"),
            };
            set_in(element, after, value, key)
        }
        _ => {
            let inner = item
                .as_table_like_mut()
                .with_context(|| format!("--set {key}: {name} is not a table"))?;
            set_in(inner, rest, value, key)
        }
    }
}

/// Every combination of the sweeps' values; the first sweep varies fastest.
pub fn combinations(sweeps: &[Sweep]) -> Vec<Vec<&str>> {
    let mut all: Vec<Vec<&str>> = vec![Vec::new()];
    for sweep in sweeps {
        all = all
            .into_iter()
            .flat_map(|prefix| {
                sweep.values.iter().map(move |value| {
                    let mut next = prefix.clone();
                    next.push(value.as_str());
                    next
                })
            })
            .collect();
    }
    // Make the first sweep vary fastest: the product above varies the last fastest.
    all.sort_by_key(|combination| {
        combination
            .iter()
            .zip(sweeps)
            .rev()
            .map(|(value, sweep)| sweep.values.iter().position(|v| v == value).unwrap_or(0))
            .collect::<Vec<_>>()
    });
    all
}

/// Height of one label line under an image, in pixels.
const LINE_HEIGHT: u32 = 20;
/// Space around each image, in pixels.
const GAP: u32 = 8;

/// `phong sweep`.
pub fn run_sweep(args: &SweepArgs) -> Result<()> {
    let sweeps: Vec<Sweep> = args
        .sets
        .iter()
        .map(|text| parse_sweep(text))
        .collect::<Result<_>>()?;
    phong::output::check_output_path(&args.output)?;
    if phong::output::ImageFormat::from_path(&args.output)? != phong::output::ImageFormat::Png {
        bail!(
            "{}: a contact sheet is written as .png",
            args.output.display()
        );
    }
    let text = std::fs::read_to_string(&args.scene)
        .with_context(|| format!("cannot read {}", args.scene.display()))?;
    let base: DocumentMut = text
        .parse()
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.scene.display()))?;
    let base_dir = args.scene.parent().map(Path::to_owned).unwrap_or_default();
    let name = args.scene.display().to_string();

    let mut images = Vec::new();
    for combination in combinations(&sweeps) {
        let mut document = base.clone();
        let mut label = Vec::new();
        for (sweep, value) in sweeps.iter().zip(&combination) {
            set_key(&mut document, &sweep.key, toml_value(value))?;
            label.push(format!("{} = {value}", sweep.key));
        }
        let mut scene = parse_scene_with(
            &document.to_string(),
            &format!("{name} (with {})", label.join(", ")),
            &SceneOptions::from_files(base_dir.clone()).with_limits(args.limits.limits()),
        )?;
        if let Some(width) = args.width {
            let aspect = f64::from(scene.settings.height) / f64::from(scene.settings.width);
            let height = ((f64::from(width) * aspect).round() as u32).max(1);
            scene.apply_overrides(
                &RenderOverrides {
                    width: Some(width),
                    height: Some(height),
                    ..RenderOverrides::default()
                },
                &args.limits.limits(),
            )?;
        }
        let (image, _) = render(&scene, RenderControl::default())?;
        images.push((image, label));
    }
    write_sheet(&images, sweeps[0].values.len(), &args.output)
}

/// Lays the images out in rows of `columns`, each with its label lines under it.
fn write_sheet(
    images: &[(phong::Framebuffer, Vec<String>)],
    columns: usize,
    path: &Path,
) -> Result<()> {
    register_font();
    let style = (FAMILY, 15)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    // A cell is as wide as its widest image or label line, so labels never overlap.
    let label_width = images
        .iter()
        .flat_map(|(_, label)| label.iter())
        .map(|text| {
            plotters::style::FontDesc::new(FontFamily::Name(FAMILY), 15.0, FontStyle::Normal)
                .box_size(text)
                .map_or(0, |(w, _)| w)
        })
        .max()
        .unwrap_or(0);
    let image_width = images.iter().map(|(i, _)| i.width()).max().unwrap_or(1);
    let cell_width = image_width.max(label_width + GAP);
    let image_height = images.iter().map(|(i, _)| i.height()).max().unwrap_or(1);
    let lines = images.iter().map(|(_, l)| l.len()).max().unwrap_or(0) as u32;
    let cell_height = image_height + lines * LINE_HEIGHT + GAP;
    let columns = columns.clamp(1, images.len().max(1)) as u32;
    let rows = (images.len() as u32).div_ceil(columns);
    let width = columns * (cell_width + GAP) + GAP;
    let height = rows * (cell_height + GAP) + GAP;
    let mut rgb = vec![255u8; width as usize * height as usize * 3];
    for (index, (image, _)) in images.iter().enumerate() {
        let (cell_left, top) = cell_origin(index as u32, columns, cell_width, cell_height);
        let left = cell_left + (cell_width - image.width()) / 2;
        for y in 0..image.height() {
            for x in 0..image.width() {
                let at = ((top + y) as usize * width as usize + (left + x) as usize) * 3;
                rgb[at..at + 3].copy_from_slice(&image.encoded(x, y));
            }
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        for (index, (_, label)) in images.iter().enumerate() {
            let (left, top) = cell_origin(index as u32, columns, cell_width, cell_height);
            for (line, text) in label.iter().enumerate() {
                let x = (left + cell_width / 2) as i32;
                let y = (top + image_height + 3 + line as u32 * LINE_HEIGHT) as i32;
                root.draw(&Text::new(text.as_str(), (x, y), style.clone()))
                    .map_err(|e| anyhow::anyhow!("cannot draw a label: {e}"))?;
            }
        }
        root.present()
            .map_err(|e| anyhow::anyhow!("cannot draw the sheet: {e}"))?;
    }
    save_rgb(&rgb, width, height, path)
}

fn cell_origin(index: u32, columns: u32, cell_width: u32, cell_height: u32) -> (u32, u32) {
    let (column, row) = (index % columns, index / columns);
    (
        GAP + column * (cell_width + GAP),
        GAP + row * (cell_height + GAP),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_commas_outside_brackets() {
        let sweep = parse_sweep("lights.0.intensity=[1, 0, 0],0.5").unwrap();
        assert_eq!(sweep.key, "lights.0.intensity");
        assert_eq!(sweep.values, ["[1, 0, 0]", "0.5"]);
    }

    #[test]
    fn the_first_sweep_varies_fastest() {
        let sweeps = [parse_sweep("a=1,2").unwrap(), parse_sweep("b=x,y").unwrap()];
        let all = combinations(&sweeps);
        assert_eq!(all, [["1", "x"], ["2", "x"], ["1", "y"], ["2", "y"]]);
    }

    #[test]
    fn keys_reach_into_arrays_of_tables_and_create_missing_tables() {
        let mut document: DocumentMut = "[[lights]]\ntype = \"point\"\n".parse().unwrap();
        set_key(
            &mut document,
            "lights.0.intensity",
            toml_value("[1, 0.5, 0]"),
        )
        .unwrap();
        set_key(&mut document, "render.model", toml_value("blinn-phong")).unwrap();
        let text = document.to_string();
        assert!(text.contains("intensity = [1, 0.5, 0]"), "{text}");
        assert!(text.contains("[render]\nmodel = \"blinn-phong\""), "{text}");
        assert!(set_key(&mut document, "lights.3.intensity", toml_value("1")).is_err());
    }
}
