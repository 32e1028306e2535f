//! Light sources: point, directional and spot lights (SPEC §1).
//!
//! A light answers one question for a surface point `p`: from which direction `L` does its
//! light arrive, from how far, and how much of its intensity `Il` is left after attenuation
//! `f` and the spot cone `c`. Whether something blocks it (the shadow factor `s`) is the
//! renderer's question, because only the scene knows its surfaces.

use crate::color::Color;
use crate::math::Vec3;

/// One light of the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Light from a position, in every direction.
    Point(PointLight),
    /// The lecture's "far-away light": the same direction `L` everywhere, no attenuation.
    Directional(DirectionalLight),
    /// A point light restricted to a cone about an axis.
    Spot(SpotLight),
}

/// A point light at `position`.
#[derive(Clone, Debug, PartialEq)]
pub struct PointLight {
    /// `p_s`, the light's position.
    pub position: Vec3,
    /// `Il`, per channel.
    pub intensity: Color,
    /// Fall-off with distance.
    pub attenuation: Attenuation,
    /// Whether this light casts shadows.
    pub shadows: bool,
}

/// A light infinitely far away, arriving along `direction` everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionalLight {
    /// The unit direction the light travels (so `L = −direction`).
    pub direction: Vec3,
    /// `Il`, per channel.
    pub intensity: Color,
    /// Whether this light casts shadows.
    pub shadows: bool,
}

/// A spot light: a point light whose light leaves only within `cutoff` of its axis.
#[derive(Clone, Debug, PartialEq)]
pub struct SpotLight {
    /// `p_s`, the light's position.
    pub position: Vec3,
    /// `D`, the unit axis of the cone (the way the light travels).
    pub direction: Vec3,
    /// Half-angle of the cone in degrees, in (0, 90].
    pub cutoff_degrees: f64,
    /// Fall-off towards the rim; 0 gives a hard-edged cone.
    pub exponent: f64,
    /// `Il`, per channel.
    pub intensity: Color,
    /// Fall-off with distance.
    pub attenuation: Attenuation,
    /// Whether this light casts shadows.
    pub shadows: bool,
}

/// The distance attenuation `[a0, a1, a2]` of point and spot lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// `a0`, constant.
    pub constant: f64,
    /// `a1`, times the distance.
    pub linear: f64,
    /// `a2`, times the squared distance.
    pub quadratic: f64,
}

impl Default for Attenuation {
    /// `[1, 0, 0]`: no fall-off.
    fn default() -> Self {
        Self {
            constant: 1.0,
            linear: 0.0,
            quadratic: 0.0,
        }
    }
}

impl Attenuation {
    /// The attenuation factor at distance `d`:
    ///
    /// ```text
    /// f = min(1, 1 / (a0 + a1·d + a2·d²))
    /// ```
    ///
    /// With all three coefficients zero the denominator is 0 and `f = min(1, ∞) = 1`.
    pub fn factor(&self, d: f64) -> f64 {
        // The default `[1, 0, 0]` gives exactly 1 at any finite distance; most lights have
        // it, and a division per light and point is worth skipping.
        if *self == Self::default() {
            return 1.0;
        }
        let denominator = self.constant + self.linear * d + self.quadratic * d * d;
        (1.0 / denominator).min(1.0)
    }
}

/// How one light reaches one surface point, before shadows and before the surface is consulted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incidence {
    /// `L`: unit vector from the point towards the light.
    pub to_light: Vec3,
    /// `d`: distance to the light (`f64::INFINITY` for a directional light).
    pub distance: f64,
    /// `f`: the attenuation factor.
    pub attenuation: f64,
    /// `c`: the spot cone factor (1 for point and directional lights).
    pub cone: f64,
    /// `Il`.
    pub intensity: Color,
}

impl Light {
    /// `L`, `d`, `f`, `c` and `Il` of this light at the point `p`.
    ///
    /// Returns `None` when `p` is exactly at the light's position: `L` is undefined there,
    /// and the light adds nothing.
    pub fn incidence(&self, p: Vec3) -> Option<Incidence> {
        match self {
            Light::Point(light) => {
                let (to_light, distance) = direction_and_distance(p, light.position)?;
                Some(Incidence {
                    to_light,
                    distance,
                    attenuation: light.attenuation.factor(distance),
                    cone: 1.0,
                    intensity: light.intensity,
                })
            }
            Light::Directional(light) => Some(Incidence {
                to_light: -light.direction,
                distance: f64::INFINITY,
                attenuation: 1.0,
                cone: 1.0,
                intensity: light.intensity,
            }),
            Light::Spot(light) => {
                let (to_light, distance) = direction_and_distance(p, light.position)?;
                Some(Incidence {
                    to_light,
                    distance,
                    attenuation: light.attenuation.factor(distance),
                    cone: light.cone(to_light),
                    intensity: light.intensity,
                })
            }
        }
    }

    /// Whether this light casts shadows (the per-light `shadows` key).
    pub fn casts_shadows(&self) -> bool {
        match self {
            Light::Point(light) => light.shadows,
            Light::Directional(light) => light.shadows,
            Light::Spot(light) => light.shadows,
        }
    }

    /// Where the light is, for lights that have a position.
    pub fn position(&self) -> Option<Vec3> {
        match self {
            Light::Point(light) => Some(light.position),
            Light::Directional(_) => None,
            Light::Spot(light) => Some(light.position),
        }
    }

    /// A short name of the kind of light, as the scene file spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            Light::Point(_) => "point",
            Light::Directional(_) => "directional",
            Light::Spot(_) => "spot",
        }
    }
}

impl SpotLight {
    /// The cone factor for a point that sees the light in direction `to_light` (`L`):
    ///
    /// ```text
    /// c = (−L·D)^exponent   if −L·D ≥ cos(cutoff)
    ///   = 0                 otherwise
    /// ```
    ///
    /// With `exponent = 0` the cone is hard-edged: `c` is 1 inside, 0 outside.
    pub fn cone(&self, to_light: Vec3) -> f64 {
        let cos_angle = (-to_light).dot(self.direction);
        if cos_angle >= self.cutoff_degrees.to_radians().cos() {
            // −L·D ≤ 1 for unit vectors; capped at 1 so that rounding a few ulps above it
            // cannot be amplified past 1 by a large exponent.
            cos_angle.min(1.0).powf(self.exponent)
        } else {
            0.0
        }
    }
}

/// `L = (p_s − p)/|p_s − p|` and `d = |p_s − p|`; `None` when the two points coincide.
fn direction_and_distance(p: Vec3, light_position: Vec3) -> Option<(Vec3, f64)> {
    let offset = light_position - p;
    let distance = offset.length();
    (distance > 0.0).then(|| (offset / distance, distance))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point_light(position: Vec3, attenuation: Attenuation) -> Light {
        Light::Point(PointLight {
            position,
            intensity: Color::ONE,
            attenuation,
            shadows: true,
        })
    }

    #[test]
    fn attenuation_defaults_to_no_fall_off() {
        assert_eq!(Attenuation::default().factor(1000.0), 1.0);
    }

    #[test]
    fn attenuation_is_the_inverse_quadratic_capped_at_one() {
        let attenuation = Attenuation {
            constant: 1.0,
            linear: 0.5,
            quadratic: 0.25,
        };
        // d = 2: 1 + 0.5·2 + 0.25·4 = 3 → f = 1/3.
        assert!((attenuation.factor(2.0) - 1.0 / 3.0).abs() < 1e-15);
        // a0 = 0.5 alone would give 2: capped to 1.
        let strong = Attenuation {
            constant: 0.5,
            linear: 0.0,
            quadratic: 0.0,
        };
        assert_eq!(strong.factor(3.0), 1.0);
    }

    #[test]
    fn all_zero_attenuation_means_no_fall_off() {
        let zero = Attenuation {
            constant: 0.0,
            linear: 0.0,
            quadratic: 0.0,
        };
        assert_eq!(zero.factor(5.0), 1.0);
    }

    #[test]
    fn a_point_light_points_from_the_surface_to_the_light() {
        let light = point_light(Vec3::new(0.0, 3.0, 4.0), Attenuation::default());
        let incidence = light.incidence(Vec3::ZERO).unwrap();
        assert_eq!(incidence.distance, 5.0);
        assert!((incidence.to_light - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-15);
        assert_eq!(incidence.cone, 1.0);
    }

    #[test]
    fn a_point_light_attenuates_with_its_distance() {
        let light = point_light(
            Vec3::new(0.0, 0.0, 2.0),
            Attenuation {
                constant: 0.0,
                linear: 0.0,
                quadratic: 1.0,
            },
        );
        // d = 2: f = min(1, 1/4) = 0.25.
        assert_eq!(light.incidence(Vec3::ZERO).unwrap().attenuation, 0.25);
    }

    #[test]
    fn a_light_at_the_point_itself_adds_nothing() {
        let light = point_light(Vec3::ONE, Attenuation::default());
        assert_eq!(light.incidence(Vec3::ONE), None);
    }

    #[test]
    fn a_directional_light_has_the_same_direction_everywhere_and_no_attenuation() {
        let light = Light::Directional(DirectionalLight {
            direction: Vec3::new(0.0, -1.0, 0.0),
            intensity: Color::splat(0.4),
            shadows: true,
        });
        for p in [Vec3::ZERO, Vec3::new(100.0, -5.0, 3.0)] {
            let incidence = light.incidence(p).unwrap();
            assert_eq!(incidence.to_light, Vec3::Y);
            assert_eq!(incidence.attenuation, 1.0);
            assert_eq!(incidence.distance, f64::INFINITY);
        }
    }

    fn spot(cutoff_degrees: f64, exponent: f64) -> SpotLight {
        SpotLight {
            position: Vec3::new(0.0, 1.0, 0.0),
            direction: Vec3::new(0.0, -1.0, 0.0),
            cutoff_degrees,
            exponent,
            intensity: Color::ONE,
            attenuation: Attenuation::default(),
            shadows: true,
        }
    }

    #[test]
    fn a_hard_spot_is_one_inside_its_cone_and_zero_outside() {
        let light = spot(30.0, 0.0);
        // Straight below: −L·D = 1 ≥ cos 30° → c = 1^0 = 1.
        assert_eq!(light.cone(Vec3::Y), 1.0);
        // 45° off the axis: cos 45° = 0.707 < cos 30° = 0.866 → c = 0.
        let at_45 = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert_eq!(light.cone(at_45), 0.0);
    }

    #[test]
    fn a_soft_spot_falls_off_as_a_power_of_the_cosine() {
        let light = spot(60.0, 2.0);
        // 45° off the axis: −L·D = cos 45° = √½ ≥ cos 60° → c = (√½)² = 0.5.
        let at_45 = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert!((light.cone(at_45) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_spot_light_combines_cone_and_attenuation() {
        let mut light = spot(60.0, 1.0);
        light.attenuation = Attenuation {
            constant: 0.0,
            linear: 1.0,
            quadratic: 0.0,
        };
        let light = Light::Spot(light);
        // p = (1, 0, 0): L = (−1, 1, 0)/√2, d = √2, f = 1/√2, c = cos 45° = 1/√2.
        let incidence = light.incidence(Vec3::new(1.0, 0.0, 0.0)).unwrap();
        let half_sqrt2 = std::f64::consts::FRAC_1_SQRT_2;
        assert!((incidence.attenuation - half_sqrt2).abs() < 1e-15);
        assert!((incidence.cone - half_sqrt2).abs() < 1e-15);
    }
}
