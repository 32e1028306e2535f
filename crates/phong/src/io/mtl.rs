//! Wavefront MTL files: the materials of OBJ meshes (SPEC §3).
//!
//! What is read, per `newmtl name`:
//!
//! - `Ka`, `Kd`, `Ks`, `Ke`: one number (grey) or three (`r g b`), non-negative, as
//!   `ka kd ks ke`; `Ns` (≥ 0) as `ns`. A material starts as [`Material::mesh_default`]
//!   (`kd = 0.8`, `ks = 0`, `ns = 1`, `ke = 0`), so that one without `Kd` looks like a mesh
//!   without any material; without `Ka`, `ka = kd` (SPEC §1) and
//!   [`MeshMaterial::ka_from_file`] is false.
//! - `illum 0` → [`Illumination::ColorOnly`], `1` → [`Illumination::NoSpecular`], `2` →
//!   [`Illumination::Full`]; `3` to `10` (ray-traced reflection, glass, …) are drawn as
//!   `illum 2`, with a warning. Without `illum`, the material uses the full model.
//! - `map_Kd file`: the diffuse texture, relative to the MTL file (`\` in the path is read as
//!   `/`). Options (`-s`, `-o`, `-t`, `-mm`, `-bm`, `-clamp`, …) are skipped with a warning.
//!
//! Statements that do not change the illumination model (`Ni`, `d`, `Tr`, `Tf`, `Pe`, PBR
//! extensions, other `map_*`, `bump`, `disp`, `decal`, `refl`, `norm`) are ignored silently;
//! any other keyword once with a warning. Keywords are matched without regard to case.
//! `spectral` and `xyz` colours are ignored with a warning.
//!
//! Errors (`file:line:column: message`): a malformed number, a wrong count of numbers, a
//! negative coefficient, a statement before the first `newmtl`, an `illum` that is not an
//! integer from 0 to 10. A texture that cannot be read or decoded is a warning: the material
//! is drawn without it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::color::Color;
use crate::io::obj::{Lines, Tokens, shown};
use crate::io::{MeshError, MeshPlace};
use crate::material::{Illumination, Material};
use crate::mesh::MeshMaterial;
use crate::texture::Texture;

/// The materials of one MTL file, in the order the file defines them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlLibrary {
    /// The materials.
    pub materials: Vec<MeshMaterial>,
    /// Things ignored or replaced, each as `file:line: message`.
    pub warnings: Vec<String>,
}

/// Reads the MTL file at `path`, and the textures it names, from the file system.
pub fn load_mtl(path: &Path) -> Result<MtlLibrary, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_mtl(&String::from_utf8_lossy(&bytes), path, &|file: &Path| {
        std::fs::read(file)
    })
}

/// Parses the MTL text of the file `path` (which names it in messages and against which
/// texture paths are resolved); `read_file` supplies the textures.
pub fn parse_mtl(
    text: &str,
    path: &Path,
    read_file: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<MtlLibrary, MeshError> {
    let mut parser = MtlParser {
        path,
        directory: path.parent().unwrap_or(Path::new("")),
        read_file,
        library: MtlLibrary::default(),
        current: None,
        textures: HashMap::new(),
        warned: Vec::new(),
    };
    for line in Lines::new(text.as_bytes(), 1) {
        parser.statement(&line.text, line.number)?;
    }
    parser.finish_material();
    Ok(parser.library)
}

/// A material being read: the coefficients so far, and whether `Ka` came.
struct Pending {
    name: String,
    material: Material,
    ka: Option<Color>,
    texture: Option<Texture>,
}

struct MtlParser<'a> {
    path: &'a Path,
    directory: &'a Path,
    read_file: &'a dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
    library: MtlLibrary,
    current: Option<Pending>,
    /// Textures already read, by path: materials often share one.
    textures: HashMap<PathBuf, Option<Texture>>,
    /// Kinds of warnings already given, so that each is given once.
    warned: Vec<String>,
}

/// Keywords that do not change the illumination model: transparency, refraction, PBR
/// extensions, bump and displacement maps.
const IGNORED: &[&str] = &[
    "ni",
    "d",
    "tr",
    "tf",
    "pe",
    "pr",
    "pm",
    "ps",
    "pc",
    "pcr",
    "aniso",
    "anisor",
    "sharpness",
    "bump",
    "disp",
    "decal",
    "refl",
    "norm",
];

impl MtlParser<'_> {
    fn error(&self, line: u32, column: u32, message: String) -> MeshError {
        MeshError::Malformed {
            path: self.path.to_path_buf(),
            place: MeshPlace::Line { line, column },
            message,
        }
    }

    fn warn(&mut self, kind: String, line: u32, message: String) {
        if !self.warned.contains(&kind) {
            self.warned.push(kind);
            self.library
                .warnings
                .push(format!("{}:{line}: {message}", self.path.display()));
        }
    }

    fn finish_material(&mut self) {
        if let Some(mut pending) = self.current.take() {
            pending.material.ka = pending.ka.unwrap_or(pending.material.kd);
            self.library.materials.push(MeshMaterial {
                name: pending.name,
                material: pending.material,
                diffuse_texture: pending.texture,
                ka_from_file: pending.ka.is_some(),
            });
        }
    }

    fn statement(&mut self, text: &[u8], line: u32) -> Result<(), MeshError> {
        let mut tokens = Tokens::new(text);
        let Some((column, first)) = tokens.next() else {
            return Ok(());
        };
        let keyword = shown(first).to_ascii_lowercase();
        if keyword == "newmtl" {
            self.finish_material();
            let (_, name) = tokens.rest();
            if name.is_empty() {
                return Err(self.error(line, column, "`newmtl` needs a material name".into()));
            }
            self.current = Some(Pending {
                name: shown(name).into_owned(),
                material: Material::mesh_default(),
                ka: None,
                texture: None,
            });
            return Ok(());
        }
        let known = matches!(keyword.as_str(), "ka" | "kd" | "ks" | "ke" | "ns" | "illum")
            || keyword.starts_with("map_")
            || IGNORED.contains(&keyword.as_str());
        if !known {
            self.warn(
                keyword.clone(),
                line,
                format!("`{}` statements are not read; ignored", shown(first)),
            );
            return Ok(());
        }
        if self.current.is_none() {
            return Err(self.error(
                line,
                column,
                format!("`{}` comes before the first `newmtl`", shown(first)),
            ));
        }
        match keyword.as_str() {
            "ka" | "kd" | "ks" | "ke" => {
                let Some(color) = self.color(tokens, first, line, column)? else {
                    return Ok(());
                };
                let pending = self.current.as_mut().expect("checked above");
                match keyword.as_str() {
                    "ka" => pending.ka = Some(color),
                    "kd" => pending.material.kd = color,
                    "ks" => pending.material.ks = color,
                    _ => pending.material.ke = color,
                }
            }
            "ns" => {
                let ns = self.only_number(tokens, first, line, column)?;
                self.current.as_mut().expect("checked above").material.ns = ns;
            }
            "illum" => {
                let (value_column, value) = tokens.next().ok_or_else(|| {
                    self.error(line, column, "`illum` needs a number from 0 to 10".into())
                })?;
                let illumination = match value {
                    b"0" => Illumination::ColorOnly,
                    b"1" => Illumination::NoSpecular,
                    b"2" => Illumination::Full,
                    b"3" | b"4" | b"5" | b"6" | b"7" | b"8" | b"9" | b"10" => {
                        self.warn(
                            format!("illum {}", shown(value)),
                            line,
                            format!(
                                "illum {} is drawn as illum 2 (ambient, diffuse and specular)",
                                shown(value)
                            ),
                        );
                        Illumination::Full
                    }
                    _ => {
                        return Err(self.error(
                            line,
                            value_column,
                            format!(
                                "illum \"{}\" is not one of the models 0 to 10",
                                shown(value)
                            ),
                        ));
                    }
                };
                self.current
                    .as_mut()
                    .expect("checked above")
                    .material
                    .illumination = illumination;
            }
            "map_kd" => self.diffuse_map(tokens, line, column)?,
            _ => {} // other maps and the ignored keywords
        }
        Ok(())
    }

    /// A finite non-negative number.
    fn number(&self, token: &[u8], line: u32, column: u32, what: &[u8]) -> Result<f64, MeshError> {
        match fast_float2::parse::<f64, _>(token) {
            Ok(value) if value.is_finite() && value >= 0.0 => Ok(value),
            Ok(value) if value.is_finite() => Err(self.error(
                line,
                column,
                format!(
                    "{}: {value} is negative; coefficients must be ≥ 0",
                    shown(what)
                ),
            )),
            _ => Err(self.error(
                line,
                column,
                format!(
                    "{}: \"{}\" is not a finite number",
                    shown(what),
                    shown(token)
                ),
            )),
        }
    }

    /// The one number of a statement such as `Ns 32`.
    fn only_number(
        &self,
        mut tokens: Tokens<'_>,
        what: &[u8],
        line: u32,
        column: u32,
    ) -> Result<f64, MeshError> {
        let (value_column, value) = tokens
            .next()
            .ok_or_else(|| self.error(line, column, format!("`{}` needs a number", shown(what))))?;
        if let Some((extra_column, _)) = tokens.next() {
            return Err(self.error(
                line,
                extra_column,
                format!("`{}` takes one number", shown(what)),
            ));
        }
        self.number(value, line, value_column, what)
    }

    /// `r g b` or one grey value; `None` for the `spectral` and `xyz` forms, which are
    /// ignored with a warning.
    fn color(
        &mut self,
        tokens: Tokens<'_>,
        what: &[u8],
        line: u32,
        column: u32,
    ) -> Result<Option<Color>, MeshError> {
        let tokens: Vec<(u32, &[u8])> = tokens.collect();
        if let Some((_, form)) = tokens.first()
            && (form.eq_ignore_ascii_case(b"spectral") || form.eq_ignore_ascii_case(b"xyz"))
        {
            self.warn(
                format!("colour {}", shown(form)),
                line,
                format!(
                    "`{} {}` colours are not read; the statement is ignored",
                    shown(what),
                    shown(form)
                ),
            );
            return Ok(None);
        }
        let values = tokens
            .iter()
            .map(|&(column, token)| self.number(token, line, column, what))
            .collect::<Result<Vec<f64>, MeshError>>()?;
        match values[..] {
            [grey] => Ok(Some(Color::splat(grey))),
            [r, g, b] => Ok(Some(Color::new(r, g, b))),
            _ => Err(self.error(
                line,
                column,
                format!(
                    "`{}` needs three numbers r g b (or one, for grey); it has {}",
                    shown(what),
                    values.len()
                ),
            )),
        }
    }

    /// `map_Kd [options] file`.
    fn diffuse_map(
        &mut self,
        mut tokens: Tokens<'_>,
        line: u32,
        column: u32,
    ) -> Result<(), MeshError> {
        let mut options = Vec::new();
        loop {
            let mut peek = Tokens::new(tokens.rest().1);
            let Some((_, option)) = peek.next() else {
                break;
            };
            // How many arguments each option takes: (at least, at most) numbers or words.
            let arguments = match option {
                b"-blendu" | b"-blendv" | b"-cc" | b"-clamp" | b"-imfchan" | b"-type" | b"-bm"
                | b"-boost" | b"-texres" => (1, 1),
                b"-mm" => (2, 2),
                b"-o" | b"-s" | b"-t" => (1, 3),
                _ => break,
            };
            tokens.next();
            options.push(shown(option).into_owned());
            for taken in 0..arguments.1 {
                let rest = tokens.rest().1;
                let Some((_, argument)) = Tokens::new(rest).next() else {
                    break;
                };
                if taken >= arguments.0 && fast_float2::parse::<f64, _>(argument).is_err() {
                    break;
                }
                tokens.next();
            }
        }
        let (_, file) = tokens.rest();
        if file.is_empty() {
            return Err(self.error(line, column, "`map_Kd` needs a file name".into()));
        }
        if !options.is_empty() {
            self.warn(
                "map options".into(),
                line,
                format!(
                    "map_Kd options ({}) are not applied; ignored",
                    options.join(" ")
                ),
            );
        }
        let asked = shown(file).replace('\\', "/");
        let texture_path = self.directory.join(&asked);
        let texture = match self.textures.get(&texture_path) {
            Some(texture) => texture.clone(),
            None => {
                let name = &self.current.as_ref().expect("checked by the caller").name;
                let texture = match (self.read_file)(&texture_path) {
                    Ok(bytes) => match Texture::decode(&bytes, &texture_path) {
                        Ok(texture) => Some(texture),
                        Err(error) => {
                            let message = format!(
                                "map_Kd \"{asked}\": {error}; material \"{name}\" is drawn \
                                 without a texture"
                            );
                            self.warn(format!("texture {asked}"), line, message);
                            None
                        }
                    },
                    Err(error) => {
                        let message = format!(
                            "map_Kd \"{asked}\": cannot read {} ({error}); material \
                             \"{name}\" is drawn without a texture",
                            texture_path.display()
                        );
                        self.warn(format!("texture {asked}"), line, message);
                        None
                    }
                };
                self.textures.insert(texture_path, texture.clone());
                texture
            }
        };
        self.current
            .as_mut()
            .expect("checked by the caller")
            .texture = texture;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses `text` as `dir/box.mtl`, with `files` as the only other files there are.
    fn parse_with(text: &str, files: &[(&str, Vec<u8>)]) -> Result<MtlLibrary, MeshError> {
        let files: HashMap<PathBuf, Vec<u8>> = files
            .iter()
            .map(|(name, bytes)| (Path::new("dir").join(name), bytes.clone()))
            .collect();
        parse_mtl(text, Path::new("dir/box.mtl"), &move |path: &Path| {
            files
                .get(path)
                .cloned()
                .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
        })
    }

    fn parse(text: &str) -> MtlLibrary {
        parse_with(text, &[]).unwrap()
    }

    fn error(text: &str) -> String {
        parse_with(text, &[]).unwrap_err().to_string()
    }

    #[test]
    fn the_coefficients_map_to_the_material() {
        let library = parse(
            "newmtl plastic\n  Ka 0.1 0.2 0.3\n  Kd 0.7 0.1 0.1\n\tKs 0.5\n  Ns 32\n  Ke 0 0 1\n",
        );
        assert_eq!(library.materials.len(), 1);
        let plastic = &library.materials[0];
        assert_eq!(plastic.name, "plastic");
        assert!(plastic.ka_from_file);
        assert_eq!(plastic.material.ka, Color::new(0.1, 0.2, 0.3));
        assert_eq!(plastic.material.kd, Color::new(0.7, 0.1, 0.1));
        assert_eq!(plastic.material.ks, Color::splat(0.5));
        assert_eq!(plastic.material.ns, 32.0);
        assert_eq!(plastic.material.ke, Color::new(0.0, 0.0, 1.0));
        assert_eq!(plastic.material.kr, Color::ZERO);
        assert_eq!(plastic.material.illumination, Illumination::Full);
        assert_eq!(plastic.diffuse_texture, None);
        assert!(library.warnings.is_empty());
    }

    #[test]
    fn without_ka_the_ambient_reflectance_follows_kd() {
        let library = parse("newmtl wall\nKd 0.63 0.065 0.05\n");
        let wall = &library.materials[0];
        assert_eq!(wall.material.ka, Color::new(0.63, 0.065, 0.05));
        assert!(!wall.ka_from_file);
    }

    #[test]
    fn a_material_without_kd_is_the_default_grey() {
        // kd = 0.8 as for a mesh without material; ks = 0, ns = 1, ke as given.
        let light = &parse("newmtl light\nKe 1 1 1\nPe 10 10 10\n").materials[0];
        assert_eq!(light.material.kd, Color::splat(0.8));
        assert_eq!(light.material.ka, Color::splat(0.8));
        assert_eq!(light.material.ks, Color::ZERO);
        assert_eq!(light.material.ns, 1.0);
        assert_eq!(light.material.ke, Color::ONE);
    }

    #[test]
    fn illum_zero_one_and_two_choose_the_terms() {
        let library = parse("newmtl a\nillum 0\nnewmtl b\nillum 1\nnewmtl c\nillum 2\n");
        let modes: Vec<Illumination> = library
            .materials
            .iter()
            .map(|m| m.material.illumination)
            .collect();
        assert_eq!(
            modes,
            [
                Illumination::ColorOnly,
                Illumination::NoSpecular,
                Illumination::Full
            ]
        );
        assert!(library.warnings.is_empty());
    }

    #[test]
    fn other_illum_models_are_drawn_as_two_with_a_warning() {
        let library = parse("newmtl glass\nillum 7\nnewmtl glass2\nillum 7\n");
        assert_eq!(
            library.materials[0].material.illumination,
            Illumination::Full
        );
        assert_eq!(
            library.warnings,
            ["dir/box.mtl:2: illum 7 is drawn as illum 2 (ambient, diffuse and specular)"]
        );
        assert_eq!(
            error("newmtl a\nillum 11\n"),
            "dir/box.mtl:2:7: illum \"11\" is not one of the models 0 to 10"
        );
    }

    #[test]
    fn statements_outside_the_model_are_ignored_silently_and_unknown_ones_once() {
        let library = parse(
            "newmtl a\nNi 1.5\nd 0.5\nTr 0.5\nTf 1 1 1\nmap_Bump b.png\nbump b.png\n\
             KEY 1\nKEY 2\n",
        );
        assert_eq!(library.materials.len(), 1);
        assert_eq!(
            library.warnings,
            ["dir/box.mtl:8: `KEY` statements are not read; ignored"]
        );
    }

    #[test]
    fn keywords_are_matched_without_regard_to_case() {
        let library = parse("NEWMTL a\nkd 0.5 0.5 0.5\nKA 0.1\n");
        assert_eq!(library.materials[0].material.kd, Color::splat(0.5));
        assert_eq!(library.materials[0].material.ka, Color::splat(0.1));
    }

    #[test]
    fn malformed_records_are_errors_at_their_line() {
        assert_eq!(
            error("newmtl a\n\nKd 0.5 0.5\n"),
            "dir/box.mtl:3:1: `Kd` needs three numbers r g b (or one, for grey); it has 2"
        );
        assert_eq!(
            error("newmtl a\nKs 0.5 -0.1 0.5\n"),
            "dir/box.mtl:2:8: Ks: -0.1 is negative; coefficients must be ≥ 0"
        );
        assert_eq!(
            error("newmtl a\nNs high\n"),
            "dir/box.mtl:2:4: Ns: \"high\" is not a finite number"
        );
        assert_eq!(
            error("Kd 1 1 1\nnewmtl a\n"),
            "dir/box.mtl:1:1: `Kd` comes before the first `newmtl`"
        );
        assert_eq!(
            error("newmtl\n"),
            "dir/box.mtl:1:1: `newmtl` needs a material name"
        );
    }

    /// A 2 × 1 RGB PNG: one white texel, one black.
    fn white_black_png() -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, 2, 1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&[255, 255, 255, 0, 0, 0]).unwrap();
        writer.finish().unwrap();
        bytes
    }

    #[test]
    fn map_kd_reads_the_texture_relative_to_the_mtl_file() {
        let library = parse_with(
            "newmtl a\nmap_Kd textures\\wood.png\nnewmtl b\nmap_Kd textures/wood.png\n",
            &[("textures/wood.png", white_black_png())],
        )
        .unwrap();
        let texture = library.materials[0].diffuse_texture.as_ref().unwrap();
        assert_eq!((texture.width, texture.height), (2, 1));
        // sRGB 255 is linear 1; sRGB 0 is linear 0.
        assert_eq!(texture.texels, [[1.0; 3], [0.0; 3]]);
        assert_eq!(library.materials[1].diffuse_texture.as_ref(), Some(texture));
        assert!(library.warnings.is_empty());
    }

    #[test]
    fn map_kd_options_are_skipped_with_a_warning() {
        let library = parse_with(
            "newmtl a\nmap_Kd -s 2 2 1 -o 0.5 -clamp on -bm 0.5 my wood.png\n",
            &[("my wood.png", white_black_png())],
        )
        .unwrap();
        assert!(library.materials[0].diffuse_texture.is_some());
        assert_eq!(
            library.warnings,
            ["dir/box.mtl:2: map_Kd options (-s -o -clamp -bm) are not applied; ignored"]
        );
    }

    #[test]
    fn a_missing_texture_is_a_warning_that_says_where_it_was_looked_for() {
        let library = parse_with("newmtl a\nKd 1 1 1\nmap_Kd lost.png\n", &[]).unwrap();
        assert_eq!(library.materials[0].diffuse_texture, None);
        assert_eq!(library.materials[0].material.kd, Color::ONE);
        assert_eq!(
            library.warnings,
            [
                "dir/box.mtl:3: map_Kd \"lost.png\": cannot read dir/lost.png (no such file); \
                 material \"a\" is drawn without a texture"
            ]
        );
    }

    #[test]
    fn a_texture_that_cannot_be_decoded_is_a_warning() {
        let library = parse_with(
            "newmtl a\nmap_Kd bad.png\n",
            &[("bad.png", b"PNG? no".to_vec())],
        )
        .unwrap();
        assert_eq!(library.materials[0].diffuse_texture, None);
        assert_eq!(library.warnings.len(), 1);
        assert!(
            library.warnings[0].starts_with("dir/box.mtl:2: map_Kd \"bad.png\": dir/bad.png: "),
            "{}",
            library.warnings[0]
        );
    }

    #[test]
    fn spectral_colours_are_ignored_with_a_warning() {
        let library = parse("newmtl a\nKd spectral wood.rfl 1.0\n");
        assert_eq!(library.materials[0].material.kd, Color::splat(0.8));
        assert_eq!(
            library.warnings,
            ["dir/box.mtl:2: `Kd spectral` colours are not read; the statement is ignored"]
        );
    }
}
