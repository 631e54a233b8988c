//! Lowering: each [`Edit`] turned into the ops that make it on the world (sets, spawns,
//! reparents, pastes, imports), run in one transaction.

use super::super::edit::{Clipboard, Edit, EntityRecord, NewEntity, Property};
use super::super::edit_ops::{Op, world_from_local};
use crate::assets::library::MeshKey;
use crate::import::{Model, load_model};
use crate::scene::components::{Attenuation, Camera, EntityId, Light, LightKind, Name, PhongMaterial, Transform};
use crate::scene::mesh_ref::{MeshRef, Shading, Shape};
use crate::scene::model::ModelRoot;
use crate::scene::{Scene, SceneSettings};
use bevy_ecs::prelude::{ChildOf, Entity, With};
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::{Document, EditError, Tx, canonical, numbered, shadow_settings_label};

impl Document {
    /// Adds the model at `path`, imported here on the calling thread (the editor imports on a
    /// worker and applies [`Edit::AddModel`]); for tests and scripts.
    pub fn import_model(&mut self, path: &Path, position: DVec3) -> Result<u64, EditError> {
        let model = Arc::new(load_model(path, &self.context.import)?);
        let summary = self.apply(Edit::AddModel { path: path.to_path_buf(), model, position })?;
        Ok(summary.created.first().copied().unwrap_or_default())
    }

    /// Turns an edit into ops, applying each as it goes; returns the step's label and the ids made.
    /// Changes the scene settings as `change` says, as one op of `tx`.
    pub(super) fn set_settings(
        &mut self,
        tx: &mut Tx,
        change: impl FnOnce(&mut SceneSettings),
    ) -> Result<(), EditError> {
        let world = &mut self.scene.world;
        let mut settings = world.resource::<SceneSettings>().clone();
        change(&mut settings);
        tx.run(world, Op::Settings(Box::new(settings)))?;
        Ok(())
    }

    /// A new entity of `kind` at `position`, turned to look at `aim_at` if given, selected.
    pub(super) fn create_ops(
        &mut self,
        tx: &mut Tx,
        kind: NewEntity,
        position: DVec3,
        aim_at: Option<DVec3>,
    ) -> Result<(String, Vec<u64>), EditError> {
        let id = self.next_id()?;
        let name = self.unique_name(kind.base_name());
        let mut record = new_entity_record(kind, id, &name, position);
        if let Some(target) = aim_at.filter(|t| t.is_finite() && *t != position) {
            record.transform.rotation = super::super::placement::look_at(position, target);
        }
        tx.run(&mut self.scene.world, Op::Spawn(vec![record]))?;
        self.selection = vec![id];
        Ok((format!("Create {name}"), vec![id]))
    }

    pub(super) fn lower(&mut self, edit: Edit, tx: &mut Tx) -> Result<(String, Vec<u64>), EditError> {
        match edit {
            Edit::Set { id, value } => {
                let value = value.normalized();
                value.check().map_err(EditError::Refused)?;
                self.set_ops(tx, id, value)?;
                Ok((self.label_for_sets(&tx.forward, &tx.inverse_in_order()), Vec::new()))
            }
            Edit::SetMany(sets) => {
                for (id, value) in sets {
                    let value = value.normalized();
                    value.check().map_err(EditError::Refused)?;
                    self.set_ops(tx, id, value)?;
                }
                Ok((self.label_for_sets(&tx.forward, &tx.inverse_in_order()), Vec::new()))
            }
            Edit::SetActiveCamera(name) => {
                self.set_settings(tx, |s| s.active_camera.clone_from(&name))?;
                let label =
                    name.map_or_else(|| "Use the first camera".to_owned(), |n| format!("Make {n} the active camera"));
                Ok((label, Vec::new()))
            }
            Edit::SetShadowSettings(shadows) => {
                shadows.problem().map_or(Ok(()), |problem| Err(EditError::Refused(problem)))?;
                self.set_settings(tx, |s| s.shadows = shadows)?;
                Ok((shadow_settings_label(&shadows), Vec::new()))
            }
            Edit::Create { kind, position, aim_at } => {
                self.create_ops(tx, kind, crate::elements::flush_tiny_vec(position), aim_at)
            }
            Edit::AddModel { path, model, position } => {
                let id = self.free_ids(1 + model.nodes.len() as u64)?;
                let name = path.file_stem().map_or_else(|| "Model".to_owned(), |s| s.to_string_lossy().into_owned());
                let name = self.unique_name(&name);
                let records = self.model_records(&path, &model, id, &name, position);
                tx.run(&mut self.scene.world, Op::Spawn(records))?;
                self.selection = vec![id];
                Ok((format!("Import {name}"), vec![id]))
            }
            Edit::Delete(ids) => {
                if ids.is_empty() {
                    return Err(EditError::Refused("nothing selected to delete".into()));
                }
                let label = self.label_for_many("Delete", &ids);
                tx.run(&mut self.scene.world, Op::Despawn(ids))?;
                self.forget_deleted_active_camera(tx)?;
                self.selection.retain(|id| self.scene.entity(*id).is_some());
                Ok((label, Vec::new()))
            }
            Edit::Duplicate { ids, offset } => {
                let clipboard = self.copy(&ids)?;
                let label = self.label_for_many("Duplicate", &ids);
                let created = self.paste_ops(tx, &clipboard, offset)?;
                Ok((label, created))
            }
            Edit::Paste { clipboard, offset } => {
                if clipboard.is_empty() {
                    return Err(EditError::Refused("the clipboard is empty".into()));
                }
                let created = self.paste_ops(tx, &clipboard, offset)?;
                let label = match created.as_slice() {
                    [one] => format!("Paste {}", self.display_name(*one)),
                    many => format!("Paste {} entities", many.len()),
                };
                Ok((label, created))
            }
            Edit::Reparent { ids, parent } => self.reparent_ops(tx, &ids, parent).map(|label| (label, Vec::new())),
            Edit::ReplaceScene(file) => {
                let mut scene = file.to_scene_with(&mut self.context);
                let roots = self.roots();
                let records = {
                    let world = &mut scene.world;
                    let mut top: Vec<(u64, Entity)> = world
                        .query_filtered::<(Entity, &EntityId), bevy_ecs::query::Without<ChildOf>>()
                        .iter(world)
                        .map(|(e, id)| (id.0, e))
                        .collect();
                    top.sort_unstable();
                    let mut records = Vec::new();
                    for (_, e) in top {
                        EntityRecord::capture_subtree(world, e, &mut records);
                    }
                    records
                };
                let warnings = std::mem::take(&mut scene.world.resource_mut::<crate::scene::SceneWarnings>().0);
                let library = std::mem::take(&mut *scene.world.resource_mut::<crate::assets::library::MeshLibrary>());
                let world = &mut self.scene.world;
                world.resource_mut::<crate::assets::library::MeshLibrary>().merge_models(library);
                world.resource_mut::<crate::scene::SceneWarnings>().0.extend(warnings);
                if !roots.is_empty() {
                    tx.run(world, Op::Despawn(roots))?;
                }
                tx.run(world, Op::Spawn(records))?;
                tx.run(world, Op::Settings(Box::new(file.settings.clone())))?;
                self.selection.clear();
                Ok(("Recover unsaved changes".to_owned(), Vec::new()))
            }
        }
    }

    /// The ops of one value set: the value, and for a renamed active camera the setting that
    /// names it.
    pub(super) fn set_ops(&mut self, tx: &mut Tx, id: u64, value: Property) -> Result<(), EditError> {
        let entity = self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?;
        let world = &mut self.scene.world;
        let renamed_camera = match &value {
            Property::Name(new) if world.get::<Camera>(entity).is_some() => {
                let old = world.get::<Name>(entity).map(|n| n.0.clone());
                let settings = world.resource::<SceneSettings>();
                (old.is_some() && settings.active_camera == old).then(|| SceneSettings {
                    active_camera: (!new.is_empty()).then(|| new.clone()),
                    ..settings.clone()
                })
            }
            _ => None,
        };
        tx.run(world, Op::Set { id, value })?;
        if let Some(settings) = renamed_camera {
            tx.run(world, Op::Settings(Box::new(settings)))?;
        }
        Ok(())
    }

    /// Forgets the active camera when no camera has its name any more (it was deleted), so
    /// the file stays valid and renders use the first camera.
    pub(super) fn forget_deleted_active_camera(&mut self, tx: &mut Tx) -> Result<(), EditError> {
        let Some(active) = self.scene.settings().active_camera.clone() else { return Ok(()) };
        let world = &mut self.scene.world;
        let exists = world.query_filtered::<&Name, With<Camera>>().iter(world).any(|n| n.0 == active);
        if !exists {
            let settings = SceneSettings { active_camera: None, ..world.resource::<SceneSettings>().clone() };
            tx.run(world, Op::Settings(Box::new(settings)))?;
        }
        Ok(())
    }

    /// The records of a model added as a new root `id` at `position`: the root and one entity
    /// per node, built as loading a scene file naming the model builds them.
    pub(super) fn model_records(
        &mut self,
        path: &Path,
        model: &Arc<Model>,
        id: u64,
        name: &str,
        position: DVec3,
    ) -> Vec<EntityRecord> {
        let resolved = canonical(path);
        self.context.preload(resolved.clone(), model.clone());
        let base = canonical(&self.context.base_dir);
        let relative = pathdiff::diff_paths(&resolved, &base).unwrap_or_else(|| resolved.clone());
        let written = relative.to_string_lossy().replace('\\', "/");
        let resolved: Arc<Path> = resolved.into();
        let first_id = id + 1;
        // Built in a scratch world by the loader's own code, then captured.
        let mut scratch = Scene::new();
        let world = &mut scratch.world;
        let root = world
            .spawn((
                EntityId(id),
                Name(name.to_owned()),
                Transform::from_translation(position),
                crate::scene::components::GlobalTransform::default(),
            ))
            .id();
        crate::scene::model::instantiate(world, root, id, &resolved, model, &[], &HashMap::new(), &mut |index| {
            first_id + index as u64
        });
        world.entity_mut(root).insert(ModelRoot {
            path: written,
            resolved: resolved.clone(),
            keys: model.nodes.iter().map(|n| (n.key.clone(), n.parent)).collect(),
            deleted: Vec::new(),
            first_id,
            missing: None,
        });
        let mut records = Vec::new();
        EntityRecord::capture_subtree(world, root, &mut records);
        crate::scene::model::register_meshes(&mut self.scene.world, &resolved, model);
        let warnings = model.warnings.clone();
        self.scene.world.resource_mut::<crate::scene::SceneWarnings>().0.extend(warnings);
        records
    }

    /// Spawns copies of the clipboard with fresh ids, names and model id ranges; selects the
    /// copies' roots and returns them.
    pub(super) fn paste_ops(
        &mut self,
        tx: &mut Tx,
        clipboard: &Clipboard,
        offset: DVec3,
    ) -> Result<Vec<u64>, EditError> {
        // One block of ids for everything pasted: each entity one, each model root its range.
        let span_of = |r: &EntityRecord| {
            r.model_root.as_ref().map_or(0, |root| {
                clipboard
                    .records
                    .iter()
                    .filter(|n| n.model_node.as_ref().is_some_and(|m| m.root == r.id))
                    .map(|n| n.id.saturating_sub(root.first_id) + 1)
                    .max()
                    .unwrap_or(0)
                    .max(root.keys.len() as u64)
            })
        };
        let total: u64 = clipboard.records.iter().filter(|r| r.model_node.is_none()).map(|r| 1 + span_of(r)).sum();
        let mut next = self.free_ids(total)?;
        let mut new_id: HashMap<u64, u64> = HashMap::new();
        // Each model root keeps its nodes' offsets from its first id.
        let mut first_of: HashMap<u64, (u64, u64)> = HashMap::new();
        for r in &clipboard.records {
            if r.model_node.is_some() {
                continue;
            }
            new_id.insert(r.id, next);
            next += 1;
            if let Some(root) = &r.model_root {
                let span = span_of(r);
                first_of.insert(r.id, (root.first_id, next));
                next += span;
            }
        }
        for r in &clipboard.records {
            if let Some(node) = &r.model_node
                && let Some(&(old_first, new_first)) = first_of.get(&node.root)
            {
                new_id.insert(r.id, new_first + r.id.saturating_sub(old_first));
            }
        }
        let mut names = self.names();
        let mut records = Vec::with_capacity(clipboard.records.len());
        let mut roots = Vec::new();
        for r in &clipboard.records {
            let Some(&id) = new_id.get(&r.id) else { continue };
            let mut copy = r.clone();
            copy.id = id;
            if let Some(&p) = r.parent.and_then(|p| new_id.get(&p)) {
                copy.parent = Some(p);
            } else {
                copy.parent = r.parent.filter(|p| self.entity(*p).is_some());
                copy.transform.translation += offset;
                if let Some(name) = &copy.name {
                    let name = if names.contains(name) { numbered(name, |n| names.contains(n)) } else { name.clone() };
                    names.insert(name.clone());
                    copy.name = Some(name);
                }
                roots.push(id);
            }
            if let Some(root) = &mut copy.model_root
                && let Some(&(_, new_first)) = first_of.get(&r.id)
            {
                root.first_id = new_first;
            }
            if let Some(node) = &mut copy.model_node
                && let Some(&root) = new_id.get(&node.root)
            {
                node.root = root;
            }
            records.push(copy);
        }
        tx.run(&mut self.scene.world, Op::Spawn(records))?;
        self.selection.clone_from(&roots);
        Ok(roots)
    }

    /// Moves entities under `parent` (or to the top level), each keeping its world transform.
    pub(super) fn reparent_ops(&mut self, tx: &mut Tx, ids: &[u64], parent: Option<u64>) -> Result<String, EditError> {
        let parent_entity = match parent {
            Some(p) => Some(self.entity(p).ok_or_else(|| EditError::Refused(format!("no entity {p}")))?),
            None => None,
        };
        let ids: Vec<u64> = ids.iter().copied().filter(|id| Some(*id) != parent).collect();
        if ids.is_empty() {
            return Err(EditError::Refused("nothing to parent".into()));
        }
        let world_from_parent =
            parent_entity.map_or(glam::DAffine3::IDENTITY, |p| world_from_local(&self.scene.world, p));
        let mut ops = Vec::new();
        for &id in &ids {
            if self.is_model_node(id) {
                return Err(EditError::Refused(format!(
                    "{} is part of an imported model and keeps its place in the model; move the model's root instead",
                    self.display_name(id)
                )));
            }
            let entity = self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?;
            let mut at = parent_entity;
            while let Some(e) = at {
                if e == entity {
                    return Err(EditError::Refused(format!(
                        "{} cannot be moved under itself or what is below it",
                        self.display_name(id)
                    )));
                }
                at = self.scene.world.get::<ChildOf>(e).map(ChildOf::parent);
            }
            let current_parent = self.scene.world.get::<ChildOf>(entity).map(ChildOf::parent);
            if current_parent == parent_entity {
                continue;
            }
            let local = world_from_parent.inverse() * world_from_local(&self.scene.world, entity);
            let (scale, rotation, translation) = local.to_scale_rotation_translation();
            ops.push(Op::Parent {
                id,
                parent,
                transform: Transform { translation, rotation: rotation.normalize(), scale },
            });
        }
        for op in ops {
            tx.run(&mut self.scene.world, op)?;
        }
        Ok(match parent {
            Some(p) => format!("{} to {}", self.label_for_many("Parent", &ids), self.display_name(p)),
            None => self.label_for_many("Clear parent of", &ids),
        })
    }
}

/// The record of a new entity of `kind`.
pub(super) fn new_entity_record(kind: NewEntity, id: u64, name: &str, position: DVec3) -> EntityRecord {
    // Lights and cameras look forward and down, as new lights do in Godot and Blender.
    let rotation = match kind {
        NewEntity::Light(_) => DQuat::from_euler(glam::EulerRot::YXZ, 0.4, -0.9, 0.0),
        _ => DQuat::IDENTITY,
    };
    let mut record = EntityRecord::new(id, name, Transform { translation: position, rotation, scale: DVec3::ONE });
    match kind {
        NewEntity::Primitive(shape) => {
            let shading = if matches!(shape, Shape::Cube | Shape::Plane) { Shading::Flat } else { Shading::Smooth };
            record.mesh = Some(MeshKey::Ref(MeshRef::Primitive { shape, shading }));
            record.material = Some(PhongMaterial::default());
        }
        NewEntity::Light(kind) => {
            let attenuation = match kind {
                LightKind::Directional => Attenuation::NONE,
                _ => Attenuation { constant: 1.0, linear: 0.09, quadratic: 0.032 },
            };
            record.light = Some(Light {
                kind,
                color: DVec3::splat(0.8),
                intensity: 1.0,
                attenuation,
                shadows: true,
                muted: false,
            });
        }
        NewEntity::Camera => record.camera = Some(Camera::default()),
        NewEntity::Empty => {}
    }
    record
}
