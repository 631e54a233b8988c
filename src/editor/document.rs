//! The document being edited: the scene, its file, the selection and the undo history, with
//! every edit the editor offers as a method (the UI, the shortcuts and the property tests all
//! call these). No egui and no wgpu here.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy_ecs::prelude::{ChildOf, Children, Entity, With};
use glam::{DQuat, DVec3};

use super::history::History;
use crate::assets::mesh::MeshKey;
use crate::import::{ImportOptions, is_model_path, load_model};
use crate::scene::components::{
    Attenuation, Camera, EntityId, GlobalTransform, Hidden, Light, LightKind, MeshComponent, Name, PhongMaterial,
    Transform,
};
use crate::scene::file::{EntityFile, ModelFile};
use crate::scene::mesh_ref::{MeshRef, Shading, Shape};
use crate::scene::model::{LoadContext, ModelNodeOf, ModelRoot, scene_for_model};
use crate::scene::{Scene, SceneFile};

/// Why an edit or a file operation was refused; shown to the user as it reads.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    #[error("{0}")]
    Refused(String),
    #[error(transparent)]
    File(#[from] crate::scene::SceneFileError),
    #[error(transparent)]
    Import(#[from] crate::import::ImportError),
}

/// What "Create" makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NewEntity {
    Primitive(Shape),
    Light(LightKind),
    Camera,
    Empty,
}

impl NewEntity {
    /// Every kind the Create menu offers, with its label.
    pub const ALL: [(&'static str, NewEntity); 11] = [
        ("Plane", NewEntity::Primitive(Shape::Plane)),
        ("Cube", NewEntity::Primitive(Shape::Cube)),
        ("Sphere", NewEntity::Primitive(Shape::Sphere { segments: crate::scene::mesh_ref::DEFAULT_SEGMENTS })),
        ("Cylinder", NewEntity::Primitive(Shape::Cylinder { segments: crate::scene::mesh_ref::DEFAULT_SEGMENTS })),
        ("Cone", NewEntity::Primitive(Shape::Cone { segments: crate::scene::mesh_ref::DEFAULT_SEGMENTS })),
        ("Arrow", NewEntity::Primitive(Shape::Arrow { segments: crate::scene::mesh_ref::DEFAULT_SEGMENTS })),
        ("Directional light", NewEntity::Light(LightKind::Directional)),
        ("Point light", NewEntity::Light(LightKind::Point)),
        ("Spot light", NewEntity::Light(LightKind::Spot { cutoff_deg: 30.0, exponent: 2.0 })),
        ("Camera", NewEntity::Camera),
        ("Empty", NewEntity::Empty),
    ];

    fn base_name(self) -> &'static str {
        match self {
            NewEntity::Primitive(Shape::Plane) => "Plane",
            NewEntity::Primitive(Shape::Cube) => "Cube",
            NewEntity::Primitive(Shape::Sphere { .. }) => "Sphere",
            NewEntity::Primitive(Shape::Cylinder { .. }) => "Cylinder",
            NewEntity::Primitive(Shape::Cone { .. }) => "Cone",
            NewEntity::Primitive(Shape::Arrow { .. }) => "Arrow",
            NewEntity::Light(LightKind::Directional) => "Directional light",
            NewEntity::Light(LightKind::Point) => "Point light",
            NewEntity::Light(LightKind::Spot { .. }) => "Spot light",
            NewEntity::Camera => "Camera",
            NewEntity::Empty => "Empty",
        }
    }
}

/// Entities copied with Ctrl+C: their scene-file form, pasted with fresh ids.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clipboard {
    entities: Vec<EntityFile>,
}

impl Clipboard {
    pub fn is_empty(&self) -> bool {
        self.entities.is_empty()
    }
}

/// A scene being edited.
pub struct Document {
    pub scene: Scene,
    /// The file it was opened from or last saved to; `None` until saved.
    pub path: Option<PathBuf>,
    /// Loads models and textures once; its folder is the one paths in the file are relative to.
    context: LoadContext,
    pub history: History,
    /// The scene file as last opened or saved, to tell whether there are unsaved changes.
    saved: Arc<str>,
    /// Entity ids selected; the last is the active one (the inspector shows it).
    pub selection: Vec<u64>,
    /// Bumped whenever `scene` is rebuilt, so the renderer knows its slots started again.
    pub generation: u64,
    error: Option<String>,
    /// The selection when the action being recorded began, where the action changes it.
    selection_before: Option<Vec<u64>>,
}

impl Document {
    /// A document for `file`, whose paths are relative to `base_dir`.
    pub fn from_file(file: &SceneFile, path: Option<PathBuf>, mut context: LoadContext) -> Self {
        let mut scene = file.to_scene_with(&mut context);
        let snapshot: Arc<str> = SceneFile::from_scene(&mut scene).to_ron_string().into();
        Self {
            scene,
            path,
            context,
            history: History::new(snapshot.clone(), Vec::new()),
            saved: snapshot,
            selection: Vec::new(),
            generation: 0,
            error: None,
            selection_before: None,
        }
    }

    /// The built-in default scene, untitled.
    pub fn default_scene() -> Self {
        let file = SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "<built-in default scene>")
            .expect("the built-in scene is valid");
        Self::from_file(&file, None, LoadContext::new(current_dir()))
    }

    /// File > New: an empty scene with a camera and a light, untitled.
    pub fn new_scene() -> Self {
        let camera = EntityFile {
            translation: crate::scene::file::vec3_file(DVec3::new(0.0, 1.5, 6.0)),
            rotation: crate::scene::file::quat_file(DQuat::from_rotation_x(-0.2)),
            camera: Some(crate::scene::file::CameraFile::Perspective {
                fov_y_deg: crate::scene::file::FovDeg(45.0),
                near: crate::scene::file::Positive(0.1),
            }),
            ..EntityFile::new(1, "Camera")
        };
        let sun = EntityFile {
            translation: crate::scene::file::vec3_file(DVec3::new(0.0, 3.0, 0.0)),
            rotation: crate::scene::file::quat_file(DQuat::from_euler(glam::EulerRot::YXZ, 0.5, -0.9, 0.0)),
            light: Some(crate::scene::file::LightFile::Directional {
                color: crate::scene::file::color_file(DVec3::splat(0.8)),
            }),
            ..EntityFile::new(2, "Sun")
        };
        let file = SceneFile {
            format_version: crate::scene::file::FORMAT_VERSION,
            settings: crate::scene::SceneSettings { active_camera: Some("Camera".into()), ..Default::default() },
            entities: vec![camera, sun],
        };
        Self::from_file(&file, None, LoadContext::new(current_dir()))
    }

    /// Opens a scene file, or a model (as an untitled scene framed by a camera and lights).
    /// Files the scene refers to outside its folder are refused (see [`Document::refused`]).
    pub fn open(path: &Path) -> Result<Self, EditError> {
        Self::open_with(path, ImportOptions::default())
    }

    /// [`Document::open`] with import options: `allow_outside_paths` reads files the scene
    /// refers to outside its folder.
    pub fn open_with(path: &Path, import: ImportOptions) -> Result<Self, EditError> {
        let dir = folder_of(path);
        let mut context = LoadContext::new(&dir);
        context.import = import;
        if is_model_path(path) {
            let model = Arc::new(load_model(path, &import)?);
            let file = scene_for_model(path, &model, &dir, true);
            context.preload(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()), model);
            return Ok(Self::from_file(&file, None, context));
        }
        let file = SceneFile::load(path)?;
        Ok(Self::from_file(&file, Some(path.to_path_buf()), context))
    }

    /// Replaces the scene with a recovered state (an autosave) as one undo step, so undo goes
    /// back to the file as saved.
    pub fn recover(&mut self, text: &str) -> Result<(), EditError> {
        let file = SceneFile::from_ron_str(text, "<recovery file>")?;
        self.apply_file(&file, "Recover unsaved changes".into());
        Ok(())
    }

    /// Paths the scene refers to outside its folder that were not read (absolute or `..`).
    pub fn refused(&self) -> &[String] {
        &self.context.refused
    }

    /// The folder paths in the scene are relative to.
    pub fn base_dir(&self) -> &Path {
        &self.context.base_dir
    }

    /// The scene file for the scene as it is now.
    pub fn to_file(&mut self) -> SceneFile {
        SceneFile::from_scene(&mut self.scene)
    }

    fn snapshot(&mut self) -> Arc<str> {
        self.to_file().to_ron_string().into()
    }

    /// Whether the scene differs from the file as last opened or saved.
    pub fn is_dirty(&self) -> bool {
        *self.history.current().snapshot != *self.saved
    }

    /// Ends a user action: records the scene as it now is as one undo step. An action that
    /// changed nothing records nothing. Returns whether a step was recorded.
    ///
    /// A state the scene file would refuse to load is not recorded: the live scene goes back
    /// to the last step and the reason waits in [`Document::take_error`].
    pub fn commit(&mut self, label: impl Into<String>) -> bool {
        let label = label.into();
        let before = self.selection_before.take().unwrap_or_else(|| self.selection.clone());
        let snapshot = self.snapshot();
        if let Err(e) = SceneFile::from_ron_str(&snapshot, "<edit>") {
            self.error = Some(format!("{label} was undone: it would make the scene file invalid ({e})"));
            let entry = self.history.current().clone();
            self.rebuild(&entry.snapshot);
            return false;
        }
        self.history.push(label, snapshot, before, self.selection.clone())
    }

    /// Remembers the selection an action that changes it began with (for undo to restore).
    fn begin(&mut self) {
        self.selection_before = Some(self.selection.clone());
    }

    /// The reason the last edit was refused, once.
    pub fn take_error(&mut self) -> Option<String> {
        self.error.take()
    }

    /// Throws away uncommitted changes to the live scene (a drag cancelled with Escape).
    pub fn revert_uncommitted(&mut self) {
        let entry = self.history.current().clone();
        if *self.snapshot() != *entry.snapshot {
            self.rebuild(&entry.snapshot);
        }
    }

    pub fn undo(&mut self) -> bool {
        let index = self.history.current_index();
        index > 0 && self.jump(index - 1)
    }

    pub fn redo(&mut self) -> bool {
        self.jump(self.history.current_index() + 1)
    }

    /// Goes to history entry `index` (the History panel), restoring its scene and selection.
    pub fn jump(&mut self, index: usize) -> bool {
        let Some((snapshot, selection)) = self.history.jump(index) else { return false };
        self.rebuild(&snapshot);
        self.selection = selection.into_iter().filter(|id| self.entity(*id).is_some()).collect();
        true
    }

    /// Replaces the scene with the one `text` describes (a snapshot, so it is valid).
    fn rebuild(&mut self, text: &str) {
        match SceneFile::from_ron_str(text, "<undo history>") {
            Ok(file) => {
                self.scene = file.to_scene_with(&mut self.context);
                self.generation += 1;
            }
            Err(error) => tracing::error!("an undo snapshot did not parse back: {error}"),
        }
    }

    /// Rebuilds the scene from an edited file and records the step.
    fn apply_file(&mut self, file: &SceneFile, label: String) {
        self.rebuild(&file.to_ron_string());
        self.commit(label);
    }

    /// Saves to `path` atomically. Saving into another folder rewrites model and texture paths
    /// so they still point at the same files.
    pub fn save(&mut self, path: &Path) -> Result<(), EditError> {
        let mut file = self.to_file();
        let new_dir = folder_of(path);
        let old_dir = self.context.base_dir.clone();
        let moved = canonical(&new_dir) != canonical(&old_dir);
        if moved {
            rebase_paths(&mut file, &old_dir, &new_dir);
        }
        file.save(path)?;
        self.path = Some(path.to_path_buf());
        if moved {
            self.context.base_dir = new_dir;
            self.rebuild(&file.to_ron_string());
            // The rebased file is the state now; it replaces the current entry's text so the
            // document is clean, and undo still goes back to the earlier states.
            let snapshot = self.snapshot();
            self.history.push("Save As".into(), snapshot, self.selection.clone(), self.selection.clone());
        }
        self.saved = self.history.current().snapshot.clone();
        Ok(())
    }

    /// The ECS entity with scene id `id`.
    pub fn entity(&self, id: u64) -> Option<Entity> {
        self.scene.entity(id)
    }

    /// The scene id of an entity.
    pub fn id_of(&self, entity: Entity) -> Option<u64> {
        self.scene.world.get::<EntityId>(entity).map(|id| id.0)
    }

    /// An id no entity, model node or model id range uses.
    pub fn next_id(&mut self) -> u64 {
        let world = &mut self.scene.world;
        let mut next = 1;
        for id in world.query::<&EntityId>().iter(world) {
            next = next.max(id.0 + 1);
        }
        for root in world.query::<&ModelRoot>().iter(world) {
            next = next.max(root.first_id + root.keys.len() as u64);
        }
        next
    }

    /// A name not used yet: `base`, else `base 2`, `base 3`...
    pub fn unique_name(&mut self, base: &str) -> String {
        let world = &mut self.scene.world;
        let names: HashSet<String> = world.query::<&Name>().iter(world).map(|n| n.0.clone()).collect();
        if !names.contains(base) {
            return base.to_owned();
        }
        numbered(base, |n| names.contains(n))
    }

    /// Creates an entity at `position` (world space) and selects it.
    pub fn create(&mut self, kind: NewEntity, position: DVec3) -> u64 {
        self.begin();
        let id = self.next_id();
        let name = self.unique_name(kind.base_name());
        // Lights and cameras look forward and down, as new lights do in Godot and Blender.
        let rotation = match kind {
            NewEntity::Light(_) => DQuat::from_euler(glam::EulerRot::YXZ, 0.4, -0.9, 0.0),
            _ => DQuat::IDENTITY,
        };
        let mut entity = self.scene.world.spawn((
            EntityId(id),
            Name(name.clone()),
            Transform { translation: position, rotation, scale: DVec3::ONE },
            GlobalTransform::default(),
        ));
        match kind {
            NewEntity::Primitive(shape) => {
                let shading = if matches!(shape, Shape::Cube | Shape::Plane) { Shading::Flat } else { Shading::Smooth };
                entity.insert((
                    MeshComponent(MeshKey::Ref(MeshRef::Primitive { shape, shading })),
                    PhongMaterial::default(),
                ));
            }
            NewEntity::Light(kind) => {
                let attenuation = match kind {
                    LightKind::Directional => Attenuation::NONE,
                    _ => Attenuation { constant: 1.0, linear: 0.09, quadratic: 0.032 },
                };
                entity.insert(Light { kind, color: DVec3::splat(0.8), attenuation });
            }
            NewEntity::Camera => {
                entity.insert(Camera::default());
            }
            NewEntity::Empty => {}
        }
        self.selection = vec![id];
        self.commit(format!("Create {name}"));
        id
    }

    /// Adds a model by reference (OBJ, glTF, GLB) as a new root at `position`, and selects it.
    pub fn import_model(&mut self, path: &Path, position: DVec3) -> Result<u64, EditError> {
        if !is_model_path(path) {
            return Err(EditError::Refused(format!(
                "{}: not a model file; expected .obj, .gltf or .glb",
                path.display()
            )));
        }
        // Imported once here so that a broken model is an error, not a placeholder.
        let resolved = canonical(path);
        let model = Arc::new(load_model(path, &self.context.import)?);
        self.context.preload(resolved.clone(), model);
        let base = canonical(&self.context.base_dir);
        let relative = pathdiff::diff_paths(&resolved, &base).unwrap_or(resolved);
        self.begin();
        let id = self.next_id();
        let mut file = self.to_file();
        let name = path.file_stem().map_or_else(|| "Model".to_owned(), |s| s.to_string_lossy().into_owned());
        let name = self.unique_name(&name);
        file.entities.push(EntityFile {
            translation: crate::scene::file::vec3_file(position),
            model: Some(ModelFile {
                path: relative.to_string_lossy().replace('\\', "/"),
                first_id: id + 1,
                deleted: Vec::new(),
                nodes: Vec::new(),
            }),
            ..EntityFile::new(id, &name)
        });
        self.selection = vec![id];
        self.apply_file(&file, format!("Import {name}"));
        Ok(id)
    }

    /// Whether `id` is a node of an imported model (whose place in the hierarchy is the model's).
    pub fn is_model_node(&mut self, id: u64) -> bool {
        self.entity(id).is_some_and(|e| self.scene.world.get::<ModelNodeOf>(e).is_some())
    }

    /// Deletes the entities (and everything below them).
    pub fn delete(&mut self, ids: &[u64]) -> Result<(), EditError> {
        let entities: Vec<Entity> = ids.iter().filter_map(|id| self.entity(*id)).collect();
        if entities.is_empty() {
            return Err(EditError::Refused("nothing selected to delete".into()));
        }
        self.begin();
        for entity in &entities {
            if let Ok(entity) = self.scene.world.get_entity_mut(*entity) {
                entity.despawn();
            }
        }
        self.selection.clear();
        self.check_active_camera();
        let label = if ids.len() == 1 { "Delete".to_owned() } else { format!("Delete {} entities", ids.len()) };
        self.commit(label);
        Ok(())
    }

    /// The entities as a clipboard: each with everything below it that the scene file writes as
    /// an entity. Model nodes cannot be copied on their own (their meshes live in the model).
    pub fn copy(&mut self, ids: &[u64]) -> Result<Clipboard, EditError> {
        for &id in ids {
            if self.is_model_node(id) {
                return Err(EditError::Refused(format!(
                    "entity {id} is part of an imported model; copy the model's root to copy the model"
                )));
            }
        }
        let file = self.to_file();
        let roots: HashSet<u64> = ids.iter().copied().collect();
        let mut children: HashMap<u64, Vec<u64>> = HashMap::new();
        for e in &file.entities {
            if let Some(parent) = e.parent {
                children.entry(parent).or_default().push(e.id);
            }
        }
        // Roots whose ancestor is also copied come along with that ancestor.
        let parent_of: HashMap<u64, u64> = file.entities.iter().filter_map(|e| Some((e.id, e.parent?))).collect();
        let has_copied_ancestor = |mut id: u64| {
            while let Some(&p) = parent_of.get(&id) {
                if roots.contains(&p) {
                    return true;
                }
                id = p;
            }
            false
        };
        let mut wanted = HashSet::new();
        let mut stack: Vec<u64> = ids.iter().copied().filter(|id| !has_copied_ancestor(*id)).collect();
        while let Some(id) = stack.pop() {
            if wanted.insert(id) {
                stack.extend(children.get(&id).into_iter().flatten());
            }
        }
        let entities = file.entities.into_iter().filter(|e| wanted.contains(&e.id)).collect();
        Ok(Clipboard { entities })
    }

    /// Pastes a clipboard with fresh ids, next to where it was copied from (same parent when
    /// that still exists); selects the pasted roots.
    pub fn paste(&mut self, clipboard: &Clipboard, label: &str) -> Result<Vec<u64>, EditError> {
        if clipboard.is_empty() {
            return Err(EditError::Refused("the clipboard is empty".into()));
        }
        self.begin();
        let mut file = self.to_file();
        let existing: HashSet<u64> = file.entities.iter().map(|e| e.id).collect();
        let mut next = self.next_id();
        let mut new_id: HashMap<u64, u64> = HashMap::new();
        for e in &clipboard.entities {
            new_id.insert(e.id, next);
            next += 1;
            if let Some(model) = &e.model {
                // The model's node ids move with it, keeping their offsets from `first_id`.
                let span = model.nodes.iter().map(|n| n.id.saturating_sub(model.first_id) + 1).max().unwrap_or(0);
                next += span.max(1) + 1024;
            }
        }
        let mut pasted_roots = Vec::new();
        let mut used_names: HashSet<String> = file.entities.iter().map(|e| e.name.clone()).collect();
        for e in &clipboard.entities {
            let mut copy = e.clone();
            copy.id = new_id[&e.id];
            let parent_copied = e.parent.is_some_and(|p| new_id.contains_key(&p));
            if parent_copied {
                copy.parent = e.parent.map(|p| new_id[&p]);
            } else {
                copy.parent = e.parent.filter(|p| existing.contains(p) || self.entity(*p).is_some());
                pasted_roots.push(copy.id);
                if !copy.name.is_empty() {
                    let base = copy.name.clone();
                    copy.name =
                        if used_names.contains(&base) { numbered(&base, |n| used_names.contains(n)) } else { base };
                    used_names.insert(copy.name.clone());
                }
            }
            if let Some(model) = &mut copy.model {
                let first = copy.id + 1;
                for node in &mut model.nodes {
                    node.id = first + node.id.saturating_sub(model.first_id);
                }
                model.first_id = first;
            }
            file.entities.push(copy);
        }
        // Children of copied model nodes point at the nodes' new ids.
        let node_map: HashMap<u64, u64> = clipboard
            .entities
            .iter()
            .zip(file.entities.iter().rev().take(clipboard.entities.len()).rev())
            .filter_map(|(old, new)| Some((old.model.as_ref()?, new.model.as_ref()?)))
            .flat_map(|(old, new)| old.nodes.iter().zip(&new.nodes).map(|(a, b)| (a.id, b.id)))
            .collect();
        let count = clipboard.entities.len();
        let start = file.entities.len() - count;
        for e in &mut file.entities[start..] {
            if let Some(p) = e.parent
                && let Some(&moved) = node_map.get(&p)
            {
                e.parent = Some(moved);
            }
        }
        self.selection.clone_from(&pasted_roots);
        self.apply_file(&file, label.to_owned());
        Ok(pasted_roots)
    }

    /// Ctrl+D: copies and pastes in one step.
    pub fn duplicate(&mut self, ids: &[u64]) -> Result<Vec<u64>, EditError> {
        let clipboard = self.copy(ids)?;
        self.paste(&clipboard, "Duplicate")
    }

    /// Moves `id` under `parent` (or to the top level), keeping where it is in the world.
    pub fn reparent(&mut self, id: u64, parent: Option<u64>) -> Result<(), EditError> {
        if self.is_model_node(id) {
            return Err(EditError::Refused(format!(
                "entity {id} is part of an imported model and keeps its place in the model; move the model's root instead"
            )));
        }
        let entity = self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?;
        let parent_entity = match parent {
            Some(p) => Some(self.entity(p).ok_or_else(|| EditError::Refused(format!("no entity {p}")))?),
            None => None,
        };
        if let Some(p) = parent_entity {
            let mut at = Some(p);
            while let Some(e) = at {
                if e == entity {
                    return Err(EditError::Refused("an entity cannot be moved under itself or its descendants".into()));
                }
                at = self.scene.world.get::<ChildOf>(e).map(ChildOf::parent);
            }
        }
        self.scene.update();
        let world_from_local = self.scene.world.get::<GlobalTransform>(entity).map_or_else(Default::default, |g| g.0);
        let world_from_parent = parent_entity
            .and_then(|p| self.scene.world.get::<GlobalTransform>(p))
            .map_or(glam::DAffine3::IDENTITY, |g| g.0);
        let local = world_from_parent.inverse() * world_from_local;
        let (scale, rotation, translation) = local.to_scale_rotation_translation();
        let mut e = self.scene.world.entity_mut(entity);
        match parent_entity {
            Some(p) => e.insert(ChildOf(p)),
            None => e.remove::<ChildOf>(),
        };
        e.insert(Transform { translation, rotation: rotation.normalize(), scale });
        self.commit(match parent {
            Some(p) => format!("Parent to {p}"),
            None => "Clear parent".into(),
        });
        Ok(())
    }

    /// Renames an entity.
    pub fn rename(&mut self, id: u64, name: &str) -> Result<(), EditError> {
        let entity = self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?;
        self.set_name(entity, name);
        self.commit(format!("Rename to {name}"));
        Ok(())
    }

    /// Sets an entity's name without recording a step; the scene's active camera, which is
    /// named, follows its camera.
    pub fn set_name(&mut self, entity: Entity, name: &str) {
        let old = self.scene.world.get::<Name>(entity).map(|n| n.0.clone());
        let is_camera = self.scene.world.get::<Camera>(entity).is_some();
        self.scene.world.entity_mut(entity).insert(Name(name.to_owned()));
        let mut settings = self.scene.world.resource_mut::<crate::scene::SceneSettings>();
        if is_camera && old.is_some() && settings.active_camera == old {
            settings.active_camera = Some(name.to_owned());
        }
    }

    /// Forgets the active camera when no camera has its name any more (it was deleted), so
    /// the file stays valid and renders use the first camera.
    fn check_active_camera(&mut self) {
        let Some(active) = self.scene.settings().active_camera.clone() else { return };
        let world = &mut self.scene.world;
        let exists = world.query_filtered::<&Name, With<Camera>>().iter(world).any(|n| n.0 == active);
        if !exists {
            world.resource_mut::<crate::scene::SceneSettings>().active_camera = None;
        }
    }

    /// Hides or shows an entity (and what is below it).
    pub fn set_hidden(&mut self, id: u64, hidden: bool) -> Result<(), EditError> {
        let entity = self.entity(id).ok_or_else(|| EditError::Refused(format!("no entity {id}")))?;
        let mut e = self.scene.world.entity_mut(entity);
        if hidden {
            e.insert(Hidden);
        } else {
            e.remove::<Hidden>();
        }
        self.commit(if hidden { "Hide" } else { "Show" });
        Ok(())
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

/// `base 2`, `base 3`... the first that `used` says is free.
fn numbered(base: &str, used: impl Fn(&str) -> bool) -> String {
    let mut i = 2u64;
    loop {
        let name = format!("{base} {i}");
        if !used(&name) {
            return name;
        }
        i += 1;
    }
}

fn current_dir() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

/// The folder a file is in (`.` for a bare name).
pub fn folder_of(path: &Path) -> PathBuf {
    path.parent().filter(|p| !p.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Rewrites the model and texture paths of `file` from relative to `from` to relative to `to`.
fn rebase_paths(file: &mut SceneFile, from: &Path, to: &Path) {
    let to = canonical(to);
    let rebase = |path: &mut String| {
        let absolute = canonical(&from.join(&*path));
        if let Some(relative) = pathdiff::diff_paths(&absolute, &to) {
            *path = relative.to_string_lossy().replace('\\', "/");
        }
    };
    for entity in &mut file.entities {
        if let Some(model) = &mut entity.model {
            rebase(&mut model.path);
            for node in &mut model.nodes {
                if let Some(texture) = node.material.as_mut().and_then(|m| m.diffuse_texture.as_mut()) {
                    rebase(texture);
                }
            }
        }
        if let Some(texture) = entity.material.as_mut().and_then(|m| m.diffuse_texture.as_mut()) {
            rebase(texture);
        }
    }
}
