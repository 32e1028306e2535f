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
