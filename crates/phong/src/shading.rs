//! The illumination equation as pure functions (SPEC §1).
//!
//! ```text
//! I = ke + ka·Ia + Σ_l f_l·s_l·c_l·Il·( kd·max(N·L, 0) + ks·spec_l ) + kr·I_mirror
//! ```
//!
//! All vectors are unit length and point *away* from the surface: `N` the shading normal
//! (already flipped towards the viewer), `L` towards the light, `V` towards the eye, `R` the
//! mirror image of `L` about `N`, `H` the halfway vector. This module knows nothing of scenes,
//! rays or threads: the renderer finds `N`, `V`, `L`, `f`, `c` and `s` and hands them here.

use crate::color::Color;
use crate::light::Incidence;
use crate::material::{Illumination, Material};
use crate::math::Vec3;

/// Which specular term the equation uses (the scene's `model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpecularModel {
    /// `(V·R)^ns` with `R = 2(N·L)N − L` (the default).
    #[default]
    Phong,
    /// `(N·H)^ns` with `H = (L + V)/|L + V|`.
    BlinnPhong,
}

/// Which `V` the specular term uses (the scene's `viewer`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Viewer {
    /// `V = −d`, the true direction to the eye at every point (the default).
    #[default]
    Local,
    /// The lecture's far-away viewer: `V = −forward` of the camera in the specular term only.
    Infinite,
}

/// The mirror image of `L` about `N`:
///
/// ```text
/// R = 2(N·L)N − L
/// ```
///
/// The same formula gives the mirror direction `2(N·V)N − V` when called with `V`.
pub fn reflect(l: Vec3, n: Vec3) -> Vec3 {
    2.0 * n.dot(l) * n - l
}

/// Lambert's cosine law, the diffuse factor:
///
/// ```text
/// max(N·L, 0)
/// ```
pub fn lambert(n: Vec3, l: Vec3) -> f64 {
    n.dot(l).max(0.0)
}

/// The Phong specular factor:
///
/// ```text
/// R = 2(N·L)N − L
/// spec = (V·R)^ns   if N·L > 0 and V·R > 0
///      = 0          otherwise
/// ```
///
/// Source: B. T. Phong, "Illumination for Computer Generated Pictures", CACM 18(6), 1975.
pub fn phong_specular(n: Vec3, l: Vec3, v: Vec3, ns: f64) -> f64 {
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let v_dot_r = v.dot(reflect(l, n));
    // V·R ≤ 1 for unit vectors, but rounding can leave it a few ulps above 1, and a large
    // ns amplifies that past 1 (ns = 1e16 turns 1 + 2e-15 into e^20): the base is capped at 1.
    if v_dot_r > 0.0 {
        v_dot_r.min(1.0).powf(ns)
    } else {
        0.0
    }
}

/// The Blinn-Phong specular factor:
///
/// ```text
/// H = (L + V)/|L + V|
/// spec = (N·H)^ns   if N·L > 0 and N·H > 0
///      = 0          otherwise, and when |L + V| = 0
/// ```
///
/// Source: J. F. Blinn, "Models of Light Reflection for Computer Synthesized Pictures",
/// SIGGRAPH 1977.
pub fn blinn_phong_specular(n: Vec3, l: Vec3, v: Vec3, ns: f64) -> f64 {
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let Some(h) = halfway(l, v) else {
        return 0.0;
    };
    let n_dot_h = n.dot(h);
    // N·H ≤ 1 for unit vectors; capped at 1 against rounding, as in [`phong_specular`].
    if n_dot_h > 0.0 {
        n_dot_h.min(1.0).powf(ns)
    } else {
        0.0
    }
}

/// The halfway vector `H = (L + V)/|L + V|`, or `None` when `L = −V`.
pub fn halfway(l: Vec3, v: Vec3) -> Option<Vec3> {
    let sum = l + v;
    let length = sum.length();
    if length > 1e-150 {
        return Some(sum / length);
    }
    // L and V nearly opposite: the squares in |L + V| would fall into the subnormal range
    // (or to 0), giving an H that is not unit length. Scaling the largest component to 1
    // first keeps every square representable.
    let largest = sum.abs().max_element();
    (largest > 0.0).then(|| {
        let scaled = sum / largest;
        scaled / scaled.length()
    })
}

impl SpecularModel {
    /// `spec_l` of this model: [`phong_specular`] or [`blinn_phong_specular`].
    pub fn specular(self, n: Vec3, l: Vec3, v: Vec3, ns: f64) -> f64 {
        match self {
            SpecularModel::Phong => phong_specular(n, l, v, ns),
            SpecularModel::BlinnPhong => blinn_phong_specular(n, l, v, ns),
        }
    }
}

/// The directions at a shaded point that the equation needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFrame {
    /// `N`: unit shading normal, flipped to the viewer's side.
    pub n: Vec3,
    /// `V` of the specular term: `−d` for the local viewer, `−forward` for the infinite one.
    pub v_specular: Vec3,
}

/// One light's share of the sum, kept as its two terms:
/// `f·s·c·Il·kd·max(N·L, 0)` and `f·s·c·Il·ks·spec`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerms {
    /// `f·s·c·Il·kd·max(N·L, 0)`.
    pub diffuse: Color,
    /// `f·s·c·Il·ks·spec`.
    pub specular: Color,
}

/// The contribution of one light to a point:
///
/// ```text
/// f·s·c·Il·( kd·max(N·L, 0) + ks·spec )
/// ```
///
/// `shadow` is `s` (1 lit, 0 blocked); `f`, `c`, `Il` and `L` come from `incidence`. A light
/// behind the surface (`N·L ≤ 0`) adds nothing. `illum 1` materials drop the specular term;
/// `illum 0` materials take no light at all.
pub fn light_terms(
    material: &Material,
    frame: &SurfaceFrame,
    incidence: &Incidence,
    shadow: f64,
    model: SpecularModel,
) -> LightTerms {
    let n = frame.n;
    let l = incidence.to_light;
    if n.dot(l) <= 0.0 || material.illumination == Illumination::ColorOnly {
        return LightTerms::default();
    }
    let arriving = incidence.attenuation * shadow * incidence.cone * incidence.intensity;
    let diffuse = arriving * material.kd * lambert(n, l);
    // With ks = 0 the term is 0 whatever spec is, so the power is not computed.
    let specular = match material.illumination {
        Illumination::Full if material.ks != Color::ZERO => {
            let spec = model.specular(n, l, frame.v_specular, material.ns);
            // spec = 0 (a gate failed) adds nothing. Skipping the product also keeps
            // Il·ks = ∞ (huge but valid coefficients) from turning into ∞·0 = NaN.
            if spec > 0.0 {
                arriving * material.ks * spec
            } else {
                Color::ZERO
            }
        }
        _ => Color::ZERO,
    };
    LightTerms {
        diffuse: saturate(diffuse),
        specular: saturate(specular),
    }
}

/// `color` with every channel beyond the largest finite `f64` brought back to it.
///
/// Valid scenes may hold coefficients and intensities up to `f64::MAX`, whose products
/// overflow. A term that saturates instead of becoming infinite can still be multiplied by a
/// zero weight (a Gouraud corner, a zero `kr` channel) without giving `∞·0 = NaN`.
pub fn saturate(color: Color) -> Color {
    color.min(Color::splat(f64::MAX))
}

/// The terms of the equation at one point, kept apart so that each can be shown on its own.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms {
    /// `ke`.
    pub emission: Color,
    /// `ka·Ia`.
    pub ambient: Color,
    /// `Σ_l f·s·c·Il·kd·max(N·L, 0)`.
    pub diffuse: Color,
    /// `Σ_l f·s·c·Il·ks·spec`.
    pub specular: Color,
    /// `kr·I_mirror`.
    pub mirror: Color,
}

impl Terms {
    /// The start of the sum at a point: `ke + ka·Ia`, with no light yet.
    ///
    /// An `illum 0` material is "colour only": `I = kd`, carried in the emission slot.
    pub fn unlit(material: &Material, ambient_intensity: Color) -> Self {
        match material.illumination {
            Illumination::ColorOnly => Self {
                emission: material.kd,
                ..Self::default()
            },
            _ => Self {
                emission: material.ke,
                ambient: material.ka * ambient_intensity,
                ..Self::default()
            },
        }
    }

    /// Adds one light's terms to the sum.
    pub fn add_light(&mut self, light: LightTerms) {
        self.diffuse += light.diffuse;
        self.specular += light.specular;
    }

    /// `I = ke + ka·Ia + Σ(diffuse + specular) + kr·I_mirror`, unclamped but finite: a sum
    /// beyond the largest finite `f64` saturates there (see [`saturate`]).
    pub fn total(&self) -> Color {
        saturate(self.emission + self.ambient + self.diffuse + self.specular + self.mirror)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_1_SQRT_2;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn reflect_mirrors_about_the_normal() {
        // L at 45° in the xy-plane: R = 2(N·L)N − L = 2·(1/√2)·(0,1,0) − (1/√2,1/√2,0).
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let r = reflect(l, Vec3::Y);
        assert!((r - Vec3::new(-FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0)).length() < 1e-15);
    }

    #[test]
    fn lambert_is_the_cosine_and_never_negative() {
        // N·L = cos 60° = 0.5.
        let l = Vec3::new(3f64.sqrt() / 2.0, 0.5, 0.0);
        assert!(close(lambert(Vec3::Y, l), 0.5));
        assert_eq!(lambert(Vec3::Y, -Vec3::Y), 0.0);
    }

    #[test]
    fn phong_peaks_where_v_is_the_reflection_of_l() {
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = reflect(l, Vec3::Y);
        assert!(close(phong_specular(Vec3::Y, l, v, 50.0), 1.0));
    }

    #[test]
    fn phong_is_the_power_of_v_dot_r() {
        // L straight above: R = N = (0,1,0). V at 60° from N: V·R = 0.5, (0.5)^3 = 0.125.
        let v = Vec3::new(3f64.sqrt() / 2.0, 0.5, 0.0);
        assert!(close(phong_specular(Vec3::Y, Vec3::Y, v, 3.0), 0.125));
    }

    #[test]
    fn phong_is_gated_by_n_dot_l_even_when_v_dot_r_is_positive() {
        // L below the surface: N·L < 0, although V = R would give V·R = 1.
        let l = Vec3::new(1.0, -0.2, 0.0).normalize();
        let v = reflect(l, Vec3::Y);
        assert!(v.dot(reflect(l, Vec3::Y)) > 0.99);
        assert_eq!(phong_specular(Vec3::Y, l, v, 1.0), 0.0);
    }

    #[test]
    fn phong_is_gated_by_v_dot_r() {
        // L at 45° on the +x side, V at 45° on the same side: R = (−1,1,0)/√2, V·R = 0.
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert_eq!(phong_specular(Vec3::Y, l, l, 1.0), 0.0);
        // V even lower on the light's side: V·R < 0.
        let v = Vec3::new(1.0, 0.1, 0.0).normalize();
        assert_eq!(phong_specular(Vec3::Y, l, v, 1.0), 0.0);
    }

    #[test]
    fn blinn_phong_is_the_power_of_n_dot_h() {
        // L = (1,1,0)/√2, V = (0,1,0): H = (L+V)/|L+V| has N·H = cos 22.5° = 0.9238795.
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let cos_22_5 = (std::f64::consts::PI / 8.0).cos();
        assert!(close(
            blinn_phong_specular(Vec3::Y, l, Vec3::Y, 2.0),
            cos_22_5 * cos_22_5
        ));
        // cos²(22.5°) = (1 + cos 45°)/2 = 0.8535534.
        assert!(close(cos_22_5 * cos_22_5, (1.0 + FRAC_1_SQRT_2) / 2.0));
    }

    #[test]
    fn blinn_phong_is_zero_when_l_is_opposite_v() {
        let l = Vec3::new(0.6, 0.8, 0.0);
        assert_eq!(halfway(l, -l), None);
        assert_eq!(blinn_phong_specular(Vec3::Y, l, -l, 1.0), 0.0);
    }

    #[test]
    fn blinn_phong_is_gated_by_n_dot_l() {
        let l = Vec3::new(1.0, -0.1, 0.0).normalize();
        assert_eq!(blinn_phong_specular(Vec3::Y, l, Vec3::Y, 1.0), 0.0);
    }

    #[test]
    fn blinn_phong_is_gated_by_n_dot_h() {
        // L just above the horizon, V far below it: L+V points below, N·H < 0.
        let l = Vec3::new(1.0, 0.01, 0.0).normalize();
        let v = Vec3::new(-1.0, -0.9, 0.0).normalize();
        assert!(halfway(l, v).unwrap().dot(Vec3::Y) < 0.0);
        assert_eq!(blinn_phong_specular(Vec3::Y, l, v, 1.0), 0.0);
    }

    #[test]
    fn phong_and_blinn_phong_agree_when_l_v_and_n_coincide() {
        assert_eq!(phong_specular(Vec3::Y, Vec3::Y, Vec3::Y, 7.0), 1.0);
        assert_eq!(blinn_phong_specular(Vec3::Y, Vec3::Y, Vec3::Y, 7.0), 1.0);
    }

    fn incidence(l: Vec3, intensity: Color) -> Incidence {
        Incidence {
            to_light: l,
            distance: 1.0,
            attenuation: 1.0,
            cone: 1.0,
            intensity,
        }
    }

    fn plastic() -> Material {
        Material {
            ks: Color::splat(0.5),
            ns: 2.0,
            ..Material::diffuse(Color::new(0.8, 0.4, 0.2))
        }
    }

    #[test]
    fn one_light_adds_kd_cos_plus_ks_spec_scaled_by_il() {
        // N = V = (0,1,0), L at 60° from N: N·L = 0.5, R = (−√3/2, 0.5, 0), V·R = 0.5.
        // diffuse = Il·kd·0.5 = 0.5·(0.8,0.4,0.2)·0.5 = (0.2, 0.1, 0.05)
        // specular = Il·ks·0.5² = 0.5·0.5·0.25 = 0.0625
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let l = Vec3::new(3f64.sqrt() / 2.0, 0.5, 0.0);
        let terms = light_terms(
            &plastic(),
            &frame,
            &incidence(l, Color::splat(0.5)),
            1.0,
            SpecularModel::Phong,
        );
        assert!((terms.diffuse - Color::new(0.2, 0.1, 0.05)).length() < 1e-15);
        assert!((terms.specular - Color::splat(0.0625)).length() < 1e-15);
    }

    #[test]
    fn a_shadowed_light_adds_nothing() {
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let terms = light_terms(
            &plastic(),
            &frame,
            &incidence(Vec3::Y, Color::ONE),
            0.0,
            SpecularModel::Phong,
        );
        assert_eq!(terms, LightTerms::default());
    }

    #[test]
    fn a_light_behind_the_surface_adds_nothing() {
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let l = Vec3::new(0.0, -1.0, 0.0);
        let terms = light_terms(
            &plastic(),
            &frame,
            &incidence(l, Color::ONE),
            1.0,
            SpecularModel::BlinnPhong,
        );
        assert_eq!(terms, LightTerms::default());
        // N·L = 0 exactly (grazing) adds nothing either.
        let grazing = light_terms(
            &plastic(),
            &frame,
            &incidence(Vec3::X, Color::ONE),
            1.0,
            SpecularModel::Phong,
        );
        assert_eq!(grazing, LightTerms::default());
    }

    #[test]
    fn attenuation_and_cone_scale_both_terms() {
        // N = L = V: diffuse = kd, specular = ks; scaled by f·c = 0.5·0.25 = 0.125.
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let mut arriving = incidence(Vec3::Y, Color::ONE);
        arriving.attenuation = 0.5;
        arriving.cone = 0.25;
        let terms = light_terms(&plastic(), &frame, &arriving, 1.0, SpecularModel::Phong);
        assert!((terms.diffuse - Color::new(0.1, 0.05, 0.025)).length() < 1e-15);
        assert!((terms.specular - Color::splat(0.0625)).length() < 1e-15);
    }

    #[test]
    fn rgb_coefficients_multiply_per_channel() {
        let material = Material {
            ks: Color::new(1.0, 0.5, 0.0),
            ns: 1.0,
            ..Material::diffuse(Color::new(0.2, 0.4, 0.6))
        };
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let terms = light_terms(
            &material,
            &frame,
            &incidence(Vec3::Y, Color::new(1.0, 0.5, 0.25)),
            1.0,
            SpecularModel::Phong,
        );
        // diffuse = Il·kd = (0.2, 0.2, 0.15); specular = Il·ks = (1, 0.25, 0).
        assert!((terms.diffuse - Color::new(0.2, 0.2, 0.15)).length() < 1e-15);
        assert!((terms.specular - Color::new(1.0, 0.25, 0.0)).length() < 1e-15);
    }

    #[test]
    fn the_sum_starts_with_emission_and_ambient() {
        let material = Material {
            ke: Color::splat(0.1),
            ..Material::diffuse(Color::new(0.5, 0.25, 1.0))
        };
        // ka defaults to kd: ka·Ia = (0.5, 0.25, 1)·0.2 = (0.1, 0.05, 0.2); + ke.
        let terms = Terms::unlit(&material, Color::splat(0.2));
        assert!((terms.total() - Color::new(0.2, 0.15, 0.3)).length() < 1e-15);
    }

    #[test]
    fn illum_0_is_colour_only_and_illum_1_has_no_specular() {
        let frame = SurfaceFrame {
            n: Vec3::Y,
            v_specular: Vec3::Y,
        };
        let colour_only = Material {
            illumination: Illumination::ColorOnly,
            ..plastic()
        };
        assert_eq!(
            Terms::unlit(&colour_only, Color::ONE).total(),
            colour_only.kd
        );
        let lit = light_terms(
            &colour_only,
            &frame,
            &incidence(Vec3::Y, Color::ONE),
            1.0,
            SpecularModel::Phong,
        );
        assert_eq!(lit, LightTerms::default());
        let no_specular = Material {
            illumination: Illumination::NoSpecular,
            ..plastic()
        };
        let lit = light_terms(
            &no_specular,
            &frame,
            &incidence(Vec3::Y, Color::ONE),
            1.0,
            SpecularModel::Phong,
        );
        assert_eq!(lit.specular, Color::ZERO);
        assert_eq!(lit.diffuse, no_specular.kd);
    }
}
