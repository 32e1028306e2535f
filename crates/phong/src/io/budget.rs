//! How much a scene will need, worked out before it is loaded: triangle counts from each mesh
//! file's header or a quick scan, and a memory estimate of the whole render, checked against
//! [`Limits`] so that a scene too large for the machine fails with a message, before the
//! big arrays are allocated, instead of exhausting memory half-way through loading.
//!
//! **What is counted, per mesh file** (without parsing it):
//!
//! | format | triangles | vertices |
//! |---|---|---|
//! | OBJ | `Σ (k − 2)` over `f` lines, `k` = the blanks on the line (an upper bound: each corner follows one) | `v`, `vn`, `vt` lines |
//! | PLY | `Σ (k − 2)` from each face record's list count (ASCII: the line's first number; binary: the count bytes) | `element vertex` |
//! | glTF | indices (or positions) accessor count ÷ 3 per triangle primitive, once per node that uses the mesh | positions accessor counts |
//!
//! and each texture's width and height from its image header (OBJ: `map_Kd` of the MTL files
//! that `mtllib` names; glTF: images in files or in the GLB's binary chunk).
//!
//! **The memory model** (bytes), measured on the loader and BVH of December 2026 (peak
//! resident set size of `phong check` on the Stanford bunny and dragon: 201 MB for the
//! dragon's 871,414 triangles, 437,645 vertices and 33.4 MB file; the leaner loader since
//! peaks at 96 MB, so the model is now high by about 2×, on the safe side):
//!
//! ```text
//! mesh    = file size                       (the text or bytes, held while parsing)
//!         + 180 · triangles                 (index arrays in the file's and the scene's
//!                                            form, the BVH, its builder's boxes and nodes)
//!         + 48 · vertices                   (positions twice, computed normals)
//!         + 24 · (triangles + vertices) · a (a = attributes the file gives: normals,
//!                                            texture coordinates, colours)
//! texture = 20 · width · height             (linear f32 RGB, and the decoder's 8-bit copy)
//! image   = 15 · width · height             (linear f32 RGB framebuffer and 8-bit RGB)
//! ```
//!
//! The estimate is meant to be on the high side: the dragon's comes to 211 MB.

use std::fmt;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use super::MeshError;
use super::file_access::FileAccess;
use crate::scene::Limits;

/// Bytes per triangle of a loaded mesh (see the module's memory model).
pub const BYTES_PER_TRIANGLE: u64 = 180;
/// Bytes per vertex of a loaded mesh.
pub const BYTES_PER_VERTEX: u64 = 48;
/// Extra bytes per triangle and per vertex for each attribute a file gives.
pub const BYTES_PER_ATTRIBUTE: u64 = 24;
/// Bytes per texel of a decoded texture.
pub const BYTES_PER_TEXEL: u64 = 20;
/// Bytes per pixel of the framebuffer: linear `[f32; 3]` and encoded `[u8; 3]`.
pub const BYTES_PER_PIXEL: u64 = 15;

/// The framebuffer of a `width × height` render, in bytes.
pub fn framebuffer_bytes(width: u32, height: u32) -> u64 {
    u64::from(width) * u64::from(height) * BYTES_PER_PIXEL
}

/// A texture's size, from its header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TextureSize {
    /// The image file (or the glTF file, for an image embedded in it).
    pub path: PathBuf,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
}

impl TextureSize {
    /// The decoded texture's bytes.
    pub fn bytes(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * BYTES_PER_TEXEL
    }
}

/// What a mesh file will need once loaded, counted before it is parsed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MeshEstimate {
    /// The file's size in bytes (glTF: with its buffers).
    pub file_bytes: u64,
    /// Triangles (an upper bound for OBJ).
    pub triangles: u64,
    /// Vertices (positions, plus normals and texture coordinates for OBJ).
    pub vertices: u64,
    /// How many per-vertex attributes the file gives (normals, texture coordinates,
    /// colours): 0..=3.
    pub attributes: u64,
    /// The textures it names that could be found, with their sizes.
    pub textures: Vec<TextureSize>,
}

impl MeshEstimate {
    /// The mesh's bytes once loaded, without its textures.
    pub fn mesh_bytes(&self) -> u64 {
        let per_attribute = BYTES_PER_ATTRIBUTE.saturating_mul(self.attributes);
        self.file_bytes
            .saturating_add(
                self.triangles
                    .saturating_mul(BYTES_PER_TRIANGLE + per_attribute),
            )
            .saturating_add(
                self.vertices
                    .saturating_mul(BYTES_PER_VERTEX + per_attribute),
            )
    }

    /// The bytes of its textures.
    pub fn texture_bytes(&self) -> u64 {
        self.textures
            .iter()
            .fold(0u64, |sum, t| sum.saturating_add(t.bytes()))
    }

    /// Mesh and textures together.
    pub fn bytes(&self) -> u64 {
        self.mesh_bytes().saturating_add(self.texture_bytes())
    }
}

/// A scene that would need more than [`Limits`] allow.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BudgetError {
    /// Too many triangles.
    #[error(
        "{} has {}{} triangles{}, over the limit of {}; raise it with --max-triangles",
        path.display(),
        if *upper_bound { "up to " } else { "" },
        format_count(*triangles),
        if *scene_total > *triangles {
            format!(" ({} in the scene with it)", format_count(*scene_total))
        } else {
            String::new()
        },
        format_count(*limit)
    )]
    Triangles {
        /// The mesh file.
        path: PathBuf,
        /// Its triangles.
        triangles: u64,
        /// Whether the count is an upper bound (OBJ's quick count).
        upper_bound: bool,
        /// The scene's triangles with this file's.
        scene_total: u64,
        /// [`Limits::max_triangles`].
        limit: u64,
    },
    /// Over the memory budget.
    #[error(
        "{} needs an estimated {} ({detail}), over the memory budget of {}; raise it with \
         --max-memory",
        path.display(),
        format_bytes(*needed),
        format_bytes(*budget)
    )]
    Memory {
        /// The mesh file.
        path: PathBuf,
        /// The whole render's estimate with this file loaded.
        needed: u64,
        /// [`Limits::max_memory_bytes`].
        budget: u64,
        /// What the estimate is made of.
        detail: String,
    },
    /// A texture over [`Limits::max_texture_dimension`].
    #[error(
        "{}: the texture {} is {width} × {height} texels, over the limit of {limit} × {limit}; \
         raise it with --max-texture (at most {})",
        mesh.display(),
        path.display(),
        crate::texture::MAX_TEXTURE_SIZE
    )]
    Texture {
        /// The mesh file that names it.
        mesh: PathBuf,
        /// The texture.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// [`Limits::max_texture_dimension`].
        limit: u32,
    },
}

/// The running total of a scene's meshes, as the scene-file reader loads them one by one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneUsage {
    /// The framebuffer's bytes.
    pub image_bytes: u64,
    /// The meshes' and textures' bytes so far.
    pub scene_bytes: u64,
    /// Triangles so far.
    pub triangles: u64,
}

impl SceneUsage {
    /// Checks that one more mesh, `estimate` of the file at `path`, fits in `limits` beside
    /// what the scene already holds; on success, counts it.
    ///
    /// # Errors
    /// The first limit the mesh breaks: a texture too large, too many triangles, or the
    /// memory budget.
    pub fn add_mesh(
        &mut self,
        path: &Path,
        estimate: &MeshEstimate,
        upper_bound: bool,
        limits: &Limits,
    ) -> Result<(), BudgetError> {
        let limit = limits.max_texture_dimension;
        if let Some(t) = estimate
            .textures
            .iter()
            .find(|t| t.width > limit || t.height > limit)
        {
            return Err(BudgetError::Texture {
                mesh: path.to_owned(),
                path: t.path.clone(),
                width: t.width,
                height: t.height,
                limit,
            });
        }
        let triangles = self.triangles.saturating_add(estimate.triangles);
        if triangles > limits.max_triangles {
            return Err(BudgetError::Triangles {
                path: path.to_owned(),
                triangles: estimate.triangles,
                upper_bound,
                scene_total: triangles,
                limit: limits.max_triangles,
            });
        }
        let scene_bytes = self.scene_bytes.saturating_add(estimate.bytes());
        let needed = self.image_bytes.saturating_add(scene_bytes);
        if needed > limits.max_memory_bytes {
            let mut detail = format!(
                "{}{} triangles, {} vertices",
                if upper_bound { "up to " } else { "" },
                format_count(estimate.triangles),
                format_count(estimate.vertices)
            );
            if !estimate.textures.is_empty() {
                detail += &format!(", {} of textures", format_bytes(estimate.texture_bytes()));
            }
            detail += &format!(
                ": {}; the image and the rest of the scene: {}",
                format_bytes(estimate.bytes()),
                format_bytes(self.image_bytes.saturating_add(self.scene_bytes))
            );
            return Err(BudgetError::Memory {
                path: path.to_owned(),
                needed,
                budget: limits.max_memory_bytes,
                detail,
            });
        }
        self.triangles = triangles;
        self.scene_bytes = scene_bytes;
        Ok(())
    }
}

/// Counts what the mesh file at `path` will need (see the module docs), reading only what
/// `access` allows. The second value says whether the triangle count is an upper bound.
///
/// # Errors
/// [`MeshError::UnknownFormat`] for other extensions, [`MeshError::Read`] when the file
/// cannot be read, and a PLY or glTF file whose header cannot be understood (the same error
/// the loader would give). A file larger than `max_file_bytes` is not read: its estimate is
/// its size alone, which is already over the budget.
pub fn estimate_mesh(
    path: &Path,
    access: &FileAccess,
    max_file_bytes: u64,
) -> Result<(MeshEstimate, bool), MeshError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !matches!(extension.as_str(), "obj" | "ply" | "gltf" | "glb") {
        return Err(MeshError::UnknownFormat {
            path: path.to_owned(),
            extension,
        });
    }
    let read_error = |file: &Path, source: std::io::Error| MeshError::Read {
        path: file.to_owned(),
        source,
    };
    let allowed = access
        .check(path)
        .map_err(|error| read_error(path, error.into()))?;
    let file_bytes = std::fs::metadata(&allowed)
        .map_err(|error| read_error(path, error))?
        .len();
    if file_bytes > max_file_bytes {
        let estimate = MeshEstimate {
            file_bytes,
            ..MeshEstimate::default()
        };
        return Ok((estimate, false));
    }
    let folder = path.parent().unwrap_or(Path::new(""));
    if extension == "obj" {
        let counts = count_obj_file(&allowed).map_err(|error| read_error(path, error))?;
        let mut textures = Vec::new();
        for names in &counts.libraries {
            for library in library_files(names, folder, access) {
                textures.extend(mtl_textures(&library, access));
            }
        }
        let attributes = u64::from(counts.normals > 0) + u64::from(counts.texcoords > 0);
        let estimate = MeshEstimate {
            file_bytes,
            triangles: counts.triangles,
            vertices: counts.positions + counts.normals + counts.texcoords,
            attributes,
            textures,
        };
        return Ok((estimate, true));
    }
    let bytes = std::fs::read(&allowed).map_err(|error| read_error(path, error))?;
    match extension.as_str() {
        "ply" => {
            let counts = super::ply::count(&bytes, path)?;
            let estimate = MeshEstimate {
                file_bytes,
                triangles: counts.triangles,
                vertices: counts.vertices,
                attributes: counts.attributes,
                textures: Vec::new(),
            };
            Ok((estimate, false))
        }
        _ => estimate_gltf(&bytes, path, access, file_bytes).map(|estimate| (estimate, false)),
    }
}

/// What the quick OBJ scan finds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct ObjCounts {
    /// `Σ (k − 2)` over `f` lines, with `k` the blanks (spaces and tabs) after the `f`.
    pub triangles: u64,
    /// `v` lines.
    pub positions: u64,
    /// `vn` lines.
    pub normals: u64,
    /// `vt` lines.
    pub texcoords: u64,
    /// The text after each `mtllib`.
    pub libraries: Vec<String>,
}

/// Counts the statements of an OBJ file that cost memory, in one pass over the lines. A face
/// `f 1 2 3` has three blanks and gives one triangle; since every corner of a face follows
/// at least one blank, counting blanks never counts fewer corners than there are (trailing
/// blanks count one corner too many, which errs on the safe side). On the 33 MB dragon this
/// costs about what two copies of the file in memory cost (docs/limits.md has the numbers).
///
/// The file is read 64 KiB at a time, so that counting a large file does not hold it in
/// memory. The block stays under glibc's 128 KiB mmap threshold: freeing a buffer above it
/// raises the threshold to that buffer's size, and the load that follows then kept 14 MB
/// more resident on the dragon (111 MB against 98 MB at the render's peak, measured).
///
/// With the `parallel` feature, on Unix, a file of at least 1 MiB is counted in two halves
/// at once, cut at the first line that starts in its second half (the dragon's scan: 27 ms
/// on one thread; from 1 MiB rather than 8 since session 15, for the bunny's 2.4 MB: its
/// load 0.9 % faster).
fn count_obj_file(file: &Path) -> std::io::Result<ObjCounts> {
    count_obj_file_with(file, 1 << 20)
}

/// [`count_obj_file`], in halves from `parallel_from` bytes on.
fn count_obj_file_with(file: &Path, parallel_from: u64) -> std::io::Result<ObjCounts> {
    const BLOCK: usize = 64 << 10;
    let file = std::fs::File::open(file)?;
    #[cfg(all(unix, feature = "parallel"))]
    {
        let size = file.metadata()?.len();
        if size >= parallel_from {
            let cut = line_start_from(&file, size / 2)?;
            let (first, second) = rayon::join(
                || count_obj(Span::new(&file, 0, Some(cut)), BLOCK),
                // To the end of the file, as the one-thread scan reads it, even if it grew.
                || count_obj(Span::new(&file, cut, None), BLOCK),
            );
            let mut counts = first?;
            counts.add(second?);
            return Ok(counts);
        }
    }
    let _ = parallel_from;
    count_obj(file, BLOCK)
}

/// The offset of the first line of `file` that starts at `offset` or after: just after the
/// first `\n` at `offset − 1` or later (the file's end if there is none).
#[cfg(all(unix, feature = "parallel"))]
fn line_start_from(file: &std::fs::File, offset: u64) -> std::io::Result<u64> {
    use std::os::unix::fs::FileExt;
    let Some(mut position) = offset.checked_sub(1) else {
        return Ok(0);
    };
    let mut window = vec![0; 4096];
    loop {
        let read = file.read_at(&mut window, position)?;
        if read == 0 {
            return Ok(position);
        }
        if let Some(newline) = memchr::memchr(b'\n', &window[..read]) {
            return Ok(position + newline as u64 + 1);
        }
        position += read as u64;
    }
}

/// The bytes `start..end` of a file (to its end without `end`), read at their offsets, so
/// that two threads can read one open file at once.
#[cfg(all(unix, feature = "parallel"))]
struct Span<'a> {
    file: &'a std::fs::File,
    position: u64,
    end: Option<u64>,
}

#[cfg(all(unix, feature = "parallel"))]
impl<'a> Span<'a> {
    fn new(file: &'a std::fs::File, start: u64, end: Option<u64>) -> Self {
        Self {
            file,
            position: start,
            end,
        }
    }
}

#[cfg(all(unix, feature = "parallel"))]
impl std::io::Read for Span<'_> {
    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        use std::os::unix::fs::FileExt;
        let room = self.end.map_or(buffer.len() as u64, |end| {
            end.saturating_sub(self.position).min(buffer.len() as u64)
        });
        let read = self
            .file
            .read_at(&mut buffer[..room as usize], self.position)?;
        self.position += read as u64;
        Ok(read)
    }
}

/// [`count_obj_file`] over any reader, `block` bytes at a time (more for a longer line).
pub(crate) fn count_obj(
    mut reader: impl std::io::Read,
    block: usize,
) -> std::io::Result<ObjCounts> {
    let mut counts = ObjCounts::default();
    let mut buffer = vec![0; block.max(1)];
    // `buffer[..kept]` is the start of a line that the last block cut.
    let mut kept = 0;
    loop {
        if kept == buffer.len() {
            // A line longer than the buffer: make room for more of it.
            buffer.resize(2 * buffer.len(), 0);
        }
        let read = reader.read(&mut buffer[kept..])?;
        if read == 0 {
            counts.add_line(&buffer[..kept]);
            return Ok(counts);
        }
        let filled = kept + read;
        let Some(last_newline) = memchr::memrchr(b'\n', &buffer[..filled]) else {
            kept = filled;
            continue;
        };
        counts.add_lines(&buffer[..last_newline]);
        buffer.copy_within(last_newline + 1..filled, 0);
        kept = filled - last_newline - 1;
    }
}

impl ObjCounts {
    /// Counts the lines of `text` (which ends without its last `\n`). With the `parallel`
    /// feature a long text is cut in two at a line break and the halves are counted at once.
    fn add_lines(&mut self, text: &[u8]) {
        #[cfg(feature = "parallel")]
        if text.len() >= 32 << 10 {
            let middle = text.len() / 2;
            if let Some(cut) = memchr::memchr(b'\n', &text[middle..]).map(|at| middle + at) {
                let count = |half: &[u8]| {
                    let mut counts = ObjCounts::default();
                    counts.add_lines(half);
                    counts
                };
                let (first, second) =
                    rayon::join(|| count(&text[..cut]), || count(&text[cut + 1..]));
                self.add(first);
                self.add(second);
                return;
            }
        }
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', text) {
            self.add_line(&text[start..end]);
            start = end + 1;
        }
        self.add_line(&text[start..]);
    }

    /// Adds the counts of the lines that follow the ones counted so far.
    #[cfg(feature = "parallel")]
    fn add(&mut self, later: ObjCounts) {
        self.triangles += later.triangles;
        self.positions += later.positions;
        self.normals += later.normals;
        self.texcoords += later.texcoords;
        self.libraries.extend(later.libraries);
    }

    /// Counts one line (without its `\n`).
    fn add_line(&mut self, line: &[u8]) {
        let line = match line.iter().position(|&b| b != b' ' && b != b'\t') {
            Some(first) => &line[first..],
            None => return,
        };
        let blank_after = |n: usize| matches!(line.get(n), Some(b' ' | b'\t'));
        match line.first() {
            Some(b'f') if blank_after(1) => {
                let corners = line[1..]
                    .iter()
                    .filter(|&&b| b == b' ' || b == b'\t')
                    .count();
                self.triangles += (corners as u64).saturating_sub(2);
            }
            Some(b'v') if blank_after(1) => self.positions += 1,
            Some(b'v') if line.get(1) == Some(&b'n') && blank_after(2) => self.normals += 1,
            Some(b'v') if line.get(1) == Some(&b't') && blank_after(2) => self.texcoords += 1,
            Some(b'm') if line.starts_with(b"mtllib") && blank_after(6) => {
                let names = String::from_utf8_lossy(&line[7..]);
                self.libraries.push(names.trim().to_owned());
            }
            _ => {}
        }
    }
}

/// The MTL files of one `mtllib` statement that exist and may be read: the whole text as one
/// name if that file exists (names may hold blanks, as the OBJ loader allows), else each
/// blank-separated word.
fn library_files(names: &str, folder: &Path, access: &FileAccess) -> Vec<PathBuf> {
    let readable = |file: &Path| access.check(file).is_ok_and(|p| p.is_file());
    let whole = folder.join(names);
    if readable(&whole) {
        return vec![whole];
    }
    names
        .split_ascii_whitespace()
        .map(|name| folder.join(name))
        .filter(|file| readable(file))
        .collect()
}

/// The `map_Kd` textures of an MTL file that exist, with their sizes from their headers.
/// The file name is the last word of the statement (options come before it); a texture that
/// cannot be found or read is left to the loader, which warns and draws without it.
fn mtl_textures(library: &Path, access: &FileAccess) -> Vec<TextureSize> {
    let Ok(bytes) = access.read(library) else {
        return Vec::new();
    };
    let text = String::from_utf8_lossy(&bytes);
    let folder = library.parent().unwrap_or(Path::new(""));
    let mut textures: Vec<TextureSize> = Vec::new();
    for line in text.lines() {
        let mut words = line.split_ascii_whitespace();
        if words.next() != Some("map_Kd") {
            continue;
        }
        let Some(name) = words.last() else {
            continue;
        };
        let path = folder.join(name.replace('\\', "/"));
        if textures.iter().any(|t| t.path == path) {
            continue;
        }
        let Ok(allowed) = access.check(&path) else {
            continue;
        };
        if let Some((width, height)) = image_file_size(&allowed) {
            textures.push(TextureSize {
                path,
                width,
                height,
            });
        }
    }
    textures
}

/// The width and height in an image file's header, without decoding it.
fn image_file_size(path: &Path) -> Option<(u32, u32)> {
    let mut reader = image::ImageReader::open(path)
        .ok()?
        .with_guessed_format()
        .ok()?;
    if reader.format().is_none() {
        reader.set_format(image::ImageFormat::from_path(path).ok()?);
    }
    reader.into_dimensions().ok()
}

/// The width and height in the header of an image held in memory.
fn image_bytes_size(bytes: &[u8]) -> Option<(u32, u32)> {
    image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .ok()?
        .into_dimensions()
        .ok()
}

/// Counts a glTF document: its JSON (and, for a GLB, the binary chunk) is read, not its
/// buffers; their `byteLength`s count towards the file's bytes.
fn estimate_gltf(
    bytes: &[u8],
    path: &Path,
    access: &FileAccess,
    file_bytes: u64,
) -> Result<MeshEstimate, MeshError> {
    let ::gltf::Gltf { document, blob } =
        ::gltf::Gltf::from_slice(bytes).map_err(|e| MeshError::Malformed {
            path: path.to_owned(),
            place: super::MeshPlace::File,
            message: format!("not a valid glTF file: {e}"),
        })?;
    let mut estimate = MeshEstimate {
        file_bytes,
        ..MeshEstimate::default()
    };
    for buffer in document.buffers() {
        if matches!(buffer.source(), ::gltf::buffer::Source::Uri(_)) {
            estimate.file_bytes = estimate.file_bytes.saturating_add(buffer.length() as u64);
        }
    }
    let mut attributes = [false; 3];
    for node in document.nodes() {
        let Some(mesh) = node.mesh() else {
            continue;
        };
        for primitive in mesh.primitives() {
            let positions = primitive
                .get(&::gltf::Semantic::Positions)
                .map_or(0, |a| a.count() as u64);
            let corners = primitive.indices().map_or(positions, |a| a.count() as u64);
            use ::gltf::mesh::Mode;
            let triangles = match primitive.mode() {
                Mode::Triangles => corners / 3,
                Mode::TriangleStrip | Mode::TriangleFan => corners.saturating_sub(2),
                _ => 0,
            };
            estimate.triangles = estimate.triangles.saturating_add(triangles);
            estimate.vertices = estimate.vertices.saturating_add(positions);
            attributes[0] |= primitive.get(&::gltf::Semantic::Normals).is_some();
            attributes[1] |= primitive.get(&::gltf::Semantic::TexCoords(0)).is_some();
            attributes[2] |= primitive.get(&::gltf::Semantic::Colors(0)).is_some();
        }
    }
    estimate.attributes = attributes.iter().filter(|&&a| a).count() as u64;
    let folder = path.parent().unwrap_or(Path::new(""));
    for image in document.images() {
        let size = match image.source() {
            ::gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                let file = folder.join(uri);
                access
                    .check(&file)
                    .ok()
                    .and_then(|allowed| image_file_size(&allowed))
            }
            ::gltf::image::Source::View { view, .. }
                if matches!(view.buffer().source(), ::gltf::buffer::Source::Bin) =>
            {
                let start = view.offset();
                let end = start.saturating_add(view.length());
                blob.as_deref()
                    .and_then(|blob| blob.get(start..end))
                    .and_then(image_bytes_size)
            }
            // Images in external buffers and data URIs are not opened here; the size limit
            // of the decoder still applies to them.
            _ => None,
        };
        if let Some((width, height)) = size {
            estimate.textures.push(TextureSize {
                path: path.to_owned(),
                width,
                height,
            });
        }
    }
    Ok(estimate)
}

/// A byte count in binary units, to one decimal where it helps: `812 B`, `4 GiB`,
/// `9.4 GiB`, `197.3 MiB`.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    let rounded = (value * 10.0).round() / 10.0;
    if unit == 0 || rounded.fract() == 0.0 {
        format!("{rounded:.0} {}", UNITS[unit])
    } else {
        format!("{rounded:.1} {}", UNITS[unit])
    }
}

/// A count with thousands separated: `871,414`.
pub fn format_count(count: u64) -> String {
    let digits = count.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, digit) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(digit);
    }
    out
}

/// A byte size that could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "\"{0}\" is not a size; write bytes (4294967296) or a number with K, M, G or T \
     (512M, 4G, 4GiB, 1.5G; all powers of 1024)"
)]
pub struct ByteSizeError(pub String);

/// Reads a byte size: plain bytes (`4294967296`), or a number with a unit `K`, `M`, `G`, `T`,
/// optionally followed by `B` or `iB` (`512M`, `4G`, `4GiB`, `1.5 GB`). Every unit is a
/// power of 1024, as memory sizes usually are: `4G` = `4GB` = `4GiB` = 4 × 1024³.
///
/// # Errors
/// [`ByteSizeError`] for anything else, and for sizes over `u64::MAX` bytes.
pub fn parse_byte_size(text: &str) -> Result<u64, ByteSizeError> {
    let error = || ByteSizeError(text.to_owned());
    let trimmed = text.trim();
    let split = trimmed
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(trimmed.len());
    let (number, unit) = trimmed.split_at(split);
    let unit = unit.trim().to_ascii_lowercase();
    let shift = match unit.as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(error()),
    };
    if number.is_empty() {
        return Err(error());
    }
    if let Ok(whole) = number.parse::<u64>() {
        return whole.checked_mul(1 << shift).ok_or_else(error);
    }
    // A fraction (1.5G): exact enough in f64 for any size below 2^53 bytes.
    let value: f64 = number.parse().map_err(|_| error())?;
    let bytes = (value * (1u64 << shift) as f64).round();
    if shift == 0 || !(0.0..1.8e19).contains(&bytes) {
        return Err(error());
    }
    Ok(bytes as u64)
}

impl fmt::Display for TextureSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({} × {})",
            self.path.display(),
            self.width,
            self.height
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_sizes_take_plain_bytes_and_binary_units() {
        assert_eq!(parse_byte_size("4096"), Ok(4096));
        assert_eq!(parse_byte_size("512M"), Ok(512 * 1024 * 1024));
        assert_eq!(parse_byte_size("4G"), Ok(4 * 1024 * 1024 * 1024));
        assert_eq!(parse_byte_size("4GiB"), Ok(4 << 30));
        assert_eq!(parse_byte_size("4 GB"), Ok(4 << 30));
        assert_eq!(parse_byte_size("64k"), Ok(65_536));
        assert_eq!(parse_byte_size("2T"), Ok(2 << 40));
        // 1.5 × 1024³ = 1,610,612,736.
        assert_eq!(parse_byte_size("1.5G"), Ok(1_610_612_736));
    }

    #[test]
    fn byte_sizes_that_are_not_sizes_are_refused() {
        for text in ["", "G", "four", "4X", "-4G", "1.5", ".", "99999999999T"] {
            assert!(parse_byte_size(text).is_err(), "{text:?} was accepted");
        }
    }

    #[test]
    fn bytes_and_counts_are_printed_for_people() {
        assert_eq!(format_bytes(812), "812 B");
        assert_eq!(format_bytes(4 << 30), "4 GiB");
        // 9.4 × 1024³ = 10,093,173,145.6.
        assert_eq!(format_bytes(10_093_173_146), "9.4 GiB");
        assert_eq!(format_bytes(1536), "1.5 KiB");
        assert_eq!(format_count(871_414), "871,414");
        assert_eq!(format_count(999), "999");
        assert_eq!(format_count(1_000_000), "1,000,000");
    }

    #[test]
    fn an_obj_scan_counts_fan_triangles_and_vertices() {
        let text = b"# a quad and a triangle\nmtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\n\
                     v 0 1 0\nvn 0 0 1\nvt 0 0\n  f 1 2 3 4\nf\t1 3 4\r\nfo 1 2 3\nvp 1\n";
        // Read in blocks of every size from one byte up, so that blocks cut lines anywhere
        // (and lines outgrow the buffer): the counts never change.
        for block in [1, 2, 3, 5, 7, 16, 1 << 20] {
            let counts = count_obj(&text[..], block).unwrap();
            // The quad fans into 4 − 2 = 2 triangles, the triangle is 1; `fo` is no face.
            assert_eq!(counts.triangles, 3, "block {block}");
            assert_eq!(counts.positions, 4, "block {block}");
            assert_eq!(counts.normals, 1, "block {block}");
            assert_eq!(counts.texcoords, 1, "block {block}");
            assert_eq!(counts.libraries, ["a.mtl"], "block {block}");
        }
    }

    #[test]
    fn an_obj_file_counted_in_halves_counts_as_in_one_pass() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("halves.obj");
        let mut text = String::from("mtllib first.mtl\n");
        for i in 0..200 {
            text += &format!("v {i} 0 0\nvn 0 0 1\nvt 0.{i} 0\n");
            if i >= 3 {
                // Faces of 3 to 6 corners, and blank and comment lines between.
                let corners: Vec<String> = (0..3 + i % 4).map(|c| (i - c).to_string()).collect();
                text += &format!("f {}\n\n# {i}\n", corners.join(" "));
            }
        }
        text += "mtllib second.mtl\nf 1 2 3";
        std::fs::write(&path, &text).unwrap();
        let whole = count_obj(text.as_bytes(), 1 << 20).unwrap();
        assert_eq!(whole.libraries, ["first.mtl", "second.mtl"]);
        // Thresholds up to the file's size take the two-half path, the last one the single
        // pass.
        for threshold in [0, 1, text.len() as u64, text.len() as u64 + 1] {
            let counts = count_obj_file_with(&path, threshold).unwrap();
            assert_eq!(counts, whole, "threshold {threshold}");
        }
        #[cfg(all(unix, feature = "parallel"))]
        {
            let file = std::fs::File::open(&path).unwrap();
            let bytes = text.as_bytes();
            for offset in 0..=bytes.len() as u64 {
                let start = line_start_from(&file, offset).unwrap() as usize;
                // A line start, or the end of a file whose last line has no `\n`.
                let at_line_start = start == 0 || bytes[start - 1] == b'\n';
                assert!(at_line_start || start == bytes.len(), "offset {offset}");
                assert!(start as u64 >= offset, "offset {offset}");
                let cut = |from: usize| {
                    let mut counts = count_obj(&bytes[..from], 7).unwrap();
                    counts.add(count_obj(&bytes[from..], 7).unwrap());
                    counts
                };
                assert_eq!(cut(start), whole, "offset {offset}");
            }
        }
    }

    #[test]
    fn the_mesh_estimate_follows_the_memory_model() {
        // 2000 triangles, 1000 vertices, a 50,000-byte file, no attributes:
        // 50,000 + 180 · 2000 + 48 · 1000 = 50,000 + 360,000 + 48,000 = 458,000.
        let plain = MeshEstimate {
            file_bytes: 50_000,
            triangles: 2000,
            vertices: 1000,
            ..MeshEstimate::default()
        };
        assert_eq!(plain.bytes(), 458_000);
        // With normals (one attribute): + 24 · (2000 + 1000) = 72,000 more, and a 100 × 50
        // texture: 20 · 5000 = 100,000 more.
        let textured = MeshEstimate {
            attributes: 1,
            textures: vec![TextureSize {
                path: "t.png".into(),
                width: 100,
                height: 50,
            }],
            ..plain
        };
        assert_eq!(textured.bytes(), 458_000 + 72_000 + 100_000);
        // An 800 × 600 image: 480,000 pixels · 15 = 7,200,000 bytes.
        assert_eq!(framebuffer_bytes(800, 600), 7_200_000);
    }

    #[test]
    fn a_mesh_over_the_budget_is_refused_with_the_estimate() {
        let limits = Limits {
            max_memory_bytes: 1 << 20,
            ..Limits::default()
        };
        // 10,000 triangles: 1,800,000 bytes alone, over 1 MiB = 1,048,576.
        let estimate = MeshEstimate {
            triangles: 10_000,
            ..MeshEstimate::default()
        };
        let mut usage = SceneUsage::default();
        let error = usage
            .add_mesh(Path::new("big.ply"), &estimate, false, &limits)
            .unwrap_err();
        let message = error.to_string();
        assert!(
            message.starts_with("big.ply needs an estimated 1.7 MiB (10,000 triangles"),
            "{message}"
        );
        assert!(
            message.ends_with("over the memory budget of 1 MiB; raise it with --max-memory"),
            "{message}"
        );
        assert_eq!(
            usage,
            SceneUsage::default(),
            "a refused mesh is not counted"
        );
    }

    #[test]
    fn triangles_add_up_over_the_scene_against_the_limit() {
        let limits = Limits {
            max_triangles: 1500,
            ..Limits::default()
        };
        let estimate = MeshEstimate {
            triangles: 1000,
            ..MeshEstimate::default()
        };
        let mut usage = SceneUsage::default();
        usage
            .add_mesh(Path::new("a.obj"), &estimate, true, &limits)
            .unwrap();
        assert_eq!(usage.triangles, 1000);
        let error = usage
            .add_mesh(Path::new("b.obj"), &estimate, true, &limits)
            .unwrap_err();
        assert_eq!(
            error.to_string(),
            "b.obj has up to 1,000 triangles (2,000 in the scene with it), over the limit \
             of 1,500; raise it with --max-triangles"
        );
    }

    #[test]
    fn a_texture_over_the_size_limit_is_refused_before_it_is_decoded() {
        let limits = Limits {
            max_texture_dimension: 256,
            ..Limits::default()
        };
        let estimate = MeshEstimate {
            triangles: 2,
            textures: vec![TextureSize {
                path: "wood.png".into(),
                width: 512,
                height: 128,
            }],
            ..MeshEstimate::default()
        };
        let error = SceneUsage::default()
            .add_mesh(Path::new("box.obj"), &estimate, true, &limits)
            .unwrap_err();
        assert!(
            error.to_string().starts_with(
                "box.obj: the texture wood.png is 512 × 128 texels, over the limit of 256 × 256"
            ),
            "{error}"
        );
    }

    #[test]
    fn a_gltf_is_counted_from_its_accessors_once_per_node_without_reading_its_buffer() {
        // One unindexed triangle (3 positions) used by two nodes: 2 triangles, 6 vertices.
        // The buffer file does not exist: only its byteLength, 36, is counted.
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("t.gltf");
        let json = r#"{"asset":{"version":"2.0"},
            "buffers":[{"uri":"t.bin","byteLength":36}],
            "bufferViews":[{"buffer":0,"byteLength":36}],
            "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                          "min":[0,0,0],"max":[1,1,0]}],
            "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
            "nodes":[{"mesh":0},{"mesh":0,"translation":[2,0,0]}],
            "scenes":[{"nodes":[0,1]}]}"#;
        std::fs::write(&path, json).unwrap();
        let (estimate, upper_bound) =
            estimate_mesh(&path, &FileAccess::Anywhere, u64::MAX).unwrap();
        assert!(!upper_bound);
        assert_eq!(estimate.triangles, 2);
        assert_eq!(estimate.vertices, 6);
        assert_eq!(estimate.file_bytes, json.len() as u64 + 36);
    }

    #[test]
    fn a_file_larger_than_the_budget_is_not_read() {
        // 100 bytes of garbage with a budget of 10: the estimate is the file's size alone,
        // and nothing is parsed (garbage would otherwise be a PLY header error).
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("g.ply");
        std::fs::write(&path, [b'x'; 100]).unwrap();
        let (estimate, _) = estimate_mesh(&path, &FileAccess::Anywhere, 10).unwrap();
        assert_eq!(estimate.file_bytes, 100);
        assert_eq!(estimate.triangles, 0);
        assert!(estimate_mesh(&path, &FileAccess::Anywhere, 1000).is_err());
    }
}
