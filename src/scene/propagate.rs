//! Transform propagation: `world_from_local` from the local transforms down the hierarchy.
//!
//! Driven by change detection: a subtree is recomputed only below an entity whose [`Transform`]
//! or parent changed, and [`GlobalTransform`] is written only when its value changes, so a static
//! scene costs nothing, marks nothing changed, and the renderer uploads nothing.

use std::collections::{HashMap, HashSet};

use bevy_ecs::prelude::*;
use glam::DAffine3;

use super::components::{GlobalTransform, Transform};

/// What propagation reads and writes at each node of the hierarchy.
type NodeData = (&'static Transform, Option<&'static ChildOf>, &'static mut GlobalTransform, Option<&'static Children>);

/// Entities whose subtree must be recomputed: their own transform or parent changed, or they
/// are new.
type Dirty = Or<(Changed<Transform>, Changed<ChildOf>, Added<GlobalTransform>)>;
/// A transformed entity that is [`Dirty`].
type DirtyNode = (With<Transform>, Dirty);

/// Recomputes [`GlobalTransform`] wherever a local transform or the hierarchy changed.
///
/// The work follows what changed, not the size of the scene: only the subtrees below the topmost
/// changed entities are walked, each once (a changed entity below another changed one is left to
/// the upper one's walk, so a chain 20,000 deep, all new, costs 20,000 steps, not 2e8). Each walk
/// starts from the parent's current world transform.
pub fn propagate_transforms(
    mut queries: ParamSet<(Query<Entity, DirtyNode>, Query<NodeData>)>,
    mut orphaned: RemovedComponents<ChildOf>,
) {
    let mut starts: Vec<Entity> = queries.p0().iter().collect();
    let mut nodes = queries.p1();
    starts.extend(orphaned.read().filter(|e| nodes.contains(*e)));
    // Only starts that propagation can walk cover what is below them.
    let start_set: HashSet<Entity> = starts.iter().copied().filter(|e| nodes.contains(*e)).collect();
    // Whether an entity or one of its ancestors is a start, remembered along every path walked,
    // so that finding the topmost starts costs each entity once however deep the tree.
    let mut start_at_or_above: HashMap<Entity, bool> = HashMap::new();
    let mut path = Vec::new();
    let mut stack: Vec<(Entity, DAffine3)> = Vec::new();
    for start in starts {
        let Ok((_, child_of, _, _)) = nodes.get(start) else {
            continue;
        };
        let parent = child_of.map(ChildOf::parent);
        // A start below another start is walked by the upper one's walk.
        let mut at = parent;
        let mut covered = false;
        while let Some(entity) = at {
            if let Some(&known) = start_at_or_above.get(&entity) {
                covered = known;
                break;
            }
            path.push(entity);
            if start_set.contains(&entity) {
                covered = true;
                break;
            }
            at = nodes.get(entity).ok().and_then(|(_, c, _, _)| c.map(ChildOf::parent));
        }
        for entity in path.drain(..) {
            start_at_or_above.insert(entity, covered);
        }
        if covered {
            continue;
        }
        let world_from_parent = parent.and_then(|p| nodes.get(p).ok()).map_or(DAffine3::IDENTITY, |(_, _, g, _)| g.0);
        stack.push((start, world_from_parent));
        while let Some((entity, world_from_parent)) = stack.pop() {
            let Ok((transform, _, mut global, children)) = nodes.get_mut(entity) else {
                continue;
            };
            global.set_if_neq(GlobalTransform(world_from_parent * transform.to_affine()));
            let world_from_local = global.0;
            if let Some(children) = children {
                stack.extend(children.iter().map(|child| (child, world_from_local)));
            }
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
