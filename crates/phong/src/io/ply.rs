//! Reading Stanford PLY meshes (ASCII and binary, either byte order) into [`MeshData`].
//!
//! What is read:
//!
//! - `element vertex`: `x y z` (required), `nx ny nz` (vertex normals), texture coordinates
//!   as `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t`, and colours as
//!   `red green blue` (also `r g b`, `diffuse_red diffuse_green diffuse_blue`). Each group
//!   is used only when all of its properties are there. Every other property, lists
//!   included, is read past and ignored (`alpha`, `confidence`, `intensity`, …).
//! - `element face`: the list property `vertex_indices` (or `vertex_index`), with any
//!   integer count and index type. Polygons are split into fans `(v0, vk, vk+1)` (SPEC §3).
//!   Other face properties are ignored.
//! - Every other element (`edge`, `material`, …) is read past and ignored; `comment` and
//!   `obj_info` lines are ignored.
//!
//! Colours: integer colour properties (`uchar` 0..255, also `ushort`, `uint`) are 8-bit (or
//! 16-, 32-bit) **sRGB** values, as scanners and Blender write them: they are divided by the
//! type's maximum and decoded to linear RGB with [`linear_from_srgb`]. Floating-point colour
//! properties (`float`, `double`, in `0..1`) are taken as already **linear**. Colours follow
//! the vertices, so `color_indices` equals `position_indices`; the renderer uses them as `kd`.
//! Texture coordinates keep PLY's convention, `v` upwards, the same as [`MeshData`]'s.
//!
//! An ASCII file holds one element per line, as every PLY writer does; that rule lets an
//! error say "line 12: vertex 3 has 5 values, the header declares 6". Errors in the header
//! and in ASCII data carry the 1-based line ([`MeshPlace::Line`]); errors in binary data
//! carry the byte offset from the start of the file ([`MeshPlace::Byte`]).
//!
//! Why a parser of our own: the PLY crates (`ply-rs`, `ply-rs-bw` 4.0) read into a
//! dynamically typed map per element, which is slow for million-triangle scans, and their
//! errors name neither the line nor the byte offset of the fault; `ply-rs-bw` also needs a
//! newer Rust than this workspace's 1.85. The format is small enough (a text header and
//! fixed-size records) that reading it directly costs about as much code as adapting theirs.

use std::path::Path;

use crate::color::linear_from_srgb;
use crate::io::mesh_error::{MeshError, MeshPlace};
use crate::mesh::MeshData;

/// Reads the PLY file at `path`.
///
/// # Errors
///
/// [`MeshError::Read`] when the file cannot be read, and every error of [`parse_ply`].
pub fn load_ply(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ply(&bytes, path)
}

/// Parses the bytes of a PLY file; `path` names it in errors.
///
/// # Errors
///
/// [`MeshError::Malformed`] for a bad header (no `ply` magic, an unknown format or type, a
/// vertex element without `x y z`), truncated or malformed data, a face index out of range
/// and a non-finite number; [`MeshError::Empty`] when the file has no triangles.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<MeshData, MeshError> {
    let header = Header::parse(bytes, path)?;
    let body = &bytes[header.body_offset..];
    match header.format {
        Format::Ascii => {
            let mut source = AsciiBody::new(body, header.body_line);
            read_elements(&header, &mut source, path)
        }
        Format::BinaryLittleEndian => {
            let mut source = BinaryBody::<false>::new(bytes, header.body_offset);
            read_elements(&header, &mut source, path)
        }
        Format::BinaryBigEndian => {
            let mut source = BinaryBody::<true>::new(bytes, header.body_offset);
            read_elements(&header, &mut source, path)
        }
    }
}

// ---------------------------------------------------------------------------------------
// The header
// ---------------------------------------------------------------------------------------

/// How the data after `end_header` is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// The scalar types of PLY, under both their old and their sized names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Bytes per value in a binary file.
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The range of an integer type, for checking ASCII values.
    fn integer_range(self) -> (i64, i64) {
        match self {
            Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
            Scalar::U8 => (0, u8::MAX.into()),
            Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
            Scalar::U16 => (0, u16::MAX.into()),
            Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
            Scalar::U32 => (0, u32::MAX.into()),
            Scalar::F32 | Scalar::F64 => (i64::MIN, i64::MAX),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }
}

/// The type of one property: a scalar, or a list with its count type and item type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropertyType {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    ty: PropertyType,
    /// The header line that declares it.
    line: u32,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    /// The header line that declares it.
    line: u32,
}

#[derive(Clone, Debug)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Where the data starts: the byte after the line `end_header`.
    body_offset: usize,
    /// The 1-based line number of the first data line (for ASCII files).
    body_line: u32,
}

/// A `Malformed` error at a 1-based line.
fn at_line(path: &Path, line: u32, message: String) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        place: MeshPlace::Line { line, column: 0 },
        message,
    }
}

impl Header {
    /// Reads the header, line by line, up to and including `end_header`.
    fn parse(bytes: &[u8], path: &Path) -> Result<Header, MeshError> {
        let mut offset = 0;
        let mut line_number = 0u32;
        let mut format = None;
        let mut elements: Vec<Element> = Vec::new();

        // Each header line ends with '\n' (a '\r' before it is dropped, for files written
        // on Windows). The data starts right after the newline of `end_header`.
        loop {
            line_number += 1;
            let Some(length) = bytes[offset..].iter().position(|&b| b == b'\n') else {
                let message = if line_number == 1 && !bytes.starts_with(b"ply") {
                    "not a PLY file: the first line must be \"ply\"".to_string()
                } else {
                    "the header has no \"end_header\" line".to_string()
                };
                return Err(at_line(path, line_number, message));
            };
            let raw = &bytes[offset..offset + length];
            offset += length + 1;
            let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
            let Ok(text) = std::str::from_utf8(raw) else {
                let message = if line_number == 1 {
                    "not a PLY file: the first line must be \"ply\"".to_string()
                } else {
                    "the header line is not text".to_string()
                };
                return Err(at_line(path, line_number, message));
            };

            if line_number == 1 {
                if text.trim_end() != "ply" {
                    return Err(at_line(
                        path,
                        1,
                        format!("not a PLY file: the first line is \"{text}\", not \"ply\""),
                    ));
                }
                continue;
            }

            let mut words = text.split_ascii_whitespace();
            let Some(keyword) = words.next() else {
                continue; // a blank line in the header carries nothing
            };
            let words: Vec<&str> = words.collect();
            match keyword {
                "comment" | "obj_info" => {}
                "format" => {
                    if format.is_some() {
                        return Err(at_line(path, line_number, "a second format line".into()));
                    }
                    format = Some(parse_format_line(&words, path, line_number)?);
                }
                "element" => {
                    let [name, count] = words[..] else {
                        return Err(at_line(
                            path,
                            line_number,
                            format!("expected \"element NAME COUNT\", found \"{}\"", text.trim()),
                        ));
                    };
                    let count = count.parse::<usize>().map_err(|_| {
                        at_line(
                            path,
                            line_number,
                            format!(
                                "element \"{name}\" has count \"{count}\"; expected a whole number"
                            ),
                        )
                    })?;
                    if elements.iter().any(|e| e.name == name) {
                        return Err(at_line(
                            path,
                            line_number,
                            format!("element \"{name}\" is declared twice"),
                        ));
                    }
                    elements.push(Element {
                        name: name.to_string(),
                        count,
                        properties: Vec::new(),
                        line: line_number,
                    });
                }
                "property" => {
                    let property = parse_property_line(&words, path, line_number)?;
                    let Some(element) = elements.last_mut() else {
                        return Err(at_line(
                            path,
                            line_number,
                            format!(
                                "property \"{}\" comes before any element line",
                                property.name
                            ),
                        ));
                    };
                    element.properties.push(property);
                }
                "end_header" => break,
                other => {
                    return Err(at_line(
                        path,
                        line_number,
                        format!(
                            "unknown header line \"{other}\"; expected format, element, \
                             property, comment, obj_info or end_header"
                        ),
                    ));
                }
            }
        }

        let Some(format) = format else {
            return Err(at_line(
                path,
                line_number,
                "the header has no format line (\"format ascii 1.0\", \
                 \"format binary_little_endian 1.0\" or \"format binary_big_endian 1.0\")"
                    .into(),
            ));
        };
        Ok(Header {
            format,
            elements,
            body_offset: offset,
            body_line: line_number + 1,
        })
    }
}

fn parse_format_line(words: &[&str], path: &Path, line: u32) -> Result<Format, MeshError> {
    let format = match words.first().copied() {
        Some("ascii") => Format::Ascii,
        Some("binary_little_endian") => Format::BinaryLittleEndian,
        Some("binary_big_endian") => Format::BinaryBigEndian,
        other => {
            return Err(at_line(
                path,
                line,
                format!(
                    "unknown PLY format \"{}\"; expected ascii, binary_little_endian or \
                     binary_big_endian",
                    other.unwrap_or("")
                ),
            ));
        }
    };
    match words.get(1..) {
        Some(["1.0"]) => Ok(format),
        _ => Err(at_line(
            path,
            line,
            format!(
                "unsupported PLY version \"{}\"; expected \"{} 1.0\"",
                words.get(1..).unwrap_or_default().join(" "),
                words[0]
            ),
        )),
    }
}

fn parse_property_line(words: &[&str], path: &Path, line: u32) -> Result<Property, MeshError> {
    let scalar = |name: &str| {
        Scalar::from_name(name).ok_or_else(|| {
            at_line(
                path,
                line,
                format!(
                    "unknown property type \"{name}\"; expected char, uchar, short, ushort, \
                     int, uint, float, double or int8, uint8, int16, uint16, int32, uint32, \
                     float32, float64"
                ),
            )
        })
    };
    match words {
        ["list", count, item, name] => {
            let count = scalar(count)?;
            if !count.is_integer() {
                return Err(at_line(
                    path,
                    line,
                    format!(
                        "list \"{name}\" has count type \"{}\"; a count must be an integer type",
                        count.name()
                    ),
                ));
            }
            Ok(Property {
                name: name.to_string(),
                ty: PropertyType::List {
                    count,
                    item: scalar(item)?,
                },
                line,
            })
        }
        [ty, name] if *ty != "list" => Ok(Property {
            name: name.to_string(),
            ty: PropertyType::Scalar(scalar(ty)?),
            line,
        }),
        _ => Err(at_line(
            path,
            line,
            format!(
                "expected \"property TYPE NAME\" or \"property list COUNT_TYPE ITEM_TYPE NAME\", \
                 found \"property {}\"",
                words.join(" ")
            ),
        )),
    }
}

// ---------------------------------------------------------------------------------------
// The data: one reader for ASCII lines, one for binary bytes of either order
// ---------------------------------------------------------------------------------------

/// Why a value could not be read.
enum ReadFault {
    /// The record (ASCII: the line; binary: the file) ended before the value.
    Missing,
    /// The value is there but is not a number of the property's type.
    Invalid(String),
}

/// A stream of element records, each a sequence of typed values.
trait Body {
    /// Moves to the next record; false when the data has ended.
    fn begin_record(&mut self) -> bool;
    /// The next value as a number.
    fn value(&mut self, ty: Scalar) -> Result<f64, ReadFault>;
    /// The next value, which must be a whole number (list counts and vertex indices).
    fn integer(&mut self, ty: Scalar) -> Result<i64, ReadFault>;
    /// Reads past one value.
    fn skip(&mut self, ty: Scalar) -> Result<(), ReadFault>;
    /// Ends the record; `Err(n)` when `n` values are left over on an ASCII line.
    fn end_record(&mut self) -> Result<(), usize>;
    /// Where the value last read (or the record just begun) is.
    fn place(&self) -> MeshPlace;
    /// Where the record just begun starts.
    fn record_place(&self) -> MeshPlace;
    /// What is left after the last record, for a warning (values or bytes, and the unit).
    fn leftover(&mut self) -> Option<String>;
    /// Binary data only: the whole file, the offset of the next byte and whether it is
    /// big-endian, for the fast paths that read fixed layouts straight from the bytes.
    fn binary(&self) -> Option<(&[u8], usize, bool)> {
        None
    }
    /// Binary data only: continues at `offset` (after a fast path has read up to there).
    fn seek(&mut self, _offset: usize) {}
    /// How many bytes of data are left. Every record takes at least one, so a header's
    /// count is reserved for only up to this many: a header may promise billions.
    fn bytes_left(&self) -> usize;
}

/// ASCII data: one record per non-blank line, values separated by white space.
struct AsciiBody<'a> {
    /// The data not yet split into lines.
    rest: &'a [u8],
    /// The 1-based line number of the first line in `rest`.
    next_line: u32,
    /// The values of the current line, and how many of them have been read.
    tokens: Vec<&'a [u8]>,
    next_token: usize,
    /// The 1-based line number of the current line.
    line: u32,
}

impl<'a> AsciiBody<'a> {
    fn new(body: &'a [u8], first_line: u32) -> Self {
        Self {
            rest: body,
            next_line: first_line,
            tokens: Vec::new(),
            next_token: 0,
            line: first_line,
        }
    }

    fn token(&mut self) -> Result<&'a str, ReadFault> {
        let token = *self.tokens.get(self.next_token).ok_or(ReadFault::Missing)?;
        self.next_token += 1;
        std::str::from_utf8(token)
            .map_err(|_| ReadFault::Invalid("the value is not text".to_string()))
    }
}

impl Body for AsciiBody<'_> {
    fn bytes_left(&self) -> usize {
        self.rest.len()
    }

    fn begin_record(&mut self) -> bool {
        // Blank lines are passed over; a record is the next line with any value on it.
        while !self.rest.is_empty() {
            let length = self
                .rest
                .iter()
                .position(|&b| b == b'\n')
                .unwrap_or(self.rest.len());
            let line = &self.rest[..length];
            self.rest = self.rest.get(length + 1..).unwrap_or_default();
            self.line = self.next_line;
            self.next_line += 1;
            self.tokens.clear();
            self.tokens.extend(
                line.split(|b| b.is_ascii_whitespace())
                    .filter(|t| !t.is_empty()),
            );
            if !self.tokens.is_empty() {
                self.next_token = 0;
                return true;
            }
        }
        false
    }

    fn value(&mut self, ty: Scalar) -> Result<f64, ReadFault> {
        if ty.is_integer() {
            return self.integer(ty).map(|i| i as f64);
        }
        let token = self.token()?;
        token.parse::<f64>().map_err(|_| {
            ReadFault::Invalid(format!("\"{token}\" is not a number of type {}", ty.name()))
        })
    }

    fn integer(&mut self, ty: Scalar) -> Result<i64, ReadFault> {
        let token = self.token()?;
        let (low, high) = ty.integer_range();
        match token.parse::<i64>() {
            Ok(value) if (low..=high).contains(&value) => Ok(value),
            _ if !ty.is_integer() => match token.parse::<f64>() {
                // A float-typed index list: accept whole numbers only.
                Ok(value) if value.fract() == 0.0 && value.abs() < 9.0e15 => Ok(value as i64),
                _ => Err(ReadFault::Invalid(format!(
                    "\"{token}\" is not a whole number"
                ))),
            },
            _ => Err(ReadFault::Invalid(format!(
                "\"{token}\" is not a value of type {} ({low}..={high})",
                ty.name()
            ))),
        }
    }

    fn skip(&mut self, _ty: Scalar) -> Result<(), ReadFault> {
        self.token().map(|_| ())
    }

    fn end_record(&mut self) -> Result<(), usize> {
        match self.tokens.len() - self.next_token {
            0 => Ok(()),
            extra => Err(extra),
        }
    }

    fn place(&self) -> MeshPlace {
        MeshPlace::Line {
            line: self.line,
            column: 0,
        }
    }

    fn record_place(&self) -> MeshPlace {
        self.place()
    }

    fn leftover(&mut self) -> Option<String> {
        let mut lines = 0;
        while self.begin_record() {
            lines += 1;
        }
        (lines > 0).then(|| format!("{lines} line(s) after the last element"))
    }
}

/// Binary data; `BIG` chooses the byte order (false: little-endian).
struct BinaryBody<'a, const BIG: bool> {
    bytes: &'a [u8],
    /// The next byte to read.
    offset: usize,
    /// Where the value last read starts.
    value_offset: usize,
    /// Where the current record starts.
    record_offset: usize,
}

impl<'a, const BIG: bool> BinaryBody<'a, BIG> {
    fn new(bytes: &'a [u8], body_offset: usize) -> Self {
        Self {
            bytes,
            offset: body_offset,
            value_offset: body_offset,
            record_offset: body_offset,
        }
    }

    /// The next `N` bytes, in the file's order.
    #[inline]
    fn take<const N: usize>(&mut self) -> Result<[u8; N], ReadFault> {
        let end = self.offset + N;
        let chunk = self.bytes.get(self.offset..end).ok_or(ReadFault::Missing)?;
        self.value_offset = self.offset;
        self.offset = end;
        Ok(chunk.try_into().expect("the slice has N bytes"))
    }
}

/// Decodes one number of type `$t` from `N` bytes in the body's byte order.
macro_rules! decode {
    ($self:ident, $t:ty) => {{
        let raw = $self.take::<{ std::mem::size_of::<$t>() }>()?;
        if BIG {
            <$t>::from_be_bytes(raw)
        } else {
            <$t>::from_le_bytes(raw)
        }
    }};
}

impl<const BIG: bool> Body for BinaryBody<'_, BIG> {
    fn bytes_left(&self) -> usize {
        self.bytes.len().saturating_sub(self.offset)
    }

    fn begin_record(&mut self) -> bool {
        self.record_offset = self.offset;
        self.value_offset = self.offset;
        self.offset < self.bytes.len()
    }

    #[inline]
    fn value(&mut self, ty: Scalar) -> Result<f64, ReadFault> {
        Ok(match ty {
            Scalar::I8 => f64::from(decode!(self, i8)),
            Scalar::U8 => f64::from(decode!(self, u8)),
            Scalar::I16 => f64::from(decode!(self, i16)),
            Scalar::U16 => f64::from(decode!(self, u16)),
            Scalar::I32 => f64::from(decode!(self, i32)),
            Scalar::U32 => f64::from(decode!(self, u32)),
            Scalar::F32 => f64::from(decode!(self, f32)),
            Scalar::F64 => decode!(self, f64),
        })
    }

    #[inline]
    fn integer(&mut self, ty: Scalar) -> Result<i64, ReadFault> {
        Ok(match ty {
            Scalar::I8 => i64::from(decode!(self, i8)),
            Scalar::U8 => i64::from(decode!(self, u8)),
            Scalar::I16 => i64::from(decode!(self, i16)),
            Scalar::U16 => i64::from(decode!(self, u16)),
            Scalar::I32 => i64::from(decode!(self, i32)),
            Scalar::U32 => i64::from(decode!(self, u32)),
            Scalar::F32 | Scalar::F64 => {
                let value = self.value(ty)?;
                if value.fract() == 0.0 && value.abs() < 9.0e15 {
                    value as i64
                } else {
                    return Err(ReadFault::Invalid(format!("{value} is not a whole number")));
                }
            }
        })
    }

    #[inline]
    fn skip(&mut self, ty: Scalar) -> Result<(), ReadFault> {
        let end = self.offset + ty.size();
        if end > self.bytes.len() {
            return Err(ReadFault::Missing);
        }
        self.value_offset = self.offset;
        self.offset = end;
        Ok(())
    }

    fn end_record(&mut self) -> Result<(), usize> {
        Ok(())
    }

    fn place(&self) -> MeshPlace {
        MeshPlace::Byte(self.value_offset as u64)
    }

    fn record_place(&self) -> MeshPlace {
        MeshPlace::Byte(self.record_offset as u64)
    }

    fn leftover(&mut self) -> Option<String> {
        let extra = self.bytes.len() - self.offset.min(self.bytes.len());
        (extra > 0).then(|| format!("{extra} byte(s) after the last element"))
    }

    fn binary(&self) -> Option<(&[u8], usize, bool)> {
        Some((self.bytes, self.offset, BIG))
    }

    fn seek(&mut self, offset: usize) {
        self.offset = offset;
        self.value_offset = offset;
        self.record_offset = offset;
    }
}

/// The value of type `ty` at `at`, or `None` when the file ends first.
#[inline(always)]
fn decode_at(bytes: &[u8], at: usize, ty: Scalar, big: bool) -> Option<f64> {
    macro_rules! get {
        ($t:ty) => {{
            let raw = bytes
                .get(at..at + std::mem::size_of::<$t>())?
                .try_into()
                .ok()?;
            if big {
                <$t>::from_be_bytes(raw)
            } else {
                <$t>::from_le_bytes(raw)
            }
        }};
    }
    Some(match ty {
        Scalar::I8 => f64::from(get!(i8)),
        Scalar::U8 => f64::from(get!(u8)),
        Scalar::I16 => f64::from(get!(i16)),
        Scalar::U16 => f64::from(get!(u16)),
        Scalar::I32 => f64::from(get!(i32)),
        Scalar::U32 => f64::from(get!(u32)),
        Scalar::F32 => f64::from(get!(f32)),
        Scalar::F64 => get!(f64),
    })
}

// ---------------------------------------------------------------------------------------
// From records to the mesh
// ---------------------------------------------------------------------------------------

/// What a vertex property means to us.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    X,
    Y,
    Z,
    Nx,
    Ny,
    Nz,
    U,
    V,
    Red,
    Green,
    Blue,
    /// Read and thrown away.
    Ignored,
}

/// The number of roles that carry a value (all but `Ignored`).
const ROLES: usize = 11;

/// The vertex property names that mean position, normal, texture coordinate and colour.
/// Groups are tried in order; the first whose names are all there wins.
const POSITION_NAMES: [[&str; 3]; 1] = [["x", "y", "z"]];
const NORMAL_NAMES: [[&str; 3]; 1] = [["nx", "ny", "nz"]];
const TEXCOORD_NAMES: [[&str; 2]; 4] = [
    ["u", "v"],
    ["s", "t"],
    ["texture_u", "texture_v"],
    ["texture_s", "texture_t"],
];
const COLOR_NAMES: [[&str; 3]; 3] = [
    ["red", "green", "blue"],
    ["r", "g", "b"],
    ["diffuse_red", "diffuse_green", "diffuse_blue"],
];

/// How each vertex property is used, and which attribute groups the vertices have.
struct VertexLayout {
    roles: Vec<Role>,
    has_normals: bool,
    has_texcoords: bool,
    /// The colour channels' types (for scaling integer sRGB values), when there are colours.
    color_types: Option<[Scalar; 3]>,
}

impl VertexLayout {
    fn new(element: &Element, path: &Path) -> Result<Self, MeshError> {
        let mut roles = vec![Role::Ignored; element.properties.len()];
        // Finds the first group whose names are all scalar properties, and assigns roles.
        let mut assign = |groups: &[&[&str]], group_roles: &[Role]| -> Option<Vec<usize>> {
            for names in groups {
                let found: Option<Vec<usize>> = names
                    .iter()
                    .map(|name| {
                        element.properties.iter().position(|p| {
                            p.name == *name && matches!(p.ty, PropertyType::Scalar(_))
                        })
                    })
                    .collect();
                if let Some(indices) = found {
                    for (&index, &role) in indices.iter().zip(group_roles) {
                        roles[index] = role;
                    }
                    return Some(indices);
                }
            }
            None
        };
        let as_slices = |groups: &'static [[&'static str; 3]]| -> Vec<&'static [&'static str]> {
            groups.iter().map(|g| &g[..]).collect()
        };

        if assign(&as_slices(&POSITION_NAMES), &[Role::X, Role::Y, Role::Z]).is_none() {
            return Err(at_line(
                path,
                element.line,
                "element \"vertex\" needs scalar properties x, y and z".into(),
            ));
        }
        let has_normals =
            assign(&as_slices(&NORMAL_NAMES), &[Role::Nx, Role::Ny, Role::Nz]).is_some();
        let texcoord_groups: Vec<&[&str]> = TEXCOORD_NAMES.iter().map(|g| &g[..]).collect();
        let has_texcoords = assign(&texcoord_groups, &[Role::U, Role::V]).is_some();
        let color_types = match assign(
            &as_slices(&COLOR_NAMES),
            &[Role::Red, Role::Green, Role::Blue],
        ) {
            Some(indices) => Some(color_channel_types(&indices, element, path)?),
            None => None,
        };
        Ok(Self {
            roles,
            has_normals,
            has_texcoords,
            color_types,
        })
    }
}

/// The colour channels' types, checked to be ones we know how to read as a colour.
fn color_channel_types(
    indices: &[usize],
    element: &Element,
    path: &Path,
) -> Result<[Scalar; 3], MeshError> {
    let mut types = [Scalar::U8; 3];
    for (channel, &index) in types.iter_mut().zip(indices) {
        let property = &element.properties[index];
        let PropertyType::Scalar(ty) = property.ty else {
            unreachable!("only scalar properties get roles");
        };
        if matches!(ty, Scalar::I8 | Scalar::I16 | Scalar::I32) {
            return Err(at_line(
                path,
                property.line,
                format!(
                    "colour property \"{}\" has the signed type {}; use uchar (sRGB 0..255), \
                     ushort, uint, or float/double (linear 0..1)",
                    property.name,
                    ty.name()
                ),
            ));
        }
        *channel = ty;
    }
    Ok(types)
}

/// A colour channel as linear intensity: integer channels are sRGB values scaled by their
/// type's maximum, floating-point channels are linear already.
fn linear_channel(value: f64, ty: Scalar) -> f64 {
    match ty {
        Scalar::U8 => linear_from_srgb(value / f64::from(u8::MAX)),
        Scalar::U16 => linear_from_srgb(value / f64::from(u16::MAX)),
        Scalar::U32 => linear_from_srgb(value / f64::from(u32::MAX)),
        _ => value,
    }
}

/// A `Malformed` error at `place`.
fn malformed(path: &Path, place: MeshPlace, message: String) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        place,
        message,
    }
}

/// Turns a fault while reading record `index` of `element` into an error.
fn fault_error<B: Body>(
    fault: ReadFault,
    body: &B,
    element: &Element,
    index: usize,
    path: &Path,
) -> MeshError {
    match fault {
        ReadFault::Missing => {
            let ended = match body.record_place() {
                MeshPlace::Byte(_) => "the file ends",
                _ => "the line ends",
            };
            malformed(
                path,
                body.record_place(),
                format!(
                    "{ended} inside {} {index} (counting from 0) of {}",
                    element.name, element.count
                ),
            )
        }
        ReadFault::Invalid(message) => malformed(
            path,
            body.place(),
            format!("{} {index}: {message}", element.name),
        ),
    }
}

/// The error for ASCII data that ends before all declared records are read.
fn missing_record<B: Body>(body: &B, element: &Element, index: usize, path: &Path) -> MeshError {
    malformed(
        path,
        body.record_place(),
        format!(
            "the file ends before {} {index} (counting from 0); the header declares {} of them",
            element.name, element.count
        ),
    )
}

/// Reads every element record of the file, keeping vertices and faces.
fn read_elements<B: Body>(
    header: &Header,
    body: &mut B,
    path: &Path,
) -> Result<MeshData, MeshError> {
    let vertex_count = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .map_or(0, |e| e.count);
    let mut mesh = MeshData::default();
    let mut short_faces = 0usize;

    for element in &header.elements {
        match element.name.as_str() {
            "vertex" => read_vertices(element, body, path, &mut mesh)?,
            "face" => {
                let Some(list_index) = element.properties.iter().position(|p| {
                    matches!(p.name.as_str(), "vertex_indices" | "vertex_index")
                        && matches!(p.ty, PropertyType::List { .. })
                }) else {
                    return Err(at_line(
                        path,
                        element.line,
                        "element \"face\" needs a list property vertex_indices \
                         (or vertex_index)"
                            .into(),
                    ));
                };
                short_faces +=
                    read_faces(element, list_index, vertex_count, body, path, &mut mesh)?;
            }
            _ => skip_element(element, body, path)?,
        }
    }

    if let Some(leftover) = body.leftover() {
        mesh.warnings.push(format!("ignored {leftover}"));
    }
    if short_faces > 0 {
        mesh.warnings.push(format!(
            "skipped {short_faces} face(s) with fewer than 3 vertices"
        ));
    }
    if mesh.position_indices.is_empty() {
        return Err(MeshError::Empty {
            path: path.to_path_buf(),
        });
    }
    // Every attribute follows the vertices, so it is indexed exactly as the positions are.
    if !mesh.normals.is_empty() {
        mesh.normal_indices = mesh.position_indices.clone();
    }
    if !mesh.texcoords.is_empty() {
        mesh.texcoord_indices = mesh.position_indices.clone();
    }
    if !mesh.colors.is_empty() {
        mesh.color_indices = mesh.position_indices.clone();
    }
    Ok(mesh)
}

fn read_vertices<B: Body>(
    element: &Element,
    body: &mut B,
    path: &Path,
    mesh: &mut MeshData,
) -> Result<(), MeshError> {
    let layout = VertexLayout::new(element, path)?;
    let count = element.count.min(body.bytes_left());
    mesh.positions.reserve_exact(count);
    if layout.has_normals {
        mesh.normals.reserve_exact(count);
    }
    if layout.has_texcoords {
        mesh.texcoords.reserve_exact(count);
    }
    if layout.color_types.is_some() {
        mesh.colors.reserve_exact(count);
    }

    // Binary vertices of scalar properties only have a fixed size: read them straight from
    // the bytes. The fast path stops at the first record it cannot take (the file ends, a
    // value is not finite), and the general reader below goes on from there and says why.
    let mut first = 0;
    if let Some((bytes, offset, big)) = body.binary() {
        let (done, next_offset) = read_fixed_vertices(element, &layout, bytes, offset, big, mesh);
        first = done;
        body.seek(next_offset);
    }

    let mut values = [0.0f32; ROLES];
    for index in first..element.count {
        if !body.begin_record() {
            return Err(missing_record(body, element, index, path));
        }
        for (property, &role) in element.properties.iter().zip(&layout.roles) {
            let fault = |f, body: &B| fault_error(f, body, element, index, path);
            match (property.ty, role) {
                (PropertyType::Scalar(ty), Role::Ignored) => {
                    body.skip(ty).map_err(|f| fault(f, body))?;
                }
                (PropertyType::Scalar(ty), role) => {
                    let mut value = body.value(ty).map_err(|f| fault(f, body))?;
                    if let Some(types) = layout.color_types {
                        match role {
                            Role::Red => value = linear_channel(value, types[0]),
                            Role::Green => value = linear_channel(value, types[1]),
                            Role::Blue => value = linear_channel(value, types[2]),
                            _ => {}
                        }
                    }
                    // The mesh stores f32: a double beyond f32's range is as unusable as NaN.
                    let value = value as f32;
                    if !value.is_finite() {
                        return Err(malformed(
                            path,
                            body.place(),
                            format!(
                                "vertex {index}: {} is {value}; every vertex value must be a \
                                 finite number",
                                property.name
                            ),
                        ));
                    }
                    values[role as usize] = value;
                }
                (PropertyType::List { count, item }, _) => {
                    skip_list(body, count, item).map_err(|f| fault(f, body))?;
                }
            }
        }
        if let Err(extra) = body.end_record() {
            return Err(malformed(
                path,
                body.record_place(),
                format!(
                    "vertex {index} has {extra} value(s) more than the header's vertex \
                     properties declare"
                ),
            ));
        }
        push_vertex(mesh, &layout, &values);
    }
    Ok(())
}

/// Adds one vertex's values (indexed by [`Role`]) to the mesh.
#[inline(always)]
fn push_vertex(mesh: &mut MeshData, layout: &VertexLayout, v: &[f32; ROLES]) {
    mesh.positions.push([
        v[Role::X as usize],
        v[Role::Y as usize],
        v[Role::Z as usize],
    ]);
    if layout.has_normals {
        mesh.normals.push([
            v[Role::Nx as usize],
            v[Role::Ny as usize],
            v[Role::Nz as usize],
        ]);
    }
    if layout.has_texcoords {
        mesh.texcoords
            .push([v[Role::U as usize], v[Role::V as usize]]);
    }
    if layout.color_types.is_some() {
        mesh.colors.push([
            v[Role::Red as usize],
            v[Role::Green as usize],
            v[Role::Blue as usize],
        ]);
    }
}

/// The binary fast path for vertices: when every vertex property is a scalar, each record
/// has the same size and each used value a fixed offset in it. Returns how many vertices
/// it read and the offset after them; it stops early (for the general reader to report)
/// at a record that is cut off or holds a non-finite value.
fn read_fixed_vertices(
    element: &Element,
    layout: &VertexLayout,
    bytes: &[u8],
    offset: usize,
    big: bool,
    mesh: &mut MeshData,
) -> (usize, usize) {
    let mut record_size = 0;
    let mut fields = Vec::new(); // (offset in the record, type, role)
    for (property, &role) in element.properties.iter().zip(&layout.roles) {
        let PropertyType::Scalar(ty) = property.ty else {
            return (0, offset); // a list makes the records' sizes vary
        };
        if role != Role::Ignored {
            fields.push((record_size, ty, role));
        }
        record_size += ty.size();
    }
    let color_types = layout.color_types;

    let mut values = [0.0f32; ROLES];
    let mut at = offset;
    for index in 0..element.count {
        if at + record_size > bytes.len() {
            return (index, at);
        }
        for &(field_offset, ty, role) in &fields {
            let Some(mut value) = decode_at(bytes, at + field_offset, ty, big) else {
                return (index, at);
            };
            if let Some(types) = color_types {
                match role {
                    Role::Red => value = linear_channel(value, types[0]),
                    Role::Green => value = linear_channel(value, types[1]),
                    Role::Blue => value = linear_channel(value, types[2]),
                    _ => {}
                }
            }
            let value = value as f32;
            if !value.is_finite() {
                return (index, at);
            }
            values[role as usize] = value;
        }
        push_vertex(mesh, layout, &values);
        at += record_size;
    }
    (element.count, at)
}

/// Reads the faces and fans them into triangles; returns how many faces had fewer than
/// three vertices (they are skipped).
fn read_faces<B: Body>(
    element: &Element,
    list_index: usize,
    vertex_count: usize,
    body: &mut B,
    path: &Path,
    mesh: &mut MeshData,
) -> Result<usize, MeshError> {
    // Most meshes are all triangles: one triangle per face is the right first guess.
    mesh.position_indices
        .reserve(element.count.min(body.bytes_left()));
    let mut short_faces = 0;
    let mut corners: Vec<u32> = Vec::with_capacity(8);

    // Binary faces with nothing but the index list: read them straight from the bytes, up
    // to the first face the fast path cannot take (cut off, an index out of range, fewer
    // than three corners). The general reader then takes that one face (skips it, or says
    // what is wrong), and the fast path goes on after it.
    let fast_layout = match (body.binary().is_some(), &element.properties[..]) {
        (
            true,
            [
                Property {
                    ty: PropertyType::List { count, item },
                    ..
                },
            ],
        ) => Some((*count, *item)),
        _ => None,
    };
    let mut index = 0;
    while index < element.count {
        if let (Some((count, item)), Some((bytes, offset, big))) = (fast_layout, body.binary()) {
            let (done, next_offset) = read_listed_faces(
                element.count - index,
                count,
                item,
                vertex_count,
                bytes,
                offset,
                big,
                mesh,
            );
            index += done;
            body.seek(next_offset);
            if index == element.count {
                break;
            }
        }
        if !body.begin_record() {
            return Err(missing_record(body, element, index, path));
        }
        for (property_index, property) in element.properties.iter().enumerate() {
            let fault = |f, body: &B| fault_error(f, body, element, index, path);
            match property.ty {
                PropertyType::List { count, item } if property_index == list_index => {
                    let n = body.integer(count).map_err(|f| fault(f, body))?;
                    if n < 0 {
                        return Err(malformed(
                            path,
                            body.place(),
                            format!("face {index} has a negative vertex count {n}"),
                        ));
                    }
                    corners.clear();
                    for _ in 0..n {
                        let vertex = body.integer(item).map_err(|f| fault(f, body))?;
                        if vertex < 0 || vertex as u64 >= vertex_count as u64 {
                            return Err(malformed(
                                path,
                                body.place(),
                                format!(
                                    "face {index} refers to vertex {vertex}, which is out of \
                                     range; the file has {vertex_count} vertices (0..{vertex_count})"
                                ),
                            ));
                        }
                        corners.push(vertex as u32);
                    }
                }
                PropertyType::List { count, item } => {
                    skip_list(body, count, item).map_err(|f| fault(f, body))?;
                }
                PropertyType::Scalar(ty) => body.skip(ty).map_err(|f| fault(f, body))?,
            }
        }
        if let Err(extra) = body.end_record() {
            return Err(malformed(
                path,
                body.record_place(),
                format!(
                    "face {index} has {extra} value(s) more than its vertex count and the \
                     header's face properties declare"
                ),
            ));
        }
        if corners.len() < 3 {
            short_faces += 1;
        } else {
            // The fan (v0, vk, vk+1) of SPEC §3.
            for k in 1..corners.len() - 1 {
                mesh.position_indices
                    .push([corners[0], corners[k], corners[k + 1]]);
            }
        }
        index += 1;
    }
    Ok(short_faces)
}

/// The binary fast path for faces that hold only their index list. Returns how many faces
/// it read and the offset after them; it stops early at a face that is cut off, has fewer
/// than three or more than 255 corners, or an index out of range. Float index types (legal,
/// but never seen) are left to the general reader.
#[allow(clippy::too_many_arguments)] // the element's shape, unpacked once for the hot loop
fn read_listed_faces(
    face_count: usize,
    count_type: Scalar,
    index_type: Scalar,
    vertex_count: usize,
    bytes: &[u8],
    offset: usize,
    big: bool,
    mesh: &mut MeshData,
) -> (usize, usize) {
    // One copy of the loop per index type, so that decoding an index is a plain load.
    let faces = FaceLayout {
        face_count,
        count_type,
        vertex_count,
        big,
    };
    match index_type {
        Scalar::I8 => faces.read::<i8>(bytes, offset, mesh),
        Scalar::U8 => faces.read::<u8>(bytes, offset, mesh),
        Scalar::I16 => faces.read::<i16>(bytes, offset, mesh),
        Scalar::U16 => faces.read::<u16>(bytes, offset, mesh),
        Scalar::I32 => faces.read::<i32>(bytes, offset, mesh),
        Scalar::U32 => faces.read::<u32>(bytes, offset, mesh),
        Scalar::F32 | Scalar::F64 => (0, offset),
    }
}

/// An integer type that vertex indices can have in a binary file.
trait IndexType: Copy {
    const SIZE: usize;
    /// The index in `raw` (exactly `SIZE` bytes), widened to `i64`.
    fn decode(raw: &[u8], big: bool) -> i64;
}

macro_rules! index_type {
    ($($t:ty),*) => {$(
        impl IndexType for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline(always)]
            fn decode(raw: &[u8], big: bool) -> i64 {
                let raw = raw.try_into().expect("SIZE bytes");
                i64::from(if big { <$t>::from_be_bytes(raw) } else { <$t>::from_le_bytes(raw) })
            }
        }
    )*};
}
index_type!(i8, u8, i16, u16, i32, u32);

/// What the face fast path needs to know about the face element.
struct FaceLayout {
    face_count: usize,
    count_type: Scalar,
    vertex_count: usize,
    big: bool,
}

impl FaceLayout {
    fn read<T: IndexType>(
        &self,
        bytes: &[u8],
        offset: usize,
        mesh: &mut MeshData,
    ) -> (usize, usize) {
        let vertex_count = self.vertex_count as i64;
        let in_range = |vertex: i64| (0..vertex_count).contains(&vertex);
        // A local vector, so that the hot loop keeps its length in a register.
        let mut triangles = std::mem::take(&mut mesh.position_indices);
        let mut corners = [0u32; 255];
        let mut at = offset;
        let mut face = 0;
        while face < self.face_count {
            let Some(n) = decode_at(bytes, at, self.count_type, self.big) else {
                break;
            };
            if !(3.0..=255.0).contains(&n) {
                break;
            }
            let n = n as usize;
            let first_index = at + self.count_type.size();
            let end = first_index + n * T::SIZE;
            let Some(indices) = bytes.get(first_index..end) else {
                break;
            };
            if n == 3 {
                // Most faces are triangles: no fan, no copy.
                let v0 = T::decode(&indices[..T::SIZE], self.big);
                let v1 = T::decode(&indices[T::SIZE..2 * T::SIZE], self.big);
                let v2 = T::decode(&indices[2 * T::SIZE..], self.big);
                if !(in_range(v0) && in_range(v1) && in_range(v2)) {
                    break;
                }
                triangles.push([v0 as u32, v1 as u32, v2 as u32]);
            } else {
                let mut all_in_range = true;
                for (corner, raw) in corners[..n].iter_mut().zip(indices.chunks_exact(T::SIZE)) {
                    let vertex = T::decode(raw, self.big);
                    all_in_range &= in_range(vertex);
                    *corner = vertex as u32;
                }
                if !all_in_range {
                    break;
                }
                // The fan (v0, vk, vk+1) of SPEC §3.
                for k in 1..n - 1 {
                    triangles.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            at = end;
            face += 1;
        }
        mesh.position_indices = triangles;
        (face, at)
    }
}

/// Reads past a list property: its count, then that many items.
fn skip_list<B: Body>(body: &mut B, count: Scalar, item: Scalar) -> Result<(), ReadFault> {
    let n = body.integer(count)?;
    if n < 0 {
        return Err(ReadFault::Invalid(format!(
            "a list has the negative count {n}"
        )));
    }
    for _ in 0..n {
        body.skip(item)?;
    }
    Ok(())
}

/// Reads past every record of an element we do not use.
fn skip_element<B: Body>(element: &Element, body: &mut B, path: &Path) -> Result<(), MeshError> {
    for index in 0..element.count {
        if !body.begin_record() {
            return Err(missing_record(body, element, index, path));
        }
        for property in &element.properties {
            let result = match property.ty {
                PropertyType::Scalar(ty) => body.skip(ty),
                PropertyType::List { count, item } => skip_list(body, count, item),
            };
            result.map_err(|f| fault_error(f, body, element, index, path))?;
        }
        if let Err(extra) = body.end_record() {
            return Err(malformed(
                path,
                body.record_place(),
                format!(
                    "{} {index} has {extra} value(s) more than the header declares",
                    element.name
                ),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Counting before reading, for the memory budget
// ---------------------------------------------------------------------------------------

/// What a PLY file holds, counted without building anything: for the scene's memory budget
/// ([`crate::io::budget`]), before the file is parsed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct PlyCounts {
    /// The `element vertex` count.
    pub vertices: u64,
    /// The triangles the faces split into: `Σ (k − 2)` over faces of `k ≥ 3` corners.
    pub triangles: u64,
    /// How many of normals, texture coordinates and colours the vertices carry (0..=3).
    pub attributes: u64,
}

/// Counts the vertices and triangles of a PLY file from its header and a walk over the
/// face records that reads only their list counts: one pass, no allocation per record.
/// Where the data is cut short or malformed the walk stops there (the parser reports it).
/// The triangles are at least the header's face count: a header may promise more faces
/// than the data holds, and the parser reserves room for the promise.
///
/// # Errors
/// The header's errors, exactly as [`parse_ply`] reports them.
pub(crate) fn count(bytes: &[u8], path: &Path) -> Result<PlyCounts, MeshError> {
    let header = Header::parse(bytes, path)?;
    let mut counts = walk_records(&header, bytes);
    let promised = header
        .elements
        .iter()
        .find(|e| e.name == "face")
        .map_or(0, |e| e.count as u64);
    counts.triangles = counts.triangles.max(promised);
    Ok(counts)
}

/// The counts of [`count`] from the records present in the data.
fn walk_records(header: &Header, bytes: &[u8]) -> PlyCounts {
    let mut counts = PlyCounts::default();
    if let Some(vertex) = header.elements.iter().find(|e| e.name == "vertex") {
        counts.vertices = vertex.count as u64;
        let has = |names: &[&str]| {
            names
                .iter()
                .any(|n| vertex.properties.iter().any(|p| p.name == *n))
        };
        counts.attributes = u64::from(has(&["nx"]))
            + u64::from(has(&["u", "s", "texture_u", "texture_s"]))
            + u64::from(has(&["red", "r", "diffuse_red"]));
    }
    let is_vertex_list = |element: &Element, property: &Property| {
        element.name == "face"
            && matches!(property.name.as_str(), "vertex_indices" | "vertex_index")
    };
    let corners_to_triangles = |k: f64| if k >= 3.0 { k as u64 - 2 } else { 0 };
    match header.format {
        Format::Ascii => {
            let body = &bytes[header.body_offset..];
            let mut lines = body
                .split(|&b| b == b'\n')
                .filter(|line| line.iter().any(|b| !b.is_ascii_whitespace()));
            for element in &header.elements {
                let wanted = element.name == "face";
                for _ in 0..element.count {
                    let Some(line) = lines.next() else {
                        return counts;
                    };
                    if !wanted {
                        continue;
                    }
                    let mut words = line
                        .split(|b| b.is_ascii_whitespace())
                        .filter(|w| !w.is_empty());
                    for property in &element.properties {
                        match property.ty {
                            PropertyType::Scalar(_) => {
                                words.next();
                            }
                            PropertyType::List { .. } => {
                                let k = words
                                    .next()
                                    .and_then(|w| std::str::from_utf8(w).ok())
                                    .and_then(|w| w.parse::<u64>().ok())
                                    .unwrap_or(0);
                                if is_vertex_list(element, property) {
                                    counts.triangles += corners_to_triangles(k as f64);
                                }
                                // At most the line's words: a hostile count skips no further.
                                for _ in 0..k {
                                    if words.next().is_none() {
                                        break;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        Format::BinaryLittleEndian | Format::BinaryBigEndian => {
            let big = header.format == Format::BinaryBigEndian;
            let mut at = header.body_offset;
            for element in &header.elements {
                let fixed: Option<usize> = element
                    .properties
                    .iter()
                    .map(|p| match p.ty {
                        PropertyType::Scalar(ty) => Some(ty.size()),
                        PropertyType::List { .. } => None,
                    })
                    .sum();
                if let Some(size) = fixed {
                    at = at.saturating_add(size.saturating_mul(element.count));
                    continue;
                }
                for _ in 0..element.count {
                    for property in &element.properties {
                        match property.ty {
                            PropertyType::Scalar(ty) => at += ty.size(),
                            PropertyType::List { count, item } => {
                                let Some(k) = decode_at(bytes, at, count, big) else {
                                    return counts;
                                };
                                let items = if k > 0.0 { k as usize } else { 0 };
                                at = at
                                    .saturating_add(count.size())
                                    .saturating_add(items.saturating_mul(item.size()));
                                // A list that runs past the end of the file is not there:
                                // its count (perhaps garbage) adds nothing.
                                if at > bytes.len() {
                                    return counts;
                                }
                                if is_vertex_list(element, property) {
                                    counts.triangles += corners_to_triangles(k);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::NO_INDEX;

    fn parse(text: &str) -> Result<MeshData, MeshError> {
        parse_ply(text.as_bytes(), Path::new("t.ply"))
    }

    /// The `(place, message)` of a `Malformed` error; panics on any other result.
    fn malformed_at(result: Result<MeshData, MeshError>) -> (MeshPlace, String) {
        match result {
            Err(MeshError::Malformed { place, message, .. }) => (place, message),
            other => panic!("expected a Malformed error, got {other:?}"),
        }
    }

    fn line(line: u32) -> MeshPlace {
        MeshPlace::Line { line, column: 0 }
    }

    /// The `(place, message)` of the `Malformed` error that [`TRIANGLE`] gives with `from`
    /// replaced by `to`.
    fn malformed_triangle(from: &str, to: &str) -> (MeshPlace, String) {
        malformed_at(parse(&TRIANGLE.replace(from, to)))
    }

    const TRIANGLE: &str = "\
ply
format ascii 1.0
comment one triangle in the z = 0 plane
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 2
";

    #[test]
    fn an_ascii_triangle_gives_its_positions_and_one_triangle() {
        let mesh = parse(TRIANGLE).unwrap();
        assert_eq!(
            mesh.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert!(mesh.normals.is_empty() && mesh.normal_indices.is_empty());
        assert!(mesh.texcoords.is_empty() && mesh.texcoord_indices.is_empty());
        assert!(mesh.colors.is_empty() && mesh.color_indices.is_empty());
        assert!(mesh.materials.is_empty() && mesh.material_indices.is_empty());
        assert!(mesh.warnings.is_empty());
    }

    #[test]
    fn windows_line_endings_are_accepted() {
        let mesh = parse(&TRIANGLE.replace('\n', "\r\n")).unwrap();
        assert_eq!(mesh.positions.len(), 3);
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn quads_and_pentagons_are_split_into_fans_from_their_first_vertex() {
        let mesh = parse(
            "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
             property float z\nelement face 2\nproperty list uchar uint vertex_index\nend_header\n\
             0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0.5 0\n4 0 1 2 3\n5 4 3 2 1 0\n",
        )
        .unwrap();
        // The quad 0 1 2 3 → (0,1,2) (0,2,3); the pentagon 4 3 2 1 0 → (4,3,2) (4,2,1) (4,1,0).
        assert_eq!(
            mesh.position_indices,
            vec![[0, 1, 2], [0, 2, 3], [4, 3, 2], [4, 2, 1], [4, 1, 0]]
        );
    }

    #[test]
    fn faces_with_fewer_than_three_vertices_are_skipped_with_a_warning() {
        let text = TRIANGLE.replace("element face 1", "element face 2") + "2 0 1\n";
        let mesh = parse(&text).unwrap();
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert_eq!(
            mesh.warnings,
            vec!["skipped 1 face(s) with fewer than 3 vertices"]
        );
    }

    #[test]
    fn normals_and_texture_coordinates_follow_the_vertices() {
        let mesh = parse(
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
             property float u\nproperty float v\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n\
             0 0 0 0 0 1 0 0\n1 0 0 0 0 2 1 0\n0 1 0 0 0.5 0.5 0 1\n3 0 1 2\n",
        )
        .unwrap();
        // Normals are kept as the file gives them, not normalised.
        assert_eq!(
            mesh.normals,
            vec![[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.5, 0.5]]
        );
        assert_eq!(mesh.texcoords, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(mesh.normal_indices, vec![[0, 1, 2]]);
        assert_eq!(mesh.texcoord_indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn every_texture_coordinate_naming_is_understood() {
        for (u, v) in [
            ("u", "v"),
            ("s", "t"),
            ("texture_u", "texture_v"),
            ("texture_s", "texture_t"),
        ] {
            let text = format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nproperty float {u}\nproperty float {v}\nelement face 1\n\
                 property list uchar int vertex_indices\nend_header\n\
                 0 0 0 0.25 0.75\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n"
            );
            let mesh = parse(&text).unwrap();
            assert_eq!(mesh.texcoords[0], [0.25, 0.75], "names {u} {v}");
            assert_eq!(mesh.texcoord_indices, vec![[0, 1, 2]]);
        }
    }

    #[test]
    fn a_half_given_normal_is_ignored() {
        // Only nx and ny: the group is incomplete, so there are no normals, and the two
        // values are read past like any other property.
        let mesh = parse(
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nproperty float ny\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n\
             0 0 0 1 0\n1 0 0 1 0\n0 1 0 1 0\n3 0 1 2\n",
        )
        .unwrap();
        assert!(mesh.normals.is_empty() && mesh.normal_indices.is_empty());
        assert_eq!(mesh.positions[1], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn byte_colours_are_decoded_from_srgb_to_linear() {
        let mesh = parse(
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
             property uchar alpha\nelement face 1\nproperty list uchar int vertex_indices\n\
             end_header\n0 0 0 255 0 128 7\n1 0 0 10 20 30 255\n0 1 0 0 0 0 0\n3 0 1 2\n",
        )
        .unwrap();
        // 255 → 1; 0 → 0; 128/255 = 0.501961 → ((0.501961 + 0.055)/1.055)^2.4
        //   = 0.527925^2.4 = exp(2.4 · ln 0.527925) = exp(2.4 · −0.638800) = 0.215861.
        // 10/255 = 0.039216 ≤ 0.04045, so it is on the linear segment: 0.039216/12.92 = 0.0030353.
        let [r, g, b] = mesh.colors[0];
        assert_eq!((r, g), (1.0, 0.0));
        assert!((b - 0.215861).abs() < 1e-5, "blue {b}");
        assert!((mesh.colors[1][0] - 0.003_035_3).abs() < 1e-6);
        assert_eq!(mesh.colors[2], [0.0, 0.0, 0.0]);
        assert_eq!(mesh.color_indices, vec![[0, 1, 2]]);
    }

    #[test]
    fn float_colours_are_taken_as_linear() {
        let mesh = parse(
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty float r\nproperty float g\nproperty float b\n\
             element face 1\nproperty list uchar int vertex_indices\n\
             end_header\n0 0 0 0.25 0.5 1\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n",
        )
        .unwrap();
        assert_eq!(mesh.colors[0], [0.25, 0.5, 1.0]);
    }

    #[test]
    fn unknown_properties_lists_and_elements_are_read_past() {
        let mesh = parse(
            "ply\nformat ascii 1.0\nobj_info scanned by hand\nelement material 1\n\
             property uchar ambient_red\nproperty list uchar float coefficients\n\
             element vertex 3\nproperty float confidence\nproperty float x\n\
             property list uchar int neighbours\nproperty float y\nproperty float z\n\
             property uchar intensity\nelement face 1\nproperty uchar flags\n\
             property list uchar int vertex_indices\nproperty list uchar float texcoord\n\
             element edge 2\nproperty int vertex1\nproperty int vertex2\nend_header\n\
             200 3 0.5 0.5 0.5\n\
             0.9 0 2 1 2 0 0 17\n0.8 1 0 0 0 18\n0.7 0 3 0 1 2 1 0 19\n\
             1 3 0 1 2 6 0 0 1 0 0 1\n\
             0 1\n1 2\n",
        )
        .unwrap();
        assert_eq!(
            mesh.positions,
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(mesh.position_indices, vec![[0, 1, 2]]);
        assert!(
            mesh.texcoords.is_empty(),
            "a per-face texcoord list is not read"
        );
        assert!(mesh.warnings.is_empty());
    }

    #[test]
    fn data_after_the_last_element_is_ignored_with_a_warning() {
        let mesh = parse(&format!("{TRIANGLE}1 2 3\n")).unwrap();
        assert_eq!(
            mesh.warnings,
            vec!["ignored 1 line(s) after the last element"]
        );
    }

    /// One `Writer` method a scalar type, named after it, that appends the value's bytes in
    /// the writer's byte order.
    macro_rules! writes {
        ($($scalar:ident),*) => {$(
            fn $scalar(&mut self, v: $scalar) -> &mut Self {
                self.put(&v.to_le_bytes(), &v.to_be_bytes())
            }
        )*};
    }

    /// Binary PLY data written value by value in either byte order.
    struct Writer {
        big_endian: bool,
        bytes: Vec<u8>,
    }

    impl Writer {
        fn new(header: &str, big_endian: bool) -> Self {
            Self {
                big_endian,
                bytes: header.as_bytes().to_vec(),
            }
        }
        fn put(&mut self, le: &[u8], be: &[u8]) -> &mut Self {
            self.bytes
                .extend_from_slice(if self.big_endian { be } else { le });
            self
        }
        writes!(u8, i8, i16, u16, i32, u32, f32, f64);
        fn parse(&self) -> Result<MeshData, MeshError> {
            parse_ply(&self.bytes, Path::new("t.ply"))
        }
    }

    fn binary_header(format: &str) -> String {
        format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
             end_header\n"
        )
    }

    /// A unit quad as four float vertices and one 4-gon.
    fn binary_quad(format: &str, big_endian: bool) -> Writer {
        let mut w = Writer::new(&binary_header(format), big_endian);
        for [x, y, z] in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.5],
        ] {
            w.f32(x).f32(y).f32(z);
        }
        w.u8(4).i32(0).i32(1).i32(2).i32(3);
        w
    }

    #[test]
    fn binary_files_of_either_byte_order_give_the_same_mesh() {
        for (format, big_endian) in [("binary_little_endian", false), ("binary_big_endian", true)] {
            let mesh = binary_quad(format, big_endian).parse().unwrap();
            assert_eq!(
                mesh.positions,
                vec![
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [1.0, 1.0, 0.0],
                    [0.0, 1.0, 0.5]
                ],
                "{format}"
            );
            assert_eq!(
                mesh.position_indices,
                vec![[0, 1, 2], [0, 2, 3]],
                "{format}"
            );
            assert!(mesh.warnings.is_empty());
        }
    }

    #[test]
    fn every_scalar_type_is_read_under_both_of_its_names() {
        for big_endian in [false, true] {
            let format = if big_endian {
                "binary_big_endian"
            } else {
                "binary_little_endian"
            };
            let header = format!(
                "ply\nformat {format} 1.0\nelement vertex 3\nproperty char x\n\
                 property int16 y\nproperty float64 z\nproperty int8 skip1\nproperty uint16 skip2\n\
                 property uint skip3\nproperty float32 skip4\nproperty uint8 skip5\n\
                 property int32 skip6\nproperty double skip7\nproperty uint32 skip8\n\
                 property short skip9\nproperty ushort skip10\nproperty uchar skip11\n\
                 element face 1\nproperty list ushort uint vertex_indices\nend_header\n"
            );
            let mut w = Writer::new(&header, big_endian);
            for (x, y, z) in [(-1i8, -300i16, 0.125f64), (2, 0, 1e10), (0, 7, -2.5)] {
                w.i8(x).i16(y).f64(z);
                w.i8(-5).u16(60_000).u32(4_000_000_000).f32(1.5).u8(200);
                w.i32(-70_000).f64(3.25).u32(1).i16(-2).u16(3).u8(4);
            }
            w.u16(3).u32(2).u32(1).u32(0);
            let mesh = w.parse().unwrap();
            // f32 holds each of these exactly: 1e10 = 2^10 · 9 765 625 and 9 765 625 < 2^24.
            assert_eq!(
                mesh.positions,
                vec![[-1.0, -300.0, 0.125], [2.0, 0.0, 1e10], [0.0, 7.0, -2.5]],
                "{format}"
            );
            assert_eq!(mesh.position_indices, vec![[2, 1, 0]]);
        }
    }

    #[test]
    fn a_binary_face_with_two_corners_is_skipped_and_the_faces_after_it_are_read() {
        let header = binary_header("binary_little_endian").replace("face 1", "face 3");
        let mut w = Writer::new(&header, false);
        for [x, y, z] in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ] {
            w.f32(x).f32(y).f32(z);
        }
        w.u8(3).i32(0).i32(1).i32(2);
        w.u8(2).i32(0).i32(1);
        w.u8(4).i32(3).i32(0).i32(1).i32(2);
        let mesh = w.parse().unwrap();
        // The quad 3 0 1 2 fans into (3,0,1), (3,1,2).
        assert_eq!(mesh.position_indices, vec![[0, 1, 2], [3, 0, 1], [3, 1, 2]]);
        assert_eq!(
            mesh.warnings,
            vec!["skipped 1 face(s) with fewer than 3 vertices"]
        );
    }

    #[test]
    fn a_generated_grid_of_twenty_thousand_triangles_reads_whole() {
        // A 101 × 101 vertex grid: 100 × 100 quads, each written as a 4-gon, fanned into 2
        // triangles: 20 000 triangles, 10 201 vertices.
        const N: u32 = 100;
        let header = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n\
             property float y\nproperty float z\nproperty float nx\nproperty float ny\n\
             property float nz\nelement face {}\nproperty list uchar uint vertex_indices\n\
             end_header\n",
            (N + 1) * (N + 1),
            N * N
        );
        let mut w = Writer::new(&header, false);
        for j in 0..=N {
            for i in 0..=N {
                w.f32(i as f32).f32(j as f32).f32(0.0);
                w.f32(0.0).f32(0.0).f32(1.0);
            }
        }
        for j in 0..N {
            for i in 0..N {
                let v0 = j * (N + 1) + i;
                w.u8(4).u32(v0).u32(v0 + 1).u32(v0 + N + 2).u32(v0 + N + 1);
            }
        }
        let mesh = w.parse().unwrap();
        assert_eq!(mesh.positions.len(), 10_201);
        assert_eq!(mesh.triangle_count(), 20_000);
        // The last quad starts at vertex 99·101 + 99 = 10 098: (10098, 10099, 10200), then
        // (10098, 10200, 10199).
        assert_eq!(mesh.position_indices[19_999], [10_098, 10_200, 10_199]);
        assert_eq!(mesh.positions[10_200], [100.0, 100.0, 0.0]);
        assert_eq!(mesh.normal_indices.len(), 20_000);
        assert!(!mesh.normal_indices.iter().flatten().any(|&i| i == NO_INDEX));
    }

    // --- Errors, each with its place ---

    #[test]
    fn a_file_without_the_magic_word_is_not_a_ply_file() {
        let (place, message) = malformed_at(parse("solid cube\nfacet normal 0 0 1\n"));
        assert_eq!(place, line(1));
        assert!(message.contains("not a PLY file"), "{message}");
    }

    #[test]
    fn an_unknown_format_names_the_accepted_ones() {
        let (place, message) =
            malformed_triangle("format ascii 1.0", "format binary_middle_endian 1.0");
        assert_eq!(place, line(2));
        assert!(message.contains("\"binary_middle_endian\""), "{message}");
        assert!(message.contains("binary_big_endian"), "{message}");
    }

    #[test]
    fn an_unknown_property_type_is_an_error_at_its_line() {
        let (place, message) = malformed_triangle("property float y", "property half y");
        assert_eq!(place, line(6));
        assert!(
            message.starts_with("unknown property type \"half\""),
            "{message}"
        );
    }

    #[test]
    fn a_header_without_end_header_is_an_error() {
        let (place, message) = malformed_at(parse("ply\nformat ascii 1.0\nelement vertex 0\n"));
        assert_eq!(place, line(4));
        assert!(message.contains("end_header"), "{message}");
    }

    #[test]
    fn a_vertex_element_without_coordinates_is_an_error_at_its_line() {
        let (place, message) = malformed_triangle("property float z", "property float w");
        assert_eq!(place, line(4));
        assert!(message.contains("x, y and z"), "{message}");
    }

    #[test]
    fn a_face_index_out_of_range_says_how_many_vertices_there_are() {
        let (place, message) = malformed_triangle("3 0 1 2", "3 0 1 3");
        assert_eq!(place, line(14));
        assert!(message.contains("vertex 3"), "{message}");
        assert!(message.contains("the file has 3 vertices"), "{message}");
        assert_eq!(malformed_triangle("3 0 1 2", "3 0 -1 2").0, line(14));
    }

    #[test]
    fn a_non_finite_coordinate_is_an_error_at_its_line() {
        let (place, message) = malformed_triangle("1 0 0\n", "1 nan 0\n");
        assert_eq!(place, line(12));
        assert!(message.contains("vertex 1: y is NaN"), "{message}");
        // 1e39 is beyond f32's range (about 3.4e38), so it would become infinite.
        assert_eq!(malformed_triangle("0 1 0\n", "0 1 1e39\n").0, line(13));
    }

    #[test]
    fn a_line_with_too_few_or_too_many_values_is_an_error() {
        let (place, message) = malformed_triangle("1 0 0\n", "1 0\n");
        assert_eq!(place, line(12));
        assert!(message.contains("vertex 1"), "{message}");
        let (place, message) = malformed_triangle("1 0 0\n", "1 0 0 4\n");
        assert_eq!(place, line(12));
        assert!(message.contains("1 value(s) more"), "{message}");
    }

    #[test]
    fn an_ascii_value_that_is_not_a_number_of_its_type_is_an_error() {
        let (place, message) = malformed_triangle("3 0 1 2", "3 0 1 two");
        assert_eq!(place, line(14));
        assert!(message.contains("\"two\""), "{message}");
        // 300 does not fit the uchar count.
        assert!(
            malformed_triangle("3 0 1 2", "300 0 1 2")
                .1
                .contains("uchar")
        );
    }

    #[test]
    fn an_ascii_file_that_ends_early_says_which_record_is_missing() {
        let (place, message) = malformed_triangle("3 0 1 2\n", "");
        assert_eq!(place, line(13));
        assert!(message.contains("face 0"), "{message}");
    }

    #[test]
    fn a_truncated_binary_file_names_the_byte_where_the_record_starts() {
        let mut w = binary_quad("binary_little_endian", false);
        let header_length = binary_header("binary_little_endian").len();
        // Cut the face's last index: the face record starts after 4 vertices of 3 floats,
        // 4·3·4 = 48 bytes into the data.
        w.bytes.truncate(w.bytes.len() - 2);
        let (place, message) = malformed_at(w.parse());
        assert_eq!(place, MeshPlace::Byte(header_length as u64 + 48));
        assert!(message.contains("the file ends inside face 0"), "{message}");
        // Cut inside vertex 2 (which starts 2·12 = 24 bytes into the data).
        w.bytes.truncate(header_length + 30);
        let (place, message) = malformed_at(w.parse());
        assert_eq!(place, MeshPlace::Byte(header_length as u64 + 24));
        assert!(message.contains("vertex 2"), "{message}");
    }

    #[test]
    fn a_binary_index_out_of_range_names_the_byte_of_the_index() {
        let mut w = Writer::new(&binary_header("binary_big_endian"), true);
        for _ in 0..4 {
            w.f32(0.0).f32(0.0).f32(0.0);
        }
        w.u8(3).i32(0).i32(4).i32(1);
        let header_length = binary_header("binary_big_endian").len() as u64;
        let (place, message) = malformed_at(w.parse());
        // 48 bytes of vertices, the count byte, then index 0 (4 bytes): index 4 is at 53.
        assert_eq!(place, MeshPlace::Byte(header_length + 53));
        assert!(message.contains("the file has 4 vertices"), "{message}");
    }

    #[test]
    fn a_binary_infinity_names_the_byte_of_the_value() {
        let mut w = Writer::new(&binary_header("binary_little_endian"), false);
        w.f32(0.0).f32(0.0).f32(0.0);
        w.f32(1.0).f32(f32::INFINITY).f32(0.0);
        let header_length = binary_header("binary_little_endian").len() as u64;
        let (place, message) = malformed_at(w.parse());
        // Vertex 1 starts at 12; its y at 16.
        assert_eq!(place, MeshPlace::Byte(header_length + 16));
        assert!(message.contains("vertex 1: y is inf"), "{message}");
    }

    #[test]
    fn a_point_cloud_without_faces_is_an_empty_mesh() {
        let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
                    property float y\nproperty float z\nend_header\n0 0 0\n";
        assert!(matches!(parse(text), Err(MeshError::Empty { .. })));
    }

    #[test]
    fn a_missing_file_is_a_read_error_naming_it() {
        let error = load_ply(Path::new("no/such/mesh.ply")).unwrap_err();
        assert!(matches!(error, MeshError::Read { .. }));
        assert!(
            error
                .to_string()
                .starts_with("no/such/mesh.ply: cannot read")
        );
    }

    #[test]
    fn load_ply_reads_a_file_from_disk() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("quad.ply");
        std::fs::write(&path, &binary_quad("binary_little_endian", false).bytes).unwrap();
        assert_eq!(load_ply(&path).unwrap().triangle_count(), 2);
    }

    #[test]
    fn an_error_prints_file_and_line() {
        let text = TRIANGLE.replace("3 0 1 2", "3 0 1 9");
        let error = parse(&text).unwrap_err().to_string();
        assert!(
            error.starts_with("t.ply:14: face 0 refers to vertex 9"),
            "{error}"
        );
    }

    #[test]
    fn the_count_of_a_binary_file_of_quads_is_two_triangles_a_face() {
        // 4 vertices and 1000 faces of 4 corners each: Σ (k − 2) = 1000 · (4 − 2) = 2000.
        let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\n\
            property float x\nproperty float y\nproperty float z\nelement face 1000\n\
            property list uchar int vertex_indices\nend_header\n"
            .to_vec();
        bytes.extend(std::iter::repeat_n(0u8, 4 * 12));
        // Each face: the count 4, then the indices 0, 1, 2, 3.
        let face: Vec<u8> = std::iter::once(4u8)
            .chain([0i32, 1, 2, 3].iter().flat_map(|index| index.to_le_bytes()))
            .collect();
        for _ in 0..1000 {
            bytes.extend_from_slice(&face);
        }
        let counts = count(&bytes, Path::new("q.ply")).unwrap();
        assert_eq!(counts.vertices, 4);
        assert_eq!(counts.triangles, 2000);
        assert_eq!(counts.attributes, 0);
        // The parser agrees.
        assert_eq!(
            parse_ply(&bytes, Path::new("q.ply"))
                .unwrap()
                .triangle_count(),
            2000
        );
    }

    #[test]
    fn a_cut_off_binary_list_counts_no_more_than_the_header_promises() {
        // One face whose count byte says 200 corners (198 triangles), but the file ends after
        // the count: the header's 1 face is what is counted.
        let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\n\
            property float x\nproperty float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n"
            .to_vec();
        bytes.push(200);
        assert_eq!(count(&bytes, Path::new("c.ply")).unwrap().triangles, 1);
    }

    #[test]
    fn a_header_that_promises_more_faces_than_the_data_holds_is_counted_by_its_promise() {
        // `element face 4000000000` over no data: the parser would reserve room for 4e9
        // triangles, so the count says 4e9 and the budget refuses the file.
        let bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\n\
            property float x\nproperty float y\nproperty float z\nelement face 4000000000\n\
            property list uchar int vertex_indices\nend_header\n";
        assert_eq!(
            count(bytes, Path::new("h.ply")).unwrap().triangles,
            4_000_000_000
        );
    }

    #[test]
    fn the_count_of_an_ascii_file_reads_each_face_s_corner_count() {
        // A triangle, a quad and a pentagon: 1 + 2 + 3 = 6 triangles; a face of two corners
        // gives none. The vertex lines (with normals) are skipped, blank lines too.
        let text = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\n\
            property float y\nproperty float z\nproperty float nx\nproperty float ny\n\
            property float nz\nelement face 4\nproperty list uchar int vertex_indices\n\
            end_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n\n1 1 0 0 0 1\n0 1 0 0 0 1\n2 2 0 0 0 1\n\
            3 0 1 2\n4 0 1 2 3\n5 0 1 4 2 3\n2 0 1\n";
        let counts = count(text.as_bytes(), Path::new("a.ply")).unwrap();
        assert_eq!(counts.vertices, 5);
        assert_eq!(counts.triangles, 6);
        assert_eq!(counts.attributes, 1);
    }

    #[test]
    fn the_count_reports_a_bad_header_as_the_parser_does() {
        let error = count(b"plx\n", Path::new("b.ply")).unwrap_err();
        assert!(error.to_string().contains("not a PLY file"), "{error}");
    }
}
