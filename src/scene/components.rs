//! ECS components of a Lantern scene: plain data, no GPU types. Transforms, materials, lights
//! and cameras are defined below the scene and the importer, in [`crate::elements`].

use std::collections::HashMap;

use bevy_ecs::lifecycle::HookContext;
use bevy_ecs::prelude::*;
use bevy_ecs::world::DeferredWorld;
use glam::DAffine3;

use crate::assets::library::MeshKey;
/// The plain data a model's nodes carry, below both the importer and the scene: here they are
/// components.
pub use crate::elements::{
    Attenuation, Camera, Light, LightKind, PhongMaterial, Projection, Rgb, TextureBinding, Transform,
};

/// Stable identity of an entity in the scene file. Never reused within a file.
///
/// Immutable (replace it to change it), so its hooks keep [`EntityIndex`] exact.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[component(immutable, on_insert = index_entity_id, on_discard = unindex_entity_id)]
pub struct EntityId(pub u64);

/// Every entity by its [`EntityId`], kept up to date by that component's hooks, so finding an
/// entity by id (the editor does, every frame) costs a hash lookup, not a scan of the world.
#[derive(Resource, Default, Debug)]
pub struct EntityIndex(HashMap<u64, Entity>);

impl EntityIndex {
    /// The entity carrying `EntityId(id)`.
    pub fn get(&self, id: u64) -> Option<Entity> {
        self.0.get(&id).copied()
    }

    /// Whether no entity carries an id.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// The entity carrying `EntityId(id)` in `world`.
pub fn entity_by_id(world: &World, id: u64) -> Option<Entity> {
    world.get_resource::<EntityIndex>()?.get(id)
}

fn index_entity_id(mut world: DeferredWorld<'_>, context: HookContext) {
    let Some(&EntityId(id)) = world.get::<EntityId>(context.entity) else { return };
    if let Some(mut index) = world.get_resource_mut::<EntityIndex>() {
        index.0.insert(id, context.entity);
    }
}

fn unindex_entity_id(mut world: DeferredWorld<'_>, context: HookContext) {
    let Some(&EntityId(id)) = world.get::<EntityId>(context.entity) else { return };
    if let Some(mut index) = world.get_resource_mut::<EntityIndex>()
        && index.0.get(&id) == Some(&context.entity)
    {
        index.0.remove(&id);
    }
}

/// Human-readable name shown in the outliner and used by `--camera NAME`.
#[derive(Component, Clone, Debug, PartialEq, Eq)]
pub struct Name(pub String);

/// `world_from_local`, written by the propagate system only when it changes.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub DAffine3);

impl Default for GlobalTransform {
    fn default() -> Self {
        Self(DAffine3::IDENTITY)
    }
}

/// The mesh an entity draws: a built-in primitive (`MeshKey::Ref`) or an imported model's mesh.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct MeshComponent(pub MeshKey);

/// Hidden by the user (the outliner's eye): neither the entity nor anything below it is drawn,
/// and a hidden light gives no light, as in Blender, Godot and three.js.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hidden;

/// The mesh casts no shadow: shadow rays and shadow maps pass through it (Blender's and Godot's
/// "cast shadows" unticked). Without it, a lit mesh casts shadows.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CastsNoShadows;

/// The light that alone lights the view (solo), by entity id: view state, never saved and no
/// undo step, as in a mixing desk. Muting (`Light::muted`) is the saved counterpart.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SoloLight(pub Option<u64>);

/// Warnings from loading a scene and its models, for the log and `lantern inspect`.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct SceneWarnings(pub Vec<String>);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn the_entity_index_follows_spawns_replacements_and_despawns() {
        let mut scene = Scene::new();
        let a = scene.world.spawn(EntityId(7)).id();
        let b = scene.world.spawn(EntityId(9)).id();
        assert_eq!((scene.entity(7), scene.entity(9), scene.entity(8)), (Some(a), Some(b), None));
        // A new id replaces the old one.
        scene.world.entity_mut(a).insert(EntityId(8));
        assert_eq!((scene.entity(7), scene.entity(8)), (None, Some(a)));
        // Removing the component, then despawning, forget the entity.
        scene.world.entity_mut(a).remove::<EntityId>();
        assert_eq!(scene.entity(8), None);
        scene.world.despawn(b);
        assert_eq!(scene.entity(9), None);
        assert!(scene.world.resource::<EntityIndex>().is_empty());
        // Despawning an entity that once had a (since reused) id leaves the new holder indexed.
        let c = scene.world.spawn(EntityId(3)).id();
        let d = scene.world.spawn(EntityId(3)).id();
        scene.world.despawn(c);
        assert_eq!(scene.entity(3), Some(d));
    }
}
