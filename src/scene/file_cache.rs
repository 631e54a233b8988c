//! The scene file kept up to date as the world changes, entry by entry: after the first pass,
//! bringing it up to date costs what changed since the last time, not what the scene holds.
//! The editor's autosave hands a [`FileSnapshot`] to its writer thread, which builds the text.
//!
//! Change detection finds what changed: any component the file is made from changed or removed
//! on an entity marks that entity's entry (or, for a model node, its model root's entry).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;

use super::SceneSettings;
use super::components::{
    Camera, CastsNoShadows, EntityId, Hidden, Light, MeshComponent, Name, PhongMaterial, Transform,
};
use super::file::{EntityFile, FORMAT_VERSION, SceneFile, entity_file};
use super::model::{ModelNodeOf, ModelRoot};

type Changed13 = Or<(
    Changed<EntityId>,
    Changed<Name>,
    Changed<Transform>,
    Changed<ChildOf>,
    Changed<Children>,
    Changed<MeshComponent>,
    Changed<PhongMaterial>,
    Changed<Light>,
    Changed<Camera>,
    Changed<Hidden>,
    Changed<CastsNoShadows>,
    Changed<ModelRoot>,
    Changed<ModelNodeOf>,
)>;

type Watch<'w, 's> = (
    Query<'w, 's, Entity, Changed13>,
    RemovedComponents<'w, 's, EntityId>,
    RemovedComponents<'w, 's, Name>,
    RemovedComponents<'w, 's, ChildOf>,
    RemovedComponents<'w, 's, Children>,
    RemovedComponents<'w, 's, PhongMaterial>,
    RemovedComponents<'w, 's, Light>,
    RemovedComponents<'w, 's, Camera>,
    RemovedComponents<'w, 's, Hidden>,
    RemovedComponents<'w, 's, MeshComponent>,
    RemovedComponents<'w, 's, CastsNoShadows>,
);

/// The scene file's entries as of the last [`FileCache::refresh`].
#[derive(Clone, Debug)]
pub struct FileSnapshot {
    pub settings: SceneSettings,
    pub entities: Arc<BTreeMap<u64, EntityFile>>,
}

impl FileSnapshot {
    /// The scene file, entities in id order.
    pub fn to_file(&self) -> SceneFile {
        SceneFile {
            format_version: FORMAT_VERSION,
            settings: self.settings.clone(),
            entities: self.entities.values().cloned().collect(),
        }
    }
}

/// Keeps a scene's file entries up to date from change detection.
pub struct FileCache {
    watch: SystemState<Watch<'static, 'static>>,
    /// The id and model root (for model nodes) of every entity seen, to find entries again
    /// after the entity is gone.
    seen: HashMap<Entity, (u64, Option<u64>)>,
    entities: Arc<BTreeMap<u64, EntityFile>>,
}

impl FileCache {
    /// A cache for `world`, filled by its first [`FileCache::refresh`].
    pub fn new(world: &mut World) -> Self {
        Self { watch: SystemState::new(world), seen: HashMap::new(), entities: Arc::default() }
    }

    /// Brings the entries up to date and returns them. Costs what changed since the last call
    /// (the first call, everything). The entries are shared with the snapshot: a snapshot still
    /// held elsewhere makes this call copy them once.
    pub fn refresh(&mut self, world: &mut World) -> FileSnapshot {
        let mut marked: HashSet<Entity> = HashSet::new();
        {
            let (changed, mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut h, mut i, mut j) =
                self.watch.get_mut(world).expect("the watch has no failing parameters");
            marked.extend(changed.iter());
            let removed_lists =
                [a.read(), b.read(), c.read(), d.read(), e.read(), f.read(), g.read(), h.read(), i.read(), j.read()];
            for removed in removed_lists {
                marked.extend(removed);
            }
        }
        let world: &World = world;
        let mut roots: HashSet<u64> = HashSet::new();
        let mut gone: Vec<u64> = Vec::new();
        let mut redo: Vec<Entity> = Vec::new();
        for entity in marked {
            let now = world.get_entity(entity).ok().and_then(|e| {
                let id = e.get::<EntityId>()?.0;
                Some((id, e.get::<ModelNodeOf>().map(|n| n.root)))
            });
            let before = self.seen.get(&entity).copied();
            if let Some((old_id, old_root)) = before
                && now.is_none_or(|(id, _)| id != old_id)
            {
                gone.push(old_id);
                roots.extend(old_root);
            }
            match now {
                Some((id, root)) => {
                    self.seen.insert(entity, (id, root));
                    roots.extend(root);
                    // A child added to or taken from a model node changes whether the node is
                    // written: its model root's entry is made again.
                    let parent_root =
                        world.get::<ChildOf>(entity).and_then(|c| world.get::<ModelNodeOf>(c.parent())).map(|n| n.root);
                    roots.extend(parent_root);
                    if root.is_none() {
                        redo.push(entity);
                    }
                }
                None => {
                    self.seen.remove(&entity);
                }
            }
        }
        let entries = Arc::make_mut(&mut self.entities);
        for id in gone {
            entries.remove(&id);
        }
        let index = world.resource::<super::components::EntityIndex>();
        redo.extend(roots.iter().filter_map(|id| index.get(*id)));
        for entity in redo {
            if let Some(file) = entity_file(world, entity) {
                entries.insert(file.id, file);
            }
        }
        FileSnapshot { settings: world.resource::<SceneSettings>().clone(), entities: self.entities.clone() }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    #[test]
    fn the_cache_follows_edits_and_equals_the_file() {
        let file = SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "default").unwrap();
        let mut scene = file.to_scene();
        let mut cache = FileCache::new(&mut scene.world);
        assert_eq!(cache.refresh(&mut scene.world).to_file(), SceneFile::from_scene(&mut scene));
        // A move, a rename, a removed name, a new entity, a despawn, a new parent.
        let world = &mut scene.world;
        let ids: Vec<(Entity, u64)> =
            world.query::<(Entity, &EntityId)>().iter(world).map(|(e, id)| (e, id.0)).collect();
        world.get_mut::<Transform>(ids[0].0).unwrap().translation += DVec3::X;
        world.entity_mut(ids[1].0).insert(Name("Renamed".into()));
        world.entity_mut(ids[2].0).remove::<Name>();
        world.spawn((EntityId(99), Transform::IDENTITY, super::super::components::GlobalTransform::default()));
        world.despawn(ids[3].0);
        world.entity_mut(ids[1].0).insert(ChildOf(ids[0].0));
        assert_eq!(cache.refresh(&mut scene.world).to_file(), SceneFile::from_scene(&mut scene));
        assert_eq!(cache.refresh(&mut scene.world).to_file(), SceneFile::from_scene(&mut scene), "nothing changed");
    }
}
