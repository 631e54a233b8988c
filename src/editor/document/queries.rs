//! Reading a document: entities by id, names (unique ones for new entities), free ids, the
//! hierarchy, and copies of entities for the clipboard.

use super::super::edit::{Clipboard, EntityRecord};
use super::super::edit_ops::world_from_local;
use crate::scene::components::{EntityId, Name};
use crate::scene::model::{ModelNodeOf, ModelRoot};
use bevy_ecs::prelude::{ChildOf, Children, Entity, With};
use std::collections::{HashMap, HashSet};

use super::{Document, EditError};

impl Document {
    /// The ECS entity with scene id `id`.
    pub fn entity(&self, id: u64) -> Option<Entity> {
        self.scene.entity(id)
    }

    /// The scene id of an entity.
    pub fn id_of(&self, entity: Entity) -> Option<u64> {
        self.scene.world.get::<EntityId>(entity).map(|id| id.0)
    }

    /// The name of entity `id` as labels show it.
    pub fn display_name(&self, id: u64) -> String {
        self.entity(id)
            .and_then(|e| self.scene.world.get::<Name>(e))
            .map_or_else(|| format!("entity {id}"), |n| n.0.clone())
    }

    /// `world_from_local` of `id`, exact after any edit (it does not wait for the schedule).
    pub fn world_from_local(&self, id: u64) -> Option<glam::DAffine3> {
        self.entity(id).map(|e| world_from_local(&self.scene.world, e))
    }

    /// An id no entity, model node or model id range uses (see [`Document::free_ids`]).
    pub fn next_id(&mut self) -> Result<u64, EditError> {
        self.free_ids(1)
    }

    /// The first of `count` consecutive ids that no entity, model node or model id range uses,
    /// all at most [`MAX_ENTITY_ID`](crate::scene::file::MAX_ENTITY_ID) (2^53, what a scene file holds): after the largest id used
    /// where they fit, else in the lowest gap that holds them. Refused where the scene has no
    /// room, or already holds [`MAX_SCENE_ENTITIES`](crate::scene::file::MAX_SCENE_ENTITIES) entities, so every save reopens.
    pub fn free_ids(&mut self, count: u64) -> Result<u64, EditError> {
        use crate::scene::file::{MAX_ENTITY_ID, MAX_SCENE_ENTITIES};
        let world = &mut self.scene.world;
        let mut used: Vec<(u64, u64)> = world.query::<&EntityId>().iter(world).map(|id| (id.0, id.0)).collect();
        let entities = used.len() as u64;
        if entities + count > MAX_SCENE_ENTITIES as u64 {
            return Err(EditError::Refused(format!(
                "a scene holds at most {MAX_SCENE_ENTITIES} entities; this one has {entities} and this would add {count}"
            )));
        }
        for root in world.query::<&ModelRoot>().iter(world) {
            if !root.keys.is_empty() {
                used.push((root.first_id, root.first_id + root.keys.len() as u64 - 1));
            }
        }
        used.sort_unstable();
        let last = used.iter().map(|r| r.1).max().unwrap_or(0);
        if last.checked_add(count).is_some_and(|end| end <= MAX_ENTITY_ID) {
            return Ok(last + 1);
        }
        let mut start = 1;
        for (lo, hi) in used {
            if lo > start && lo - start >= count {
                return Ok(start);
            }
            start = start.max(hi.saturating_add(1));
        }
        if start.checked_add(count - 1).is_some_and(|end| end <= MAX_ENTITY_ID) {
            return Ok(start);
        }
        Err(EditError::Refused(format!("no {count} consecutive ids are free below {MAX_ENTITY_ID} (2^53)")))
    }

    /// A name not used yet: `base`, else the next by `numbered` ("Cube 2" taken gives
    /// "Cube 3", not "Cube 2 2").
    pub fn unique_name(&mut self, base: &str) -> String {
        let (stem, _) = name_stem(base);
        // Only names starting with the stem can be taken by it or its numbered forms.
        let world = &mut self.scene.world;
        let names: HashSet<String> =
            world.query::<&Name>().iter(world).filter(|n| n.0.starts_with(stem)).map(|n| n.0.clone()).collect();
        if !names.contains(base) {
            return base.to_owned();
        }
        numbered(base, |n| names.contains(n))
    }

    pub(super) fn names(&mut self) -> HashSet<String> {
        let world = &mut self.scene.world;
        world.query::<&Name>().iter(world).map(|n| n.0.clone()).collect()
    }

    /// Whether `id` is a node of an imported model (whose place in the hierarchy is the model's).
    pub fn is_model_node(&self, id: u64) -> bool {
        self.entity(id).is_some_and(|e| self.scene.world.get::<ModelNodeOf>(e).is_some())
    }

    /// The entities as a clipboard: each with everything below it. Model nodes cannot be copied
    /// on their own (their meshes live in the model).
    pub fn copy(&self, ids: &[u64]) -> Result<Clipboard, EditError> {
        let mut entities = Vec::new();
        for &id in ids {
            if self.is_model_node(id) {
                return Err(EditError::Refused(format!(
                    "{} is part of an imported model; copy the model's root to copy the model",
                    self.display_name(id)
                )));
            }
            entities.push(self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?);
        }
        let world = &self.scene.world;
        let mut records = Vec::new();
        for root in super::super::edit_ops::topmost(world, &entities) {
            EntityRecord::capture_subtree(world, root, &mut records);
        }
        Ok(Clipboard { records })
    }

    /// The entities at the top of the hierarchy, by id.
    pub(super) fn roots(&mut self) -> Vec<u64> {
        let world = &mut self.scene.world;
        let mut roots: Vec<u64> =
            world.query_filtered::<&EntityId, bevy_ecs::query::Without<ChildOf>>().iter(world).map(|id| id.0).collect();
        roots.sort_unstable();
        roots
    }

    /// The top-level entities and each entity's children, ordered by id, for the outliner.
    pub fn hierarchy(&mut self) -> (Vec<Entity>, HashMap<Entity, Vec<Entity>>) {
        let world = &mut self.scene.world;
        let mut roots: Vec<(u64, Entity)> = world
            .query_filtered::<(Entity, &EntityId), bevy_ecs::query::Without<ChildOf>>()
            .iter(world)
            .map(|(e, id)| (id.0, e))
            .collect();
        roots.sort_unstable();
        let mut children = HashMap::new();
        for (entity, kids) in world.query_filtered::<(Entity, &Children), With<EntityId>>().iter(world) {
            let mut kids: Vec<(u64, Entity)> =
                kids.iter().filter_map(|&k| world.get::<EntityId>(k).map(|id| (id.0, k))).collect();
            kids.sort_unstable();
            children.insert(entity, kids.into_iter().map(|(_, e)| e).collect());
        }
        (roots.into_iter().map(|(_, e)| e).collect(), children)
    }
}

/// `base` without the number at its end, and that number ("Cube 2" -> ("Cube", Some(2))).
pub(super) fn name_stem(base: &str) -> (&str, Option<u64>) {
    match base.rsplit_once(' ') {
        Some((stem, number))
            if !stem.is_empty() && !number.is_empty() && number.bytes().all(|b| b.is_ascii_digit()) =>
        {
            (stem, number.parse::<u64>().ok())
        }
        _ => (base, None),
    }
}

/// The next free name after `base`, as Godot numbers copies: a name ending in a number counts on
/// from it ("Cube 2" -> "Cube 3", "Room 101" -> "Room 102"), another gets `base 2`, `base 3`...;
/// the first that `used` says is free.
pub(super) fn numbered(base: &str, used: impl Fn(&str) -> bool) -> String {
    let (stem, number) = name_stem(base);
    let mut i = number.map_or(2, |n| n.saturating_add(1));
    loop {
        let name = format!("{stem} {i}");
        if !used(&name) {
            return name;
        }
        i = i.saturating_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::numbered;

    #[test]
    pub(super) fn a_copy_of_a_numbered_name_counts_on_from_its_stem() {
        let taken = ["Cube", "Cube 2", "Lamp 2", "Room 101"];
        let used = |n: &str| taken.contains(&n);
        assert_eq!(numbered("Cube", used), "Cube 3");
        assert_eq!(numbered("Cube 2", used), "Cube 3", "not \"Cube 2 2\"");
        assert_eq!(numbered("Lamp 2", used), "Lamp 3");
        assert_eq!(numbered("Room 101", used), "Room 102");
        assert_eq!(numbered("Take 1", used), "Take 2");
        assert_eq!(numbered("Top 10 ", used), "Top 10  2", "no number at the very end");
    }
}
