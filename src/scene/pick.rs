//! Picking: which drawn object or light mesh a ray from the viewport hits first, by ray against
//! triangles in each mesh's own frame (a box test first), in f64.

use glam::{DAffine3, DVec3};

use super::render_sync::DrawSlots;
use crate::assets::mesh::MeshData;

/// A ray in world space; `direction` need not be unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub direction: DVec3,
}

/// The nearest hit of a pick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickHit {
    /// The [`super::EntityId`] of the entity whose mesh (or light mesh) was hit.
    pub entity_id: u64,
    /// Where, in world space.
    pub point: DVec3,
    /// World-space distance from the ray's origin.
    pub distance: f64,
}

/// The first drawn surface along `ray`, over everything the scene draws (light meshes included
/// when they are drawn). Hidden entities are not drawn, so they cannot be picked.
pub fn pick(slots: &DrawSlots, ray: Ray) -> Option<PickHit> {
    pick_where(slots, ray, |_| true)
}

/// The nearest hit of `ray` among the drawn items `keep` accepts (placement looks for the
/// surface under a point among objects, not light meshes).
pub fn pick_where(slots: &DrawSlots, ray: Ray, keep: impl Fn(&super::view::DrawItem) -> bool) -> Option<PickHit> {
    let direction = ray.direction.try_normalize()?;
    let mut best: Option<PickHit> = None;
    for item in slots.items.iter().flatten().filter(|item| keep(item)) {
        let Some(mesh) = slots.meshes.get(&item.mesh) else { continue };
        let Some(bounds) = slots.local_bounds(&item.mesh) else { continue };
        let Some(t_local) = hit_mesh(mesh, bounds, item.world_from_local, ray.origin, direction) else { continue };
        let point = ray.origin + direction * t_local;
        let distance = t_local;
        if best.is_none_or(|b| distance < b.distance) {
            best = Some(PickHit { entity_id: item.entity_id, point, distance });
        }
    }
    best
}

/// Distance along the unit world ray to the nearest triangle of `mesh` drawn with
/// `world_from_local`, if any. A singular transform (scale 0) draws nothing pickable.
fn hit_mesh(
    mesh: &MeshData,
    (lo, hi): (DVec3, DVec3),
    world_from_local: DAffine3,
    origin: DVec3,
    direction: DVec3,
) -> Option<f64> {
    if world_from_local.matrix3.determinant().abs() < 1e-300 {
        return None;
    }
    let local_from_world = world_from_local.inverse();
    // The same ray parameter `t` (world distance) in both frames: the direction is not renormalised.
    let o = local_from_world.transform_point3(origin);
    let d = local_from_world.transform_vector3(direction);
    slab(o, d, lo, hi)?;
    let mut nearest: Option<f64> = None;
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| glam::Vec3::from(mesh.positions[i as usize]).as_dvec3());
        if let Some(t) = ray_triangle(o, d, a, b, c)
            && nearest.is_none_or(|n| t < n)
        {
            nearest = Some(t);
        }
    }
    nearest
}

/// Whether the ray meets the box at some `t >= 0` (a slab test; flat boxes count).
fn slab(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<()> {
    let mut t0 = 0.0_f64;
    let mut t1 = f64::INFINITY;
    for axis in 0..3 {
        let (o, d, lo, hi) = (o[axis], d[axis], lo[axis], hi[axis]);
        if d.abs() < 1e-300 {
            if o < lo || o > hi {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo - o) / d, (hi - o) / d);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    // A little slack so a ray grazing a flat box's face is not lost to rounding.
    (t0 <= t1 * (1.0 + 1e-9) + 1e-12).then_some(())
}

/// Möller-Trumbore, both faces: the distance `t >= 0` to triangle `abc`, if the ray meets it.
fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= 0.0).then_some(t)
}

#[cfg(test)]
mod tests {
    use glam::DQuat;

    use super::*;
    use crate::scene::SceneFile;
    use crate::scene::components::{EntityId, Hidden, Transform};

    const SCENE: &str = r#"(format_version: 1, entities: [
        (id: 1, name: "Near", translation: (0, 0, 2), mesh: Some(Primitive(shape: Cube))),
        (id: 2, name: "Far", translation: (0, 0, -2), scale: (3, 3, 3), mesh: Some(Primitive(shape: Sphere()))),
        (id: 3, name: "Lamp", translation: (5, 0, 0), light: Some(Point(color: (1, 1, 1)))),
    ])"#;

    fn scene() -> crate::scene::Scene {
        SceneFile::from_ron_str(SCENE, "pick").unwrap().to_scene()
    }

    fn ray(origin: DVec3, towards: DVec3) -> Ray {
        Ray { origin, direction: towards - origin }
    }

    #[test]
    fn the_nearest_surface_wins_and_light_meshes_are_pickable() {
        let scene = scene();
        let slots = scene.world.resource::<DrawSlots>();
        let from_front = pick(slots, ray(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO)).unwrap();
        assert_eq!(from_front.entity_id, 1);
        assert!((from_front.distance - 7.5).abs() < 1e-9, "{from_front:?}");
        let from_behind = pick(slots, ray(DVec3::new(0.0, 0.0, -10.0), DVec3::ZERO)).unwrap();
        assert_eq!(from_behind.entity_id, 2);
        // The sphere has radius 0.5 scaled by 3: its far pole is 1.5 from its centre.
        assert!((from_behind.distance - 6.5).abs() < 0.01, "{from_behind:?}");
        assert_eq!(pick(slots, ray(DVec3::new(5.0, 0.0, 10.0), DVec3::new(5.0, 0.0, 0.0))).unwrap().entity_id, 3);
        assert_eq!(pick(slots, ray(DVec3::new(0.0, 9.0, 10.0), DVec3::new(0.0, 9.0, 0.0))), None);
    }

    #[test]
    fn hidden_entities_and_rotated_meshes() {
        let mut scene = scene();
        let world = &mut scene.world;
        let near =
            world.query::<(bevy_ecs::entity::Entity, &EntityId)>().iter(world).find(|(_, id)| id.0 == 1).unwrap().0;
        world.entity_mut(near).insert(Hidden);
        scene.update();
        let slots = scene.world.resource::<DrawSlots>();
        assert_eq!(pick(slots, ray(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO)).unwrap().entity_id, 2);

        scene.world.entity_mut(near).remove::<Hidden>();
        scene.world.entity_mut(near).insert(Transform {
            rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4),
            ..Transform::from_translation(DVec3::new(0.0, 0.0, 2.0))
        });
        scene.update();
        let slots = scene.world.resource::<DrawSlots>();
        let hit = pick(slots, ray(DVec3::new(0.0, 0.0, 10.0), DVec3::new(0.0, 0.0, 2.0))).unwrap();
        // A cube turned 45 degrees shows its edge, half a diagonal from its centre.
        assert_eq!(hit.entity_id, 1);
        assert!((hit.distance - (8.0 - 0.5 * 2f64.sqrt())).abs() < 1e-9, "{hit:?}");
    }
}
