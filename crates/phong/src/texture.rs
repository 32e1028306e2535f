//! Image textures: decoded to linear RGB once, sampled with repeat wrapping and bilinear
//! filtering.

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
    /// The texel colour at `(u, v)`, with `v = 0` at the bottom row: repeat wrapping and
    /// bilinear filtering between the four nearest texel centres.
    pub fn sample(&self, u: f64, v: f64) -> crate::color::Color {
        use crate::color::Color;
        if self.width == 0 || self.height == 0 {
            return Color::ONE;
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        // Texel centres sit at (i + 0.5)/w; row 0 of the image is the top, v = 1.
        let x = (u - u.floor()) * w - 0.5;
        let y = (1.0 - (v - v.floor())) * h - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: f64, j: f64| {
            let i = i.rem_euclid(w) as usize;
            let j = j.rem_euclid(h) as usize;
            let [r, g, b] = self.texels[j * self.width as usize + i];
            Color::new(f64::from(r), f64::from(g), f64::from(b))
        };
        let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
        let bottom = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}
