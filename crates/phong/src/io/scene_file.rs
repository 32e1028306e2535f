//! The TOML scene file of SPEC §3: parsing and validation, with the file, line, column and
//! key of every error.
//!
//! The document is parsed with `toml`'s span-keeping parser and then read table by table.
//! Each table states the keys it accepts (which depend on a light's or an object's `type`),
//! so a misspelt key, or one that belongs to another type, is an error that names it.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::budget::{BudgetError, MeshEstimate, SceneUsage};
use super::location::{LineIndex, Location};
use crate::camera::{Camera, CameraError, Projection};
use crate::color::{Color, Encoding};
use crate::geometry::{Mesh, MeshShading, Plane, Shape, Sphere, Transform};
use crate::io::MeshError;
use crate::io::file_access::FileAccess;
use crate::light::{Attenuation, DirectionalLight, Light, PointLight, SpotLight};
use crate::material::Material;
use crate::math::Vec3;
use crate::mesh::MeshData;
use crate::scene::{LimitError, Limits, NamedMaterial, Object, RenderSettings, Scene};
use crate::shading::{SpecularModel, Viewer};

/// A scene file that cannot be used: where, which key, and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct SceneError {
    /// Where in the file.
    pub location: Location,
    /// The dotted path of the key, e.g. `lights[1].cutoff` (empty for syntax errors).
    pub key: String,
    /// What is wrong.
    pub kind: SceneErrorKind,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.location, self.kind)
        } else {
            write!(f, "{}: {}: {}", self.location, self.key, self.kind)
        }
    }
}

/// The classes of scene-file errors.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneErrorKind {
    /// The text is not valid TOML.
    #[error("invalid TOML: {0}")]
    Syntax(String),
    /// A key this table does not accept.
    #[error("unknown key \"{key}\"{suggestion}; accepted here: {accepted}")]
    UnknownKey {
        /// The key as written.
        key: String,
        /// ` (did you mean "…"?)`, or empty.
        suggestion: String,
        /// The keys this table accepts.
        accepted: String,
    },
    /// A value of the wrong TOML type.
    #[error("expected {expected}, found {found}")]
    WrongType {
        /// What the key takes.
        expected: &'static str,
        /// What the file has.
        found: String,
    },
    /// A required key is absent.
    #[error("missing required key \"{key}\"{context}")]
    MissingKey {
        /// The missing key.
        key: &'static str,
        /// Why it is required, e.g. ` (a spot light needs it)`.
        context: String,
    },
    /// A string that is not one of the accepted words.
    #[error("\"{value}\" is not one of {accepted}")]
    UnknownChoice {
        /// The value as written.
        value: String,
        /// The accepted values.
        accepted: String,
    },
    /// An object names a material that `[materials]` does not define.
    #[error("material \"{name}\" is not defined{suggestion}; defined: {known}")]
    UndefinedMaterial {
        /// The name as written.
        name: String,
        /// ` (did you mean "…"?)`, or empty.
        suggestion: String,
        /// The defined names.
        known: String,
    },
    /// `nan` or `inf`.
    #[error("{0} is not a finite number")]
    NonFinite(String),
    /// A direction or normal of length zero.
    #[error("[{0}] has zero length, so it gives no direction")]
    ZeroLength(String),
    /// `up` parallel to `look_at − position`.
    #[error("up is parallel to the view direction (look_at − position); choose another up")]
    UpParallelToView,
    /// `look_at` equals `position`.
    #[error("look_at is the same point as position, so there is no view direction")]
    NoViewDirection,
    /// A number outside its range.
    #[error("{value} is outside {allowed}")]
    OutOfRange {
        /// The value as written.
        value: String,
        /// The accepted range.
        allowed: String,
    },
    /// A negative coefficient, intensity or attenuation.
    #[error("{0} is negative; it must be 0 or more")]
    Negative(String),
    /// A radius, scale or height that is not positive.
    #[error("{0} is not positive; it must be greater than 0")]
    NotPositive(String),
    /// The mesh file of a `type = "mesh"` object cannot be used.
    #[error("{0}")]
    Mesh(String),
    /// A mesh would take the scene over one of its [`Limits`] (counted before it is read).
    #[error(transparent)]
    OverBudget(#[from] BudgetError),
    /// The render settings and the scene together are over the memory budget.
    #[error(transparent)]
    OverLimit(#[from] LimitError),
}

/// A scene file that could not be read or used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: cannot read the scene file: {source}", path.display())]
    Read {
        /// The path given.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file's content is wrong.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// Counts what a mesh file will need before it is read (the path is already joined to
/// `base_dir`): the estimate, whether its triangle count is an upper bound, and the largest
/// file it should read to find out. [`super::budget::estimate_mesh`] for real files.
pub type EstimateMesh<'a> =
    &'a dyn Fn(&Path, &FileAccess, u64) -> Result<(MeshEstimate, bool), MeshError>;

/// How a scene file reaches the mesh files it names, and how large a scene it accepts.
pub struct SceneOptions<'a> {
    /// The folder that `file = ...` paths are relative to (the scene file's folder).
    pub base_dir: PathBuf,
    /// Reads a mesh file (the path is already joined to `base_dir`) and the files it names,
    /// under the policy.
    pub load_mesh: &'a dyn Fn(&Path, &FileAccess) -> Result<MeshData, MeshError>,
    /// Counts a mesh file's triangles, vertices and textures before `load_mesh` reads it, so
    /// that a mesh over the [`Limits`] is refused before it is allocated.
    pub estimate_mesh: EstimateMesh<'a>,
    /// Which files may be read: anywhere, or only inside one root folder.
    pub access: FileAccess,
    /// The largest scene accepted.
    pub limits: Limits,
}

impl SceneOptions<'_> {
    /// Mesh paths relative to `base_dir`, read from anywhere in the file system.
    pub fn from_files(base_dir: impl Into<PathBuf>) -> SceneOptions<'static> {
        SceneOptions {
            base_dir: base_dir.into(),
            load_mesh: &super::mesh_file::load_mesh_with,
            estimate_mesh: &super::budget::estimate_mesh,
            access: FileAccess::Anywhere,
            limits: Limits::default(),
        }
    }

    /// The same options with other limits.
    pub fn with_limits(self, limits: Limits) -> Self {
        Self { limits, ..self }
    }

    /// Mesh paths relative to `base_dir`, and every file read confined to `root`: `..`,
    /// absolute paths and symbolic links that lead outside it are refused.
    pub fn confined(
        base_dir: impl Into<PathBuf>,
        root: impl Into<PathBuf>,
    ) -> SceneOptions<'static> {
        SceneOptions {
            access: FileAccess::Within(root.into()),
            ..Self::from_files(base_dir)
        }
    }
}

/// Reads and validates the scene file at `path`; mesh files are found relative to it.
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read, [`LoadError::Scene`] when it is invalid.
pub fn load_scene(path: &Path) -> Result<Scene, LoadError> {
    load_scene_with_limits(path, Limits::default())
}

/// Reads and validates the scene file at `path` under `limits` (the command line's
/// `--max-*` flags); mesh files are found relative to it.
///
/// # Errors
/// [`LoadError::Read`] when the file cannot be read, [`LoadError::Scene`] when it is invalid
/// or over a limit.
pub fn load_scene_with_limits(path: &Path, limits: Limits) -> Result<Scene, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
        path: path.to_owned(),
        source,
    })?;
    let base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
    Ok(parse_scene_with(
        &text,
        &path.display().to_string(),
        &SceneOptions::from_files(base_dir).with_limits(limits),
    )?)
}

/// Parses and validates a scene from `text`; `file` names it in error messages, and mesh
/// files are read relative to the folder of `file` (the current folder for a bare name).
///
/// # Errors
/// The first problem found, with its location and key.
pub fn parse_scene(text: &str, file: &str) -> Result<Scene, SceneError> {
    let base_dir = Path::new(file)
        .parent()
        .map(Path::to_owned)
        .unwrap_or_default();
    parse_scene_with(text, file, &SceneOptions::from_files(base_dir))
}

/// Parses and validates a scene from `text`, reading mesh files through `options`.
///
/// # Errors
/// The first problem found, with its location and key.
pub fn parse_scene_with(
    text: &str,
    file: &str,
    options: &SceneOptions<'_>,
) -> Result<Scene, SceneError> {
    let index = LineIndex::new(file, text);
    let document = DeTable::parse(text).map_err(|error| SceneError {
        location: index.locate(error.span().map_or(0, |span| span.start)),
        key: String::new(),
        kind: SceneErrorKind::Syntax(error.message().trim().to_owned()),
    })?;
    let reader = Reader {
        index: &index,
        limits: options.limits,
        options,
        warnings: std::cell::RefCell::new(Vec::new()),
        usage: std::cell::Cell::new(SceneUsage::default()),
    };
    let root = TableReader {
        reader: &reader,
        table: document.get_ref(),
        span: 0..0,
        path: String::new(),
        context: String::new(),
    };
    reader.scene(&root)
}

type Value<'i> = Spanned<DeValue<'i>>;

/// The state shared by every table of one file.
struct Reader<'a> {
    index: &'a LineIndex<'a>,
    limits: Limits,
    options: &'a SceneOptions<'a>,
    /// Things the user should know that are not errors (from mesh files).
    warnings: std::cell::RefCell<Vec<String>>,
    /// What the scene needs so far, against `limits`: the framebuffer, then each mesh.
    usage: std::cell::Cell<SceneUsage>,
}

/// One table of the document, with its dotted path for messages.
struct TableReader<'r, 'i> {
    reader: &'r Reader<'r>,
    table: &'r DeTable<'i>,
    /// Where the table begins: missing keys are reported there.
    span: Range<usize>,
    /// `lights[1]`, `render`, … (empty for the document itself).
    path: String,
    /// ` (a spot light needs it)`: appended to missing-key messages.
    context: String,
}

type Result<T, E = SceneError> = std::result::Result<T, E>;

impl Reader<'_> {
    fn error(&self, span: &Range<usize>, key: &str, kind: SceneErrorKind) -> SceneError {
        SceneError {
            location: self.index.locate(span.start),
            key: key.to_owned(),
            kind,
        }
    }

    fn scene(&self, root: &TableReader<'_, '_>) -> Result<Scene> {
        root.check_keys(&[
            "render",
            "camera",
            "ambient",
            "lights",
            "materials",
            "objects",
        ])?;
        let settings = match root.table("render")? {
            Some(table) => self.render_settings(&table)?,
            None => {
                let settings = RenderSettings::default();
                self.limits
                    .check_memory(&settings, 0)
                    .map_err(|error| root.error_at("render", SceneErrorKind::OverLimit(error)))?;
                settings
            }
        };
        self.usage.set(SceneUsage {
            image_bytes: super::budget::framebuffer_bytes(settings.width, settings.height),
            ..SceneUsage::default()
        });
        let camera = match root.table("camera")? {
            Some(table) => self.camera(&table)?,
            None => return Err(root.missing("camera")),
        };
        let ambient = match root.table("ambient")? {
            Some(table) => {
                table.check_keys(&["intensity"])?;
                table.required(table.non_negative_color("intensity"), "intensity")?
            }
            None => Color::ZERO,
        };
        let lights = root
            .array_of_tables("lights")?
            .iter()
            .map(|table| self.light(table))
            .collect::<Result<Vec<_>>>()?;
        let mut materials = match root.table("materials")? {
            Some(table) => self.materials(&table)?,
            None => Vec::new(),
        };
        let mut objects = Vec::new();
        for table in root.array_of_tables("objects")? {
            objects.push(self.object(&table, &mut materials)?);
        }
        let mut scene = Scene::new(settings, camera, ambient, lights, materials, objects);
        scene.warnings = self.warnings.take();
        scene.resident_bytes = self.usage.get().scene_bytes;
        Ok(scene)
    }

    fn render_settings(&self, table: &TableReader<'_, '_>) -> Result<RenderSettings> {
        table.check_keys(&[
            "width",
            "height",
            "samples",
            "model",
            "viewer",
            "shadows",
            "max_depth",
            "background",
            "encoding",
        ])?;
        let defaults = RenderSettings::default();
        let limits = &self.limits;
        let width = table.integer_limited("width", 1, limits.max_dimension, "--max-size")?;
        let height = table.integer_limited("height", 1, limits.max_dimension, "--max-size")?;
        let settings = RenderSettings {
            width: width.unwrap_or(defaults.width),
            height: height.unwrap_or(defaults.height),
            samples: table
                .integer_limited("samples", 1, limits.max_samples, "--max-samples")?
                .unwrap_or(defaults.samples),
            model: table
                .choice(
                    "model",
                    &[
                        ("phong", SpecularModel::Phong),
                        ("blinn-phong", SpecularModel::BlinnPhong),
                    ],
                )?
                .unwrap_or(defaults.model),
            viewer: table
                .choice(
                    "viewer",
                    &[("local", Viewer::Local), ("infinite", Viewer::Infinite)],
                )?
                .unwrap_or(defaults.viewer),
            shadows: table.boolean("shadows")?.unwrap_or(defaults.shadows),
            max_depth: table
                .integer_limited("max_depth", 0, limits.max_depth, "--max-depth")?
                .unwrap_or(defaults.max_depth),
            background: table
                .non_negative_color("background")?
                .unwrap_or(defaults.background),
            encoding: table
                .choice(
                    "encoding",
                    &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
                )?
                .unwrap_or(defaults.encoding),
        };
        // Each value is in its range (read above); what is left is width × height and the
        // framebuffer's memory.
        let key = if width.is_some() { "width" } else { "height" };
        limits
            .check(&settings)
            .and_then(|()| limits.check_memory(&settings, 0))
            .map_err(|error| table.error_at(key, SceneErrorKind::OverLimit(error)))?;
        Ok(settings)
    }

    fn camera(&self, table: &TableReader<'_, '_>) -> Result<Camera> {
        table.check_keys(&[
            "position",
            "look_at",
            "up",
            "fov_y",
            "projection",
            "ortho_height",
        ])?;
        let position = table.required(table.vec3("position"), "position")?;
        let look_at = table.required(table.vec3("look_at"), "look_at")?;
        let up = table.direction("up")?.unwrap_or(Vec3::Y);
        let projection = table
            .choice(
                "projection",
                &[("perspective", false), ("orthographic", true)],
            )?
            .unwrap_or(false);
        let fov_y_degrees = table.number("fov_y")?.unwrap_or(45.0);
        if !(fov_y_degrees > 0.0 && fov_y_degrees < 180.0) {
            return Err(table.error_at(
                "fov_y",
                SceneErrorKind::OutOfRange {
                    value: fov_y_degrees.to_string(),
                    allowed: "(0, 180) degrees".into(),
                },
            ));
        }
        let projection = if projection {
            let ortho = table.with_context(" (an orthographic camera needs it)");
            let ortho_height = ortho.required(ortho.positive("ortho_height"), "ortho_height")?;
            Projection::Orthographic { ortho_height }
        } else {
            table.positive("ortho_height")?;
            Projection::Perspective { fov_y_degrees }
        };
        Camera::look_at(position, look_at, up, projection).map_err(|error| match error {
            CameraError::NoViewDirection => {
                table.error_at("look_at", SceneErrorKind::NoViewDirection)
            }
            CameraError::UpParallelToView => {
                let key = if table.value("up").is_some() {
                    "up"
                } else {
                    "look_at"
                };
                table.error_at(key, SceneErrorKind::UpParallelToView)
            }
        })
    }

    fn light(&self, table: &TableReader<'_, '_>) -> Result<Light> {
        let kind = table.required(
            table.choice("type", &[("point", 0u8), ("directional", 1), ("spot", 2)]),
            "type",
        )?;
        let intensity = |t: &TableReader<'_, '_>| -> Result<Color> {
            Ok(t.non_negative_color("intensity")?.unwrap_or(Color::ONE))
        };
        let shadows =
            |t: &TableReader<'_, '_>| -> Result<bool> { Ok(t.boolean("shadows")?.unwrap_or(true)) };
        match kind {
            0 => {
                let table = table.with_context(" (a point light needs it)");
                table.check_keys(&["type", "position", "intensity", "attenuation", "shadows"])?;
                Ok(Light::Point(PointLight {
                    position: table.required(table.vec3("position"), "position")?,
                    intensity: intensity(&table)?,
                    attenuation: table.attenuation()?,
                    shadows: shadows(&table)?,
                }))
            }
            1 => {
                let table = table.with_context(" (a directional light needs it)");
                table.check_keys(&["type", "direction", "intensity", "shadows"])?;
                Ok(Light::Directional(DirectionalLight {
                    direction: table.required(table.direction("direction"), "direction")?,
                    intensity: intensity(&table)?,
                    shadows: shadows(&table)?,
                }))
            }
            _ => {
                let table = table.with_context(" (a spot light needs it)");
                table.check_keys(&[
                    "type",
                    "position",
                    "direction",
                    "cutoff",
                    "exponent",
                    "intensity",
                    "attenuation",
                    "shadows",
                ])?;
                let cutoff_degrees = table.required(table.number("cutoff"), "cutoff")?;
                if !(cutoff_degrees > 0.0 && cutoff_degrees <= 90.0) {
                    return Err(table.error_at(
                        "cutoff",
                        SceneErrorKind::OutOfRange {
                            value: cutoff_degrees.to_string(),
                            allowed: "(0, 90] degrees".into(),
                        },
                    ));
                }
                Ok(Light::Spot(SpotLight {
                    position: table.required(table.vec3("position"), "position")?,
                    direction: table.required(table.direction("direction"), "direction")?,
                    cutoff_degrees,
                    exponent: table.non_negative("exponent")?.unwrap_or(0.0),
                    intensity: intensity(&table)?,
                    attenuation: table.attenuation()?,
                    shadows: shadows(&table)?,
                }))
            }
        }
    }

    fn materials(&self, table: &TableReader<'_, '_>) -> Result<Vec<NamedMaterial>> {
        let mut materials = Vec::new();
        for (name, value) in table.table {
            let key_path = table.key_path(name.get_ref());
            let DeValue::Table(inner) = value.get_ref() else {
                return Err(self.error(
                    &value.span(),
                    &key_path,
                    SceneErrorKind::WrongType {
                        expected: "a table of material coefficients",
                        found: describe(value.get_ref()),
                    },
                ));
            };
            let material = TableReader {
                reader: self,
                table: inner,
                span: name.span(),
                path: key_path,
                context: " (every material needs kd)".into(),
            };
            materials.push(NamedMaterial::new(
                name.get_ref().to_string(),
                self.material(&material)?,
            ));
        }
        Ok(materials)
    }

    fn material(&self, table: &TableReader<'_, '_>) -> Result<Material> {
        table.check_keys(&["ka", "kd", "ks", "ns", "kr", "ke"])?;
        let kd = table.required(table.non_negative_color("kd"), "kd")?;
        let defaults = Material::diffuse(kd);
        Ok(Material {
            ka: table.non_negative_color("ka")?.unwrap_or(defaults.ka),
            kd,
            ks: table.non_negative_color("ks")?.unwrap_or(defaults.ks),
            ns: table.non_negative("ns")?.unwrap_or(defaults.ns),
            kr: table.non_negative_color("kr")?.unwrap_or(defaults.kr),
            ke: table.non_negative_color("ke")?.unwrap_or(defaults.ke),
            illumination: defaults.illumination,
        })
    }

    fn object(
        &self,
        table: &TableReader<'_, '_>,
        materials: &mut Vec<NamedMaterial>,
    ) -> Result<Object> {
        let kind = table.required(
            table.choice("type", &[("sphere", 0u8), ("plane", 1), ("mesh", 2)]),
            "type",
        )?;
        let shape = match kind {
            0 => {
                let table = table.with_context(" (a sphere needs it)");
                table.check_keys(&["type", "center", "radius", "material"])?;
                Shape::Sphere(Sphere {
                    center: table.required(table.vec3("center"), "center")?,
                    radius: table.required(table.positive("radius"), "radius")?,
                })
            }
            1 => {
                let table = table.with_context(" (a plane needs it)");
                table.check_keys(&["type", "point", "normal", "material"])?;
                Shape::Plane(Plane {
                    point: table.required(table.vec3("point"), "point")?,
                    normal: table.required(table.direction("normal"), "normal")?,
                })
            }
            _ => {
                let table = table.with_context(" (a mesh needs it)");
                table.check_keys(&[
                    "type",
                    "file",
                    "material",
                    "shading",
                    "translate",
                    "rotate",
                    "scale",
                ])?;
                let scene_material = self.object_material(&table, materials)?;
                return self.mesh(&table, scene_material, materials);
            }
        };
        let material = match self.object_material(table, materials)? {
            Some(index) => index,
            None => default_material(materials),
        };
        Ok(Object { shape, material })
    }

    /// The scene material an object names with `material`, if it names one.
    fn object_material(
        &self,
        table: &TableReader<'_, '_>,
        materials: &[NamedMaterial],
    ) -> Result<Option<usize>> {
        let Some(name) = table.string("material")? else {
            return Ok(None);
        };
        let found = materials.iter().position(|m| m.name == name);
        found.map(Some).ok_or_else(|| {
            let known: Vec<&str> = materials.iter().map(|m| m.name.as_str()).collect();
            table.error_at(
                "material",
                SceneErrorKind::UndefinedMaterial {
                    suggestion: did_you_mean(name, &known),
                    known: if known.is_empty() {
                        "none".into()
                    } else {
                        known.join(", ")
                    },
                    name: name.to_owned(),
                },
            )
        })
    }

    /// A `type = "mesh"` object: the file is read, transformed and given its materials.
    fn mesh(
        &self,
        table: &TableReader<'_, '_>,
        scene_material: Option<usize>,
        materials: &mut Vec<NamedMaterial>,
    ) -> Result<Object> {
        let file = table.required(table.string("file"), "file")?;
        let shading = table
            .choice(
                "shading",
                &[
                    ("flat", MeshShading::Flat),
                    ("gouraud", MeshShading::Gouraud),
                    ("phong", MeshShading::Phong),
                ],
            )?
            .unwrap_or_default();
        let scale = match table.value("scale") {
            Some(value) if matches!(value.get_ref(), DeValue::Array(_)) => {
                table.triple(value, "scale", "a number or [sx, sy, sz]")?
            }
            Some(_) => Vec3::splat(table.required(table.number("scale"), "scale")?),
            None => Vec3::ONE,
        };
        if scale.min_element() <= 0.0 {
            return Err(table.error_at(
                "scale",
                SceneErrorKind::NotPositive(scale.min_element().to_string()),
            ));
        }
        let transform = Transform {
            scale,
            rotate_degrees: table.vec3("rotate")?.unwrap_or(Vec3::ZERO),
            translate: table.vec3("translate")?.unwrap_or(Vec3::ZERO),
        };
        let path = self.options.base_dir.join(file);
        let mesh_error = |message: String| table.error_at("file", SceneErrorKind::Mesh(message));
        self.options
            .access
            .check(&path)
            .map_err(|error| mesh_error(error.to_string()))?;
        // Counted before it is read: a mesh over the limits is refused before its arrays
        // are allocated. A file larger than the budget is not even opened.
        let mut usage = self.usage.get();
        let (estimate, upper_bound) =
            (self.options.estimate_mesh)(&path, &self.options.access, self.limits.max_memory_bytes)
                .map_err(|error| mesh_error(error.to_string()))?;
        usage
            .add_mesh(Path::new(file), &estimate, upper_bound, &self.limits)
            .map_err(|error| table.error_at("file", SceneErrorKind::OverBudget(error)))?;
        self.usage.set(usage);
        let mut data = (self.options.load_mesh)(&path, &self.options.access)
            .map_err(|error| mesh_error(error.to_string()))?;
        let file_materials = match scene_material {
            Some(_) => Vec::new(),
            None => mesh_materials(&data, file, materials),
        };
        let fallback = scene_material.unwrap_or_else(|| default_material(materials));
        let material_of = |index: Option<u32>| -> u32 {
            let from_file = index.and_then(|i| file_materials.get(i as usize).copied());
            from_file.unwrap_or(fallback) as u32
        };
        let use_file_appearance = scene_material.is_none();
        // The warnings before the build, which takes the file's arrays as its own.
        let mut mesh_warnings = std::mem::take(&mut data.warnings);
        mesh_warnings.extend(crate::lint::mesh_warnings(
            &data,
            &transform,
            &path.display().to_string(),
        ));
        let (mesh, degenerate) =
            Mesh::from_data(data, &transform, shading, material_of, use_file_appearance).map_err(
                |error| {
                    table.error_at(
                        "file",
                        SceneErrorKind::Mesh(format!("{}: {error}", path.display())),
                    )
                },
            )?;
        let mut warnings = self.warnings.borrow_mut();
        warnings.extend(mesh_warnings);
        if degenerate > 0 {
            warnings.push(format!(
                "{}: skipped {degenerate} degenerate (zero-area) triangle{}",
                path.display(),
                if degenerate == 1 { "" } else { "s" }
            ));
        }
        Ok(Object {
            shape: Shape::Mesh(Box::new(mesh)),
            material: fallback,
        })
    }
}

/// Adds a mesh file's materials to the scene's; returns their scene indices.
fn mesh_materials(data: &MeshData, file: &str, materials: &mut Vec<NamedMaterial>) -> Vec<usize> {
    data.materials
        .iter()
        .map(|m| {
            materials.push(NamedMaterial {
                name: format!("{file}:{}", m.name),
                material: m.material.clone(),
                diffuse_texture: m.diffuse_texture.clone().map(Arc::new),
                ka_follows_kd: !m.ka_from_file,
            });
            materials.len() - 1
        })
        .collect()
}

/// The index of the material that objects without a `material` key get (`kd = 0.8`),
/// added once, after the file's own materials.
fn default_material(materials: &mut Vec<NamedMaterial>) -> usize {
    const NAME: &str = "(default: kd = 0.8)";
    if let Some(index) = materials.iter().position(|m| m.name == NAME) {
        return index;
    }
    materials.push(NamedMaterial {
        ka_follows_kd: true,
        ..NamedMaterial::new(NAME, Material::mesh_default())
    });
    materials.len() - 1
}

impl<'r, 'i> TableReader<'r, 'i> {
    fn clone_view(&self) -> Self {
        Self {
            reader: self.reader,
            table: self.table,
            span: self.span.clone(),
            path: self.path.clone(),
            context: self.context.clone(),
        }
    }

    fn with_context(&self, context: &str) -> Self {
        Self {
            context: context.into(),
            ..self.clone_view()
        }
    }

    fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_owned()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn value(&self, key: &str) -> Option<&'r Value<'i>> {
        self.table.get(key)
    }

    fn error_at(&self, key: &str, kind: SceneErrorKind) -> SceneError {
        let span = self
            .value(key)
            .map_or(self.span.clone(), |value| value.span());
        self.reader.error(&span, &self.key_path(key), kind)
    }

    fn value_error(&self, value: &Value<'_>, key: &str, kind: SceneErrorKind) -> SceneError {
        self.reader.error(&value.span(), &self.key_path(key), kind)
    }

    fn missing(&self, key: &'static str) -> SceneError {
        self.reader.error(
            &self.span,
            &self.key_path(key),
            SceneErrorKind::MissingKey {
                key,
                context: self.context.clone(),
            },
        )
    }

    fn required<T>(&self, value: Result<Option<T>>, key: &'static str) -> Result<T> {
        value?.ok_or_else(|| self.missing(key))
    }

    /// Every key of this table must be one of `accepted`.
    fn check_keys(&self, accepted: &[&str]) -> Result<()> {
        for (key, _) in self.table {
            let name = key.get_ref().as_ref();
            if !accepted.contains(&name) {
                return Err(self.reader.error(
                    &key.span(),
                    &self.key_path(name),
                    SceneErrorKind::UnknownKey {
                        key: name.to_owned(),
                        suggestion: did_you_mean(name, accepted),
                        accepted: accepted.join(", "),
                    },
                ));
            }
        }
        Ok(())
    }

    fn wrong_type(&self, value: &Value<'_>, key: &str, expected: &'static str) -> SceneError {
        self.value_error(
            value,
            key,
            SceneErrorKind::WrongType {
                expected,
                found: describe(value.get_ref()),
            },
        )
    }

    fn table(&self, key: &str) -> Result<Option<TableReader<'r, 'i>>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        match value.get_ref() {
            DeValue::Table(table) => Ok(Some(TableReader {
                reader: self.reader,
                table,
                span: header_span(self.table, key).unwrap_or(value.span()),
                path: self.key_path(key),
                context: String::new(),
            })),
            _ => Err(self.wrong_type(value, key, "a table")),
        }
    }

    fn array_of_tables(&self, key: &str) -> Result<Vec<TableReader<'r, 'i>>> {
        let Some(value) = self.value(key) else {
            return Ok(Vec::new());
        };
        let DeValue::Array(array) = value.get_ref() else {
            return Err(self.wrong_type(value, key, "an array of tables ([[…]])"));
        };
        array
            .iter()
            .enumerate()
            .map(|(i, element)| match element.get_ref() {
                DeValue::Table(table) => Ok(TableReader {
                    reader: self.reader,
                    table,
                    span: element.span(),
                    path: format!("{}[{i}]", self.key_path(key)),
                    context: String::new(),
                }),
                _ => Err(self.wrong_type(element, key, "a table")),
            })
            .collect()
    }

    fn number(&self, key: &str) -> Result<Option<f64>> {
        self.value(key)
            .map(|value| self.number_of(value, key))
            .transpose()
    }

    fn number_of(&self, value: &Value<'_>, key: &str) -> Result<f64> {
        let number = match value.get_ref() {
            DeValue::Integer(integer) => i64::from_str_radix(integer.as_str(), integer.radix())
                .map(|i| i as f64)
                .map_err(|_| self.wrong_type(value, key, "a number"))?,
            DeValue::Float(float) => float
                .as_str()
                .parse::<f64>()
                .map_err(|_| self.wrong_type(value, key, "a number"))?,
            _ => return Err(self.wrong_type(value, key, "a number")),
        };
        if number.is_finite() {
            Ok(number)
        } else {
            Err(self.value_error(value, key, SceneErrorKind::NonFinite(number.to_string())))
        }
    }

    fn non_negative(&self, key: &str) -> Result<Option<f64>> {
        match self.number(key)? {
            Some(n) if n < 0.0 => Err(self.error_at(key, SceneErrorKind::Negative(n.to_string()))),
            other => Ok(other),
        }
    }

    fn positive(&self, key: &str) -> Result<Option<f64>> {
        match self.number(key)? {
            Some(n) if n <= 0.0 => {
                Err(self.error_at(key, SceneErrorKind::NotPositive(n.to_string())))
            }
            other => Ok(other),
        }
    }

    /// [`TableReader::integer_in`] for a value bounded by one of the [`Limits`]: a value over
    /// the maximum names `flag`, which raises it.
    fn integer_limited(&self, key: &str, min: u32, max: u32, flag: &str) -> Result<Option<u32>> {
        self.integer_in(key, min, max).map_err(|mut error| {
            if let SceneErrorKind::OutOfRange { value, allowed } = &mut error.kind {
                let over = value.parse::<i128>().is_ok_and(|v| v > i128::from(max));
                if over {
                    *allowed += &crate::scene::raise_hint(flag);
                }
            }
            error
        })
    }

    fn integer_in(&self, key: &str, min: u32, max: u32) -> Result<Option<u32>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        let DeValue::Integer(integer) = value.get_ref() else {
            return Err(self.wrong_type(value, key, "an integer"));
        };
        let text = integer.as_str();
        let parsed = i64::from_str_radix(text, integer.radix()).ok();
        match parsed.and_then(|n| u32::try_from(n).ok()) {
            Some(n) if (min..=max).contains(&n) => Ok(Some(n)),
            _ => Err(self.value_error(
                value,
                key,
                SceneErrorKind::OutOfRange {
                    value: text.to_owned(),
                    allowed: format!("{min}..={max}"),
                },
            )),
        }
    }

    fn boolean(&self, key: &str) -> Result<Option<bool>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        match value.get_ref() {
            DeValue::Boolean(b) => Ok(Some(*b)),
            _ => Err(self.wrong_type(value, key, "true or false")),
        }
    }

    fn string(&self, key: &str) -> Result<Option<&'r str>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        match value.get_ref() {
            DeValue::String(s) => Ok(Some(s.as_ref())),
            _ => Err(self.wrong_type(value, key, "a string")),
        }
    }

    fn choice<T: Copy>(&self, key: &str, choices: &[(&str, T)]) -> Result<Option<T>> {
        let Some(word) = self.string(key)? else {
            return Ok(None);
        };
        match choices.iter().find(|(name, _)| *name == word) {
            Some((_, value)) => Ok(Some(*value)),
            None => {
                let names: Vec<&str> = choices.iter().map(|(name, _)| *name).collect();
                Err(self.error_at(
                    key,
                    SceneErrorKind::UnknownChoice {
                        value: word.to_owned(),
                        accepted: names
                            .iter()
                            .map(|n| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(", "),
                    },
                ))
            }
        }
    }

    fn vec3(&self, key: &str) -> Result<Option<Vec3>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        self.triple(value, key, "an array of 3 numbers [x, y, z]")
            .map(Some)
    }

    fn triple(&self, value: &Value<'_>, key: &str, expected: &'static str) -> Result<Vec3> {
        let DeValue::Array(array) = value.get_ref() else {
            return Err(self.wrong_type(value, key, expected));
        };
        if array.len() != 3 {
            return Err(self.value_error(
                value,
                key,
                SceneErrorKind::WrongType {
                    expected,
                    found: format!("an array of {} values", array.len()),
                },
            ));
        }
        let x = self.number_of(&array[0], key)?;
        let y = self.number_of(&array[1], key)?;
        let z = self.number_of(&array[2], key)?;
        Ok(Vec3::new(x, y, z))
    }

    /// A unit direction: any non-zero vector, normalised.
    fn direction(&self, key: &str) -> Result<Option<Vec3>> {
        match self.vec3(key)? {
            Some(v) => v.try_normalize().map(Some).ok_or_else(|| {
                self.error_at(
                    key,
                    SceneErrorKind::ZeroLength(format!("{}, {}, {}", v.x, v.y, v.z)),
                )
            }),
            None => Ok(None),
        }
    }

    /// A scalar (the same for all three channels) or `[r, g, b]`, each at least 0.
    fn non_negative_color(&self, key: &str) -> Result<Option<Color>> {
        let Some(value) = self.value(key) else {
            return Ok(None);
        };
        let color = match value.get_ref() {
            DeValue::Array(_) => self.triple(value, key, "a number or [r, g, b]")?,
            DeValue::Integer(_) | DeValue::Float(_) => Color::splat(self.number_of(value, key)?),
            _ => return Err(self.wrong_type(value, key, "a number or [r, g, b]")),
        };
        if color.min_element() < 0.0 {
            return Err(self.value_error(
                value,
                key,
                SceneErrorKind::Negative(color.min_element().to_string()),
            ));
        }
        Ok(Some(color))
    }

    fn attenuation(&self) -> Result<Attenuation> {
        let Some(value) = self.value("attenuation") else {
            return Ok(Attenuation::default());
        };
        let [constant, linear, quadratic] = self
            .triple(value, "attenuation", "an array of 3 numbers [a0, a1, a2]")?
            .to_array();
        if constant.min(linear).min(quadratic) < 0.0 {
            return Err(self.value_error(
                value,
                "attenuation",
                SceneErrorKind::Negative(constant.min(linear).min(quadratic).to_string()),
            ));
        }
        Ok(Attenuation {
            constant,
            linear,
            quadratic,
        })
    }
}

/// Where a `[table]` header's key was written, for missing-key messages.
fn header_span(table: &DeTable<'_>, key: &str) -> Option<Range<usize>> {
    table
        .iter()
        .find(|(name, _)| name.get_ref() == key)
        .map(|(name, _)| name.span())
}

/// The TOML type and value of a value, for "found …" in messages.
fn describe(value: &DeValue<'_>) -> String {
    match value {
        DeValue::String(s) => format!("the string \"{s}\""),
        DeValue::Integer(i) => format!("the integer {i}"),
        DeValue::Float(f) => format!("the float {f}"),
        DeValue::Boolean(b) => format!("{b}"),
        other => format!("a {}", other.type_str()),
    }
}

/// ` (did you mean "…"?)` for the accepted word closest to `word`, if one is close.
fn did_you_mean(word: &str, accepted: &[&str]) -> String {
    accepted
        .iter()
        .map(|candidate| (edit_distance(word, candidate), candidate))
        .filter(|(distance, candidate)| *distance <= 2.max(candidate.len() / 3))
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, candidate)| format!(" (did you mean \"{candidate}\"?)"))
        .unwrap_or_default()
}

/// Levenshtein distance between two short words.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::geometry::mesh::icosphere;
    use crate::io::MeshPlace;

    fn sphere_mesh(path: &Path, _access: &FileAccess) -> Result<MeshData, MeshError> {
        if path.ends_with("ball.obj") {
            Ok(icosphere(3))
        } else {
            Err(MeshError::Malformed {
                path: path.to_owned(),
                place: MeshPlace::Line { line: 2, column: 1 },
                message: "face index 7 is out of range; the file has 3 vertices".into(),
            })
        }
    }

    fn with_mesh(object: &str) -> Result<Scene, SceneError> {
        let text = format!(
            "[render]\nwidth = 9\nheight = 9\n[camera]\nposition = [0.0, 0.0, 5.0]\n\
             look_at = [0.0, 0.0, 0.0]\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 5.0]\n\
             [materials.red]\nkd = [1.0, 0.0, 0.0]\n[[objects]]\ntype = \"mesh\"\n{object}\n"
        );
        let options = SceneOptions {
            base_dir: PathBuf::from("meshes"),
            load_mesh: &sphere_mesh,
            estimate_mesh: &|_, _, _| Ok((MeshEstimate::default(), false)),
            access: FileAccess::Anywhere,
            limits: Limits::default(),
        };
        parse_scene_with(&text, "m.toml", &options)
    }

    #[test]
    fn a_mesh_object_is_loaded_relative_to_the_scene_and_transformed() {
        let scene =
            with_mesh("file = \"ball.obj\"\nscale = 2.0\ntranslate = [1.0, 0.0, 0.0]").unwrap();
        let Shape::Mesh(mesh) = &scene.objects[0].shape else {
            panic!("a mesh");
        };
        assert_eq!(mesh.triangle_count(), 1280);
        // Unit icosphere scaled by 2 and moved by +1 in x: x from −1 to 3.
        let bounds = mesh.bounds();
        assert!((bounds.min.x + 1.0).abs() < 1e-6 && (bounds.max.x - 3.0).abs() < 1e-6);
        // No material anywhere: the default, kd = 0.8.
        assert_eq!(
            scene.materials[scene.objects[0].material].material.kd,
            Color::splat(0.8)
        );
    }

    #[test]
    fn the_scene_material_overrides_the_mesh_file() {
        let scene = with_mesh("file = \"ball.obj\"\nmaterial = \"red\"").unwrap();
        assert_eq!(scene.materials[scene.objects[0].material].name, "red");
    }

    #[test]
    fn a_broken_mesh_file_is_reported_at_the_file_key_with_its_own_location() {
        let error = with_mesh("file = \"broken.obj\"").unwrap_err();
        let message = error.to_string();
        assert!(
            message.starts_with("m.toml:14:8: objects[0].file: "),
            "{message}"
        );
        assert!(
            message.contains("broken.obj:2:1: face index 7"),
            "{message}"
        );
    }

    #[test]
    fn mesh_keys_of_other_objects_are_unknown() {
        let error = with_mesh("file = \"ball.obj\"\nradius = 1.0").unwrap_err();
        assert!(
            matches!(error.kind, SceneErrorKind::UnknownKey { .. }),
            "{error}"
        );
        let error = with_mesh("file = \"ball.obj\"\nscale = 0.0").unwrap_err();
        assert!(
            matches!(error.kind, SceneErrorKind::NotPositive(_)),
            "{error}"
        );
        let error = with_mesh("file = \"ball.obj\"\nshading = \"smooth\"").unwrap_err();
        assert!(
            matches!(error.kind, SceneErrorKind::UnknownChoice { .. }),
            "{error}"
        );
    }

    #[test]
    fn a_confined_scene_may_not_name_a_mesh_outside_its_root() {
        let top = tempfile::tempdir().unwrap();
        let root = top.path().join("root");
        std::fs::create_dir(&root).unwrap();
        let triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        std::fs::write(root.join("inside.obj"), triangle).unwrap();
        std::fs::write(top.path().join("outside.obj"), triangle).unwrap();
        let scene = |file: &str| {
            format!(
                "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                 [[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\n"
            )
        };
        let options = SceneOptions::confined(&root, &root);
        assert!(parse_scene_with(&scene("inside.obj"), "s.toml", &options).is_ok());
        for escape in [
            "../outside.obj",
            &top.path().join("outside.obj").display().to_string(),
        ] {
            let error = parse_scene_with(&scene(escape), "s.toml", &options).unwrap_err();
            assert_eq!(error.key, "objects[0].file");
            assert!(error.to_string().contains("refused"), "{error}");
        }
        // Without confinement the same file is read.
        let open = SceneOptions::from_files(&root);
        assert!(parse_scene_with(&scene("../outside.obj"), "s.toml", &open).is_ok());
    }

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("widht", "width"), 2);
        assert_eq!(edit_distance("glas", "glass"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn suggestions_are_offered_only_for_close_words() {
        assert_eq!(
            did_you_mean("glas", &["glass", "mirror"]),
            " (did you mean \"glass\"?)"
        );
        assert_eq!(did_you_mean("zzzzzz", &["glass", "mirror"]), "");
    }
}
