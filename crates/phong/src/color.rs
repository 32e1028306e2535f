//! Linear RGB colours and their encoding into 8-bit pixel values (SPEC §1, "Output").
//!
//! A [`Color`] is linear RGB in `[0, ∞)` everywhere in the renderer; it is clamped and encoded
//! only when a pixel is written. Coefficients (`ka kd ks kr ke`) and intensities (`Ia`, `Il`)
//! are colours too: the equation is evaluated per channel, so a colour times a colour is the
//! component-wise product.

use crate::math::Vec3;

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
