//! Linear RGB colours and their encoding into 8-bit pixel values (SPEC §1, "Output").
//!
//! A [`Color`] is linear RGB in `[0, ∞)` everywhere in the renderer; it is clamped and encoded
//! only when a pixel is written. Coefficients (`ka kd ks kr ke`) and intensities (`Ia`, `Il`)
//! are colours too: the equation is evaluated per channel, so a colour times a colour is the
//! component-wise product.

use crate::math::Vec3;
use wide::f64x4;

/// Linear RGB, one `f64` per channel (`x` = red, `y` = green, `z` = blue).
pub type Color = Vec3;

/// How a clamped linear intensity becomes an 8-bit value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// `floor(255·I + 0.5)`: the value as OpenGL's fixed pipeline writes it (the default).
    #[default]
    Linear,
    /// The sRGB transfer curve of IEC 61966-2-1, then `floor(255·I + 0.5)`.
    Srgb,
}

impl Encoding {
    /// The 8-bit value of one channel: clamp `I` to `[0, 1]`, apply the transfer curve, then
    /// `floor(255·I + 0.5)`. A NaN (which the renderer never produces) encodes as 0.
    pub fn encode(self, intensity: f64) -> u8 {
        let clamped = clamp_unit(intensity);
        match self {
            Encoding::Linear => to_byte(clamped),
            Encoding::Srgb => to_byte(srgb_from_linear(clamped)),
        }
    }

    /// The three 8-bit values of a colour (the choice of curve made once for the three).
    pub fn encode_color(self, color: Color) -> [u8; 3] {
        let channels = color.to_array().map(clamp_unit);
        match self {
            Encoding::Linear => channels.map(to_byte),
            Encoding::Srgb => channels.map(|c| to_byte(srgb_from_linear(c))),
        }
    }

    /// [`Encoding::encode_color`] for a row of colours, their bytes one after another in
    /// `out` (three per colour; as many colours as both hold).
    ///
    /// The linear encoding takes four channels at a time: the comparisons of [`clamp_unit`]
    /// and the arithmetic of `floor(255·I + 0.5)` in `f64` lanes, each rounded as the
    /// channel-by-channel code rounds it, so the bytes are the same. (Pixel by pixel, the
    /// encoding was 4.8 % of a bunny render's instructions; in lanes it is 1.8 %.)
    pub fn encode_colors(self, colors: &[Color], out: &mut [u8]) {
        let colors = &colors[..colors.len().min(out.len() / 3)];
        let out = &mut out[..3 * colors.len()];
        let (four_at_a_time, rest) = match self {
            Encoding::Linear => colors.split_at(colors.len() / 4 * 4),
            Encoding::Srgb => colors.split_at(0),
        };
        let (out_four, out_rest) = out.split_at_mut(3 * four_at_a_time.len());
        for (four, bytes) in four_at_a_time
            .chunks_exact(4)
            .zip(out_four.chunks_exact_mut(12))
        {
            let channels: [f64; 12] = std::array::from_fn(|i| four[i / 3][i % 3]);
            for (lanes, bytes) in channels.chunks_exact(4).zip(bytes.chunks_exact_mut(4)) {
                let values = linear_bytes(f64x4::from([lanes[0], lanes[1], lanes[2], lanes[3]]));
                bytes.copy_from_slice(&values);
            }
        }
        for (color, bytes) in rest.iter().zip(out_rest.chunks_exact_mut(3)) {
            bytes.copy_from_slice(&self.encode_color(*color));
        }
    }
}

/// [`clamp_unit`] then [`to_byte`] in four lanes.
fn linear_bytes(intensity: f64x4) -> [u8; 4] {
    let (zero, one) = (f64x4::ZERO, f64x4::ONE);
    // A NaN fails both comparisons, as in `clamp_unit`: the first makes it 0.
    let above_zero = intensity.simd_gt(zero).select(intensity, zero);
    let clamped = above_zero.simd_lt(one).select(above_zero, one);
    let scaled = f64x4::splat(255.0) * clamped + f64x4::splat(0.5);
    // In [0.5, 255.5], so its floor is the byte. Adding 2^52 to that whole number puts it,
    // exactly, in the low bits of the significand.
    let shifted = scaled.floor() + f64x4::splat(4_503_599_627_370_496.0);
    let bits: [u64; 4] = wide::bytemuck::cast(shifted);
    bits.map(|bits| bits as u8)
}

/// `floor(255·c + 0.5)` for `c` in `[0, 1]`: the value is in `[0.5, 255.5]`, so truncation is
/// the floor.
fn to_byte(c: f64) -> u8 {
    (255.0 * c + 0.5) as u8
}

/// `I` clamped to `[0, 1]` (SPEC §1: "each channel is clamped to [0, 1]"); NaN becomes 0.
///
/// Two comparisons, which a NaN fails: the first makes it 0 (and, for an `I` above 0, the
/// second is `min(I, 1)`).
pub fn clamp_unit(intensity: f64) -> f64 {
    let above_zero = if intensity > 0.0 { intensity } else { 0.0 };
    if above_zero < 1.0 { above_zero } else { 1.0 }
}

/// The sRGB transfer curve (IEC 61966-2-1) for `c` in `[0, 1]`:
///
/// ```text
/// c_srgb = 12.92·c                   if c ≤ 0.0031308
///        = 1.055·c^(1/2.4) − 0.055   otherwise
/// ```
pub fn srgb_from_linear(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`srgb_from_linear`], for decoding sRGB texels:
///
/// ```text
/// c = c_srgb/12.92                      if c_srgb ≤ 0.04045
///   = ((c_srgb + 0.055)/1.055)^2.4      otherwise
/// ```
pub fn linear_from_srgb(c: f64) -> f64 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_encoding_rounds_half_up() {
        // 255·0.5 + 0.5 = 128.0 → 128; 255·0.2 + 0.5 = 51.5 → 51.
        assert_eq!(Encoding::Linear.encode(0.5), 128);
        assert_eq!(Encoding::Linear.encode(0.2), 51);
        assert_eq!(Encoding::Linear.encode(1.0), 255);
        assert_eq!(Encoding::Linear.encode(0.0), 0);
    }

    #[test]
    fn encoding_clamps_to_the_unit_interval() {
        assert_eq!(Encoding::Linear.encode(7.0), 255);
        assert_eq!(Encoding::Linear.encode(-3.0), 0);
        assert_eq!(Encoding::Srgb.encode(2.0), 255);
        assert_eq!(Encoding::Linear.encode(f64::NAN), 0);
    }

    #[test]
    fn a_row_is_encoded_as_its_colours_one_by_one() {
        // Channels around every byte's edges, out of range and NaN, in rows of every
        // length up to 9 (the lanes take four colours, the rest one by one).
        let channel = |i: usize| match i % 7 {
            0 => f64::NAN,
            1 => -0.25,
            2 => 1.5,
            _ => (i as f64 * 0.5 + 0.5) / 255.0 - 1e-17 * (i % 3) as f64,
        };
        let colors: Vec<Color> = (0..9)
            .map(|p| Color::new(channel(3 * p), channel(3 * p + 1), channel(3 * p + 2)))
            .collect();
        for encoding in [Encoding::Linear, Encoding::Srgb] {
            for len in 0..=colors.len() {
                let mut row = vec![0u8; 3 * len];
                encoding.encode_colors(&colors[..len], &mut row);
                let one_by_one: Vec<u8> = colors[..len]
                    .iter()
                    .flat_map(|&color| encoding.encode_color(color))
                    .collect();
                assert_eq!(row, one_by_one, "{encoding:?}, {len} colours");
            }
        }
        // Every value that rounds to a new byte, and the ties at k + 0.5 (which round up).
        let ties: Vec<Color> = (0..=255)
            .map(|k| Color::splat((f64::from(k) + 0.5) / 255.0))
            .collect();
        let mut row = vec![0u8; 3 * ties.len()];
        Encoding::Linear.encode_colors(&ties, &mut row);
        for (color, bytes) in ties.iter().zip(row.chunks_exact(3)) {
            assert_eq!(bytes, Encoding::Linear.encode_color(*color));
        }
    }

    #[test]
    fn srgb_of_one_half_is_188() {
        // 1.055·0.5^(1/2.4) − 0.055 = 0.735357; 255·0.735357 + 0.5 = 188.02 → 188.
        assert_eq!(Encoding::Srgb.encode(0.5), 188);
    }

    #[test]
    fn srgb_is_linear_near_black() {
        // 12.92 · 0.001 = 0.01292; 255·0.01292 + 0.5 = 3.79 → 3.
        assert!((srgb_from_linear(0.001) - 0.01292).abs() < 1e-15);
        assert_eq!(Encoding::Srgb.encode(0.001), 3);
    }

    #[test]
    fn srgb_decoding_inverts_encoding() {
        for i in 0..=100 {
            let c = f64::from(i) / 100.0;
            assert!((linear_from_srgb(srgb_from_linear(c)) - c).abs() < 1e-12);
        }
    }
}
