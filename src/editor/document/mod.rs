//! The document being edited: the scene, its file, the selection and the undo history.
//! [`Document::apply`] is the one gate through which the editor changes the scene: it turns an
//! [`Edit`] into ops on the live world and records them, with their inverses, as one undo step.
//! No egui and no wgpu here.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DQuat, DVec3};

pub use super::edit::{Clipboard, Edit, EntityRecord, NewEntity, Property};
use super::edit_ops::Op;
use super::history::History;
use crate::import::{ImportOptions, is_model_path, load_model};
use crate::scene::file::EntityFile;
use crate::scene::file::scene_for_model;
use crate::scene::model::LoadContext;
use crate::scene::{Scene, SceneFile, SceneSettings};

mod labels;
mod lowering;
mod paths;
mod queries;
mod transaction;

use labels::{lowercase_first, shadow_settings_label};
pub use paths::folder_of;
use paths::{canonical, current_dir, rebase_file, rebaser};
use queries::numbered;
use transaction::{Tx, same_values};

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
    scene: Scene,
    /// The file it was opened from or last saved to; `None` until saved.
    pub path: Option<PathBuf>,
    /// What the window calls it while it has no file ("Default scene"; `None`: "Untitled").
    pub unsaved_name: Option<String>,
    /// Loads models and textures once; its folder is the one paths in the file are relative to.
    context: LoadContext,
    history: History,
    /// The history's serial when last opened or saved (`None`: that state is gone).
    saved_serial: Option<u64>,
    /// Entity ids selected; the last is the active one (the inspector shows it).
    selection: Vec<u64>,
    live: Option<Live>,
    /// The scene file, kept up to date entry by entry for autosave.
    file_cache: crate::scene::file_cache::FileCache,
    /// Tells documents apart (a file opened replaces the document).
    instance: u64,
}

static NEXT_DOCUMENT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Document {
    /// The scene, to read. Every change goes through [`Document::apply`] (or a live edit), so
    /// undo, autosave and tests see it.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene, the document given up (a benchmark or a test renders it on its own).
    pub fn into_scene(self) -> Scene {
        self.scene
    }

    /// The scene's world, to read.
    pub fn world(&self) -> &bevy_ecs::world::World {
        &self.scene.world
    }

    /// The scene for readers that need `&mut`: bevy's queries and change detection (the
    /// renderers' prepare, views, the probe) keep their state in the world. Not for changes:
    /// nothing outside the document writes the world (`tests/it/layers.rs` checks the editor's
    /// files for it).
    pub fn scene_for_queries(&mut self) -> &mut Scene {
        &mut self.scene
    }

    /// The undo history, to read.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// How many steps the history keeps (the oldest go first).
    pub fn limit_history_steps(&mut self, steps: usize) {
        self.history.limit_steps = steps;
    }

    /// The selected entity ids; the last is the active one.
    pub fn selection(&self) -> &[u64] {
        &self.selection
    }

    /// The light drawn alone, if any: view state, never saved and never an undo step.
    pub fn solo(&self) -> Option<u64> {
        self.scene.world.get_resource::<crate::scene::components::SoloLight>().and_then(|s| s.0)
    }

    /// Draws only `light` (`None`: every light again). View state, as Blender's and Godot's
    /// solo: not saved, not a step, and kept across undo.
    pub fn set_solo(&mut self, light: Option<u64>) {
        self.scene.world.resource_mut::<crate::scene::components::SoloLight>().0 = light;
    }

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
            if let Err(e) = super::edit_ops::apply_ops(&mut self.scene.world, inverse) {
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
        if let Err(e) = super::edit_ops::apply_ops(&mut self.scene.world, ops) {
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
        if let Err(e) = super::edit_ops::apply_ops(&mut self.scene.world, ops) {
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
}
