//! Wavefront OBJ files (SPEC §3): positions, texture coordinates, normals and polygonal
//! faces, with their materials from `mtllib` files ([`super::mtl`]).
//!
//! What is read:
//!
//! - `v x y z [w]` (`w` is ignored; values after it, such as vertex colours, are ignored with
//!   a warning), `vt u [v [w]]` (`v` defaults to 0), `vn x y z`;
//! - `f` with corners written `v`, `v/vt`, `v//vn` or `v/vt/vn`; positive indices count
//!   from 1, negative ones back from the last element defined *before* the face (`-1` is the
//!   latest). An index must name an element defined earlier in the file. Polygons are split
//!   into the fan `(v0, vk, vk+1)`; corners keep their own indices (nothing is merged);
//! - `mtllib` (one file, or several separated by spaces; paths are relative to the OBJ file)
//!   and `usemtl`, which names the material of the faces after it. A `usemtl` may name a
//!   material of any `mtllib` in the file, before or after it;
//! - `o`, `g`, `s` and comments (`#` at the start of a line or of a token) are ignored;
//!   CRLF and LF line endings, blanks and tabs, and `\` at the end of a line (it joins the
//!   next line to this one) are accepted.
//!
//! Other statements (`l`, `p`, free-form curves, …) are ignored with one warning each.
//!
//! **Errors** (`file:line:column: message`): an index out of range (the message says how
//! many elements are defined before that line), index 0, a coordinate that is not a number
//! or not finite as a 32-bit float, a face with fewer than three corners, a malformed
//! corner, a malformed MTL file, and a file without triangles.
//!
//! **Warnings** (the mesh still loads, [`MeshData::warnings`]): an MTL file or a texture that
//! cannot be read (the message says which path the file asked for and where it was looked
//! for; its faces get the default material, `kd = 0.8`, or no texture), and a `usemtl` name
//! that no MTL file defines (its faces get the default material). A missing material is a
//! warning, not an error, because OBJ files often travel without their MTL files and the
//! geometry is still worth seeing.
//!
//! **Speed.** The parser reads bytes, finds line ends with `memchr` and parses numbers with
//! `fast-float2`. With the `parallel` feature a large file is cut into chunks at line ends;
//! a first parallel pass counts each chunk's lines and vertices (so that every chunk knows
//! its first line number and how many vertices come before it), a second parses the chunks
//! in parallel, and the pieces are joined in order. The result, errors included, is the
//! same as the sequential parse of the whole file.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::Path;

use crate::io::mtl;
use crate::io::{MeshError, MeshPlace};
use crate::mesh::{MeshData, MeshMaterial, NO_INDEX};

/// Reads the OBJ file at `path`, and the MTL files and textures it names, from the file
/// system. Bytes that are not UTF-8 (old exporters write Latin-1 names) are replaced.
pub fn load_obj(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_obj_bytes(bytes, path, &|file: &Path| std::fs::read(file))
}

/// [`parse_obj`] of a file's bytes, taken by value so that they are freed as soon as they
/// are parsed, before the parsed pieces are joined (the text of a large mesh is larger than
/// its arrays). Bytes that are not UTF-8 are replaced.
pub(crate) fn parse_obj_bytes(
    bytes: Vec<u8>,
    path: &Path,
    read_file: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<MeshData, MeshError> {
    // Checking is much faster than the lossy conversion, and nearly every file passes.
    let text = match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(error) => String::from_utf8_lossy(error.as_bytes()).into_owned(),
    };
    let chunks = parse_chunks(text.as_bytes(), path)?;
    drop(text);
    assemble(chunks, path, read_file)
}

/// Parses the OBJ text of the file `path` (which names it in messages and against which
/// `mtllib` paths are resolved); `read_file` supplies the MTL files and textures it names.
pub fn parse_obj(
    text: &str,
    path: &Path,
    read_file: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<MeshData, MeshError> {
    let chunks = parse_chunks(text.as_bytes(), path)?;
    assemble(chunks, path, read_file)
}

// ---------------------------------------------------------------------------------------
// Lines and tokens, shared with the MTL parser.

/// One logical line: a physical line, or several joined by a trailing `\`.
pub(crate) struct Line<'a> {
    /// The 1-based number of its (first) physical line.
    pub number: u32,
    /// Its text without the line ending; continued lines are joined with a blank.
    pub text: Cow<'a, [u8]>,
}

/// The logical lines of a text.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    next_number: u32,
}

impl<'a> Lines<'a> {
    /// The lines of `text`, the first of which is line `first_number`.
    pub fn new(text: &'a [u8], first_number: u32) -> Self {
        Self {
            rest: text,
            next_number: first_number,
        }
    }

    /// The next physical line, without its `\n` or `\r\n`.
    fn physical(&mut self) -> &'a [u8] {
        let (line, rest) = match memchr::memchr(b'\n', self.rest) {
            Some(end) => (&self.rest[..end], &self.rest[end + 1..]),
            None => (self.rest, &[][..]),
        };
        self.rest = rest;
        self.next_number += 1;
        line.strip_suffix(b"\r").unwrap_or(line)
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = Line<'a>;

    fn next(&mut self) -> Option<Line<'a>> {
        if self.rest.is_empty() {
            return None;
        }
        let number = self.next_number;
        let first = self.physical();
        let Some(mut head) = first.strip_suffix(b"\\") else {
            return Some(Line {
                number,
                text: Cow::Borrowed(first),
            });
        };
        // A continued line (rare): join the pieces with blanks.
        let mut joined = Vec::new();
        loop {
            joined.extend_from_slice(head);
            joined.push(b' ');
            if self.rest.is_empty() {
                break;
            }
            let next = self.physical();
            match next.strip_suffix(b"\\") {
                Some(continued) => head = continued,
                None => {
                    joined.extend_from_slice(next);
                    break;
                }
            }
        }
        Some(Line {
            number,
            text: Cow::Owned(joined),
        })
    }
}

/// Blanks between tokens: space, tab, vertical tab, form feed.
fn is_blank(byte: u8) -> bool {
    matches!(byte, b' ' | b'\t' | 0x0b | 0x0c)
}

/// The blank-separated tokens of a line, up to a `#` that starts a token.
pub(crate) struct Tokens<'a> {
    line: &'a [u8],
    at: usize,
}

impl<'a> Tokens<'a> {
    /// The tokens of `line`.
    pub fn new(line: &'a [u8]) -> Self {
        Self { line, at: 0 }
    }

    /// The rest of the line after the tokens read so far, without leading and trailing
    /// blanks (for names, which may contain blanks), with the 1-based column it starts at.
    pub fn rest(&self) -> (u32, &'a [u8]) {
        let mut start = self.at;
        while start < self.line.len() && is_blank(self.line[start]) {
            start += 1;
        }
        let mut end = self.line.len();
        while end > start && is_blank(self.line[end - 1]) {
            end -= 1;
        }
        (start as u32 + 1, &self.line[start..end])
    }
}

impl<'a> Iterator for Tokens<'a> {
    /// The 1-based column of the token and the token.
    type Item = (u32, &'a [u8]);

    fn next(&mut self) -> Option<(u32, &'a [u8])> {
        let line = self.line;
        let mut start = self.at;
        while start < line.len() && is_blank(line[start]) {
            start += 1;
        }
        if start == line.len() || line[start] == b'#' {
            self.at = line.len();
            return None;
        }
        let mut end = start + 1;
        while end < line.len() && !is_blank(line[end]) {
            end += 1;
        }
        self.at = end;
        Some((start as u32 + 1, &line[start..end]))
    }
}

/// A token as text, for messages.
pub(crate) fn shown(token: &[u8]) -> Cow<'_, str> {
    String::from_utf8_lossy(token)
}

/// `1 vertex`, `4 vertices`.
fn count_of(count: u32, singular: &str, plural: &str) -> String {
    if count == 1 {
        format!("1 {singular}")
    } else {
        format!("{count} {plural}")
    }
}

// ---------------------------------------------------------------------------------------
// Chunks.

/// How many of each element come before a chunk, and its first line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Counts {
    positions: u32,
    texcoords: u32,
    normals: u32,
    lines: u32,
    /// `f` lines (at least one triangle each): only for reserving a chunk's room.
    faces: u32,
}

/// The statements the parser knows by their first token.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Keyword {
    Position,
    Texcoord,
    Normal,
    Face,
    UseMaterial,
    MaterialLibrary,
    Ignored,
    Unknown,
}

fn keyword(token: &[u8]) -> Keyword {
    match token {
        b"v" => Keyword::Position,
        b"vt" => Keyword::Texcoord,
        b"vn" => Keyword::Normal,
        b"f" => Keyword::Face,
        b"usemtl" => Keyword::UseMaterial,
        b"mtllib" => Keyword::MaterialLibrary,
        b"o" | b"g" | b"s" => Keyword::Ignored,
        _ => Keyword::Unknown,
    }
}

/// How many lines, positions, texture coordinates and normals a chunk holds (the first
/// parallel pass: it parses no numbers).
#[cfg(feature = "parallel")]
fn count_chunk(text: &[u8]) -> Counts {
    let mut counts = Counts::default();
    let mut lines = Lines::new(text, 0);
    for line in lines.by_ref() {
        let statement = match line.text.as_ref() {
            // The common lines, told by their first bytes.
            [b'v', blank, ..] if is_blank(*blank) => Some(Keyword::Position),
            [b'f', blank, ..] if is_blank(*blank) => Some(Keyword::Face),
            text => Tokens::new(text).next().map(|(_, token)| keyword(token)),
        };
        match statement {
            Some(Keyword::Position) => counts.positions += 1,
            Some(Keyword::Texcoord) => counts.texcoords += 1,
            Some(Keyword::Normal) => counts.normals += 1,
            Some(Keyword::Face) => counts.faces += 1,
            _ => {}
        }
    }
    counts.lines = lines.next_number;
    counts
}

/// The chunk size for parallel parsing: large enough that the per-chunk work dwarfs the
/// cost of the first pass and of joining.
#[cfg(feature = "parallel")]
const CHUNK_BYTES: usize = 1 << 20;

/// `text` cut at line ends into pieces of about `size` bytes (never inside a line that a
/// `\` continues).
#[cfg(feature = "parallel")]
fn split_into_chunks(text: &[u8], size: usize) -> Vec<&[u8]> {
    let mut chunks = Vec::new();
    let mut start = 0;
    while start < text.len() {
        let mut end = (start + size).min(text.len());
        while end < text.len() {
            let Some(offset) = memchr::memchr(b'\n', &text[end..]) else {
                end = text.len();
                break;
            };
            let newline = end + offset;
            end = newline + 1;
            let line = &text[..newline];
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if !line.ends_with(b"\\") {
                break;
            }
        }
        chunks.push(&text[start..end]);
        start = end;
    }
    chunks
}

#[cfg(feature = "parallel")]
fn parse_chunks(text: &[u8], path: &Path) -> Result<Vec<Chunk>, MeshError> {
    use rayon::prelude::*;

    let pieces = split_into_chunks(text, CHUNK_BYTES);
    if pieces.len() <= 1 {
        return Ok(vec![parse_chunk(
            text,
            path,
            Counts::default(),
            &Counts::default(),
        )?]);
    }
    let counts: Vec<Counts> = pieces.par_iter().map(|piece| count_chunk(piece)).collect();
    let mut before = Counts::default();
    let starts: Vec<Counts> = counts
        .iter()
        .map(|count| {
            let start = before;
            before.positions += count.positions;
            before.texcoords += count.texcoords;
            before.normals += count.normals;
            before.lines += count.lines;
            start
        })
        .collect();
    let results: Vec<Result<Chunk, MeshError>> = pieces
        .par_iter()
        .zip(starts)
        .zip(&counts)
        .map(|((piece, start), own)| parse_chunk(piece, path, start, own))
        .collect();
    // The first error in file order, as the sequential parser would report it.
    results.into_iter().collect()
}

#[cfg(not(feature = "parallel"))]
fn parse_chunks(text: &[u8], path: &Path) -> Result<Vec<Chunk>, MeshError> {
    Ok(vec![parse_chunk(
        text,
        path,
        Counts::default(),
        &Counts::default(),
    )?])
}

/// The parts one after another, copied in parallel (one part per chunk of the file).
fn concatenate<'a, T: Copy + Default + Send + Sync + 'a>(
    parts: impl Iterator<Item = &'a [T]>,
) -> Vec<T> {
    let parts: Vec<&[T]> = parts.collect();
    let mut all = vec![T::default(); parts.iter().map(|part| part.len()).sum()];
    let mut slots = Vec::with_capacity(parts.len());
    let mut rest = &mut all[..];
    for part in &parts {
        let (slot, tail) = std::mem::take(&mut rest).split_at_mut(part.len());
        slots.push(slot);
        rest = tail;
    }
    let copy = |(slot, part): (&mut [T], &&[T])| slot.copy_from_slice(part);
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        slots.into_par_iter().zip(&parts).for_each(copy);
    }
    #[cfg(not(feature = "parallel"))]
    slots.into_iter().zip(&parts).for_each(copy);
    all
}

/// What one chunk of the file holds, with indices already absolute.
#[derive(Default)]
struct Chunk {
    positions: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    normals: Vec<[f32; 3]>,
    position_indices: Vec<[u32; 3]>,
    /// Empty while no triangle of the chunk has texture coordinates.
    texcoord_indices: Vec<[u32; 3]>,
    /// Empty while no triangle of the chunk has normals.
    normal_indices: Vec<[u32; 3]>,
    /// `(first triangle of the chunk, name)` at each `usemtl`; triangles before the first
    /// one keep the material the previous chunk ended with.
    material_runs: Vec<(usize, u32)>,
    /// The `usemtl` names of the chunk, with the line of their first use.
    material_names: Vec<(String, u32)>,
    /// `mtllib` statements: the text after the keyword and its line.
    libraries: Vec<(String, u32)>,
    /// `(kind, line, message)`: the loader keeps the first of each kind.
    warnings: Vec<(String, u32, String)>,
}

/// One face corner: indices into positions, texture coordinates and normals.
#[derive(Clone, Copy)]
struct Corner {
    position: u32,
    texcoord: u32,
    normal: u32,
}

struct ChunkParser<'p> {
    path: &'p Path,
    /// Elements defined before the current line, in the whole file.
    defined: Counts,
    chunk: Chunk,
    name_ids: HashMap<String, u32>,
    corners: Vec<Corner>,
}

/// Parses one chunk, whose elements are numbered after `start`'s; `own` (its counts from the
/// first pass, or zero) sizes its arrays, so that they are not moved as they grow.
fn parse_chunk(text: &[u8], path: &Path, start: Counts, own: &Counts) -> Result<Chunk, MeshError> {
    let mut chunk = Chunk::default();
    chunk.positions.reserve_exact(own.positions as usize);
    chunk.texcoords.reserve_exact(own.texcoords as usize);
    chunk.normals.reserve_exact(own.normals as usize);
    chunk.position_indices.reserve(own.faces as usize);
    let mut parser = ChunkParser {
        path,
        defined: start,
        chunk,
        name_ids: HashMap::new(),
        corners: Vec::with_capacity(8),
    };
    for line in Lines::new(text, start.lines + 1) {
        parser.statement(&line.text, line.number)?;
    }
    Ok(parser.chunk)
}

impl ChunkParser<'_> {
    fn error(&self, line: u32, column: u32, message: String) -> MeshError {
        MeshError::Malformed {
            path: self.path.to_path_buf(),
            place: MeshPlace::Line { line, column },
            message,
        }
    }

    fn statement(&mut self, text: &[u8], line: u32) -> Result<(), MeshError> {
        // Nearly every line of a large mesh is a plain `v x y z` or `f i j k`: those are
        // read straight from the bytes, and anything else (or anything unusual about them,
        // which the general path words the message for) goes the general way.
        match text {
            [b'v', blank, rest @ ..] if is_blank(*blank) && self.plain_position(rest) => {
                return Ok(());
            }
            [b'f', blank, rest @ ..] if is_blank(*blank) && self.plain_face(rest) => {
                return Ok(());
            }
            _ => {}
        }
        let mut tokens = Tokens::new(text);
        let Some((column, first)) = tokens.next() else {
            return Ok(()); // blank line or comment
        };
        match keyword(first) {
            Keyword::Position => {
                let [x, y, z] =
                    self.numbers::<3>(&mut tokens, line, column, "a vertex", "x y z")?;
                if let Some((column, w)) = tokens.next() {
                    self.number(w, line, column)?;
                    if tokens.next().is_some() {
                        self.warn(
                            "vertex values".into(),
                            line,
                            "values after `v x y z w` (vertex colours?) are not read; ignored"
                                .into(),
                        );
                    }
                }
                if self.defined.positions == NO_INDEX - 1 {
                    return Err(self.error(line, column, "too many vertices".into()));
                }
                self.chunk.positions.push([x, y, z]);
                self.defined.positions += 1;
            }
            Keyword::Texcoord => {
                let (u_column, u) = tokens.next().ok_or_else(|| {
                    self.error(
                        line,
                        column,
                        "`vt` needs u [v [w]]; it has no numbers".into(),
                    )
                })?;
                let u = self.number(u, line, u_column)?;
                let v = match tokens.next() {
                    Some((column, v)) => self.number(v, line, column)?,
                    None => 0.0,
                };
                if let Some((column, w)) = tokens.next() {
                    self.number(w, line, column)?;
                }
                if let Some((column, _)) = tokens.next() {
                    return Err(self.error(
                        line,
                        column,
                        "`vt` takes at most three numbers, u [v [w]]".into(),
                    ));
                }
                if self.defined.texcoords == NO_INDEX - 1 {
                    return Err(self.error(line, column, "too many texture coordinates".into()));
                }
                self.chunk.texcoords.push([u, v]);
                self.defined.texcoords += 1;
            }
            Keyword::Normal => {
                let normal = self.numbers::<3>(&mut tokens, line, column, "a normal", "x y z")?;
                if let Some((column, _)) = tokens.next() {
                    return Err(self.error(line, column, "`vn` takes three numbers, x y z".into()));
                }
                if self.defined.normals == NO_INDEX - 1 {
                    return Err(self.error(line, column, "too many normals".into()));
                }
                self.chunk.normals.push(normal);
                self.defined.normals += 1;
            }
            Keyword::Face => self.face(tokens, line, column)?,
            Keyword::UseMaterial => {
                let (_, name) = tokens.rest();
                if name.is_empty() {
                    return Err(self.error(line, column, "`usemtl` needs a material name".into()));
                }
                let name = shown(name);
                let next_id = self.name_ids.len() as u32;
                let id = *self.name_ids.entry(name.to_string()).or_insert_with(|| {
                    self.chunk.material_names.push((name.to_string(), line));
                    next_id
                });
                let first_triangle = self.chunk.position_indices.len();
                match self.chunk.material_runs.last_mut() {
                    Some(run) if run.0 == first_triangle => run.1 = id,
                    _ => self.chunk.material_runs.push((first_triangle, id)),
                }
            }
            Keyword::MaterialLibrary => {
                let (_, names) = tokens.rest();
                if names.is_empty() {
                    return Err(self.error(line, column, "`mtllib` needs a file name".into()));
                }
                self.chunk.libraries.push((shown(names).into_owned(), line));
            }
            Keyword::Ignored => {}
            Keyword::Unknown => {
                let (kind, message) = match first {
                    b"l" | b"p" => (
                        "lines and points".to_string(),
                        "lines (`l`) and points (`p`) are not drawn; ignored".to_string(),
                    ),
                    b"vp" | b"cstype" | b"deg" | b"bmat" | b"step" | b"curv" | b"curv2"
                    | b"surf" | b"parm" | b"trim" | b"hole" | b"scrv" | b"sp" | b"end" | b"con" => {
                        (
                            "free-form geometry".to_string(),
                            format!(
                                "free-form geometry (`{}` …) is not read; ignored",
                                shown(first)
                            ),
                        )
                    }
                    _ => (
                        format!("`{}`", shown(first)),
                        format!("`{}` statements are not read; ignored", shown(first)),
                    ),
                };
                self.warn(kind, line, message);
            }
        }
        Ok(())
    }

    /// `x y z` after a `v`: three finite numbers and nothing else. Stores the vertex and
    /// returns true; returns false, storing nothing, for anything else.
    fn plain_position(&mut self, text: &[u8]) -> bool {
        let mut rest = text;
        let mut position = [0.0; 3];
        for coordinate in &mut position {
            let Some((value, after)) = plain_number(rest) else {
                return false;
            };
            *coordinate = value;
            rest = after;
        }
        if !rest.iter().all(|&byte| is_blank(byte)) || self.defined.positions == NO_INDEX - 1 {
            return false;
        }
        self.chunk.positions.push(position);
        self.defined.positions += 1;
        true
    }

    /// The corners after an `f` when each is a plain vertex index (`v`, `v/vt`, `v//vn` or
    /// `v/vt/vn` with unsigned indices in range) and there are at least three. Stores the
    /// face's triangles and returns true; returns false, storing nothing, for anything else.
    fn plain_face(&mut self, text: &[u8]) -> bool {
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        let mut rest = text;
        loop {
            rest = skip_blanks(rest);
            if rest.is_empty() {
                break;
            }
            match self.plain_corner(rest) {
                Some((corner, after)) => {
                    corners.push(corner);
                    rest = after;
                }
                None => {
                    self.corners = corners;
                    return false;
                }
            }
        }
        let plain = corners.len() >= 3;
        if plain {
            self.fan(&corners);
        }
        self.corners = corners;
        plain
    }

    /// One plain corner at the start of `text` and the text after it, which must start
    /// with a blank or be empty.
    fn plain_corner<'t>(&self, text: &'t [u8]) -> Option<(Corner, &'t [u8])> {
        let defined = self.defined;
        let (position, mut rest) = plain_index(text, defined.positions)?;
        let mut corner = Corner {
            position,
            texcoord: NO_INDEX,
            normal: NO_INDEX,
        };
        if let [b'/', after @ ..] = rest {
            rest = after;
            if !matches!(rest.first(), Some(b'/')) {
                (corner.texcoord, rest) = plain_index(rest, defined.texcoords)?;
            }
            if let [b'/', after @ ..] = rest {
                (corner.normal, rest) = plain_index(after, defined.normals)?;
            }
        }
        match rest.first() {
            None => Some((corner, rest)),
            Some(&byte) if is_blank(byte) => Some((corner, rest)),
            _ => None,
        }
    }

    /// Records a warning, unless one of the same kind came before in this chunk.
    fn warn(&mut self, kind: String, line: u32, message: String) {
        if !self.chunk.warnings.iter().any(|w| w.0 == kind) {
            self.chunk.warnings.push((kind, line, message));
        }
    }

    /// A finite 32-bit number.
    fn number(&self, token: &[u8], line: u32, column: u32) -> Result<f32, MeshError> {
        match fast_float2::parse_partial::<f32, _>(token) {
            Ok((value, length)) if length == token.len() => {
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(self.error(
                        line,
                        column,
                        format!("\"{}\" is not a finite 32-bit number", shown(token)),
                    ))
                }
            }
            _ => Err(self.error(
                line,
                column,
                format!("\"{}\" is not a number", shown(token)),
            )),
        }
    }

    /// `N` numbers for `what`, whose fields are `fields` (for the message).
    fn numbers<const N: usize>(
        &self,
        tokens: &mut Tokens<'_>,
        line: u32,
        column: u32,
        what: &str,
        fields: &str,
    ) -> Result<[f32; N], MeshError> {
        let mut values = [0.0; N];
        for (i, value) in values.iter_mut().enumerate() {
            let Some((column, token)) = tokens.next() else {
                return Err(self.error(
                    line,
                    column,
                    format!("{what} needs {N} numbers, {fields}; this one has {i}"),
                ));
            };
            *value = self.number(token, line, column)?;
        }
        Ok(values)
    }

    fn face(&mut self, tokens: Tokens<'_>, line: u32, column: u32) -> Result<(), MeshError> {
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        for (column, token) in tokens {
            corners.push(self.corner(token, line, column)?);
        }
        if corners.len() < 3 {
            return Err(self.error(
                line,
                column,
                format!(
                    "a face needs at least 3 vertices; this one has {}",
                    corners.len()
                ),
            ));
        }
        self.fan(&corners);
        self.corners = corners;
        Ok(())
    }

    /// A polygon of three or more corners as a fan of triangles from its first corner.
    fn fan(&mut self, corners: &[Corner]) {
        for k in 1..corners.len() - 1 {
            self.triangle([corners[0], corners[k], corners[k + 1]]);
        }
    }

    fn triangle(&mut self, corners: [Corner; 3]) {
        let before = self.chunk.position_indices.len();
        self.chunk
            .position_indices
            .push(corners.map(|corner| corner.position));
        attach(
            &mut self.chunk.texcoord_indices,
            before,
            corners.map(|corner| corner.texcoord),
        );
        attach(
            &mut self.chunk.normal_indices,
            before,
            corners.map(|corner| corner.normal),
        );
    }

    /// One face corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`.
    fn corner(&self, token: &[u8], line: u32, column: u32) -> Result<Corner, MeshError> {
        let mut parts = [(0usize, &token[..0]); 3];
        let mut count = 0;
        let mut start = 0;
        for (i, &byte) in token.iter().enumerate().chain([(token.len(), &b'/')]) {
            if byte == b'/' {
                if count == 3 {
                    return Err(self.error(
                        line,
                        column,
                        format!(
                            "\"{}\" is not a face vertex; write v, v/vt, v//vn or v/vt/vn",
                            shown(token)
                        ),
                    ));
                }
                parts[count] = (start, &token[start..i]);
                count += 1;
                start = i + 1;
            }
        }
        let index = |part: usize, defined: u32, singular: &str, plural: &str| {
            let (offset, text) = parts[part];
            let column = column + offset as u32;
            if part > 0 && text.is_empty() {
                return Ok(NO_INDEX);
            }
            let index = parse_index(text).ok_or_else(|| {
                self.error(
                    line,
                    column,
                    format!(
                        "\"{}\" is not a {singular} index (in \"{}\")",
                        shown(text),
                        shown(token)
                    ),
                )
            })?;
            resolve(index, defined, singular, plural)
                .map_err(|message| self.error(line, column, message))
        };
        Ok(Corner {
            position: index(0, self.defined.positions, "vertex", "vertices")?,
            texcoord: if count > 1 {
                index(
                    1,
                    self.defined.texcoords,
                    "texture coordinate",
                    "texture coordinates",
                )?
            } else {
                NO_INDEX
            },
            normal: if count > 2 {
                index(2, self.defined.normals, "normal", "normals")?
            } else {
                NO_INDEX
            },
        })
    }
}

/// Appends one triangle's indices of an optional attribute, keeping the list empty while
/// no triangle has the attribute and filling earlier triangles with [`NO_INDEX`] when the
/// first one that has it comes.
fn attach(indices: &mut Vec<[u32; 3]>, triangles_before: usize, triangle: [u32; 3]) {
    if triangle == [NO_INDEX; 3] && indices.is_empty() {
        return;
    }
    indices.resize(triangles_before, [NO_INDEX; 3]);
    indices.push(triangle);
}

/// `text` without its leading blanks.
fn skip_blanks(text: &[u8]) -> &[u8] {
    let start = text
        .iter()
        .position(|&byte| !is_blank(byte))
        .unwrap_or(text.len());
    &text[start..]
}

/// A finite number after optional blanks, ending at a blank or at the end of `text`, and
/// the text after it. The same numbers as [`ChunkParser::number`] accepts: the parse stops
/// where the token would end, since a blank continues no number.
fn plain_number(text: &[u8]) -> Option<(f32, &[u8])> {
    let text = skip_blanks(text);
    let (value, length) =
        short_decimal(text).or_else(|| fast_float2::parse_partial::<f32, _>(text).ok())?;
    let rest = &text[length..];
    let ends = rest.first().is_none_or(|&byte| is_blank(byte));
    (length > 0 && ends && value.is_finite()).then_some((value, rest))
}

/// A short decimal at the start of `text` (`-0.0317978`: an optional minus, digits, an
/// optional point and digits, no exponent) and its length, or `None` for anything else,
/// which [`plain_number`] leaves to `fast_float2`.
///
/// When its digits, read as a whole number `w`, are at most 2^24 and at most ten of them
/// follow the point, `w` and `10^e` are both exact in `f32`, so the one division
/// `w / 10^e` rounds the exact value once: the correctly rounded `f32`, as `fast_float2`
/// gives it (Clinger's fast path). A mesh's coordinates are nearly all like this, and the
/// general parser took about 220 instructions for each.
fn short_decimal(text: &[u8]) -> Option<(f32, usize)> {
    /// `10^e` for `e` in `0..=10`, each exact in `f32` (`5^10 < 2^24`).
    const POWERS_OF_TEN: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    const LARGEST_EXACT: u64 = 1 << 24;
    let negative = text.first() == Some(&b'-');
    let mut at = usize::from(negative);
    let mut whole: u64 = 0;
    let mut digits = 0;
    let mut read_digits = |at: &mut usize| {
        while let Some(&byte) = text.get(*at) {
            if !byte.is_ascii_digit() || whole > LARGEST_EXACT {
                break;
            }
            whole = 10 * whole + u64::from(byte - b'0');
            digits += 1;
            *at += 1;
        }
    };
    read_digits(&mut at);
    let mut after_point = 0;
    if text.get(at) == Some(&b'.') {
        at += 1;
        let before = at;
        read_digits(&mut at);
        after_point = at - before;
    }
    let ends_plainly = !matches!(text.get(at), Some(b'0'..=b'9' | b'e' | b'E'));
    if digits == 0 || whole > LARGEST_EXACT || after_point > 10 || !ends_plainly {
        return None;
    }
    let magnitude = whole as f32 / POWERS_OF_TEN[after_point];
    Some((if negative { -magnitude } else { magnitude }, at))
}

/// An unsigned 1-based index of one of the `defined` elements at the start of `text`, as a
/// 0-based index, and the text after its digits.
fn plain_index(text: &[u8], defined: u32) -> Option<(u32, &[u8])> {
    let digits = text.iter().take_while(|byte| byte.is_ascii_digit()).count();
    if digits == 0 || digits > 9 {
        return None;
    }
    let value = text[..digits]
        .iter()
        .fold(0u32, |value, &digit| 10 * value + u32::from(digit - b'0'));
    (1..=defined)
        .contains(&value)
        .then(|| (value - 1, &text[digits..]))
}

/// A decimal integer with an optional sign; huge values saturate (and are then out of range).
fn parse_index(text: &[u8]) -> Option<i64> {
    let (negative, digits) = match text.split_first() {
        Some((b'-', digits)) => (true, digits),
        Some((b'+', digits)) => (false, digits),
        _ => (false, text),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value: i64 = 0;
    for &digit in digits {
        if !digit.is_ascii_digit() {
            return None;
        }
        value = value
            .saturating_mul(10)
            .saturating_add(i64::from(digit - b'0'));
    }
    Some(if negative { -value } else { value })
}

/// The 0-based index that the OBJ index `index` names when `defined` elements come before it.
fn resolve(index: i64, defined: u32, singular: &str, plural: &str) -> Result<u32, String> {
    let resolved = match index {
        0 => {
            return Err(format!(
                "{singular} index 0 is not valid: OBJ indices start at 1 (or count back from -1)"
            ));
        }
        1.. => index - 1,
        _ => i64::from(defined) + index,
    };
    if (0..i64::from(defined)).contains(&resolved) {
        Ok(resolved as u32)
    } else {
        Err(format!(
            "{singular} index {index} is out of range: the file defines {} before this line",
            count_of(defined, singular, plural)
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Joining the chunks and loading the materials.

fn assemble(
    chunks: Vec<Chunk>,
    path: &Path,
    read_file: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<MeshData, MeshError> {
    let mut mesh = MeshData {
        positions: concatenate(chunks.iter().map(|c| &c.positions[..])),
        texcoords: concatenate(chunks.iter().map(|c| &c.texcoords[..])),
        normals: concatenate(chunks.iter().map(|c| &c.normals[..])),
        position_indices: concatenate(chunks.iter().map(|c| &c.position_indices[..])),
        ..MeshData::default()
    };
    let has_texcoords = chunks.iter().any(|c| !c.texcoord_indices.is_empty());
    let has_normals = chunks.iter().any(|c| !c.normal_indices.is_empty());
    let has_materials = chunks.iter().any(|c| !c.material_runs.is_empty());

    // (line, message) for sorting; messages from MTL files sit at their `mtllib` line.
    let mut warnings: Vec<(u32, String)> = Vec::new();
    let mut warned: HashSet<String> = HashSet::new();
    let here = |line: u32, message: &str| format!("{}:{line}: {message}", path.display());

    // Materials first: `usemtl` may name a material of a later `mtllib`.
    let mut materials: Vec<MeshMaterial> = Vec::new();
    let mut material_ids: HashMap<String, u32> = HashMap::new();
    let directory = path.parent().unwrap_or(Path::new(""));
    for (names, line) in chunks.iter().flat_map(|c| &c.libraries) {
        for (file, bytes) in read_libraries(names, directory, read_file) {
            let bytes = match bytes {
                Ok(bytes) => bytes,
                Err(error) => {
                    warnings.push((
                        *line,
                        here(
                            *line,
                            &format!(
                                "mtllib \"{}\": cannot read {} ({error}); its materials are \
                                 replaced by the default material (kd = 0.8)",
                                file.0,
                                file.1.display()
                            ),
                        ),
                    ));
                    continue;
                }
            };
            let library = mtl::parse_mtl(&String::from_utf8_lossy(&bytes), &file.1, read_file)?;
            warnings.extend(library.warnings.into_iter().map(|w| (*line, w)));
            for material in library.materials {
                match material_ids.get(&material.name) {
                    Some(&id) => {
                        warnings.push((
                            *line,
                            here(
                                *line,
                                &format!(
                                    "material \"{}\" is defined again in {}; the later \
                                     definition is used",
                                    material.name,
                                    file.1.display()
                                ),
                            ),
                        ));
                        materials[id as usize] = material;
                    }
                    None => {
                        material_ids.insert(material.name.clone(), materials.len() as u32);
                        materials.push(material);
                    }
                }
            }
        }
    }

    let mut unknown_names: HashSet<String> = HashSet::new();
    let mut current_material = NO_INDEX;
    for chunk in chunks {
        let triangles = chunk.position_indices.len();
        for (kind, line, message) in chunk.warnings {
            if warned.insert(kind) {
                warnings.push((line, here(line, &message)));
            }
        }
        for (has, all, part) in [
            (
                has_texcoords,
                &mut mesh.texcoord_indices,
                chunk.texcoord_indices,
            ),
            (has_normals, &mut mesh.normal_indices, chunk.normal_indices),
        ] {
            if has {
                let start = all.len();
                all.extend(part);
                all.resize(start + triangles, [NO_INDEX; 3]);
            }
        }
        if has_materials {
            let global: Vec<u32> = chunk
                .material_names
                .iter()
                .map(|(name, line)| match material_ids.get(name) {
                    Some(&id) => id,
                    None => {
                        if unknown_names.insert(name.clone()) {
                            warnings.push((
                                *line,
                                here(
                                    *line,
                                    &format!(
                                        "usemtl \"{name}\": no MTL file of this mesh defines \
                                         it; its faces get the default material (kd = 0.8)"
                                    ),
                                ),
                            ));
                        }
                        NO_INDEX
                    }
                })
                .collect();
            let mut at = 0;
            for (first, id) in chunk.material_runs {
                mesh.material_indices
                    .extend(std::iter::repeat_n(current_material, first - at));
                current_material = global[id as usize];
                at = first;
            }
            mesh.material_indices
                .extend(std::iter::repeat_n(current_material, triangles - at));
        }
    }
    mesh.materials = materials;

    if mesh.position_indices.is_empty() {
        return Err(MeshError::Empty {
            path: path.to_path_buf(),
        });
    }
    warnings.sort_by_key(|w| w.0);
    mesh.warnings = warnings.into_iter().map(|w| w.1).collect();
    Ok(mesh)
}

/// The MTL files a `mtllib` statement names, as `((name as written, path tried), bytes)`.
/// The whole text is one file name if such a file exists (names may contain blanks);
/// otherwise each blank-separated word is one.
#[allow(clippy::type_complexity)]
fn read_libraries(
    names: &str,
    directory: &Path,
    read_file: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Vec<((String, std::path::PathBuf), std::io::Result<Vec<u8>>)> {
    let whole = directory.join(names);
    let bytes = read_file(&whole);
    if bytes.is_ok() || !names.contains(|c: char| c.is_ascii_whitespace()) {
        return vec![((names.to_string(), whole), bytes)];
    }
    names
        .split_ascii_whitespace()
        .map(|name| {
            let file = directory.join(name);
            let bytes = read_file(&file);
            ((name.to_string(), file), bytes)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    proptest! {
        /// The fast path gives `fast_float2`'s value, bit for bit, and its length, for any
        /// decimal it takes.
        #[test]
        fn short_decimals_are_read_as_fast_float_reads_them(
            minus in any::<bool>(),
            whole in "[0-9]{0,9}",
            point in any::<bool>(),
            fraction in "[0-9]{0,12}",
            after in prop_oneof![Just(""), Just(" 1"), Just("e5"), Just("x"), Just("/")],
        ) {
            let text = format!(
                "{}{whole}{}{fraction}{after}",
                if minus { "-" } else { "" },
                if point { "." } else { "" },
            );
            if let Some((value, length)) = super::short_decimal(text.as_bytes()) {
                let (expected, expected_length) =
                    fast_float2::parse_partial::<f32, _>(text.as_bytes()).unwrap();
                prop_assert_eq!(value.to_bits(), expected.to_bits(), "{}", text);
                prop_assert_eq!(length, expected_length, "{}", text);
            }
        }
    }

    #[test]
    fn short_decimals_take_a_scanned_meshs_coordinates() {
        for (text, value) in [
            ("0.0317978", 0.0317978f32),
            ("-0.0503644 ", -0.0503644),
            ("16777216", 16777216.0),
            ("12.", 12.0),
            (".5", 0.5),
            ("-0", -0.0),
        ] {
            let (read, _) = super::short_decimal(text.as_bytes()).unwrap();
            assert_eq!(read.to_bits(), value.to_bits(), "{text}");
        }
        // Left to the general parser: an exponent, too many digits, no digits.
        for text in ["1e5", "16777217", "0.12345678901", "-", ".", "inf", "+1"] {
            assert_eq!(super::short_decimal(text.as_bytes()), None, "{text}");
        }
    }

    use super::*;
    use crate::color::Color;

    /// Parses `text` as `dir/mesh.obj`, with `files` as the only other files there are.
    fn parse_with(text: &str, files: &[(&str, &[u8])]) -> Result<MeshData, MeshError> {
        let files: HashMap<std::path::PathBuf, Vec<u8>> = files
            .iter()
            .map(|(name, bytes)| (Path::new("dir").join(name), bytes.to_vec()))
            .collect();
        parse_obj(text, Path::new("dir/mesh.obj"), &move |path: &Path| {
            files
                .get(path)
                .cloned()
                .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
        })
    }

    fn parse(text: &str) -> Result<MeshData, MeshError> {
        parse_with(text, &[])
    }

    fn error(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    /// A parser that has seen 4 vertices, 2 texture coordinates and 3 normals.
    fn parser_after_some_elements() -> ChunkParser<'static> {
        ChunkParser {
            path: Path::new("mesh.obj"),
            defined: Counts {
                positions: 4,
                texcoords: 2,
                normals: 3,
                lines: 0,
                faces: 0,
            },
            chunk: Chunk::default(),
            name_ids: HashMap::new(),
            corners: Vec::new(),
        }
    }

    #[test]
    fn the_plain_number_path_accepts_what_the_general_path_accepts_and_no_more() {
        let parser = parser_after_some_elements();
        for token in [
            "1", "-2.5", "+3", ".5", "5.", "1e3", "1E-3", "1.5e", "inf", "-inf", "nan", "1e39",
            "0x10", "1,5", "--1", "1.2.3", "e5", "1/2",
        ] {
            let general = parser.number(token.as_bytes(), 1, 1).ok();
            for after in ["", " 7", "\t7", "#x", "/2"] {
                let text = format!("{token}{after}");
                let plain = plain_number(text.as_bytes()).map(|(value, _)| value);
                if after.starts_with(['#', '/']) {
                    assert_eq!(plain, None, "{text:?}");
                } else {
                    assert_eq!(plain, general, "{text:?}");
                }
            }
        }
    }

    #[test]
    fn the_plain_corner_path_agrees_with_the_general_path_wherever_it_answers() {
        let parser = parser_after_some_elements();
        let fields = |corner: Corner| (corner.position, corner.texcoord, corner.normal);
        for token in [
            "1",
            "4",
            "5",
            "0",
            "-1",
            "+1",
            "007",
            "1/2",
            "1/3",
            "1//3",
            "1//4",
            "1/2/3",
            "1//",
            "1/",
            "1/2/",
            "1/2/3/4",
            "a",
            "1a",
            "4294967296",
            "2/1/1",
        ] {
            let general = parser.corner(token.as_bytes(), 1, 1).ok().map(fields);
            let plain = parser
                .plain_corner(token.as_bytes())
                .map(|(corner, _)| fields(corner));
            if plain.is_some() {
                assert_eq!(plain, general, "{token:?}");
            }
            // Where the general path fails, the plain one must fail too, leaving the message
            // to the general path.
            if general.is_none() {
                assert_eq!(plain, None, "{token:?}");
            }
        }
        // The common corners do take the plain path.
        for token in ["1", "4", "1/2", "1//3", "1/2/3"] {
            assert!(parser.plain_corner(token.as_bytes()).is_some(), "{token:?}");
        }
    }

    #[test]
    fn plain_and_unusual_lines_give_the_same_mesh() {
        // The same square, once in the plain form and once with the forms that take the
        // general path: leading blanks, a `w`, comments, tabs, negative indices.
        let plain = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
        let unusual = "  v 0 0 0\nv 1 0 0 1\nv\t1 1 0 # corner\nv 0 1 0\n\
                       f -4 -3 -2 # first\n f 1 3 +4\n";
        let (plain, unusual) = (parse(plain).unwrap(), parse(unusual).unwrap());
        assert_eq!(plain.positions, unusual.positions);
        assert_eq!(plain.position_indices, unusual.position_indices);
        assert_eq!(plain.position_indices, [[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn a_triangle_keeps_its_positions_and_winding() {
        let mesh = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(
            mesh.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert!(mesh.normal_indices.is_empty());
        assert!(mesh.texcoord_indices.is_empty());
        assert!(mesh.material_indices.is_empty());
        assert!(mesh.warnings.is_empty());
    }

    #[test]
    fn every_corner_form_gives_its_own_indices() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\
                    vt 0 0\nvt 1 0\nvt 0 1\n\
                    vn 0 0 1\nvn 0 0 -1\n\
                    f 1 2 3\n\
                    f 1/1 2/2 3/3\n\
                    f 1//2 2//2 3//1\n\
                    f 3/1/1 2/2/2 1/3/1\n";
        let mesh = parse(text).unwrap();
        assert_eq!(mesh.texcoords, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(mesh.normals, vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]);
        assert_eq!(
            mesh.position_indices,
            vec![[0, 1, 2], [0, 1, 2], [0, 1, 2], [2, 1, 0]]
        );
        const N: u32 = NO_INDEX;
        assert_eq!(
            mesh.texcoord_indices,
            vec![[N, N, N], [0, 1, 2], [N, N, N], [0, 1, 2]]
        );
        assert_eq!(
            mesh.normal_indices,
            vec![[N, N, N], [N, N, N], [1, 1, 0], [0, 1, 0]]
        );
    }

    #[test]
    fn negative_indices_count_back_from_the_latest_element() {
        // After four vertices, -4 is the first and -1 the fourth; after the fifth vertex,
        // -1 is the fifth.
        let text = format!("{SQUARE}vt 0.5 0.5\nf -4/-1 -3/-1 -2/-1\nv 2 2 0\nf -1 -2 -3\n");
        let mesh = parse(&text).unwrap();
        assert_eq!(mesh.position_indices, vec![[0, 1, 2], [4, 3, 2]]);
        assert_eq!(mesh.texcoord_indices, vec![[0, 0, 0], [NO_INDEX; 3]]);
    }

    #[test]
    fn polygons_are_split_into_fans_around_their_first_vertex() {
        let text = format!("{SQUARE}v 0.5 2 0\nf 1 2 3 4\nf 1 2 3 5 4\n");
        let mesh = parse(&text).unwrap();
        assert_eq!(
            mesh.position_indices,
            vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 4], [0, 4, 3]]
        );
    }

    #[test]
    fn vertices_are_shared_by_index_and_never_merged() {
        // Two vertices at the same place stay two vertices.
        let mesh = parse("v 0 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 4\nf 2 3 4\n").unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.position_indices, vec![[0, 2, 3], [1, 2, 3]]);
    }

    #[test]
    fn crlf_tabs_trailing_blanks_comments_and_continuations_are_accepted() {
        let text = "# a comment\r\n\
                    \r\n\
                    o thing\r\n\
                    g group\r\n\
                    s 1\r\n\
                    v\t0  0 0   \r\n\
                    v 1 0 0 # the second vertex\r\n\
                    v 0 \\\r\n  1 0\r\n\
                    f 1 2 \\\n 3   \r\n";
        let mesh = parse(text).unwrap();
        assert_eq!(
            mesh.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    }

    #[test]
    fn a_line_after_a_continuation_keeps_its_own_number() {
        // Lines 1-2 are one vertex; line 3 is the face with the bad index.
        let message = error("v 0 0 \\\n0\nf 1 1 2\n");
        assert_eq!(
            message,
            "dir/mesh.obj:3:7: vertex index 2 is out of range: the file defines 1 vertex \
             before this line"
        );
    }

    #[test]
    fn the_fourth_vertex_value_w_is_accepted_and_more_values_are_ignored_with_a_warning() {
        let mesh = parse("v 0 0 0 1\nv 1 0 0 1 0.5 0.5\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(mesh.positions[1], [1.0, 0.0, 0.0]);
        assert_eq!(
            mesh.warnings,
            vec![
                "dir/mesh.obj:2: values after `v x y z w` (vertex colours?) are not read; \
                 ignored"
            ]
        );
    }

    #[test]
    fn a_texture_coordinate_without_v_has_v_zero() {
        let mesh = parse("v 0 0 0\nvt 0.25\nvt 0.5 0.75 0\nf 1/1 1/2 1/1\n").unwrap();
        assert_eq!(mesh.texcoords, vec![[0.25, 0.0], [0.5, 0.75]]);
    }

    #[test]
    fn an_index_past_the_defined_vertices_is_an_error_that_says_the_count() {
        assert_eq!(
            error(&format!("{SQUARE}f 1 2 9\n")),
            "dir/mesh.obj:5:7: vertex index 9 is out of range: the file defines 4 vertices \
             before this line"
        );
        // A vertex defined after the face does not count.
        assert_eq!(
            error("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n"),
            "dir/mesh.obj:3:7: vertex index 3 is out of range: the file defines 2 vertices \
             before this line"
        );
        assert_eq!(
            error(&format!("{SQUARE}f -1 -2 -5\n")),
            "dir/mesh.obj:5:9: vertex index -5 is out of range: the file defines 4 vertices \
             before this line"
        );
        assert_eq!(
            error(&format!("{SQUARE}vt 0 0\nf 1/1 2/2 3/1\n")),
            "dir/mesh.obj:6:9: texture coordinate index 2 is out of range: the file defines \
             1 texture coordinate before this line"
        );
        assert_eq!(
            error(&format!("{SQUARE}f 1//1 2//1 3//1\n")),
            "dir/mesh.obj:5:6: normal index 1 is out of range: the file defines 0 normals \
             before this line"
        );
    }

    #[test]
    fn index_zero_is_an_error() {
        assert_eq!(
            error(&format!("{SQUARE}f 0 1 2\n")),
            "dir/mesh.obj:5:3: vertex index 0 is not valid: OBJ indices start at 1 (or count \
             back from -1)"
        );
    }

    #[test]
    fn a_coordinate_that_is_not_a_finite_number_is_an_error() {
        assert_eq!(
            error("v 0 zero 0\n"),
            "dir/mesh.obj:1:5: \"zero\" is not a number"
        );
        assert_eq!(
            error("v 0 0 0\nv 1 0 nan\n"),
            "dir/mesh.obj:2:7: \"nan\" is not a finite 32-bit number"
        );
        // 1e39 is beyond the largest f32, 3.4e38.
        assert_eq!(
            error("vn 1e39 0 0\n"),
            "dir/mesh.obj:1:4: \"1e39\" is not a finite 32-bit number"
        );
        assert_eq!(
            error("vt inf\n"),
            "dir/mesh.obj:1:4: \"inf\" is not a finite 32-bit number"
        );
        assert_eq!(
            error("v 1 2\n"),
            "dir/mesh.obj:1:1: a vertex needs 3 numbers, x y z; this one has 2"
        );
    }

    #[test]
    fn a_face_with_fewer_than_three_vertices_is_an_error() {
        assert_eq!(
            error(&format!("{SQUARE}f 1 2\n")),
            "dir/mesh.obj:5:1: a face needs at least 3 vertices; this one has 2"
        );
    }

    #[test]
    fn a_malformed_corner_is_an_error() {
        assert_eq!(
            error(&format!("{SQUARE}f 1 2 3/1/1/1\n")),
            "dir/mesh.obj:5:7: \"3/1/1/1\" is not a face vertex; write v, v/vt, v//vn or \
             v/vt/vn"
        );
        assert_eq!(
            error(&format!("{SQUARE}f 1 2 x\n")),
            "dir/mesh.obj:5:7: \"x\" is not a vertex index (in \"x\")"
        );
    }

    #[test]
    fn a_file_without_faces_is_empty() {
        assert_eq!(error(SQUARE), "dir/mesh.obj: the mesh has no triangles");
        assert_eq!(error(""), "dir/mesh.obj: the mesh has no triangles");
    }

    #[test]
    fn unknown_statements_are_ignored_with_one_warning_each() {
        let text = format!("{SQUARE}l 1 2\nl 2 3\nf 1 2 3\ncurv 0 1 1 2\nfoo\nfoo\n");
        let mesh = parse(&text).unwrap();
        assert_eq!(
            mesh.warnings,
            vec![
                "dir/mesh.obj:5: lines (`l`) and points (`p`) are not drawn; ignored",
                "dir/mesh.obj:8: free-form geometry (`curv` …) is not read; ignored",
                "dir/mesh.obj:9: `foo` statements are not read; ignored",
            ]
        );
    }

    const TWO_MATERIALS: &str = "newmtl red\nKd 0.8 0.1 0.1\n\nnewmtl green\nKd 0.1 0.8 0.1\n";

    #[test]
    fn usemtl_sets_the_material_of_the_faces_after_it() {
        let text = format!(
            "mtllib two.mtl\n{SQUARE}f 1 2 3\nusemtl green\nf 1 2 3 4\nusemtl red\nf 2 3 4\n"
        );
        let mesh = parse_with(&text, &[("two.mtl", TWO_MATERIALS.as_bytes())]).unwrap();
        let names: Vec<&str> = mesh.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["red", "green"]);
        assert_eq!(mesh.materials[1].material.kd, Color::new(0.1, 0.8, 0.1));
        // Before the first usemtl the file names no material.
        assert_eq!(mesh.material_indices, vec![NO_INDEX, 1, 1, 0]);
        assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    }

    #[test]
    fn usemtl_may_name_a_material_of_a_later_mtllib() {
        let text = format!("{SQUARE}usemtl red\nf 1 2 3\nmtllib two.mtl\n");
        let mesh = parse_with(&text, &[("two.mtl", TWO_MATERIALS.as_bytes())]).unwrap();
        assert_eq!(mesh.material_indices, vec![0]);
    }

    #[test]
    fn an_unknown_material_is_a_warning_and_its_faces_get_the_default() {
        let text = format!(
            "mtllib two.mtl\n{SQUARE}usemtl blue\nf 1 2 3\nusemtl red\nf 1 2 3\nusemtl blue\n\
             f 1 2 3\n"
        );
        let mesh = parse_with(&text, &[("two.mtl", TWO_MATERIALS.as_bytes())]).unwrap();
        assert_eq!(mesh.material_indices, vec![NO_INDEX, 0, NO_INDEX]);
        assert_eq!(
            mesh.warnings,
            vec![
                "dir/mesh.obj:6: usemtl \"blue\": no MTL file of this mesh defines it; its \
                 faces get the default material (kd = 0.8)"
            ]
        );
    }

    #[test]
    fn a_missing_mtl_file_is_a_warning_that_says_where_it_was_looked_for() {
        let text = format!("mtllib lost.mtl\n{SQUARE}usemtl red\nf 1 2 3\n");
        let mesh = parse(&text).unwrap();
        assert!(mesh.materials.is_empty());
        assert_eq!(mesh.material_indices, vec![NO_INDEX]);
        assert_eq!(
            mesh.warnings,
            vec![
                "dir/mesh.obj:1: mtllib \"lost.mtl\": cannot read dir/lost.mtl (no such \
                 file); its materials are replaced by the default material (kd = 0.8)",
                "dir/mesh.obj:6: usemtl \"red\": no MTL file of this mesh defines it; its \
                 faces get the default material (kd = 0.8)",
            ]
        );
    }

    #[test]
    fn mtllib_may_name_several_files_or_one_name_with_blanks() {
        let one = "newmtl a\nKd 1 0 0\n".as_bytes();
        let two = "newmtl b\nKd 0 1 0\n".as_bytes();
        let text = format!("mtllib one.mtl two.mtl\nmtllib my materials.mtl\n{SQUARE}f 1 2 3\n");
        let mesh = parse_with(
            &text,
            &[
                ("one.mtl", one),
                ("two.mtl", two),
                ("my materials.mtl", "newmtl c\nKd 0 0 1\n".as_bytes()),
            ],
        )
        .unwrap();
        let names: Vec<&str> = mesh.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["a", "b", "c"]);
    }

    #[test]
    fn a_malformed_mtl_file_is_an_error_at_its_own_line() {
        let text = format!("mtllib bad.mtl\n{SQUARE}f 1 2 3\n");
        let message = parse_with(&text, &[("bad.mtl", b"newmtl a\nKd 0.5 0.5\n")])
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "dir/bad.mtl:2:1: `Kd` needs three numbers r g b (or one, for grey); it has 2"
        );
    }

    /// A text with vertices, texture coordinates, normals, materials, negative indices,
    /// continued lines and polygons spread over many lines, for comparing chunkings.
    #[cfg(feature = "parallel")]
    fn varied_mesh(faces: usize) -> String {
        let mut text = String::from("mtllib two.mtl\n");
        for i in 0..faces {
            let x = i as f32 * 0.5;
            text += &format!("v {x} 0 0\nv {x} 1 0\nv {x} 1 \\\n 1\nvt {x} 0.5\nvn 0 0 1\n");
            match i % 4 {
                0 => text += "usemtl red\nf -3/-1/-1 -2/-1/-1 -1/-1/-1\n",
                1 => text += "f -1 -2 -3 -4\n",
                2 => text += "usemtl green\nf 1//1 2//1 -1//-1\n",
                _ => text += "# comment\r\nf -1/1 -2/1 \\\n -3/1\r\n",
            }
        }
        text
    }

    #[cfg(feature = "parallel")]
    fn parse_in_chunks(text: &str, chunk_bytes: usize) -> Result<Vec<Chunk>, MeshError> {
        use rayon::prelude::*;
        let pieces = split_into_chunks(text.as_bytes(), chunk_bytes);
        let mut before = Counts::default();
        let mut starts = Vec::new();
        for piece in &pieces {
            starts.push(before);
            let count = count_chunk(piece);
            before.positions += count.positions;
            before.texcoords += count.texcoords;
            before.normals += count.normals;
            before.lines += count.lines;
        }
        let results: Vec<_> = pieces
            .par_iter()
            .zip(starts)
            .map(|(piece, start)| {
                let own = count_chunk(piece);
                parse_chunk(piece, Path::new("dir/mesh.obj"), start, &own)
            })
            .collect();
        results.into_iter().collect()
    }

    #[cfg(feature = "parallel")]
    #[test]
    fn parsing_in_parallel_chunks_gives_the_sequential_result() {
        let text = varied_mesh(200);
        let files = HashMap::from([("dir/two.mtl", TWO_MATERIALS.as_bytes().to_vec())]);
        let read = |path: &Path| {
            files
                .get(path.to_str().unwrap())
                .cloned()
                .ok_or_else(|| std::io::Error::from(std::io::ErrorKind::NotFound))
        };
        let path = Path::new("dir/mesh.obj");
        let whole = assemble(
            vec![
                parse_chunk(text.as_bytes(), path, Counts::default(), &Counts::default()).unwrap(),
            ],
            path,
            &read,
        )
        .unwrap();
        assert_eq!(whole.triangle_count(), 200 / 4 * (1 + 2 + 1 + 1));
        for chunk_bytes in [1, 7, 64, 1000] {
            let chunks = parse_in_chunks(&text, chunk_bytes).unwrap();
            assert!(chunks.len() > 1);
            assert_eq!(
                assemble(chunks, path, &read).unwrap(),
                whole,
                "chunks of {chunk_bytes} bytes"
            );
        }
    }

    #[cfg(feature = "parallel")]
    #[test]
    fn parsing_in_parallel_chunks_reports_the_first_error_in_the_file() {
        let mut text = varied_mesh(100);
        text += "f 1 2 0\n";
        text += &varied_mesh(10);
        text += "v 1 2 x\n";
        let sequential = parse_chunk(
            text.as_bytes(),
            Path::new("dir/mesh.obj"),
            Counts::default(),
            &Counts::default(),
        )
        .err()
        .unwrap()
        .to_string();
        assert!(
            sequential.contains("vertex index 0 is not valid"),
            "{sequential}"
        );
        for chunk_bytes in [1, 50, 3000] {
            let parallel = parse_in_chunks(&text, chunk_bytes)
                .err()
                .unwrap()
                .to_string();
            assert_eq!(parallel, sequential);
        }
    }
}
