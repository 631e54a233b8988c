//! The light model in f64, exactly as `docs/lighting.md` states it, and sRGB encoding.
//!
//! Keep in sync with `shaders/phong.wgsl`: the reference renderer calls [`shade`] and the shader
//! evaluates the same steps in f32.

use glam::DVec3;

use crate::scene::components::LightKind;
use crate::scene::view::LightView;

/// Smallest attenuation denominator: keeps a light at distance 0 finite (see `docs/lighting.md`).
pub const ATTENUATION_DENOMINATOR_MIN: f64 = 1e-6;

/// Where the GPU's per-pixel sums of light terms (diffuse with ambient, and specular) stop
/// growing: every term is finite in f32 (a radiance of at most 1e15 over the denominator's floor
/// 1e-6, times a material value of at most 1e15), but a sum over hundreds of lights is not.
/// Kept so, the colour `emissive + surface x sum + specular` stays below [`RADIANCE_MAX`].
pub const LIGHT_SUM_MAX: f64 = 1e22;

/// The largest colour either renderer writes, per channel (`1e15 + 1e15 x LIGHT_SUM_MAX + LIGHT_SUM_MAX`
/// rounded up): the reference clamps its colour here so every output, f32 EXR included, is
/// finite. Any colour near either bound is thousands of times past white: an 8-bit pixel is 255
/// in both renderers (docs/robustness.md).
pub const RADIANCE_MAX: f64 = 2e37;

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

/// One light's part of the colour at a point, and the quantities it came from: what the probe
/// (`lantern probe`, the editor's probe) shows, and what [`shade_with_shadows`] sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerms {
    /// The light reaches the point (a spot's cone holds it); otherwise every term is zero.
    pub reaches: bool,
    /// `L.n` (unclamped), and `R.e` (unclamped; 0 where `L.n <= 0`, as no highlight is drawn).
    pub n_dot_l: f64,
    pub r_dot_e: f64,
    /// Distance to the light (`None` for a directional light).
    pub distance: Option<f64>,
    /// `1 / (k_c + k_l d + k_q d^2)` (1 for a directional light).
    pub attenuation: f64,
    /// `(-L.d)^f` for a spot light (1 for the others; 0 outside the cone).
    pub spot_factor: f64,
    /// A surface blocks the light here: only its ambient term is added.
    pub shadowed: bool,
    /// `c_l k_a`, `c_l k_d max(L.n, 0)` and `c_l k_s max(R.e, 0)^p`, with `c_l` the light's
    /// colour arriving here (attenuation and spot factor applied); linear RGB.
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
}

impl LightTerms {
    /// The light's whole part: `ambient + diffuse + specular`, added in that order.
    pub fn total(&self) -> DVec3 {
        self.ambient + self.diffuse + self.specular
    }
}

/// Light `light`'s terms at point `p` with unit (or zero) normal `n`, seen along unit `e`;
/// `in_shadow(l)` says whether the light, arriving along `l`, is blocked, and is asked only for
/// a light with shadows on where `L.n > 0` and the light reaches `p`.
pub fn light_terms(
    material: &Material,
    light: &LightView,
    p: DVec3,
    n: DVec3,
    e: DVec3,
    in_shadow: impl FnOnce(DVec3) -> bool,
) -> LightTerms {
    let mut terms = LightTerms { attenuation: 1.0, spot_factor: 1.0, ..LightTerms::default() };
    if light.kind != LightKind::Directional {
        let d = (light.position - p).length();
        let denominator = light.constant + light.linear * d + light.quadratic * d * d;
        terms.distance = Some(d);
        terms.attenuation = 1.0 / denominator.max(ATTENUATION_DENOMINATOR_MIN);
    }
    let Some((l, radiance)) = incoming(light, p) else {
        terms.spot_factor = 0.0;
        return terms;
    };
    if let LightKind::Spot { exponent, .. } = light.kind {
        terms.spot_factor = pow_safe((-l).dot(light.direction).clamp(0.0, 1.0), exponent);
    }
    terms.reaches = true;
    let n_dot_l = n.dot(l);
    terms.n_dot_l = n_dot_l;
    terms.ambient = radiance * material.ambient;
    if n_dot_l > 0.0 && light.shadows && radiance != DVec3::ZERO && in_shadow(l) {
        terms.shadowed = true;
        return terms;
    }
    terms.diffuse = radiance * (material.diffuse * n_dot_l.max(0.0));
    if n_dot_l > 0.0 {
        let r = 2.0 * n_dot_l * n - l;
        terms.r_dot_e = r.dot(e);
        terms.specular = radiance * (material.specular * pow_safe(terms.r_dot_e.max(0.0), material.shininess));
    }
    terms
}

/// [`shade`] with shadows: `in_shadow(i, light, l)` says whether light `i`, arriving along `l`,
/// is blocked at `p`; it is asked only for lights with shadows on, where `L.n > 0` and the
/// light reaches `p`. A blocked light adds its ambient term only (`docs/lighting.md`). The sum
/// is of each light's [`LightTerms::total`], in the lights' order, so a probe's terms add up to
/// exactly this colour.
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
        let terms = light_terms(material, light, p, n, e, |l| in_shadow(i, light, l));
        if terms.reaches {
            color += terms.total();
        }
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

/// The linear sRGB colour of a black body at `kelvin` (clamped to 1000 to 40,000 K), scaled so
/// its brightest channel is 1: Planck's law integrated over 380 to 780 nm against the CIE 1931
/// observer (the multi-lobe fit of Wyman, Sloan and Shirley 2013), then XYZ to linear sRGB (D65).
pub fn blackbody_linear_rgb(kelvin: f64) -> DVec3 {
    let t = if kelvin.is_finite() { kelvin.clamp(1000.0, 40_000.0) } else { 6500.0 };
    let lobe = |lambda: f64, mu: f64, below: f64, above: f64| {
        let s = if lambda < mu { below } else { above };
        (-0.5 * ((lambda - mu) / s).powi(2)).exp()
    };
    // Second radiation constant hc/k, in nm K.
    let c2 = 1.438_776_9e7;
    let mut xyz = DVec3::ZERO;
    let mut lambda = 380.0;
    while lambda <= 780.0 {
        let x = 1.056 * lobe(lambda, 599.8, 37.9, 31.0) + 0.362 * lobe(lambda, 442.0, 16.0, 26.7)
            - 0.065 * lobe(lambda, 501.1, 20.4, 26.2);
        let y = 0.821 * lobe(lambda, 568.8, 46.9, 40.5) + 0.286 * lobe(lambda, 530.9, 16.3, 31.1);
        let z = 1.217 * lobe(lambda, 437.0, 11.8, 36.0) + 0.681 * lobe(lambda, 459.0, 26.0, 13.8);
        let planck = lambda.powi(-5) / ((c2 / (lambda * t)).exp() - 1.0);
        xyz += DVec3::new(x, y, z) * planck;
        lambda += 5.0;
    }
    let rgb = DVec3::new(
        3.240_454_2 * xyz.x - 1.537_138_5 * xyz.y - 0.498_531_4 * xyz.z,
        -0.969_266_0 * xyz.x + 1.876_010_8 * xyz.y + 0.041_556_0 * xyz.z,
        0.055_643_4 * xyz.x - 0.204_025_9 * xyz.y + 1.057_225_2 * xyz.z,
    )
    .max(DVec3::ZERO);
    let peak = rgb.max_element();
    if peak > 0.0 { rgb / peak } else { DVec3::ONE }
}

#[cfg(test)]
mod blackbody_tests {
    use super::blackbody_linear_rgb;

    #[test]
    fn black_bodies_run_from_red_through_white_to_blue() {
        let candle = blackbody_linear_rgb(1900.0);
        assert!(candle.x == 1.0 && candle.z < 0.05, "{candle}");
        let daylight = blackbody_linear_rgb(6504.0);
        assert!(daylight.min_element() > 0.85, "near D65 white: {daylight}");
        let sky = blackbody_linear_rgb(12_000.0);
        assert!(sky.z == 1.0 && sky.x < 0.8, "{sky}");
        // Warmer is redder, all along.
        let mut last = 0.0;
        for k in [2000.0, 3000.0, 4000.0, 5000.0, 6000.0] {
            let c = blackbody_linear_rgb(k);
            assert!(c.z / c.x > last, "{k} K: {c}");
            last = c.z / c.x;
        }
    }
}
