//! Materials: the coefficients of the illumination equation (SPEC §1).
//!
//! A material says how a surface reflects: `ka` (ambient), `kd` (diffuse), `ks` (specular),
//! `ns` (the specular exponent, "shininess"), `kr` (mirror) and `ke` (emission). It knows
//! nothing about geometry or lights.

use crate::color::Color;

/// The coefficients of one surface, as the contract names them.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflectance `ka`. Defaults to `kd`: ambient light is usually reflected diffusely.
    pub ka: Color,
    /// Diffuse (Lambert) reflectance `kd`. Required in scene files.
    pub kd: Color,
    /// Specular reflectance `ks`. Default 0.
    pub ks: Color,
    /// Specular exponent `ns` (shininess). Default 1.
    pub ns: f64,
    /// Mirror reflectance `kr`. Default 0: no mirror ray is traced.
    pub kr: Color,
    /// Emission `ke`, added whatever the lights. Default 0.
    pub ke: Color,
    /// Which terms of the equation apply (OBJ's `illum`; scene-file materials use all of them).
    pub illumination: Illumination,
}

/// Which terms a material takes part in, after the `illum` statement of OBJ's MTL files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Illumination {
    /// `illum 0`: colour only, `I = kd`, no lights, no ambient.
    ColorOnly,
    /// `illum 1`: ambient and diffuse; the specular term is dropped.
    NoSpecular,
    /// `illum 2` and scene-file materials: the whole equation.
    #[default]
    Full,
}

impl Material {
    /// A material with diffuse reflectance `kd` and every other coefficient at its default:
    /// `ka = kd`, `ks = 0`, `ns = 1`, `kr = 0`, `ke = 0`.
    pub fn diffuse(kd: Color) -> Self {
        Self {
            ka: kd,
            kd,
            ks: Color::ZERO,
            ns: 1.0,
            kr: Color::ZERO,
            ke: Color::ZERO,
            illumination: Illumination::Full,
        }
    }

    /// The material a mesh gets when neither the scene nor its file gives one: `kd = 0.8`.
    pub fn mesh_default() -> Self {
        Self::diffuse(Color::splat(0.8))
    }

    /// True when a mirror ray must be traced from this surface.
    pub fn is_mirror(&self) -> bool {
        self.illumination == Illumination::Full && self.kr != Color::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ambient_reflectance_defaults_to_diffuse() {
        let material = Material::diffuse(Color::new(0.7, 0.1, 0.1));
        assert_eq!(material.ka, Color::new(0.7, 0.1, 0.1));
        assert_eq!(material.ks, Color::ZERO);
        assert_eq!(material.ns, 1.0);
        assert_eq!(material.kr, Color::ZERO);
        assert_eq!(material.ke, Color::ZERO);
        assert!(!material.is_mirror());
    }

    #[test]
    fn a_mesh_without_material_is_grey_eight_tenths() {
        assert_eq!(Material::mesh_default().kd, Color::splat(0.8));
    }
}
