//! Where new entities and imported models go, so they can be seen and used: objects and models
//! rest by their bounds on the surface under the viewport's pivot (the ground when nothing is
//! there), beside what is already there rather than inside it, at coordinates on the snap grid;
//! lights and cameras go a little above and beside the pivot, aimed at it. No egui: it reads the
//! draw slots the renderer and picking read.

use glam::{DMat3, DQuat, DVec3};

use crate::scene::pick::{Ray, pick_where};
use crate::scene::render_sync::DrawSlots;

/// What placement needs of the view: the pivot, the view's right and the direction towards the
/// viewer, how far the viewer is, and the grid step.
#[derive(Clone, Copy, Debug)]
pub struct PlaceView {
    pub pivot: DVec3,
    pub right: DVec3,
    pub toward_viewer: DVec3,
    pub distance: f64,
    pub step: f64,
}

/// The world boxes of what the scene draws that has volume (flat ground planes and light
/// meshes left out): where a new object should not be put.
pub fn solid_boxes(slots: &DrawSlots) -> Vec<(DVec3, DVec3)> {
    slots
        .items
        .iter()
        .flatten()
        .filter(|item| !item.mesh.is_light_mesh())
        .filter_map(|item| {
            let (lo, hi) = slots.local_bounds(&item.mesh)?;
            let (lo, hi) = crate::render::culling::world_bounds(&item.world_from_local, lo, hi);
            ((hi - lo).min_element() > 1e-6).then_some((lo, hi))
        })
        .collect()
}

/// The height of the surface under `(x, z)`: the first object hit by a ray straight down from
/// above the whole scene (light meshes left out), else the ground grid at 0.
pub fn surface_below(slots: &DrawSlots, x: f64, z: f64) -> f64 {
    surface_hit(slots, x, z).unwrap_or(0.0)
}

/// The height of the first object under `(x, z)`, if any (light meshes left out).
fn surface_hit(slots: &DrawSlots, x: f64, z: f64) -> Option<f64> {
    let top = scene_top(slots);
    if !top.is_finite() {
        return None;
    }
    let ray = Ray { origin: DVec3::new(x, top + 1.0, z), direction: DVec3::NEG_Y };
    pick_where(slots, ray, |item| !item.mesh.is_light_mesh()).map(|hit| hit.point.y)
}

/// The height of the first surface below `from`, the entities `skip` accepts left out (light
/// meshes too); `None` when there is none.
pub fn floor_below(slots: &DrawSlots, from: DVec3, skip: impl Fn(u64) -> bool) -> Option<f64> {
    let ray = Ray { origin: from, direction: DVec3::NEG_Y };
    pick_where(slots, ray, |item| !item.mesh.is_light_mesh() && !skip(item.entity_id)).map(|hit| hit.point.y)
}

/// The highest point of what the scene draws (0 for an empty scene).
fn scene_top(slots: &DrawSlots) -> f64 {
    slots
        .items
        .iter()
        .flatten()
        .filter_map(|item| {
            let (lo, hi) = slots.local_bounds(&item.mesh)?;
            Some(crate::render::culling::world_bounds(&item.world_from_local, lo, hi).1.y)
        })
        .fold(0.0_f64, f64::max)
}

/// Whether the box `(lo, hi)` overlaps any of `taken` by more than a hair (resting on top of
/// one, or touching its side, is not overlapping).
fn overlaps(lo: DVec3, hi: DVec3, taken: &[(DVec3, DVec3)]) -> bool {
    let hair = 1e-6 * (hi - lo).abs().max_element().max(1.0);
    taken.iter().any(|(c, d)| (lo + hair).cmplt(*d).all() && (*c + hair).cmplt(hi).all())
}

/// Where the origin of an object whose box in its own frame is `(lo, hi)` goes: on the grid
/// point nearest the pivot, resting on the surface there; where that is taken, the nearest free
/// place along the view's right (kept horizontal), in steps of the object's width, on the grid.
pub fn place_object(slots: &DrawSlots, view: &PlaceView, lo: DVec3, hi: DVec3) -> DVec3 {
    let taken = solid_boxes(slots);
    let snap = |v: f64| snap_to(v, view.step);
    let along = DVec3::new(view.right.x, 0.0, view.right.z).try_normalize().unwrap_or(DVec3::X);
    let width = (hi - lo).abs().dot(along.abs()).max(1e-3) * 1.05;
    // On the surface, its height cleaned of the ray's rounding noise (2.0000000000000027); a
    // place with nothing under it (past the ground's edge) is taken only when no place over
    // something is free.
    let resting = |x: f64, z: f64| DVec3::new(x, (surface_below(slots, x, z) * 1e9).round() / 1e9 - lo.y, z);
    let over_something = |x: f64, z: f64| surface_hit(slots, x, z).is_some() || scene_top(slots) <= 0.0;
    let mut first = None;
    let mut over_nothing = None;
    for k in 0..=32 {
        for side in [1.0, -1.0] {
            if k == 0 && side < 0.0 {
                continue;
            }
            let wanted = view.pivot + along * (side * f64::from(k) * width);
            // On the grid, unless rounding puts it back into what it is moving away from.
            for (x, z) in [(snap(wanted.x), snap(wanted.z)), (wanted.x, wanted.z)] {
                let p = resting(x, z);
                first.get_or_insert(p);
                if !overlaps(lo + p, hi + p, &taken) {
                    if over_something(x, z) {
                        return p;
                    }
                    over_nothing.get_or_insert(p);
                }
            }
        }
    }
    over_nothing.or(first).unwrap_or(view.pivot)
}

/// Where a new light or camera goes and how it is turned: a little above, to the right of and
/// towards the viewer from the pivot (farther for a farther view), on the grid, above any
/// object it would be inside, looking at the pivot (its -Z towards it).
pub fn place_aimed(slots: &DrawSlots, view: &PlaceView) -> (DVec3, DQuat) {
    // Within the view: a fraction of its height at the pivot (the view's 45 degrees or so).
    let scale = (view.distance * 0.25).clamp(0.5, 1e6);
    let toward = DVec3::new(view.toward_viewer.x, 0.0, view.toward_viewer.z).try_normalize().unwrap_or(DVec3::Z);
    let right = DVec3::new(view.right.x, 0.0, view.right.z).try_normalize().unwrap_or(DVec3::X);
    let target = view.pivot;
    let wanted = target + (right * 0.8 + DVec3::Y * 1.0 + toward * 0.6) * scale;
    let snap = |v: f64| snap_to(v, view.step);
    let mut position = DVec3::new(snap(wanted.x), snap(wanted.y), snap(wanted.z));
    // Out of any object it would be inside, upwards.
    let taken = solid_boxes(slots);
    for _ in 0..taken.len() {
        let Some((_, hi)) = taken.iter().find(|(lo, hi)| position.cmpgt(*lo).all() && position.cmplt(*hi).all()) else {
            break;
        };
        position.y = snap(hi.y + 0.5 * scale).max(hi.y + view.step.min(0.5 * scale));
    }
    (position, look_at(position, target))
}

/// The rotation that turns -Z towards `target` from `from`, keeping +Y up (no roll).
pub fn look_at(from: DVec3, target: DVec3) -> DQuat {
    let Some(forward) = (target - from).try_normalize() else { return DQuat::IDENTITY };
    let right = forward.cross(DVec3::Y).try_normalize().unwrap_or(DVec3::X);
    let up = right.cross(forward);
    DQuat::from_mat3(&DMat3::from_cols(right, up, -forward)).normalize()
}

/// The box of a built-in primitive in its own frame.
pub fn primitive_bounds(shape: crate::scene::mesh_ref::Shape) -> (DVec3, DVec3) {
    let mesh = crate::assets::primitives::build(shape);
    mesh.positions
        .iter()
        .map(|p| glam::Vec3::from(*p).as_dvec3())
        .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(p), hi.max(p)))
}

/// `value` on the nearest multiple of `step`, computed so that steps like 0.1 give the number
/// as typed (6.4, not 6.400000000000001).
pub fn snap_to(value: f64, step: f64) -> f64 {
    if !(step > 0.0 && step.is_finite()) {
        return value;
    }
    let k = (value / step).round();
    let per_unit = (1.0 / step).round();
    if per_unit >= 1.0 && (per_unit * step - 1.0).abs() < 1e-12 { k / per_unit } else { k * step }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_turns_minus_z_towards_the_target_without_roll() {
        let from = DVec3::new(3.0, 4.0, 2.0);
        let q = look_at(from, DVec3::ZERO);
        let forward = q * DVec3::NEG_Z;
        assert!((forward - (-from).normalize()).length() < 1e-12, "{forward}");
        assert!((q * DVec3::X).y.abs() < 1e-12, "no roll: the right stays horizontal");
        assert!((q * DVec3::Y).y > 0.0, "up stays up");
        // Straight down: still a rotation, pointing down.
        let down = look_at(DVec3::new(0.0, 5.0, 0.0), DVec3::ZERO) * DVec3::NEG_Z;
        assert!((down - DVec3::NEG_Y).length() < 1e-12);
    }

    #[test]
    fn touching_is_not_overlapping() {
        let taken = [(DVec3::ZERO, DVec3::ONE)];
        assert!(!overlaps(DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 2.0, 1.0), &taken), "resting on top");
        assert!(!overlaps(DVec3::new(1.0, 0.0, 0.0), DVec3::new(2.0, 1.0, 1.0), &taken), "beside");
        assert!(overlaps(DVec3::splat(0.5), DVec3::splat(1.5), &taken));
    }

    #[test]
    fn primitives_have_their_unit_boxes() {
        use crate::scene::mesh_ref::Shape;
        let (lo, hi) = primitive_bounds(Shape::Cube);
        assert_eq!((lo, hi), (DVec3::splat(-0.5), DVec3::splat(0.5)));
        assert_eq!(primitive_bounds(Shape::Plane).0.y, 0.0);
    }
}
