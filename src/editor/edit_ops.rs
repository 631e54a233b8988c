//! Ops: the smallest changes to a world (set a value, spawn or despawn a record, reparent),
//! each returning its inverse, so undo replays inverses; and the world reads they need.

use super::edit::{EntityRecord, Property, normalized_transform};
use crate::scene::SceneSettings;
use crate::scene::components::{Camera, CastsNoShadows, EntityId, Hidden, Light, Name, PhongMaterial, Transform};
use crate::scene::model::ModelRoot;
use bevy_ecs::prelude::{ChildOf, Entity, World};
use glam::DAffine3;

/// A primitive change to the live world. Applying one returns its inverse.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Set {
        id: u64,
        value: Property,
    },
    /// Spawns the records, parents first.
    Spawn(Vec<EntityRecord>),
    /// Despawns the entities and everything below them.
    Despawn(Vec<u64>),
    /// Moves `id` under `parent` with a new local transform.
    Parent {
        id: u64,
        parent: Option<u64>,
        transform: Transform,
    },
    Settings(Box<SceneSettings>),
}

impl Op {
    /// The op under the scene's rule for small numbers (see [`Property::normalized`]), whatever
    /// made its values: a set, a reparent's new local transform, a spawned record's components.
    /// The document runs every op through it, so no step writes what a saved file would not read back.
    #[must_use]
    pub fn normalized(self) -> Self {
        match self {
            Op::Set { id, value } => Op::Set { id, value: value.normalized() },
            Op::Parent { id, parent, transform } => {
                Op::Parent { id, parent, transform: normalized_transform(transform) }
            }
            Op::Spawn(records) => Op::Spawn(records.into_iter().map(EntityRecord::normalized).collect()),
            other @ (Op::Despawn(_) | Op::Settings(_)) => other,
        }
    }

    /// The entity and component a `Set` writes, so a live drag keeps one op per value.
    pub fn set_key(&self) -> Option<(u64, u8)> {
        match self {
            Op::Set { id, value } => Some((*id, value.kind())),
            Op::Settings(_) => Some((u64::MAX, u8::MAX)),
            _ => None,
        }
    }

    /// Heap bytes it holds, its own size included.
    pub fn heap_bytes(&self) -> usize {
        size_of::<Self>()
            + match self {
                Op::Set { value, .. } => value.heap_bytes(),
                Op::Spawn(records) => records.iter().map(EntityRecord::heap_bytes).sum(),
                Op::Despawn(ids) => ids.capacity() * size_of::<u64>(),
                Op::Parent { .. } => 0,
                Op::Settings(_) => size_of::<SceneSettings>(),
            }
    }

    /// Applies the op to `world`; returns the op that undoes it. A refused op changes nothing.
    pub fn apply(self, world: &mut World) -> Result<Op, String> {
        let find = |world: &World, id: u64| {
            crate::scene::components::entity_by_id(world, id).ok_or_else(|| format!("no entity {id}"))
        };
        match self {
            Op::Set { id, value } => {
                let entity = find(world, id)?;
                let old = set(world, entity, id, value)?;
                Ok(Op::Set { id, value: old })
            }
            Op::Spawn(records) => {
                for r in &records {
                    if crate::scene::components::entity_by_id(world, r.id).is_some() {
                        return Err(format!("entity {} exists already", r.id));
                    }
                }
                let ids: std::collections::HashSet<u64> = records.iter().map(|r| r.id).collect();
                let roots =
                    records.iter().filter(|r| r.parent.is_none_or(|p| !ids.contains(&p))).map(|r| r.id).collect();
                for r in &records {
                    r.spawn(world);
                }
                Ok(Op::Despawn(roots))
            }
            Op::Despawn(ids) => {
                let entities: Vec<Entity> = ids.iter().map(|id| find(world, *id)).collect::<Result<_, _>>()?;
                // An entity below another one being deleted goes with it.
                let roots = topmost(world, &entities);
                let mut records = Vec::new();
                for &root in &roots {
                    EntityRecord::capture_subtree(world, root, &mut records);
                }
                for root in roots {
                    world.entity_mut(root).despawn();
                }
                Ok(Op::Spawn(records))
            }
            Op::Parent { id, parent, transform } => {
                let entity = find(world, id)?;
                let parent_entity = parent.map(|p| find(world, p)).transpose()?;
                let old_parent =
                    world.get::<ChildOf>(entity).and_then(|c| world.get::<EntityId>(c.parent())).map(|p| p.0);
                let old_transform = world.get::<Transform>(entity).copied().unwrap_or_default();
                let mut e = world.entity_mut(entity);
                match parent_entity {
                    Some(p) => {
                        e.insert(ChildOf(p));
                    }
                    None => {
                        e.remove::<ChildOf>();
                    }
                }
                e.insert(transform);
                Ok(Op::Parent { id, parent: old_parent, transform: old_transform })
            }
            Op::Settings(settings) => {
                let old = world.resource::<SceneSettings>().clone();
                if old != *settings {
                    world.insert_resource(*settings);
                }
                Ok(Op::Settings(Box::new(old)))
            }
        }
    }
}

/// Sets one value of `entity` (scene id `id`); returns what it was. A value equal to the one
/// there is not written, so change detection sees only real changes.
pub(super) fn set(world: &mut World, entity: Entity, id: u64, value: Property) -> Result<Property, String> {
    let mut e = world.entity_mut(entity);
    let old = match value {
        Property::Transform(t) => {
            let old = e.get::<Transform>().copied().ok_or_else(|| format!("entity {id} has no transform"))?;
            if old != t {
                e.insert(t);
            }
            Property::Transform(old)
        }
        Property::Material(m) => {
            let old = e.get::<PhongMaterial>().cloned().ok_or_else(|| format!("entity {id} has no material"))?;
            if old != *m {
                e.insert(*m);
            }
            Property::Material(Box::new(old))
        }
        Property::Light(l) => {
            let old = e.get::<Light>().copied().ok_or_else(|| format!("entity {id} is not a light"))?;
            if old != l {
                e.insert(l);
            }
            Property::Light(old)
        }
        Property::Camera(c) => {
            let old = e.get::<Camera>().copied().ok_or_else(|| format!("entity {id} is not a camera"))?;
            if old != c {
                e.insert(c);
            }
            Property::Camera(old)
        }
        Property::Name(n) => {
            let old = e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default();
            if n == old {
            } else if n.is_empty() {
                e.remove::<Name>();
            } else {
                e.insert(Name(n));
            }
            Property::Name(old)
        }
        Property::Hidden(hidden) => {
            let old = e.contains::<Hidden>();
            if hidden == old {
            } else if hidden {
                e.insert(Hidden);
            } else {
                e.remove::<Hidden>();
            }
            Property::Hidden(old)
        }
        Property::CastsShadows(casts) => {
            let old = !e.contains::<CastsNoShadows>();
            if casts == old {
            } else if casts {
                e.remove::<CastsNoShadows>();
            } else {
                e.insert(CastsNoShadows);
            }
            Property::CastsShadows(old)
        }
        Property::ModelPath(path) => {
            let mut root = e.get_mut::<ModelRoot>().ok_or_else(|| format!("entity {id} is not a model"))?;
            let old = root.path.clone();
            if old != path {
                root.path = path;
            }
            Property::ModelPath(old)
        }
    };
    Ok(old)
}

/// Applies `ops` in order; returns their inverses in the order that undoes them. When one is
/// refused, those already applied are undone and the world is as it was.
pub fn apply_ops(world: &mut World, ops: Vec<Op>) -> Result<Vec<Op>, String> {
    let mut inverse = Vec::with_capacity(ops.len());
    for op in ops {
        match op.apply(world) {
            Ok(undo) => inverse.push(undo),
            Err(message) => {
                for undo in inverse.into_iter().rev() {
                    if let Err(e) = undo.apply(world) {
                        tracing::error!("rolling back a refused edit failed: {e}");
                    }
                }
                return Err(message);
            }
        }
    }
    inverse.reverse();
    Ok(inverse)
}

/// The entities of `entities` that no other of them is above, each once, in order: the roots
/// of the subtrees they make together.
pub fn topmost(world: &World, entities: &[Entity]) -> Vec<Entity> {
    let chosen: std::collections::HashSet<Entity> = entities.iter().copied().collect();
    let mut roots = Vec::new();
    for &entity in entities {
        let mut at = world.get::<ChildOf>(entity).map(ChildOf::parent);
        let mut covered = false;
        while let Some(p) = at {
            covered |= chosen.contains(&p);
            at = world.get::<ChildOf>(p).map(ChildOf::parent);
        }
        if !covered && !roots.contains(&entity) {
            roots.push(entity);
        }
    }
    roots
}

/// `world_from_local` of an entity from the local transforms up its parent chain, exact whether
/// or not the schedule has run since the last edit.
pub fn world_from_local(world: &World, entity: Entity) -> DAffine3 {
    let mut m = DAffine3::IDENTITY;
    let mut at = Some(entity);
    while let Some(e) = at {
        if let Some(t) = world.get::<Transform>(e) {
            m = t.to_affine() * m;
        }
        at = world.get::<ChildOf>(e).map(ChildOf::parent);
    }
    m
}
