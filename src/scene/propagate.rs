//! Transform propagation: `world_from_local` from the local transforms down the hierarchy.
//!
//! Driven by change detection: a subtree is recomputed only below an entity whose [`Transform`]
//! or parent changed, and [`GlobalTransform`] is written only when its value changes, so a static
//! scene marks nothing changed and the renderer uploads nothing.

use bevy_ecs::prelude::*;
use glam::DAffine3;

use super::components::{GlobalTransform, Transform};

/// What propagation reads and writes at each node of the hierarchy.
type NodeData =
    (Ref<'static, Transform>, Option<Ref<'static, ChildOf>>, &'static mut GlobalTransform, Option<&'static Children>);

/// Recomputes [`GlobalTransform`] wherever a local transform or the hierarchy changed.
pub fn propagate_transforms(
    roots: Query<Entity, (With<Transform>, Without<ChildOf>)>,
    mut nodes: Query<NodeData>,
    mut orphaned: RemovedComponents<ChildOf>,
) {
    let orphaned: Vec<Entity> = orphaned.read().collect();
    let mut stack: Vec<(Entity, DAffine3, bool)> =
        roots.iter().map(|root| (root, DAffine3::IDENTITY, orphaned.contains(&root))).collect();
    while let Some((entity, world_from_parent, parent_changed)) = stack.pop() {
        let Ok((transform, child_of, mut global, children)) = nodes.get_mut(entity) else {
            continue;
        };
        let changed =
            parent_changed || transform.is_changed() || child_of.is_some_and(|c| c.is_changed()) || global.is_added();
        if changed {
            global.set_if_neq(GlobalTransform(world_from_parent * transform.to_affine()));
        }
        let world_from_local = global.0;
        if let Some(children) = children {
            stack.extend(children.iter().map(|child| (child, world_from_local, changed)));
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec3};

    use super::*;

    fn run(world: &mut World, schedule: &mut Schedule) {
        schedule.run(world);
        world.clear_trackers();
    }

    #[test]
    fn children_follow_their_parents_and_static_scenes_change_nothing() {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        schedule.add_systems(propagate_transforms);
        let parent = world
            .spawn((
                Transform {
                    translation: DVec3::new(10.0, 0.0, 0.0),
                    rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
                    scale: DVec3::splat(2.0),
                },
                GlobalTransform::default(),
            ))
            .id();
        let child =
            world.spawn((Transform::from_translation(DVec3::X), GlobalTransform::default(), ChildOf(parent))).id();
        run(&mut world, &mut schedule);
        let at = world.get::<GlobalTransform>(child).unwrap().0.translation;
        assert!(at.abs_diff_eq(DVec3::new(10.0, 0.0, -2.0), 1e-12), "{at}");

        // Nothing moved: no GlobalTransform is marked changed.
        let mut changed = world.query_filtered::<Entity, Changed<GlobalTransform>>();
        run(&mut world, &mut schedule);
        assert_eq!(changed.iter(&world).count(), 0);

        // Moving the parent moves the child.
        world.get_mut::<Transform>(parent).unwrap().translation.y = 5.0;
        schedule.run(&mut world);
        assert_eq!(changed.iter(&world).count(), 2);
        let at = world.get::<GlobalTransform>(child).unwrap().0.translation;
        assert!(at.abs_diff_eq(DVec3::new(10.0, 5.0, -2.0), 1e-12), "{at}");
        world.clear_trackers();

        // Unparenting puts the child back in the world frame.
        world.entity_mut(child).remove::<ChildOf>();
        run(&mut world, &mut schedule);
        let at = world.get::<GlobalTransform>(child).unwrap().0.translation;
        assert!(at.abs_diff_eq(DVec3::X, 1e-12), "{at}");
    }
}
