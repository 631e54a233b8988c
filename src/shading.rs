//! The light model in f64, exactly as `docs/lighting.md` states it, and sRGB encoding.
//!
//! Keep in sync with `shaders/phong.wgsl`: the reference renderer calls [`shade`] and the shader
//! evaluates the same steps in f32.

use glam::DVec3;

use crate::scene::components::LightKind;
use crate::scene::view::LightView;

/// Smallest attenuation denominator: keeps a light at distance 0 finite (see `docs/lighting.md`).
pub const ATTENUATION_DENOMINATOR_MIN: f64 = 1e-6;

/// Phong material as the model sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    pub shininess: f64,
}

/// `x^p` for `x >= 0` with `0^0 = 1`; a non-positive base gives 0 for `p > 0`.
pub fn pow_safe(x: f64, p: f64) -> f64 {
    if p == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(p)
    }
}

/// Unit vector towards the light and the light's colour arriving at `p` (attenuation and spot
/// factor applied), or `None` where a spot light does not reach.
pub fn incoming(light: &LightView, p: DVec3) -> Option<(DVec3, DVec3)> {
    if light.kind == LightKind::Directional {
        return Some((-light.direction, light.color));
    }
    let to_light = light.position - p;
    let d = to_light.length();
    let l = to_light.normalize_or_zero();
    let denominator = light.constant + light.linear * d + light.quadratic * d * d;
    let mut radiance = light.color / denominator.max(ATTENUATION_DENOMINATOR_MIN);
    if let LightKind::Spot { cutoff_deg, exponent } = light.kind {
        let cos_angle = (-l).dot(light.direction);
        if cos_angle <= cos_cutoff(cutoff_deg) {
            return None;
        }
        radiance *= pow_safe(cos_angle.clamp(0.0, 1.0), exponent);
    }
    Some((l, radiance))
}

/// `cos(cutoff)`, exact at the ends (cos 90 deg = 0, cos 180 deg = -1).
pub fn cos_cutoff(cutoff_deg: f64) -> f64 {
    if cutoff_deg == 90.0 {
        0.0
    } else if cutoff_deg >= 180.0 {
        -1.0
    } else {
        cutoff_deg.to_radians().cos()
    }
}

/// The colour at point `p` with unit (or zero) normal `n`, seen along unit `e` (towards the eye):
/// `sum_i c_li (k_d max(L.n, 0) + k_s max(R.e, 0)^p + k_a)`, specular only where `L.n > 0`.
pub fn shade(material: &Material, lights: &[LightView], p: DVec3, n: DVec3, e: DVec3) -> DVec3 {
    shade_with_shadows(material, lights, p, n, e, |_, _, _| false)
}

/// Relative offset of a shadow ray's origin (see [`shadow_ray`]): 2^-12 of the distance from
/// the camera to the shaded point.
pub const SHADOW_OFFSET_RELATIVE: f64 = 1.0 / 4096.0;

/// The shadow ray from point `p` with normal `n` (unit, facing the light's side) towards a light
/// whose unit direction from `p` is `l`: the origin is moved off the surface along `n` by
/// [`SHADOW_OFFSET_RELATIVE`] times `|p - camera|`, so the surface cannot shadow itself through
/// rounding (at 1e7 from the origin too: both renderers work relative to the camera), and the
/// ray runs from there to the light's position (`t` in `[0, 1)` of `light - origin`), or along
/// `l` without end for a directional light. Returns the origin, the direction and the largest `t`.
pub fn shadow_ray(light: &LightView, p: DVec3, n: DVec3, l: DVec3, camera: DVec3) -> (DVec3, DVec3, f64) {
    let origin = p + n * (SHADOW_OFFSET_RELATIVE * (p - camera).length());
    if light.kind == LightKind::Directional {
        (origin, l, f64::INFINITY)
    } else {
        (origin, light.position - origin, 1.0)
    }
}

/// [`shade`] with shadows: `in_shadow(i, light, l)` says whether light `i`, arriving along `l`,
/// is blocked at `p`; it is asked only for lights with shadows on, where `L.n > 0` and the
/// light reaches `p`. A blocked light adds its ambient term only (`docs/lighting.md`).
pub fn shade_with_shadows(
    material: &Material,
    lights: &[LightView],
    p: DVec3,
    n: DVec3,
    e: DVec3,
    mut in_shadow: impl FnMut(usize, &LightView, DVec3) -> bool,
) -> DVec3 {
    let mut color = DVec3::ZERO;
    for (i, light) in lights.iter().enumerate() {
        let Some((l, radiance)) = incoming(light, p) else {
            continue;
        };
        let n_dot_l = n.dot(l);
        if n_dot_l > 0.0 && light.shadows && radiance != DVec3::ZERO && in_shadow(i, light, l) {
            color += radiance * material.ambient;
            continue;
        }
        let specular = if n_dot_l > 0.0 {
            let r = 2.0 * n_dot_l * n - l;
            material.specular * pow_safe(r.dot(e).max(0.0), material.shininess)
        } else {
            DVec3::ZERO
        };
        color += radiance * (material.diffuse * n_dot_l.max(0.0) + specular + material.ambient);
    }
    color
}

/// Linear to sRGB-encoded, for a value already clamped to [0, 1].
pub fn linear_to_srgb(linear: f64) -> f64 {
    if linear <= 0.003_130_8 { 12.92 * linear } else { 1.055 * linear.powf(1.0 / 2.4) - 0.055 }
}

/// One linear channel to an 8-bit sRGB code: clamped to [0, 1], encoded, rounded. NaN gives 0.
pub fn linear_to_srgb8(linear: f64) -> u8 {
    if linear.is_nan() {
        return 0;
    }
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_matches_the_standard_table() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(0.5), 188);
        assert_eq!(linear_to_srgb8(0.215_860_5), 128);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f64::NAN), 0);
    }

    #[test]
    fn pow_safe_has_no_nan() {
        assert_eq!(pow_safe(0.0, 0.0), 1.0);
        assert_eq!(pow_safe(-0.5, 3.0), 0.0);
        assert_eq!(pow_safe(-0.5, 0.0), 1.0);
        assert!((pow_safe(0.5, 2.0) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn cutoff_ends_are_exact() {
        assert_eq!(cos_cutoff(90.0), 0.0);
        assert_eq!(cos_cutoff(180.0), -1.0);
        assert!((cos_cutoff(60.0) - 0.5).abs() < 1e-15);
    }
}
