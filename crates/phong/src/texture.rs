//! Image textures: decoded to linear RGB once, sampled with repeat wrapping and bilinear
//! filtering.
//!
//! **Colour rule.** Integer colour textures (8- and 16-bit PNG, JPEG, TGA) are taken to be
//! sRGB-encoded, as glTF requires for base-colour textures and as most OBJ exporters assume
//! for `map_Kd`: each texel is decoded with [`linear_from_srgb`] when the texture is read,
//! so that it can multiply `kd` in the (linear) illumination equation. Alpha is ignored;
//! grey images give grey texels.
//!
//! **Coordinates.** `(u, v) = (0, 0)` is the bottom-left corner of the image and `(1, 1)` the
//! top-right one, as in OBJ and PLY; texel centres lie at `((i + ½)/width, 1 − (j + ½)/height)`
//! for column `i` and row `j` (row 0 at the top). Loaders of formats whose `v` points down
//! (glTF) store `1 − v` in [`crate::mesh::MeshData::texcoords`].

use std::io::Cursor;
use std::path::Path;

use crate::color::{Color, linear_from_srgb};
use crate::io::{MeshError, MeshPlace};

/// The largest width and height a texture may have, in texels. A 16384 × 16384 texture
/// takes 3 GiB as linear `f32` RGB.
pub const MAX_TEXTURE_SIZE: u32 = 16_384;

/// The most memory the image decoder may use at once (bytes), over the decoded image itself.
const MAX_DECODER_ALLOCATION: u64 = 4 << 30;

/// A texture in linear RGB, row 0 at the top of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGB texels, row by row from the top.
    pub texels: Vec<[f32; 3]>,
}

impl Texture {
    /// Decodes a PNG, JPEG or TGA image (`path` names it in errors and, for TGA, which has
    /// no signature, tells the format by its extension) into linear RGB (see the module's
    /// colour rule).
    ///
    /// Errors: an unknown or unsupported format, a corrupt file, or a width or height over
    /// [`MAX_TEXTURE_SIZE`].
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Texture, MeshError> {
        let malformed = |message: String| MeshError::Malformed {
            path: path.to_path_buf(),
            place: MeshPlace::File,
            message,
        };
        let reader = || -> Result<image::ImageReader<Cursor<&[u8]>>, MeshError> {
            let mut reader = image::ImageReader::new(Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|error| malformed(format!("cannot read the texture: {error}")))?;
            if reader.format().is_none() {
                match image::ImageFormat::from_path(path) {
                    Ok(format) => reader.set_format(format),
                    Err(_) => {
                        return Err(malformed(
                            "unknown texture format; phong reads PNG, JPEG and TGA".into(),
                        ));
                    }
                }
            }
            let mut limits = image::Limits::default();
            limits.max_alloc = Some(MAX_DECODER_ALLOCATION);
            reader.limits(limits);
            Ok(reader)
        };
        let unusable = |error: image::ImageError| match error {
            image::ImageError::Unsupported(_) => malformed(format!(
                "unsupported texture format ({error}); phong reads PNG, JPEG and TGA"
            )),
            _ => malformed(format!("cannot decode the texture: {error}")),
        };

        // The size first, so that a huge image is refused before it is decoded.
        let (width, height) = reader()?.into_dimensions().map_err(unusable)?;
        if width > MAX_TEXTURE_SIZE || height > MAX_TEXTURE_SIZE {
            return Err(malformed(format!(
                "the texture is {width} × {height} texels; at most \
                 {MAX_TEXTURE_SIZE} × {MAX_TEXTURE_SIZE} are allowed"
            )));
        }
        if width == 0 || height == 0 {
            return Err(malformed("the texture has no texels".into()));
        }
        let image = reader()?.decode().map_err(unusable)?;

        let texels = if image.color().bytes_per_pixel() / image.color().channel_count() == 1 {
            // 8 bits a channel: decode through a table of the 256 possible values.
            let table: [f32; 256] =
                std::array::from_fn(|i| linear_from_srgb(i as f64 / 255.0) as f32);
            image
                .into_rgb8()
                .pixels()
                .map(|p| {
                    [
                        table[p[0] as usize],
                        table[p[1] as usize],
                        table[p[2] as usize],
                    ]
                })
                .collect()
        } else {
            let decode = |c: u16| linear_from_srgb(f64::from(c) / 65_535.0) as f32;
            image
                .into_rgb16()
                .pixels()
                .map(|p| [decode(p[0]), decode(p[1]), decode(p[2])])
                .collect()
        };
        Ok(Texture {
            width,
            height,
            texels,
        })
    }

    /// The texel in column `x` and row `y` (row 0 at the top), both wrapped into the image.
    fn texel(&self, x: i64, y: i64) -> Color {
        let x = x.rem_euclid(i64::from(self.width)) as usize;
        let y = y.rem_euclid(i64::from(self.height)) as usize;
        let [r, g, b] = self.texels[y * self.width as usize + x];
        Color::new(f64::from(r), f64::from(g), f64::from(b))
    }

    /// The colour at texture coordinates `(u, v)` (`v` upwards, see the module docs): the
    /// texture repeats outside `[0, 1]²`, and the four texels around the point are blended
    /// bilinearly:
    ///
    /// ```text
    /// x = u·width − ½,  y = (1 − v)·height − ½,   i = ⌊x⌋, j = ⌊y⌋, s = x − i, t = y − j
    /// colour = (1−s)(1−t)·T[i, j] + s(1−t)·T[i+1, j] + (1−s)t·T[i, j+1] + st·T[i+1, j+1]
    /// ```
    ///
    /// with indices taken modulo the size. A non-finite coordinate counts as 0.
    pub fn sample(&self, u: f64, v: f64) -> Color {
        let finite = |c: f64| if c.is_finite() { c } else { 0.0 };
        // Wrap first, so that huge coordinates keep their fractional precision.
        let (u, v) = (finite(u).rem_euclid(1.0), finite(v).rem_euclid(1.0));
        let x = u * f64::from(self.width) - 0.5;
        let y = (1.0 - v) * f64::from(self.height) - 0.5;
        let (i, j) = (x.floor(), y.floor());
        let (s, t) = (x - i, y - j);
        let (i, j) = (i as i64, j as i64);
        self.texel(i, j) * ((1.0 - s) * (1.0 - t))
            + self.texel(i + 1, j) * (s * (1.0 - t))
            + self.texel(i, j + 1) * ((1.0 - s) * t)
            + self.texel(i + 1, j + 1) * (s * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 texture: red, green on the top row; blue, white on the bottom row.
    fn two_by_two() -> Texture {
        Texture {
            width: 2,
            height: 2,
            texels: vec![
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
        }
    }

    fn assert_close(actual: Color, expected: Color) {
        assert!(
            (actual - expected).abs().max_element() < 1e-12,
            "{actual} is not {expected}"
        );
    }

    #[test]
    fn a_texel_centre_gives_that_texel() {
        let texture = two_by_two();
        // Top-left centre: u = 0.25, v = 0.75 → x = 0.25·2 − 0.5 = 0, y = 0.25·2 − 0.5 = 0.
        assert_close(texture.sample(0.25, 0.75), Color::new(1.0, 0.0, 0.0));
        // Bottom-right centre: u = 0.75, v = 0.25 → x = 1, y = 1: white.
        assert_close(texture.sample(0.75, 0.25), Color::ONE);
        // Bottom-left centre: v = 0 is the bottom of the image, so this is blue.
        assert_close(texture.sample(0.25, 0.25), Color::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn the_middle_of_the_texture_is_the_mean_of_all_four_texels() {
        // u = v = 0.5 → x = y = 0.5, s = t = 0.5: each texel weighs 1/4.
        // (red + green + blue + white)/4 = (2, 2, 2)/4 = 0.5.
        assert_close(two_by_two().sample(0.5, 0.5), Color::splat(0.5));
    }

    #[test]
    fn bilinear_weights_follow_the_distance_to_the_texel_centres() {
        // u = 0.375, v = 0.75 → x = 0.25, y = 0: s = 0.25 along the top row.
        // 0.75·red + 0.25·green = (0.75, 0.25, 0).
        assert_close(
            two_by_two().sample(0.375, 0.75),
            Color::new(0.75, 0.25, 0.0),
        );
        // u = 0.5, v = 0.625 → x = 0.5, y = 0.375·2 − 0.5 = 0.25: s = 0.5, t = 0.25.
        // 0.375·red + 0.375·green + 0.125·blue + 0.125·white = (0.5, 0.5, 0.25).
        assert_close(two_by_two().sample(0.5, 0.625), Color::new(0.5, 0.5, 0.25));
    }

    #[test]
    fn the_texture_repeats_across_its_edges() {
        let texture = two_by_two();
        // u = 0, v = 0.75 → x = −0.5: halfway between column −1 (= column 1, green) and
        // column 0 (red) on the top row: (0.5, 0.5, 0).
        assert_close(texture.sample(0.0, 0.75), Color::new(0.5, 0.5, 0.0));
        // One period further in u and two back in v changes nothing.
        assert_close(texture.sample(1.25, -1.25), texture.sample(0.25, 0.75));
        // v = 1 → y = −0.5: halfway between row −1 (= row 1, blue) and row 0 (red), at the
        // centre of column 0: (0.5, 0, 0.5).
        assert_close(texture.sample(0.25, 1.0), Color::new(0.5, 0.0, 0.5));
    }

    #[test]
    fn a_non_finite_coordinate_counts_as_zero() {
        let texture = two_by_two();
        assert_close(texture.sample(f64::NAN, 0.75), texture.sample(0.0, 0.75));
    }

    /// A PNG of `width × height` grey texels of 8-bit value `grey`, encoded by the png crate.
    fn grey_png(width: u32, height: u32, grey: u8) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().unwrap();
        writer
            .write_image_data(&vec![grey; (width * height) as usize])
            .unwrap();
        writer.finish().unwrap();
        bytes
    }

    #[test]
    fn eight_bit_texels_are_decoded_from_srgb() {
        let texture = Texture::decode(&grey_png(3, 2, 188), Path::new("grey.png")).unwrap();
        assert_eq!((texture.width, texture.height), (3, 2));
        // 188/255 = 0.737255 > 0.04045, so ((0.737255 + 0.055)/1.055)^2.4 = 0.750953^2.4
        // = exp(2.4 · ln 0.750953) = exp(−0.687387) = ½·exp(0.005760) = 0.502888.
        for texel in &texture.texels {
            assert!((f64::from(texel[0]) - 0.502_888).abs() < 1e-5);
            assert_eq!(texel[0], texel[2]);
        }
    }

    #[test]
    fn an_oversized_texture_is_refused_before_decoding() {
        let bytes = grey_png(MAX_TEXTURE_SIZE + 1, 1, 0);
        let message = Texture::decode(&bytes, Path::new("wide.png"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "wide.png: the texture is 16385 × 1 texels; at most 16384 × 16384 are allowed"
        );
    }

    #[test]
    fn garbage_is_an_unknown_format() {
        let message = Texture::decode(b"not an image", Path::new("notes.txt"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "notes.txt: unknown texture format; phong reads PNG, JPEG and TGA"
        );
    }
}
