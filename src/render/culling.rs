//! What a frame may skip: objects outside the view frustum, and lights whose contribution to an
//! object is too small to matter (or zero: black lights, spots whose cone misses it).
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

/// What light culling needs to know of a light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightReach {
    pub kind: LightKind,
    pub position: DVec3,
    pub direction: DVec3,
    /// Brightest channel of the light's colour.
    pub brightness: f64,
    pub constant: f64,
    pub linear: f64,
    pub quadratic: f64,
}

/// What light culling needs to know of every light.
pub fn light_reaches(lights: &[LightView]) -> Vec<LightReach> {
    lights
        .iter()
        .map(|l| LightReach {
            kind: l.kind,
            position: l.position,
            direction: l.direction,
            brightness: l.color.max_element().max(0.0),
            constant: l.constant,
            linear: l.linear,
            quadratic: l.quadratic,
        })
        .collect()
}

/// The most `light` can add to any channel at any point of the box `(min, max)` for a material
/// whose brightest channel of `k_a + k_d + k_s` is `brightest`: 0 where a spot's cone misses
/// the box, else the light's colour over its attenuation at the box's nearest point (the spot
/// factor is at most 1). Infinite for directional lights, which are never skipped.
pub fn max_contribution(light: &LightReach, brightest: f64, min: DVec3, max: DVec3) -> f64 {
    if light.brightness <= 0.0 {
        return 0.0;
    }
    if light.kind == LightKind::Directional {
        return f64::INFINITY;
    }
    if let LightKind::Spot { cutoff_deg, .. } = light.kind
        && !cone_reaches(light.position, light.direction, cutoff_deg, min, max)
    {
        return 0.0;
    }
    let d = light.position.clamp(min, max).distance(light.position);
    let denominator = light.constant + light.linear * d + light.quadratic * d * d;
    light.brightness * brightest / denominator.max(crate::shading::ATTENUATION_DENOMINATOR_MIN)
}

/// The distance from `light` beyond which it adds less than [`HALF_STEP_LINEAR`] to a material
/// whose brightest channel of `k_a + k_d + k_s` is `brightest`: where light culling stops
/// counting it. `None` for directional lights and lights whose attenuation never falls that far
/// (`k_l = k_q = 0`); 0 for a light too weak to matter anywhere.
pub fn light_range(light: &LightReach, brightest: f64) -> Option<f64> {
    if light.kind == LightKind::Directional {
        return None;
    }
    // brightness * brightest / (k_c + k_l d + k_q d^2) = HALF_STEP_LINEAR, solved for d.
    let needed = light.brightness * brightest / HALF_STEP_LINEAR - light.constant;
    if needed <= 0.0 {
        return Some(0.0);
    }
    let (a, b) = (light.quadratic, light.linear);
    if a > 0.0 {
        Some((-b + (b * b + 4.0 * a * needed).sqrt()) / (2.0 * a))
    } else if b > 0.0 {
        Some(needed / b)
    } else {
        None
    }
}

/// Whether a spot's cone may touch the box, tested against the box's bounding sphere.
fn cone_reaches(apex: DVec3, direction: DVec3, cutoff_deg: f64, min: DVec3, max: DVec3) -> bool {
    if cutoff_deg >= 90.0 {
        // A wide cone reaches nearly everything; not worth testing.
        return true;
    }
    let centre = (min + max) / 2.0;
    let radius = (max - min).length() / 2.0;
    let to_centre = centre - apex;
    let distance = to_centre.length();
    if distance <= radius {
        return true;
    }
    let angle = (to_centre.dot(direction) / distance).clamp(-1.0, 1.0).acos();
    let spread = (radius / distance).clamp(-1.0, 1.0).asin();
    angle - spread < cutoff_deg.to_radians() || cos_cutoff(cutoff_deg) <= -1.0
}

/// Bit `i` set when light `i` (of the first 256) is evaluated for the box. Lights that add
/// nothing there (black, or a spot whose cone misses) are skipped, and then the weakest of the
/// rest, as long as the most they can add up to stays within `budget` (linear): so skipping
/// changes no point of the box by more than `budget`. Lights past 256 are always evaluated.
pub fn light_mask(reach: &[LightReach], brightest: f64, budget: f64, min: DVec3, max: DVec3) -> [u32; 8] {
    let mut mask = [0u32; 8];
    // Few lights are weak enough to be candidates; a small array avoids allocating per object.
    let mut candidates: smallvec::SmallVec<[(f64, usize); 16]> = smallvec::SmallVec::new();
    for (i, light) in reach.iter().enumerate().take(256) {
        let most = max_contribution(light, brightest, min, max);
        if most > 0.0 {
            mask[i / 32] |= 1 << (i % 32);
            if most.is_finite() && most <= budget {
                candidates.push((most, i));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut skipped = 0.0;
    for (most, i) in candidates {
        if skipped + most > budget {
            break;
        }
        skipped += most;
        mask[i / 32] &= !(1 << (i % 32));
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
            shadows: false,
        }
    }

    #[test]
    fn weak_lights_are_skipped_only_while_their_sum_stays_within_the_budget() {
        let near = point(DVec3::ZERO, 1.0);
        let far = point(DVec3::new(100.0, 0.0, 0.0), 1.0);
        let reach = light_reaches(&[near, far, far, far]);
        let (min, max) = (DVec3::splat(-0.5), DVec3::splat(0.5));
        // Each far light adds at most 1 / (1 + 99.5^2) ~ 1.01e-4 to the box.
        let each = max_contribution(&reach[1], 1.0, min, max);
        assert!((each - 1.0 / (1.0 + 99.5f64.powi(2))).abs() < 1e-15);
        assert_eq!(
            light_mask(&reach, 1.0, 2.5 * each, min, max)[0],
            0b1001,
            "two of the three far lights fit the budget"
        );
        assert_eq!(light_mask(&reach, 1.0, 0.0, min, max)[0], 0b1111, "a zero budget skips nothing that adds light");
        let black = LightView { color: DVec3::ZERO, ..near };
        assert_eq!(light_mask(&light_reaches(&[black]), 1.0, 0.0, min, max)[0], 0, "black lights always skipped");
    }

    #[test]
    fn the_light_range_is_where_the_contribution_falls_to_half_a_step() {
        let light = LightReach {
            kind: LightKind::Point,
            position: DVec3::ZERO,
            direction: DVec3::NEG_Z,
            brightness: 0.8,
            constant: 1.0,
            linear: 0.09,
            quadratic: 0.032,
        };
        let r = light_range(&light, 1.1).unwrap();
        let at = |d: f64| max_contribution(&light, 1.1, DVec3::new(d, 0.0, 0.0), DVec3::new(d, 0.0, 0.0));
        assert!((at(r) - HALF_STEP_LINEAR).abs() < 1e-12 * HALF_STEP_LINEAR.max(1.0), "{} at {r}", at(r));
        assert!(at(r * 0.99) > HALF_STEP_LINEAR && at(r * 1.01) < HALF_STEP_LINEAR);
        let linear = LightReach { quadratic: 0.0, ..light };
        let r = light_range(&linear, 1.1).unwrap();
        assert!((max_contribution(&linear, 1.1, DVec3::X * r, DVec3::X * r) - HALF_STEP_LINEAR).abs() < 1e-15);
        assert_eq!(light_range(&LightReach { linear: 0.0, quadratic: 0.0, ..light }, 1.1), None, "no falloff");
        assert_eq!(light_range(&LightReach { kind: LightKind::Directional, ..light }, 1.1), None);
    }

    #[test]
    fn a_spot_skips_boxes_outside_its_cone() {
        let spot = LightView { kind: LightKind::Spot { cutoff_deg: 20.0, exponent: 1.0 }, ..point(DVec3::ZERO, 0.0) };
        let reach = light_reaches(&[spot]);
        let inside = max_contribution(&reach[0], 1.0, DVec3::new(-0.1, -0.1, -5.1), DVec3::new(0.1, 0.1, -4.9));
        assert!(inside > 0.0, "on the axis");
        assert_eq!(max_contribution(&reach[0], 1.0, DVec3::new(4.9, -0.1, -0.1), DVec3::new(5.1, 0.1, 0.1)), 0.0);
        assert_eq!(max_contribution(&reach[0], 1.0, DVec3::new(-0.1, -0.1, 4.9), DVec3::new(0.1, 0.1, 5.1)), 0.0);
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
