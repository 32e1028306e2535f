//! Proptest strategies for the parts of a random valid scene: every value they give is
//! valid by construction (positive radii, unit directions, non-negative coefficients).
//! Where the tests differ (image sizes, exponents, how far lights may be), the range is a
//! parameter.

use std::ops::RangeInclusive;

use phong::camera::{Camera, Projection};
use phong::color::Color;
use phong::geometry::Shape;
use phong::light::{Attenuation, DirectionalLight, Light, PointLight, SpotLight};
use phong::material::{Illumination, Material};
use phong::math::Vec3;
use phong::scene::{Object, RenderSettings};
use phong::shading::{SpecularModel, Viewer};
use proptest::prelude::*;

/// A unit vector in any direction (drawn in the cube `[−1, 1]³`, too short ones left out).
pub fn unit_vector() -> impl Strategy<Value = Vec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_filter_map("too short to normalise", |v| {
        let v = Vec3::new(v.0, v.1, v.2);
        (v.length() > 0.1).then(|| v.normalize())
    })
}

/// A point in the cube `[−half_size, half_size)³`.
pub fn point_in(half_size: f64) -> impl Strategy<Value = Vec3> + Clone {
    prop::array::uniform3(-half_size..half_size).prop_map(Vec3::from_array)
}

/// A colour with channels in `[0, max)`.
pub fn color(max: f64) -> impl Strategy<Value = Color> {
    prop::array::uniform3(0.0..max).prop_map(Color::from_array)
}

/// A material with exponent `ns` drawn from `ns`; `kr` is zero unless `mirrors`.
pub fn random_material(
    mirrors: bool,
    ns: impl Strategy<Value = f64>,
) -> impl Strategy<Value = Material> {
    (
        prop::option::of(color(1.0)),
        color(1.0),
        color(1.0),
        ns,
        color(1.0),
        color(0.3),
    )
        .prop_map(move |(ka, kd, ks, ns, kr, ke)| Material {
            ka: ka.unwrap_or(kd),
            kd,
            ks,
            ns,
            kr: if mirrors { kr } else { Color::ZERO },
            ke,
            illumination: Illumination::Full,
        })
}

/// Attenuation `[a0, a1, a2]` in `[0, 2) × [0, 1) × [0, 0.5)`.
pub fn random_attenuation() -> impl Strategy<Value = Attenuation> {
    (0.0..2.0f64, 0.0..1.0f64, 0.0..0.5f64).prop_map(|(constant, linear, quadratic)| Attenuation {
        constant,
        linear,
        quadratic,
    })
}

/// A point, directional or spot light with intensity up to 1.5 per channel, placed by
/// `position` (so that callers can put lights inside objects or on surfaces), a spot's
/// exponent drawn from `spot_exponent`.
pub fn light_at(
    position: impl Strategy<Value = Vec3> + Clone,
    spot_exponent: impl Strategy<Value = f64>,
) -> impl Strategy<Value = Light> {
    prop_oneof![
        (
            position.clone(),
            color(1.5),
            random_attenuation(),
            any::<bool>()
        )
            .prop_map(|(position, intensity, attenuation, shadows)| {
                Light::Point(PointLight {
                    position,
                    intensity,
                    attenuation,
                    shadows,
                })
            }),
        (unit_vector(), color(1.5), any::<bool>()).prop_map(|(direction, intensity, shadows)| {
            Light::Directional(DirectionalLight {
                direction,
                intensity,
                shadows,
            })
        }),
        (
            position,
            unit_vector(),
            1.0..=90.0f64,
            spot_exponent,
            color(1.5),
            random_attenuation(),
            any::<bool>()
        )
            .prop_map(
                |(
                    position,
                    direction,
                    cutoff_degrees,
                    exponent,
                    intensity,
                    attenuation,
                    shadows,
                )| {
                    Light::Spot(SpotLight {
                        position,
                        direction,
                        cutoff_degrees,
                        exponent,
                        intensity,
                        attenuation,
                        shadows,
                    })
                }
            ),
    ]
}

/// A perspective camera of 20° to 120° or an orthographic one 1 to 8 units high.
pub fn random_projection() -> impl Strategy<Value = Projection> {
    prop_oneof![
        (20.0..120.0f64).prop_map(|fov_y_degrees| Projection::Perspective { fov_y_degrees }),
        (1.0..8.0f64).prop_map(|ortho_height| Projection::Orthographic { ortho_height }),
    ]
}

/// Render settings of a `width × height` image with `samples` per pixel, either model,
/// either viewer, shadows on or off and a background up to 1; `max_depth` is 0 to 3 when
/// `mirrors`, else 0.
pub fn random_settings(
    width: RangeInclusive<u32>,
    height: RangeInclusive<u32>,
    samples: RangeInclusive<u32>,
    mirrors: bool,
) -> impl Strategy<Value = RenderSettings> {
    (
        width,
        height,
        samples,
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        0..=3u32,
        color(1.0),
    )
        .prop_map(
            move |(width, height, samples, blinn, infinite, shadows, max_depth, background)| {
                RenderSettings {
                    width,
                    height,
                    samples,
                    model: if blinn {
                        SpecularModel::BlinnPhong
                    } else {
                        SpecularModel::Phong
                    },
                    viewer: if infinite {
                        Viewer::Infinite
                    } else {
                        Viewer::Local
                    },
                    shadows,
                    max_depth: if mirrors { max_depth } else { 0 },
                    background,
                    ..RenderSettings::default()
                }
            },
        )
}

/// A camera 4 to 8 units along +z from the origin, looking at it: `up = (0, 1, 0)` is never
/// along its view.
pub fn camera_towards_origin() -> impl Strategy<Value = Camera> {
    (-2.0..2.0f64, -2.0..2.0f64, 4.0..8.0f64, random_projection()).prop_map(
        |(x, y, z, projection)| {
            Camera::look_at(Vec3::new(x, y, z), Vec3::ZERO, Vec3::Y, projection)
                .expect("the camera looks mostly along −z")
        },
    )
}

/// The objects of `shapes`, each with the material its index picks among `materials`.
pub fn objects_of(shapes: Vec<(Shape, prop::sample::Index)>, materials: usize) -> Vec<Object> {
    shapes
        .into_iter()
        .map(|(shape, index)| Object {
            shape,
            material: index.index(materials),
        })
        .collect()
}
