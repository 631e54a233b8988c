//! What a frame may skip: objects outside the view frustum, and lights too far from an object
//! (or outside a spot's cone) to change its colour by half an 8-bit step.
//!
//! Pure CPU geometry in f64, so it is tested on its own and needs no GPU.

use glam::{DAffine3, DMat4, DVec3, DVec4};

use crate::scene::components::LightKind;
use crate::scene::view::LightView;
use crate::shading::cos_cutoff;

/// Half of the smallest 8-bit sRGB step in linear light (the step from code 0 to 1): below this
/// a contribution can never change a rounded pixel by itself.
pub const HALF_STEP_LINEAR: f64 = 0.5 / 255.0 / 12.92;

/// The box a mesh with local bounds `(min, max)` occupies in the world under `world_from_local`.
pub fn world_bounds(world_from_local: &DAffine3, min: DVec3, max: DVec3) -> (DVec3, DVec3) {
    let centre = world_from_local.transform_point3((min + max) / 2.0);
    let half = (max - min) / 2.0;
    let m = world_from_local.matrix3;
    let extent = m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
    (centre - extent, centre + extent)
}

/// The six planes of a view frustum, as `a x + b y + c z + d >= 0` inside, in the frame
/// `clip_from_frame` maps from (Gribb and Hartmann's row sums).
#[derive(Clone, Copy, Debug)]
pub struct Frustum {
    planes: [DVec4; 6],
}

impl Frustum {
    /// The frustum of a reverse-Z projection (depth 1 near, 0 far or at infinity).
    pub fn from_clip(clip_from_frame: &DMat4) -> Self {
        let [r0, r1, r2, r3] = [0, 1, 2, 3].map(|i| clip_from_frame.row(i));
        Self { planes: [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2] }
    }

    /// Whether any part of the box may be inside (conservative: never drops a visible box).
    pub fn intersects(&self, min: DVec3, max: DVec3) -> bool {
        self.planes.iter().all(|p| {
            let normal = p.truncate();
            let farthest = DVec3::select(normal.cmpge(DVec3::ZERO), max, min);
            normal.dot(farthest) + p.w >= 0.0 || !normal.is_finite()
        })
    }
}

/// How far a point or spot light can matter, and its cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightReach {
    pub kind: LightKind,
    pub position: DVec3,
    pub direction: DVec3,
    /// Beyond this distance the light adds less than the threshold; infinite without falloff.
    pub range: f64,
    /// The light is black: it adds nothing anywhere.
    pub black: bool,
}

/// The distance beyond which `light` adds less than `threshold` (linear) to a material whose
/// brightest channel of `k_a + k_d + k_s` is `brightest`: the root of
/// `k_c + k_l d + k_q d^2 = c_max brightest / threshold`.
pub fn light_range(light: &LightView, brightest: f64, threshold: f64) -> f64 {
    let bound = light.color.max_element() * brightest / threshold;
    let (c, l, q) = (light.constant, light.linear, light.quadratic);
    if c >= bound {
        return 0.0;
    }
    if q > 0.0 {
        (-l + (l * l + 4.0 * q * (bound - c)).sqrt()) / (2.0 * q)
    } else if l > 0.0 {
        (bound - c) / l
    } else {
        f64::INFINITY
    }
}

/// The reach of every light for a scene whose brightest material is `brightest`. The threshold
/// is half an 8-bit step, times `scale`, shared among the point and spot lights, so that all
/// the light skipped at a point adds up to at most `scale` half steps.
pub fn light_reaches(lights: &[LightView], brightest: f64, scale: f64) -> Vec<LightReach> {
    let local = lights.iter().filter(|l| l.kind != LightKind::Directional).count().max(1);
    let threshold = HALF_STEP_LINEAR * scale / local as f64;
    lights
        .iter()
        .map(|l| LightReach {
            kind: l.kind,
            position: l.position,
            direction: l.direction,
            range: if l.kind == LightKind::Directional { f64::INFINITY } else { light_range(l, brightest, threshold) },
            black: l.color.max_element() <= 0.0,
        })
        .collect()
}

/// Whether a light may add to any point of the box `(min, max)`.
pub fn reaches(light: &LightReach, min: DVec3, max: DVec3) -> bool {
    if light.black {
        return false;
    }
    if light.kind == LightKind::Directional {
        return true;
    }
    let nearest = light.position.clamp(min, max);
    if nearest.distance(light.position) > light.range {
        return false;
    }
    let LightKind::Spot { cutoff_deg, .. } = light.kind else {
        return true;
    };
    if cutoff_deg >= 90.0 {
        // A wide cone reaches nearly everything; not worth testing.
        return true;
    }
    // The cone against the box's bounding sphere.
    let centre = (min + max) / 2.0;
    let radius = (max - min).length() / 2.0;
    let to_centre = centre - light.position;
    let distance = to_centre.length();
    if distance <= radius {
        return true;
    }
    let angle = (to_centre.dot(light.direction) / distance).clamp(-1.0, 1.0).acos();
    let spread = (radius / distance).clamp(-1.0, 1.0).asin();
    angle - spread < cutoff_deg.to_radians() || cos_cutoff(cutoff_deg) <= -1.0
}

/// Bit `i` set when light `i` (of the first 256) may reach the box; lights beyond 256 are
/// always evaluated by the shader.
pub fn light_mask(reach: &[LightReach], min: DVec3, max: DVec3) -> [u32; 8] {
    let mut mask = [0u32; 8];
    for (i, light) in reach.iter().enumerate().take(256) {
        if reaches(light, min, max) {
            mask[i / 32] |= 1 << (i % 32);
        }
    }
    mask
}

#[cfg(test)]
mod tests {
    use glam::DQuat;

    use super::*;

    fn point(position: DVec3, quadratic: f64) -> LightView {
        LightView {
            kind: LightKind::Point,
            color: DVec3::ONE,
            constant: 1.0,
            linear: 0.0,
            quadratic,
            position,
            direction: DVec3::NEG_Z,
        }
    }

    #[test]
    fn the_range_is_where_the_light_falls_to_the_threshold() {
        let light = point(DVec3::ZERO, 0.5);
        let r = light_range(&light, 1.0, 1e-3);
        assert!((1.0 / (1.0 + 0.5 * r * r) - 1e-3).abs() < 1e-12, "{r}");
        let no_falloff = point(DVec3::ZERO, 0.0);
        assert_eq!(light_range(&no_falloff, 1.0, 1e-3), f64::INFINITY);
        let dim = LightView { color: DVec3::splat(1e-5), ..light };
        assert_eq!(light_range(&dim, 1.0, 1e-3), 0.0, "a light below the threshold at distance 0 reaches nothing");
    }

    #[test]
    fn boxes_beyond_range_or_outside_a_cone_are_not_reached() {
        let reach = light_reaches(&[point(DVec3::ZERO, 1.0)], 1.0, 1.0)[0];
        assert!(reaches(&reach, DVec3::splat(1.0), DVec3::splat(2.0)));
        let far = reach.range * 1.01;
        assert!(!reaches(&reach, DVec3::new(far, 0.0, 0.0), DVec3::new(far + 1.0, 1.0, 1.0)));

        let spot = LightView {
            kind: LightKind::Spot { cutoff_deg: 20.0, exponent: 1.0 },
            quadratic: 0.0,
            ..point(DVec3::ZERO, 0.0)
        };
        let reach = light_reaches(&[spot], 1.0, 1.0)[0];
        assert!(reaches(&reach, DVec3::new(-0.1, -0.1, -5.1), DVec3::new(0.1, 0.1, -4.9)), "on the axis");
        assert!(!reaches(&reach, DVec3::new(4.9, -0.1, -0.1), DVec3::new(5.1, 0.1, 0.1)), "at 90 degrees");
        assert!(!reaches(&reach, DVec3::new(-0.1, -0.1, 4.9), DVec3::new(0.1, 0.1, 5.1)), "behind");
    }

    #[test]
    fn the_frustum_keeps_what_is_in_view_and_drops_what_is_behind() {
        let clip = DMat4::perspective_infinite_reverse_rh(1.0, 1.5, 0.1);
        let frustum = Frustum::from_clip(&clip);
        assert!(frustum.intersects(DVec3::new(-1.0, -1.0, -11.0), DVec3::new(1.0, 1.0, -9.0)));
        assert!(!frustum.intersects(DVec3::new(-1.0, -1.0, 9.0), DVec3::new(1.0, 1.0, 11.0)), "behind");
        assert!(!frustum.intersects(DVec3::new(100.0, -1.0, -11.0), DVec3::new(102.0, 1.0, -9.0)), "to the side");
        assert!(frustum.intersects(DVec3::new(-1e6, -1e6, -1e6), DVec3::new(1e6, 1e6, 1e6)), "around the camera");
    }

    #[test]
    fn world_bounds_hold_every_transformed_corner() {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::new(2.0, -1.0, 0.5),
            DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1),
            DVec3::new(5.0, 6.0, 7.0),
        );
        let (lo, hi) = world_bounds(&m, DVec3::splat(-0.5), DVec3::splat(0.5));
        for corner in 0..8 {
            let local = DVec3::new(
                if corner & 1 == 0 { -0.5 } else { 0.5 },
                if corner & 2 == 0 { -0.5 } else { 0.5 },
                if corner & 4 == 0 { -0.5 } else { 0.5 },
            );
            let p = m.transform_point3(local);
            assert!(p.cmpge(lo - 1e-12).all() && p.cmple(hi + 1e-12).all(), "{p} outside {lo} {hi}");
        }
    }
}
