//! The framebuffer and its encoders: PNG (8-bit, the scene's encoding), PFM and OpenEXR
//! (32-bit float, linear, unclamped), each written to any `Write`.
//!
//! Writing files (atomically) is [`crate::output`]'s job; this module only turns pixels
//! into bytes.

use std::io::{self, Cursor, Write};

use crate::color::Color;

/// The `f32` a framebuffer stores for a linear intensity: a value beyond the range of
/// `f32` (about 3.4e38, reachable with huge but valid coefficients) saturates at `f32::MAX`
/// instead of becoming infinite, so that PFM and EXR files hold only finite numbers.
pub fn linear_f32(color: Color) -> [f32; 3] {
    color
        .to_array()
        .map(|channel| channel.min(f64::from(f32::MAX)) as f32)
}

/// A rendered image: the linear value of every pixel, and its 8-bit encoding.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    width: u32,
    height: u32,
    /// Linear unclamped RGB, row 0 at the top.
    linear: Vec<[f32; 3]>,
    /// `floor(255·encode(clamp(I)) + 0.5)` per channel, row 0 at the top.
    encoded: Vec<u8>,
    /// Whether `linear` holds the image (see [`Framebuffer::has_linear`]).
    has_linear: bool,
}

/// Why an image could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    /// The PNG encoder failed.
    #[error("png encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// The OpenEXR encoder failed.
    #[error("exr encoding failed: {0}")]
    Exr(#[from] exr::error::Error),
    /// Writing the bytes failed.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// A float format was asked of an image rendered without its linear values.
    #[error("the image was rendered for a PNG only and has no linear values to write")]
    NoLinearValues,
}

impl Framebuffer {
    /// A black image of `width × height`.
    pub fn new(width: u32, height: u32) -> Self {
        let pixels = width as usize * height as usize;
        Self {
            width,
            height,
            // Zeroed allocations: the pages are mapped on first write, and a buffer that is
            // never written (see `drop_linear`) costs no memory.
            linear: vec![[0.0; 3]; pixels],
            encoded: vec![0; pixels * 3],
            has_linear: true,
        }
    }

    /// Whether the image has its linear values. A render for a PNG alone keeps only the
    /// 8-bit ones (see [`crate::render::RenderControl::eight_bit_only`]); then
    /// [`Framebuffer::linear`] reads 0 everywhere, and PFM and EXR cannot be written.
    pub fn has_linear(&self) -> bool {
        self.has_linear
    }

    /// Marks the linear values as not kept: the renderer will not write them.
    pub(crate) fn drop_linear(&mut self) {
        self.has_linear = false;
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The linear, unclamped value of pixel `(x, y)`.
    pub fn linear(&self, x: u32, y: u32) -> [f32; 3] {
        self.linear[self.index(x, y)]
    }

    /// The 8-bit value of pixel `(x, y)`, as the PNG stores it.
    pub fn encoded(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * self.index(x, y);
        [self.encoded[i], self.encoded[i + 1], self.encoded[i + 2]]
    }

    /// All 8-bit values, RGB, row by row from the top.
    pub fn encoded_bytes(&self) -> &[u8] {
        &self.encoded
    }

    /// All linear values, row by row from the top.
    pub fn linear_pixels(&self) -> &[[f32; 3]] {
        &self.linear
    }

    /// Sets pixel `(x, y)`: its linear value and its 8-bit encoding.
    pub fn set(&mut self, x: u32, y: u32, linear: [f32; 3], encoded: [u8; 3]) {
        let i = self.index(x, y);
        self.linear[i] = linear;
        self.encoded[3 * i..3 * i + 3].copy_from_slice(&encoded);
    }

    /// Bands of `rows` rows of both buffers (the last band may be shorter), for filling them
    /// in parallel.
    pub(crate) fn bands_mut(
        &mut self,
        rows: u32,
    ) -> (
        std::slice::ChunksMut<'_, [f32; 3]>,
        std::slice::ChunksMut<'_, u8>,
    ) {
        let band = self.width.max(1) as usize * rows.max(1) as usize;
        (
            self.linear.chunks_mut(band),
            self.encoded.chunks_mut(3 * band),
        )
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Writes the 8-bit image as an RGB PNG. The fastest compression (fdeflate, each row
    /// filtered against the one above): on a 1080p render, deflate at the default level costs
    /// more than the render itself, and `Compression::Fast`'s adaptive filter choice took
    /// twice the instructions of this for files a third smaller (92M against 44M on
    /// "spheres", 436 against 697 KB).
    ///
    /// # Errors
    /// When the encoder or the writer fails.
    pub fn write_png(&self, out: impl Write) -> Result<(), EncodeError> {
        let mut writer = png_encoder(out, self.width, self.height).write_header()?;
        writer.write_image_data(&self.encoded)?;
        writer.finish()?;
        Ok(())
    }

    /// Writes the linear image as a colour PFM: little-endian `f32` RGB, rows from the
    /// bottom to the top, as that format requires.
    ///
    /// # Errors
    /// When the writer fails.
    pub fn write_pfm(&self, mut out: impl Write) -> Result<(), EncodeError> {
        if !self.has_linear {
            return Err(EncodeError::NoLinearValues);
        }
        write!(out, "PF\n{} {}\n-1.0\n", self.width, self.height)?;
        let mut row_bytes = Vec::with_capacity(self.width as usize * 12);
        for y in (0..self.height).rev() {
            row_bytes.clear();
            for x in 0..self.width {
                for channel in self.linear(x, y) {
                    row_bytes.extend_from_slice(&channel.to_le_bytes());
                }
            }
            out.write_all(&row_bytes)?;
        }
        Ok(())
    }

    /// Writes the linear image as an OpenEXR file with 32-bit float R, G and B channels.
    ///
    /// # Errors
    /// When the encoder or the writer fails.
    pub fn write_exr(&self, mut out: impl Write) -> Result<(), EncodeError> {
        if !self.has_linear {
            return Err(EncodeError::NoLinearValues);
        }
        use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let [r, g, b] = self.linear(x as u32, y as u32);
            (r, g, b)
        });
        let image = Image::from_channels((self.width as usize, self.height as usize), channels);
        let mut bytes = Cursor::new(Vec::new());
        image.write().non_parallel().to_buffered(&mut bytes)?;
        out.write_all(bytes.get_ref())?;
        Ok(())
    }
}

/// An 8-bit RGB PNG encoder with [`Framebuffer::write_png`]'s settings.
fn png_encoder<W: Write>(out: W, width: u32, height: u32) -> png::Encoder<'static, W> {
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fastest);
    encoder
}

/// A PNG encoded into memory row by row, as a render finishes its rows
/// ([`crate::render::RenderControl::rows_in_order`]), so that the encoding overlaps the
/// rendering of the rows below instead of following the whole render. The pixels are
/// [`Framebuffer::write_png`]'s, with the same filter and compression; only the split of the
/// compressed data into `IDAT` chunks may differ.
pub struct PngStream {
    writer: png::StreamWriter<'static, SharedBytes>,
    bytes: SharedBytes,
    /// The first error met while writing rows, reported by [`PngStream::finish`].
    error: Option<EncodeError>,
}

/// The file's bytes, shared by the encoder that appends to them (it keeps its writer to the
/// end) and the [`PngStream`] that hands them out.
#[derive(Clone, Default)]
struct SharedBytes(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl SharedBytes {
    fn bytes(&self) -> std::sync::MutexGuard<'_, Vec<u8>> {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

impl Write for SharedBytes {
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        self.bytes().extend_from_slice(data);
        Ok(data.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl std::fmt::Debug for PngStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PngStream")
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

impl PngStream {
    /// Bytes of compressed data per `IDAT` chunk: a 1080p render takes a few chunks.
    const CHUNK: usize = 1 << 18;

    /// Starts a `width × height` PNG (its signature and header).
    ///
    /// # Errors
    /// When the size is not one a PNG can have.
    pub fn new(width: u32, height: u32) -> Result<Self, EncodeError> {
        let bytes = SharedBytes::default();
        let writer = png_encoder(bytes.clone(), width, height)
            .write_header()?
            .into_stream_writer_with_size(Self::CHUNK)?;
        Ok(Self {
            writer,
            bytes,
            error: None,
        })
    }

    /// Encodes the next whole rows of the image, three bytes a pixel, from the top down.
    pub fn write_rows(&mut self, rows: &[u8]) {
        if self.error.is_none()
            && let Err(error) = self.writer.write_all(rows)
        {
            self.error = Some(error.into());
        }
    }

    /// Ends the PNG once every row was written, and returns the file's bytes.
    ///
    /// # Errors
    /// The first error of [`PngStream::write_rows`], or rows missing.
    pub fn finish(self) -> Result<Vec<u8>, EncodeError> {
        if let Some(error) = self.error {
            return Err(error);
        }
        // The end chunk is written when the encoder is dropped, here.
        self.writer.finish()?;
        Ok(std::mem::take(&mut *self.bytes.bytes()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_one() -> Framebuffer {
        let mut image = Framebuffer::new(2, 1);
        image.set(0, 0, [0.25, 0.5, 2.0], [64, 128, 255]);
        image.set(1, 0, [1.0, 0.0, 0.0], [255, 0, 0]);
        image
    }

    #[test]
    fn pfm_has_the_header_and_little_endian_floats() {
        let mut bytes = Vec::new();
        two_by_one().write_pfm(&mut bytes).unwrap();
        let header = b"PF\n2 1\n-1.0\n";
        assert_eq!(&bytes[..header.len()], header);
        let floats: Vec<f32> = bytes[header.len()..]
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        assert_eq!(floats, [0.25, 0.5, 2.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn pfm_rows_run_from_the_bottom_up() {
        let mut image = Framebuffer::new(1, 2);
        image.set(0, 0, [1.0, 1.0, 1.0], [255; 3]);
        let mut bytes = Vec::new();
        image.write_pfm(&mut bytes).unwrap();
        let body = &bytes[b"PF\n1 2\n-1.0\n".len()..];
        // The first row in the file is the bottom row (y = 1), which is black.
        assert_eq!(&body[..12], &[0u8; 12]);
        assert_eq!(f32::from_le_bytes(body[12..16].try_into().unwrap()), 1.0);
    }

    #[test]
    fn png_round_trips_the_encoded_bytes() {
        let mut bytes = Vec::new();
        two_by_one().write_png(&mut bytes).unwrap();
        let decoder = png::Decoder::new(Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut pixels).unwrap();
        assert_eq!(pixels, [64, 128, 255, 255, 0, 0]);
    }

    #[test]
    fn exr_starts_with_the_magic_number() {
        let mut bytes = Vec::new();
        two_by_one().write_exr(&mut bytes).unwrap();
        assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01]);
    }
}
