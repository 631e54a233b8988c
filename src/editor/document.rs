//! The document being edited: the scene, its file, the selection and the undo history.
//! [`Document::apply`] is the one gate through which the editor changes the scene: it turns an
//! [`Edit`] into ops on the live world and records them, with their inverses, as one undo step.
//! No egui and no wgpu here.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy_ecs::prelude::{ChildOf, Children, Entity, With};
use glam::{DQuat, DVec3};

pub use super::edit::{Clipboard, Edit, EntityRecord, NewEntity, Property};
use super::edit::{Op, world_from_local};
use super::history::History;
use crate::assets::library::MeshKey;
use crate::import::{ImportOptions, Model, is_model_path, load_model};
use crate::scene::components::{Attenuation, Camera, EntityId, Light, LightKind, Name, PhongMaterial, Transform};
use crate::scene::file::EntityFile;
use crate::scene::file::scene_for_model;
use crate::scene::mesh_ref::{MeshRef, Shading, Shape};
use crate::scene::model::{LoadContext, ModelNodeOf, ModelRoot};
use crate::scene::{Scene, SceneFile, SceneSettings};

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

/// What an applied edit did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EditSummary {
    /// The step's label; `None` when the edit changed nothing and no step was recorded.
    pub step: Option<String>,
    /// Ids of the entities the edit made (the roots of what it pasted or imported).
    pub created: Vec<u64>,
}

/// A live edit in progress (a drag in a number field, a gizmo drag): applied as it goes, recorded
/// as one step when it ends.
#[derive(Debug, Default)]
struct Live {
    /// One op per value set, holding its latest value.
    forward: Vec<Op>,
    /// One op per value set, restoring what it was when the drag began.
    inverse: Vec<Op>,
    /// Where each value's op is in `forward`: a drag of a large selection stays linear.
    index: HashMap<(u64, u8), usize>,
    selection_before: Vec<u64>,
}

/// A scene being edited.
pub struct Document {
    pub scene: Scene,
    /// The file it was opened from or last saved to; `None` until saved.
    pub path: Option<PathBuf>,
    /// What the window calls it while it has no file ("Default scene"; `None`: "Untitled").
    pub unsaved_name: Option<String>,
    /// Loads models and textures once; its folder is the one paths in the file are relative to.
    context: LoadContext,
    pub history: History,
    /// The history's serial when last opened or saved (`None`: that state is gone).
    saved_serial: Option<u64>,
    /// Entity ids selected; the last is the active one (the inspector shows it).
    pub selection: Vec<u64>,
    live: Option<Live>,
    /// The scene file, kept up to date entry by entry for autosave.
    file_cache: crate::scene::file_cache::FileCache,
    /// Tells documents apart (a file opened replaces the document).
    instance: u64,
}

static NEXT_DOCUMENT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Document {
    /// A document for `file`, whose paths are relative to `context`'s folder.
    pub fn from_file(file: &SceneFile, path: Option<PathBuf>, mut context: LoadContext) -> Self {
        let mut scene = file.to_scene_with(&mut context);
        let history = History::new();
        let mut file_cache = crate::scene::file_cache::FileCache::new(&mut scene.world);
        file_cache.refresh(&mut scene.world);
        Self {
            scene,
            path,
            unsaved_name: None,
            context,
            saved_serial: Some(history.serial()),
            history,
            selection: Vec::new(),
            live: None,
            file_cache,
            instance: NEXT_DOCUMENT.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    /// The built-in default scene, not yet saved anywhere (its title says what it is).
    pub fn default_scene() -> Self {
        let file = SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "<built-in default scene>")
            .expect("the built-in scene is valid");
        Self {
            unsaved_name: Some("Default scene".to_owned()),
            ..Self::from_file(&file, None, LoadContext::new(current_dir()))
        }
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
                intensity: crate::scene::file::NonNegative(1.0),
                shadows: true,
                muted: false,
            }),
            ..EntityFile::new(2, "Sun")
        };
        let file = SceneFile {
            format_version: crate::scene::file::FORMAT_VERSION,
            settings: SceneSettings { active_camera: Some("Camera".into()), ..Default::default() },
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
        Self::open_trusting(path, import, &[])
    }

    /// [`Document::open_with`], reading files outside the scene's folder when they are inside
    /// one of the `trusted` folders (the editor's: where its user imported from or saved to).
    pub fn open_trusting(path: &Path, import: ImportOptions, trusted: &[PathBuf]) -> Result<Self, EditError> {
        let dir = folder_of(path);
        let mut context = LoadContext::new(&dir);
        context.import = import;
        context.trusted = trusted.iter().map(|d| canonical(d)).collect();
        if is_model_path(path) {
            let model = Arc::new(load_model(path, &import)?);
            let file = scene_for_model(path, &model, &dir, true);
            context.preload(canonical(path), model);
            return Ok(Self::from_file(&file, None, context));
        }
        let file = SceneFile::load(path)?;
        Ok(Self::from_file(&file, Some(path.to_path_buf()), context))
    }

    /// Replaces the scene with a recovered state (an autosave) as one undo step, so undo goes
    /// back to the file as saved.
    pub fn recover(&mut self, text: &str) -> Result<(), EditError> {
        let file = SceneFile::from_ron_str(text, "<recovery file>")?;
        self.apply(Edit::ReplaceScene(Box::new(file)))?;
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

    /// How models are imported into this document.
    pub fn import_options(&self) -> ImportOptions {
        self.context.import
    }

    /// The scene file for the scene as it is now.
    pub fn to_file(&mut self) -> SceneFile {
        SceneFile::from_scene(&mut self.scene)
    }

    /// The scene file as it is now, brought up to date entry by entry: costs what changed since
    /// the last call (autosave calls it on the UI thread and writes on its own).
    pub fn file_snapshot(&mut self) -> crate::scene::file_cache::FileSnapshot {
        self.file_cache.refresh(&mut self.scene.world)
    }

    /// Whether the scene differs from the file as last opened or saved.
    pub fn is_dirty(&self) -> bool {
        self.live.is_some() || self.saved_serial != Some(self.history.serial())
    }

    /// Names the document's current state: it changes with every step, undo and redo, and
    /// comes back when the history does.
    pub fn state_serial(&self) -> (u64, bool) {
        (self.history.serial(), self.live.is_some())
    }

    /// Which document this is: a new one for every file opened.
    pub fn instance(&self) -> u64 {
        self.instance
    }

    /// Brings derived data (world transforms, draw slots) up to date: the editor runs this once
    /// per frame, after the frame's edits.
    pub fn update(&mut self) {
        self.scene.update();
    }

    /// Applies an edit as one undo step. A refused edit changes nothing and says why; an edit
    /// that changes nothing records no step.
    pub fn apply(&mut self, edit: Edit) -> Result<EditSummary, EditError> {
        self.commit_live();
        let before = self.selection.clone();
        let mut tx = Tx::default();
        let result = self.lower(edit, &mut tx);
        match result {
            Ok((label, created)) => {
                let (forward, inverse) = tx.finish();
                if forward.is_empty() || same_values(&forward, &inverse) {
                    // Values set to what they were (nothing was written): nothing to record.
                    return Ok(EditSummary { step: None, created });
                }
                let live_ids: Vec<u64> =
                    self.selection.iter().copied().filter(|id| self.entity(*id).is_some()).collect();
                self.selection = live_ids;
                self.history.push(label.clone(), forward, inverse, before, self.selection.clone());
                Ok(EditSummary { step: Some(label), created })
            }
            Err(e) => {
                tx.rollback(&mut self.scene.world);
                self.selection = before;
                Err(e)
            }
        }
    }

    /// Applies a value set that is part of a drag: the whole drag becomes one step when
    /// [`Document::commit_live`] is called (the pointer was released).
    pub fn apply_live(&mut self, edit: Edit) -> Result<(), EditError> {
        let sets = match edit {
            Edit::Set { id, value } => vec![(id, value.normalized())],
            Edit::SetMany(sets) => sets.into_iter().map(|(id, value)| (id, value.normalized())).collect(),
            other => return self.apply(other).map(|_| ()),
        };
        for (_, value) in &sets {
            value.check().map_err(EditError::Refused)?;
        }
        let mut tx = Tx::default();
        for (id, value) in sets {
            // Through `set_ops`, so typing a new name for the active camera keeps it active.
            if let Err(e) = self.set_ops(&mut tx, id, value) {
                tx.rollback(&mut self.scene.world);
                return Err(e);
            }
        }
        let selection = self.selection.clone();
        let live = self.live.get_or_insert_with(|| Live { selection_before: selection, ..Live::default() });
        let (forward, inverse) = (tx.forward, tx.inverse);
        for (f, i) in forward.into_iter().zip(inverse) {
            let Some(key) = f.set_key() else { continue };
            if let Some(&at) = live.index.get(&key) {
                live.forward[at] = f;
            } else {
                live.index.insert(key, live.forward.len());
                live.forward.push(f);
                live.inverse.push(i);
            }
        }
        Ok(())
    }

    /// Whether a live edit is waiting to be recorded.
    pub fn has_live(&self) -> bool {
        self.live.is_some()
    }

    /// Records the live edit in progress as one step; returns its label, or `None` when there
    /// was none or it ended where it began.
    pub fn commit_live(&mut self) -> Option<String> {
        self.commit_live_as(None, None)
    }

    /// Records the live edit in progress as one step, its label followed by `detail` ("Move
    /// Cube" and "by 2 along X"); with `into_step`, the serial of the current step, as part of
    /// that step instead, renamed with the same label (a duplicate that follows the mouse is one
    /// action). Returns the label, or `None` when there was no live edit or it ended where it
    /// began.
    pub fn commit_live_as(&mut self, detail: Option<&str>, into_step: Option<u64>) -> Option<String> {
        let live = self.live.take()?;
        if same_values(&live.forward, &live.inverse) {
            return None;
        }
        let mut label = self.label_for_sets(&live.forward, &live.inverse);
        if let Some(detail) = detail.filter(|d| !d.is_empty()) {
            label = format!("{label} {detail}");
        }
        let mut inverse = live.inverse;
        inverse.reverse();
        if into_step == Some(self.history.serial()) {
            let whole = match self.history.undo_label() {
                Some(first) => format!("{first}, {}", lowercase_first(&label)),
                None => label,
            };
            if self.history.amend_current(whole.clone(), live.forward.clone(), inverse.clone(), self.selection.clone())
            {
                return Some(whole);
            }
            label = whole;
        }
        self.history.push(label.clone(), live.forward, inverse, live.selection_before, self.selection.clone());
        Some(label)
    }

    /// Undoes the current step and forgets it, as if it had never been made (a Blender-keys
    /// duplicate cancelled with Escape). `step` is its serial: anything else changes nothing.
    pub fn discard_step(&mut self, step: u64) -> bool {
        self.cancel_live();
        if self.history.serial() != step || !self.undo() {
            return false;
        }
        self.history.drop_redo_tail();
        true
    }

    /// Throws away the live edit in progress (a drag cancelled with Escape).
    pub fn cancel_live(&mut self) {
        if let Some(live) = self.live.take() {
            let mut inverse = live.inverse;
            inverse.reverse();
            if let Err(e) = super::edit::apply_ops(&mut self.scene.world, inverse) {
                tracing::error!("cancelling a drag failed: {e}");
            }
        }
    }

    /// Selects `ids` (the last is the active one). Not an edit: no step, but the step the
    /// selection follows remembers it for redo.
    pub fn select(&mut self, ids: Vec<u64>) {
        self.selection = ids;
        if self.live.is_none() {
            self.history.set_selection_after(&self.selection);
        }
    }

    pub fn undo(&mut self) -> bool {
        self.commit_live();
        let Some(step) = self.history.step_back() else { return false };
        let (ops, selection) = (step.inverse.clone(), step.selection_before.clone());
        if let Err(e) = super::edit::apply_ops(&mut self.scene.world, ops) {
            tracing::error!("undo failed: {e}");
            self.history.unstep_back();
            return false;
        }
        self.selection = selection.into_iter().filter(|id| self.entity(*id).is_some()).collect();
        true
    }

    pub fn redo(&mut self) -> bool {
        self.commit_live();
        let Some(step) = self.history.step_forward() else { return false };
        let (ops, selection) = (step.forward.clone(), step.selection_after.clone());
        if let Err(e) = super::edit::apply_ops(&mut self.scene.world, ops) {
            tracing::error!("redo failed: {e}");
            self.history.unstep_forward();
            return false;
        }
        self.selection = selection.into_iter().filter(|id| self.entity(*id).is_some()).collect();
        true
    }

    /// Goes to history state `index` (the History panel): undoes or redoes the steps between.
    pub fn jump(&mut self, index: usize) -> bool {
        self.commit_live();
        let mut moved = false;
        while self.history.current_index() > index {
            moved |= self.undo();
            if !moved {
                break;
            }
        }
        while self.history.current_index() < index && index < self.history.len() {
            if !self.redo() {
                break;
            }
            moved = true;
        }
        moved
    }

    /// Saves to `path` atomically. Saving into another folder rewrites model and texture paths
    /// so they still point at the same files (in the scene and in the undo history).
    pub fn save(&mut self, path: &Path) -> Result<(), EditError> {
        self.commit_live();
        let new_dir = folder_of(path);
        let old_dir = self.context.base_dir.clone();
        let moved = canonical(&new_dir) != canonical(&old_dir);
        let mut file = self.to_file();
        if moved {
            let rebase = rebaser(&old_dir, &new_dir);
            rebase_file(&mut file, &rebase);
            file.save(path)?;
            self.rebase_live(&rebase);
            self.context.base_dir = new_dir;
        } else {
            file.save(path)?;
        }
        self.path = Some(path.to_path_buf());
        self.saved_serial = Some(self.history.serial());
        Ok(())
    }

    /// Rewrites the paths the live scene and the history hold.
    fn rebase_live(&mut self, rebase: &dyn Fn(&mut String)) {
        let world = &mut self.scene.world;
        for mut root in world.query::<&mut ModelRoot>().iter_mut(world) {
            rebase(&mut root.path);
        }
        for mut material in world.query::<&mut PhongMaterial>().iter_mut(world) {
            if material.diffuse_texture.as_ref().is_some_and(|t| t.path.is_some()) {
                let texture = material.diffuse_texture.as_mut().and_then(|t| t.path.as_mut());
                if let Some(p) = texture {
                    rebase(p);
                }
            }
        }
        let texture = |m: &mut PhongMaterial| {
            if let Some(p) = m.diffuse_texture.as_mut().and_then(|t| t.path.as_mut()) {
                rebase(p);
            }
        };
        for op in self.history.ops_mut() {
            match op {
                Op::Set { value: Property::Material(m), .. } => texture(m),
                Op::Spawn(records) => {
                    for r in records {
                        if let Some(root) = &mut r.model_root {
                            rebase(&mut root.path);
                        }
                        if let Some(m) = &mut r.material {
                            texture(m);
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// Model roots whose file is outside the scene's folder (`..` or absolute): id and path.
    pub fn models_outside(&mut self) -> Vec<(u64, String)> {
        let world = &mut self.scene.world;
        let mut out: Vec<(u64, String)> = world
            .query::<(&EntityId, &ModelRoot)>()
            .iter(world)
            .filter(|(_, root)| {
                let p = Path::new(&root.path);
                p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir))
            })
            .map(|(id, root)| (id.0, root.path.clone()))
            .collect();
        out.sort();
        out
    }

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

    fn names(&mut self) -> HashSet<String> {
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
        for root in super::edit::topmost(world, &entities) {
            EntityRecord::capture_subtree(world, root, &mut records);
        }
        Ok(Clipboard { records })
    }

    /// Adds the model at `path`, imported here on the calling thread (the editor imports on a
    /// worker and applies [`Edit::AddModel`]); for tests and scripts.
    pub fn import_model(&mut self, path: &Path, position: DVec3) -> Result<u64, EditError> {
        let model = Arc::new(load_model(path, &self.context.import)?);
        let summary = self.apply(Edit::AddModel { path: path.to_path_buf(), model, position })?;
        Ok(summary.created.first().copied().unwrap_or_default())
    }

    /// Turns an edit into ops, applying each as it goes; returns the step's label and the ids made.
    /// Changes the scene settings as `change` says, as one op of `tx`.
    fn set_settings(&mut self, tx: &mut Tx, change: impl FnOnce(&mut SceneSettings)) -> Result<(), EditError> {
        let world = &mut self.scene.world;
        let mut settings = world.resource::<SceneSettings>().clone();
        change(&mut settings);
        tx.run(world, Op::Settings(Box::new(settings)))?;
        Ok(())
    }

    /// A new entity of `kind` at `position`, turned to look at `aim_at` if given, selected.
    fn create_ops(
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
            record.transform.rotation = super::placement::look_at(position, target);
        }
        tx.run(&mut self.scene.world, Op::Spawn(vec![record]))?;
        self.selection = vec![id];
        Ok((format!("Create {name}"), vec![id]))
    }

    fn lower(&mut self, edit: Edit, tx: &mut Tx) -> Result<(String, Vec<u64>), EditError> {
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
    fn set_ops(&mut self, tx: &mut Tx, id: u64, value: Property) -> Result<(), EditError> {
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
    fn forget_deleted_active_camera(&mut self, tx: &mut Tx) -> Result<(), EditError> {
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
    fn model_records(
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
    fn paste_ops(&mut self, tx: &mut Tx, clipboard: &Clipboard, offset: DVec3) -> Result<Vec<u64>, EditError> {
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
    fn reparent_ops(&mut self, tx: &mut Tx, ids: &[u64], parent: Option<u64>) -> Result<String, EditError> {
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

    /// "Delete Cube", "Delete 3 entities".
    fn label_for_many(&self, verb: &str, ids: &[u64]) -> String {
        match ids {
            [one] => format!("{verb} {}", self.display_name(*one)),
            many => format!("{verb} {} entities", many.len()),
        }
    }

    /// The label of a step of value sets: what changed, and whose; one typed field of one
    /// entity says which and from what to what ("Cutoff of Spot 22° -> 45°").
    fn label_for_sets(&self, forward: &[Op], inverse: &[Op]) -> String {
        if let ([Op::Set { id, value: new }], [Op::Set { value: old, .. }]) = (forward, inverse)
            && let Some(change) = one_field_change(new, old)
        {
            let (field, from, to) = change;
            return format!("{field} of {} {from} -> {to}", self.display_name(*id));
        }
        self.label_for_sets_by_verb(forward, inverse)
    }

    fn label_for_sets_by_verb(&self, forward: &[Op], inverse: &[Op]) -> String {
        let mut verbs = Vec::new();
        let mut ids = Vec::new();
        for (f, i) in forward.iter().zip(inverse) {
            let (Op::Set { id, value: new }, Op::Set { value: old, .. }) = (f, i) else { continue };
            let verb =
                match (new, old) {
                    (Property::Transform(a), Property::Transform(b)) => {
                        match (a.translation != b.translation, a.rotation != b.rotation, a.scale != b.scale) {
                            (true, false, false) => "Move",
                            (false, true, false) => "Rotate",
                            (false, false, true) => "Scale",
                            _ => "Transform",
                        }
                    }
                    (Property::Material(_), _) => "Edit the material of",
                    (Property::Light(a), Property::Light(b)) if Light { shadows: b.shadows, ..*a } == *b => {
                        if a.shadows { "Turn shadows on for" } else { "Turn shadows off for" }
                    }
                    (Property::Light(a), Property::Light(b)) if Light { muted: b.muted, ..*a } == *b => {
                        if a.muted {
                            "Mute"
                        } else {
                            "Unmute"
                        }
                    }
                    (Property::Light(_), _) => "Edit the light",
                    (Property::CastsShadows(true), _) => "Cast shadows from",
                    (Property::CastsShadows(false), _) => "Cast no shadows from",
                    (Property::Camera(_), _) => "Edit the camera",
                    (Property::Name(n), Property::Name(o)) => {
                        if forward.len() <= 2 {
                            return format!(
                                "Rename {} to {n}",
                                if o.is_empty() { format!("entity {id}") } else { o.clone() }
                            );
                        }
                        "Rename"
                    }
                    (Property::Hidden(true), _) => "Hide",
                    (Property::Hidden(false), _) => "Show",
                    (Property::ModelPath(_), _) => "Move the model file of",
                    _ => "Change",
                };
            if !verbs.contains(&verb) {
                verbs.push(verb);
            }
            if !ids.contains(id) {
                ids.push(*id);
            }
        }
        let verb = if verbs.len() == 1 { verbs[0] } else { "Change" };
        self.label_for_many(verb, &ids)
    }

    /// The entities at the top of the hierarchy, by id.
    fn roots(&mut self) -> Vec<u64> {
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

/// Ops applied so far by one edit, with their inverses, so a refusal half-way undoes them.
#[derive(Default)]
struct Tx {
    forward: Vec<Op>,
    /// In the order they were made (the reverse of the order that undoes them).
    inverse: Vec<Op>,
}

impl Tx {
    fn run(&mut self, world: &mut bevy_ecs::world::World, op: Op) -> Result<(), EditError> {
        let op = op.normalized();
        let inverse = op.clone().apply(world).map_err(EditError::Refused)?;
        self.forward.push(op);
        self.inverse.push(inverse);
        Ok(())
    }

    fn inverse_in_order(&self) -> Vec<Op> {
        self.inverse.clone()
    }

    fn rollback(self, world: &mut bevy_ecs::world::World) {
        for undo in self.inverse.into_iter().rev() {
            if let Err(e) = undo.apply(world) {
                tracing::error!("rolling back a refused edit failed: {e}");
            }
        }
    }

    /// The ops, and the ops that undo them in the order they are applied.
    fn finish(self) -> (Vec<Op>, Vec<Op>) {
        let mut inverse = self.inverse;
        inverse.reverse();
        (self.forward, inverse)
    }
}

/// Whether value sets put back exactly what was there (`inverse` in either order).
fn same_values(forward: &[Op], inverse: &[Op]) -> bool {
    let before: HashMap<(u64, u8), &Op> = inverse.iter().filter_map(|i| Some((i.set_key()?, i))).collect();
    forward.iter().all(|f| f.set_key().and_then(|key| before.get(&key)).is_some_and(|i| *i == f))
}

/// The record of a new entity of `kind`.
fn new_entity_record(kind: NewEntity, id: u64, name: &str, position: DVec3) -> EntityRecord {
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

/// A function rewriting a path relative to `from` to one relative to `to`.
fn rebaser(from: &Path, to: &Path) -> impl Fn(&mut String) + use<> {
    let (from, to) = (from.to_path_buf(), canonical(to));
    move |path: &mut String| {
        let absolute = canonical(&from.join(&*path));
        if let Some(relative) = pathdiff::diff_paths(&absolute, &to) {
            *path = relative.to_string_lossy().replace('\\', "/");
        }
    }
}

/// Rewrites the model and texture paths of `file`.
fn rebase_file(file: &mut SceneFile, rebase: &dyn Fn(&mut String)) {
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

/// `base` without the number at its end, and that number ("Cube 2" -> ("Cube", Some(2))).
fn name_stem(base: &str) -> (&str, Option<u64>) {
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
fn numbered(base: &str, used: impl Fn(&str) -> bool) -> String {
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

fn current_dir() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

/// The folder a file is in (`.` for a bare name).
/// The one number field a light, material or camera edit changed, with its old and new value
/// as the inspector shows them; `None` when it changed none or more than one.
fn one_field_change(new: &Property, old: &Property) -> Option<(&'static str, String, String)> {
    let number = |v: f64| {
        let text = format!("{v:.4}");
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    };
    let colour = |c: DVec3| format!("({}, {}, {})", number(c.x), number(c.y), number(c.z));
    let mut changes: Vec<(&'static str, String, String)> = Vec::new();
    let mut field = |name: &'static str, a: f64, b: f64, unit: &str| {
        if a.to_bits() != b.to_bits() {
            changes.push((name, format!("{}{unit}", number(b)), format!("{}{unit}", number(a))));
        }
    };
    let mut colours: Vec<(&'static str, DVec3, DVec3)> = Vec::new();
    match (new, old) {
        (Property::Light(a), Property::Light(b)) => {
            if a.shadows != b.shadows || a.muted != b.muted {
                return None;
            }
            colours.push(("Colour", a.color, b.color));
            field("Intensity", a.intensity, b.intensity, "");
            field("Constant k_c", a.attenuation.constant, b.attenuation.constant, "");
            field("Linear k_l", a.attenuation.linear, b.attenuation.linear, "");
            field("Quadratic k_q", a.attenuation.quadratic, b.attenuation.quadratic, "");
            match (a.kind, b.kind) {
                (
                    LightKind::Spot { cutoff_deg: c1, exponent: e1 },
                    LightKind::Spot { cutoff_deg: c0, exponent: e0 },
                ) => {
                    field("Cutoff", c1, c0, "°");
                    field("Exponent", e1, e0, "");
                }
                (k1, k0) if k1 != k0 => return None,
                _ => {}
            }
        }
        (Property::Material(a), Property::Material(b)) => {
            if a.diffuse_texture != b.diffuse_texture {
                return None;
            }
            colours.push(("Ambient k_a", a.ambient, b.ambient));
            colours.push(("Diffuse k_d", a.diffuse, b.diffuse));
            colours.push(("Specular k_s", a.specular, b.specular));
            colours.push(("Emissive", a.emissive, b.emissive));
            field("Shininess", a.shininess, b.shininess, "");
        }
        (Property::Camera(a), Property::Camera(b)) => match (a.projection, b.projection) {
            (
                crate::elements::Projection::Perspective { fov_y_deg: f1, near: n1 },
                crate::elements::Projection::Perspective { fov_y_deg: f0, near: n0 },
            ) => {
                field("Field of view", f1, f0, "°");
                field("Near", n1, n0, "");
            }
            (
                crate::elements::Projection::Orthographic { height: h1, near: n1, far: r1 },
                crate::elements::Projection::Orthographic { height: h0, near: n0, far: r0 },
            ) => {
                field("Height", h1, h0, "");
                field("Near", n1, n0, "");
                field("Far", r1, r0, "");
            }
            _ => return None,
        },
        _ => return None,
    }
    for (name, a, b) in colours {
        if a.to_array().map(f64::to_bits) != b.to_array().map(f64::to_bits) {
            changes.push((name, colour(b), colour(a)));
        }
    }
    match <[_; 1]>::try_from(changes) {
        Ok([one]) => Some(one),
        Err(_) => None,
    }
}

/// `text` with its first letter in lower case ("Move Cube" becomes "move Cube").
fn lowercase_first(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| c.to_lowercase().chain(chars).collect())
}

pub fn folder_of(path: &Path) -> PathBuf {
    path.parent().filter(|p| !p.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The undo step's name for choosing `shadows`.
fn shadow_settings_label(shadows: &crate::scene::ShadowSettings) -> String {
    match shadows.technique {
        crate::scene::ShadowTechnique::Exact => "Use exact shadows".to_owned(),
        crate::scene::ShadowTechnique::Maps => {
            format!("Use shadow maps of {} texels, PCF {}x{}", shadows.map_size, shadows.pcf, shadows.pcf)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::numbered;

    #[test]
    fn a_copy_of_a_numbered_name_counts_on_from_its_stem() {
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
