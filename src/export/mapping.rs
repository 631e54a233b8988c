//! Lantern's Phong lights and materials as glTF's standard values (`docs/export.md` has the
//! tables): what maps exactly, what is fitted and how, and what is lost.

use std::f64::consts::PI;

use glam::DVec3;

use crate::elements::{Attenuation, Light, LightKind, PhongMaterial};

/// A `KHR_lights_punctual` light as written, with what it could not say exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    /// "directional", "point" or "spot".
    pub kind: &'static str,
    /// Linear RGB with its largest channel 1 (or white for a black light).
    pub color: [f64; 3],
    /// Candela (point, spot) or lux (directional), in a reader's physically based units.
    pub intensity: f64,
    /// `innerConeAngle`, `outerConeAngle` in radians (spot lights).
    pub cones: Option<[f64; 2]>,
    /// What the reader will see differently, one line each (empty: exact).
    pub approximations: Vec<String>,
}

/// The distances over which a light's falloff is fitted: from the light to the nearest and the
/// farthest point of the lit geometry's bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceSpan {
    pub near: f64,
    pub far: f64,
}

/// Samples of the falloff fit, spread evenly in log distance.
const FIT_SAMPLES: usize = 64;

/// `light` (with its world position) for a glTF reader. A physically based reader's Lambertian
/// diffuse is `albedo / pi` times the irradiance, where Phong's is `k_d` times it: the
/// intensity carries a factor pi, so `k_d` as the base colour gives the same diffuse picture.
pub fn light(light: &Light, span: Option<DistanceSpan>) -> GltfLight {
    let radiance = light.radiance();
    let peak = radiance.max_element();
    let color = if peak > 0.0 { (radiance / peak).to_array() } else { [1.0; 3] };
    let mut approximations = Vec::new();
    let muted = light.muted;
    if muted {
        approximations.push("muted: written with intensity 0 (its values are in extras.lantern)".to_owned());
    }
    let strength = if muted { 0.0 } else { PI * peak };
    let (kind, intensity, cones) = match light.kind {
        LightKind::Directional => ("directional", strength, None),
        LightKind::Point | LightKind::Spot { .. } => {
            let (factor, note) = inverse_square_factor(light.attenuation, span);
            approximations.extend(note);
            let kind = if matches!(light.kind, LightKind::Point) { "point" } else { "spot" };
            let cones = match light.kind {
                LightKind::Spot { cutoff_deg, exponent } => {
                    let (cones, notes) = spot_cones(cutoff_deg, exponent);
                    approximations.extend(notes);
                    Some(cones)
                }
                _ => None,
            };
            (kind, strength * factor, cones)
        }
    };
    GltfLight { kind, color, intensity, cones, approximations }
}

/// The factor `s` for which `s / d^2` stands for `1 / (k_c + k_l d + k_q d^2)`: exactly
/// `1 / k_q` where the attenuation is purely quadratic; otherwise the least-squares fit in log
/// space over `span` (the geometric mean of `d^2 / att(d)`), with the largest ratio of the two
/// over the span as a note. Without a span (nothing lit), the fit runs over 0.1 to 100.
pub fn inverse_square_factor(attenuation: Attenuation, span: Option<DistanceSpan>) -> (f64, Option<String>) {
    let Attenuation { constant, linear, quadratic } = attenuation;
    if constant == 0.0 && linear == 0.0 && quadratic > 0.0 {
        return (1.0 / quadratic, None);
    }
    let span = span.unwrap_or(DistanceSpan { near: 0.1, far: 100.0 });
    let far = span.far.max(1e-6);
    let near = span.near.clamp(far * 1e-3, far);
    let denominator = |d: f64| constant + linear * d + quadratic * d * d;
    let samples: Vec<f64> = (0..FIT_SAMPLES)
        .map(|i| near * (far / near).powf(i as f64 / (FIT_SAMPLES - 1) as f64))
        .filter(|d| denominator(*d) > 0.0)
        .collect();
    if samples.is_empty() {
        return (0.0, Some("attenuation is infinite at every lit distance: written with intensity 0".to_owned()));
    }
    let log_mean = samples.iter().map(|d| (d * d / denominator(*d)).ln()).sum::<f64>() / samples.len() as f64;
    let factor = log_mean.exp();
    let worst = samples
        .iter()
        .map(|d| {
            let ratio = factor / (d * d) * denominator(*d);
            ratio.max(1.0 / ratio)
        })
        .fold(1.0, f64::max);
    let note = format!(
        "falloff 1/({constant} + {linear} d + {quadratic} d^2) fitted by inverse square over d = {near:.3} to \
         {far:.3}: up to {worst:.3}x off at the ends",
    );
    (factor, Some(note))
}

/// glTF's cone falloff at `cos_angle` for the cone angles (the format's sample implementation:
/// the square of the linear step from the outer to the inner cone's cosine).
pub fn gltf_cone_falloff(cos_angle: f64, inner: f64, outer: f64) -> f64 {
    let (cos_inner, cos_outer) = (inner.cos(), outer.cos());
    let t = ((cos_angle - cos_outer) / (cos_inner - cos_outer).max(1e-12)).clamp(0.0, 1.0);
    t * t
}

/// The largest outer cone angle the file can hold: the f32 just below 90 degrees (the f32
/// nearest pi/2 is above it, and the validator refuses that).
pub const MAX_OUTER_CONE: f64 = 1.570_796_251_296_997;

/// Inner and outer cone angles for a spot of `cutoff_deg` and exponent `f`: the outer angle
/// is the cutoff (at most 90 degrees, the format's limit), the inner the one whose glTF
/// falloff is nearest `cos(angle)^f` in least squares over the cone (searched on a grid of a
/// thousand angles, always below the outer: the validator refuses equal angles).
pub fn spot_cones(cutoff_deg: f64, exponent: f64) -> ([f64; 2], Vec<String>) {
    let mut notes = Vec::new();
    let mut outer = cutoff_deg.to_radians();
    if outer > MAX_OUTER_CONE {
        notes.push(format!("cutoff {cutoff_deg} degrees is past the format's 90: written as 90"));
        outer = MAX_OUTER_CONE;
    }
    let angles: Vec<f64> = (0..=200).map(|i| outer * f64::from(i) / 200.0).collect();
    let error = |inner: f64| {
        angles.iter().map(|a| (a.cos().powf(exponent) - gltf_cone_falloff(a.cos(), inner, outer)).powi(2)).sum::<f64>()
    };
    let highest = outer * 0.999;
    let (inner, err) = (0..1000)
        .map(|i| highest * f64::from(i) / 999.0)
        .map(|inner| (inner, error(inner)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0.0, 0.0));
    let rms = (err / angles.len() as f64).sqrt();
    notes.push(format!(
        "cone falloff cos^{exponent} fitted by the format's smooth edge (inner {:.2} degrees): {rms:.3} rms over the cone",
        inner.to_degrees()
    ));
    ([inner, outer], notes)
}

/// A material as glTF's metallic-roughness values (`KHR_materials_specular` for `k_s`).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfMaterial {
    pub base_color: [f64; 3],
    pub roughness: f64,
    pub specular_color: [f64; 3],
    /// Emissive colour with its largest channel at most 1, and the strength it is scaled by
    /// (`KHR_materials_emissive_strength` where above 1).
    pub emissive: [f64; 3],
    pub emissive_strength: f64,
    pub approximations: Vec<String>,
}

/// The roughness whose highlight the importer maps back to `shininess`: the inverse of
/// `import::gltf::shininess_from_roughness` (`p = (2 / alpha^2 - 2) / 4`, `alpha = r^2`).
pub fn roughness_from_shininess(shininess: f64) -> f64 {
    let alpha = (2.0 / (4.0 * shininess.max(0.0) + 2.0)).sqrt();
    alpha.sqrt().clamp(0.0, 1.0)
}

pub fn material(material: &PhongMaterial) -> GltfMaterial {
    let mut approximations = Vec::new();
    let clamp = |c: DVec3, what: &str, notes: &mut Vec<String>| {
        if c.max_element() > 1.0 {
            notes.push(format!("{what} {c} is above 1: clamped"));
        }
        c.clamp(DVec3::ZERO, DVec3::ONE).to_array()
    };
    let base_color = clamp(material.diffuse, "k_d", &mut approximations);
    let specular_color = clamp(material.specular, "k_s", &mut approximations);
    if material.ambient != DVec3::ZERO {
        approximations.push("k_a has no place in glTF: kept in extras.lantern only".to_owned());
    }
    let peak = material.emissive.max_element();
    let (emissive, emissive_strength) =
        if peak > 1.0 { ((material.emissive / peak).to_array(), peak) } else { (material.emissive.to_array(), 1.0) };
    GltfMaterial {
        base_color,
        roughness: roughness_from_shininess(material.shininess),
        specular_color,
        emissive,
        emissive_strength,
        approximations,
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    #[test]
    fn purely_quadratic_falloff_is_exact_and_others_are_fitted() {
        let quadratic = Attenuation { constant: 0.0, linear: 0.0, quadratic: 0.5 };
        assert_eq!(inverse_square_factor(quadratic, None), (2.0, None));
        // 1 / (1 + d^2) is close to 1 / d^2 far away: the fit over 10..100 is near 1.
        let soft = Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 };
        let (factor, note) = inverse_square_factor(soft, Some(DistanceSpan { near: 10.0, far: 100.0 }));
        assert!((factor - 1.0).abs() < 0.01, "{factor}");
        assert!(note.unwrap().contains("fitted"));
    }

    #[test]
    fn lights_carry_pi_and_peak_and_mute_to_zero() {
        let mut light = Light {
            kind: LightKind::Directional,
            color: DVec3::new(0.5, 1.0, 0.25),
            intensity: 2.0,
            attenuation: Attenuation::NONE,
            shadows: false,
            muted: false,
        };
        let written = super::light(&light, None);
        assert_eq!(written.color, [0.25, 0.5, 0.125].map(|c| c * 2.0));
        assert!((written.intensity - 2.0 * PI).abs() < 1e-12);
        assert!(written.approximations.is_empty(), "directional: exact");
        light.muted = true;
        assert_eq!(super::light(&light, None).intensity, 0.0);
    }

    #[test]
    fn spot_cones_stay_apart_and_follow_the_exponent() {
        let ([inner, outer], _) = spot_cones(30.0, 0.0);
        assert!(inner < outer && outer == 30f64.to_radians());
        assert!(inner > outer * 0.95, "a hard cone: the inner angle near the outer {inner} {outer}");
        let ([soft_inner, _], _) = spot_cones(30.0, 60.0);
        assert!(soft_inner < inner * 0.5, "a steep falloff: a small inner angle {soft_inner}");
        let ([_, wide], notes) = spot_cones(120.0, 1.0);
        assert_eq!(wide, MAX_OUTER_CONE);
        assert!(f64::from(wide as f32) <= FRAC_PI_2 && f64::from(wide as f32) == wide, "an f32 at most 90 degrees");
        assert!(notes[0].contains("past the format's 90"));
    }

    #[test]
    fn roughness_goes_back_to_the_same_shininess() {
        for p in [1.0, 8.0, 32.0, 500.0, 5000.0] {
            let back = crate::import::gltf::shininess_from_roughness(roughness_from_shininess(p));
            assert!((back - p).abs() < 1e-9 * p, "{p} -> {back}");
        }
    }
}
