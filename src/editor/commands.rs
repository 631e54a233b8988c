//! The editor's actions: what menus, shortcuts and panels ask for, each turned into an
//! [`Edit`] for the document's gate or into a change of view state.

use std::path::Path;

use glam::DVec3;

use super::camera::ViewportCamera;
use super::document::Property;
use super::document::{Document, Edit, EditSummary, NewEntity};
use super::import_job::{ImportJob, ImportOutcome};
use super::layout;
use super::layout::Keymap;
use super::state::{DialogPurpose, EditorState, Level, LogLine, Pending};
use super::viewport_state::GizmoKind;
use crate::import::is_model_path;
use crate::render::mesh_prep::Parts;

impl EditorState {
    pub fn info(&mut self, text: impl Into<String>) {
        self.messages.log.push(LogLine { level: Level::Info, text: text.into() });
    }

    pub fn warn(&mut self, text: impl Into<String>) {
        self.messages.log.push(LogLine { level: Level::Warning, text: text.into() });
    }

    /// An error: in the Log, and in the status line where the user is looking.
    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        tracing::warn!("{text}");
        self.messages.status = Some((Level::Error, text.clone()));
        self.messages.log.push(LogLine { level: Level::Error, text });
    }

    /// A message for the status line (and the Log).
    pub fn notify(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.messages.status = Some((Level::Info, text.clone()));
        self.messages.log.push(LogLine { level: Level::Info, text });
    }

    /// Applies an edit through the document's gate; a refusal is shown to the user.
    pub fn apply(&mut self, edit: Edit) -> Option<EditSummary> {
        self.finish_live_edit_now();
        match self.doc.apply(edit) {
            Ok(summary) => {
                self.panels.inspector_error = None;
                Some(summary)
            }
            Err(e) => {
                self.error(e.to_string());
                None
            }
        }
    }

    /// After a document was opened or replaced: log its warnings, frame its camera.
    pub(super) fn document_opened(&mut self) {
        let warnings: Vec<String> = self.doc.scene().warnings().to_vec();
        for warning in warnings {
            self.warn(warning);
        }
        if let Ok(view) = crate::scene::view::find_camera(self.doc.scene_for_queries(), None) {
            let (_, bounds) = self.doc.scene_for_queries().mesh_stats();
            let distance = bounds.map_or(5.0, |(lo, hi)| {
                let center = (lo + hi) / 2.0;
                (center - view.position()).length().max(1e-3)
            });
            self.camera = ViewportCamera::from_view(&view, distance);
        }
        if let Some(path) = self.doc.path.clone() {
            self.session.settings.add_recent(&path);
            self.save_settings();
        }
        self.session.autosave = super::autosave::Autosave::default();
        self.dialogs.recovery = super::autosave::Recovery::find(&self.session.config_dir, self.doc.path.as_deref());
        let mut refused = self.doc.refused().to_vec();
        if let Some(path) = self.doc.path.clone() {
            // A scene opened without this user's trusted folders (by a caller that did not pass
            // them) reopens with them.
            let context_trusts = |written: &str| {
                let mut context = crate::scene::model::LoadContext::new(super::document::folder_of(&path));
                context.trusted = self
                    .session
                    .settings
                    .trusted_dirs
                    .iter()
                    .map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.clone()))
                    .collect();
                context.is_trusted(written)
            };
            if !refused.is_empty() && refused.iter().all(|w| context_trusts(w)) {
                match Document::open_trusting(
                    &path,
                    crate::import::ImportOptions::default(),
                    &self.session.settings.trusted_dirs,
                ) {
                    Ok(doc) => {
                        self.doc = doc;
                        refused.clear();
                    }
                    Err(e) => self.error(format!("could not open {}: {e}", path.display())),
                }
            }
            if let Some(view) = super::camera::SavedView::load(&self.session.config_dir, &path) {
                self.camera.restore(&view);
            }
        }
        self.dialogs.outside = (!refused.is_empty() && self.doc.path.is_some()).then_some(refused);
        self.panels.assets = None;
    }

    pub(super) fn save_settings(&mut self) {
        if let Err(e) = self.session.settings.save(&self.session.config_dir) {
            let dir = self.session.config_dir.display().to_string();
            self.warn(format!("{dir}: could not save the editor settings: {e}"));
        }
    }

    pub(super) fn remember_layout(&mut self) {
        self.session.settings.layout.clone_from(&self.session.layout_name);
        self.save_settings();
    }

    pub(super) fn switch_layout(&mut self, name: &str) {
        match layout::load_layout(&self.session.config_dir, name) {
            Ok(dock) => {
                self.session.layout_request = Some(dock);
                name.clone_into(&mut self.session.layout_name);
                self.remember_layout();
            }
            Err(message) => self.error(message),
        }
    }

    /// Runs `action` now, or asks first when it would lose unsaved changes.
    pub fn guard(&mut self, action: Pending) {
        if self.doc.is_dirty() {
            self.dialogs.pending = Some(action);
        } else {
            self.run_pending(action);
        }
    }

    pub(super) fn run_pending(&mut self, action: Pending) {
        match action {
            Pending::New => {
                self.doc = Document::new_scene();
                self.document_opened();
            }
            Pending::Open(path) => self.open_now(&path),
            Pending::Quit => self.quit = true,
        }
    }

    /// Opens a scene or model file, replacing the document (no question asked).
    pub fn open_now(&mut self, path: &Path) {
        match Document::open_trusting(
            path,
            crate::import::ImportOptions::default(),
            &self.session.settings.trusted_dirs,
        ) {
            Ok(doc) => {
                self.doc = doc;
                self.info(format!("opened {}", path.display()));
                self.document_opened();
            }
            Err(e) => self.error(format!("could not open {}: {e}", path.display())),
        }
    }

    /// Saves to the document's file, or asks for one. Returns whether it saved.
    pub fn save(&mut self) -> bool {
        if let Some(path) = self.doc.path.clone() {
            self.save_to(&path)
        } else {
            self.open_dialog(DialogPurpose::SaveAs);
            false
        }
    }

    pub fn save_to(&mut self, path: &Path) -> bool {
        self.finish_live_edit_now();
        let was = self.doc.path.clone();
        match self.doc.save(path) {
            Ok(()) => {
                self.notify(format!("saved {}", path.display()));
                if let Some(dir) = path.parent() {
                    self.trust(dir);
                }
                let outside = self.doc.models_outside();
                if !outside.is_empty() {
                    self.dialogs.copy_models = Some(outside);
                }
                if let Err(e) = super::camera::SavedView::save(&self.camera.saved(), &self.session.config_dir, path) {
                    self.warn(format!("could not remember the view of {}: {e}", path.display()));
                }
                // After any autosave under way, which would bring its file back.
                self.flush_autosave();
                super::autosave::Recovery::remove(&self.session.config_dir, was.as_deref());
                super::autosave::Recovery::remove(&self.session.config_dir, Some(path));
                self.session.autosave.reset();
                self.session.settings.add_recent(path);
                self.save_settings();
                true
            }
            Err(e) => {
                self.error(format!("could not save {}: {e}", path.display()));
                false
            }
        }
    }

    pub fn undo(&mut self) {
        self.finish_live_edit_now();
        self.panels.inspector_error = None;
        if !self.doc.undo() {
            self.info("nothing to undo");
        }
    }

    pub fn redo(&mut self) {
        self.finish_live_edit_now();
        self.panels.inspector_error = None;
        if !self.doc.redo() {
            self.info("nothing to redo");
        }
    }

    /// What placing a new entity needs of the view (see `placement`).
    fn place_view(&self) -> super::placement::PlaceView {
        let world_from_view = self.camera.world_from_view();
        super::placement::PlaceView {
            pivot: self.camera.trackball.pivot,
            right: world_from_view.matrix3 * DVec3::X,
            toward_viewer: world_from_view.matrix3 * DVec3::Z,
            distance: self.camera.trackball.distance,
            step: self.viewport.snap_distance,
        }
    }

    /// Creates `kind` where it can be seen and used: an object rests on the surface under the
    /// pivot, beside what is there; a light or camera goes above and beside, aimed at the pivot.
    pub fn create(&mut self, kind: NewEntity) {
        use super::placement;
        let view = self.place_view();
        let slots = self.doc.world().resource::<crate::scene::render_sync::DrawSlots>();
        let (position, aim_at) = match kind {
            NewEntity::Primitive(shape) => {
                let (lo, hi) = placement::primitive_bounds(shape);
                (placement::place_object(slots, &view, lo, hi), None)
            }
            NewEntity::Light(_) | NewEntity::Camera => (placement::place_aimed(slots, &view).0, Some(view.pivot)),
            NewEntity::Empty => (placement::place_object(slots, &view, DVec3::ZERO, DVec3::ZERO), None),
        };
        self.apply(Edit::Create { kind, position, aim_at });
    }

    /// Starts importing a model on a worker thread; it is added as one step when it is ready
    /// (see `dialogs::import_progress`).
    pub fn import(&mut self, path: &Path) {
        self.finish_live_edit_now();
        if let Some(job) = &self.jobs.import_job {
            let busy = job.path.display().to_string();
            self.error(format!("{}: not imported; {busy} is still being imported", path.display()));
            return;
        }
        if !is_model_path(path) {
            self.error(format!("{}: not a model file; expected .obj, .gltf or .glb", path.display()));
            return;
        }
        if let Some(dir) = path.parent() {
            self.session.settings.last_import_dir = Some(dir.to_path_buf());
            self.trust(dir);
        }
        let position = self.camera.trackball.pivot;
        // What the viewport's renderer will ask for when it first draws the model.
        let slots = self.doc.world().resource::<crate::scene::render_sync::DrawSlots>();
        let exact = self.doc.scene().settings().shadows.technique == crate::scene::ShadowTechnique::Exact;
        let parts = Parts { coarse: true, shadow_bvh: exact && slots.lights.iter().any(|l| l.shadows) };
        self.jobs.import_job = Some(ImportJob::start(path, self.doc.import_options(), position, parts));
    }

    /// Adds a finished import to the scene as one step, selects it and frames it.
    pub fn finish_import(&mut self, job: &ImportJob, outcome: ImportOutcome) {
        match outcome {
            ImportOutcome::Loaded(model, prepared) => {
                self.jobs.prepared_meshes.extend(prepared);
                let warnings = model.warnings.clone();
                // Beside what is already there, so the new model is not hidden inside it.
                // Resting on the surface under the pivot, beside what is already there.
                let view = super::placement::PlaceView { pivot: job.position, ..self.place_view() };
                let slots = self.doc.world().resource::<crate::scene::render_sync::DrawSlots>();
                let position = model
                    .bounds()
                    .map_or(job.position, |(lo, hi)| super::placement::place_object(slots, &view, lo, hi));
                let edit = Edit::AddModel { path: job.path.clone(), model, position };
                if let Some(summary) = self.apply(edit) {
                    let ms = job.started.elapsed().as_millis();
                    self.notify(format!("imported {} in {ms} ms", job.path.display()));
                    for w in warnings {
                        self.warn(w);
                    }
                    self.doc.select(summary.created);
                    self.jobs.focus_after_update = true;
                }
            }
            ImportOutcome::Failed(message) => self.error(format!("could not import: {message}")),
            ImportOutcome::Cancelled => {
                self.notify(format!("import of {} cancelled; nothing changed", job.path.display()));
            }
        }
    }

    pub fn delete_selection(&mut self) {
        let ids = self.doc.selection().to_vec();
        if ids.is_empty() {
            return;
        }
        self.apply(Edit::Delete(ids));
    }

    /// Ctrl+D: the copy lands beside the original (offset by the selection's width along X), or
    /// in the Blender keymap follows the mouse until a click places it, as in Blender.
    pub fn duplicate_selection(&mut self) {
        let ids = self.doc.selection().to_vec();
        if ids.is_empty() {
            return;
        }
        let blender = self.viewport.keymap == Keymap::Blender;
        let width =
            super::viewport_state::bounds_of(&mut self.doc, &ids).map_or(1.0, |(lo, hi)| (hi.x - lo.x).max(0.25));
        let offset = if blender { DVec3::ZERO } else { DVec3::X * super::placement::snap_to(width * 1.25, 0.25) };
        if self.apply(Edit::Duplicate { ids, offset }).is_some() && blender {
            self.viewport.modal_pending = Some(GizmoKind::Translate);
        }
    }

    pub fn copy_selection(&mut self) {
        let ids = self.doc.selection().to_vec();
        match self.doc.copy(&ids) {
            Ok(clipboard) => self.session.clipboard = clipboard,
            Err(e) => self.error(e.to_string()),
        }
    }

    pub fn paste(&mut self) {
        if self.session.clipboard.is_empty() {
            self.info("the clipboard is empty");
            return;
        }
        self.apply(Edit::Paste { clipboard: self.session.clipboard.clone(), offset: DVec3::ZERO });
    }

    /// Remembers `dir` as a folder this user works in: scenes naming files in it reopen
    /// without the outside-files question.
    pub fn trust(&mut self, dir: &Path) {
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        if !self.session.settings.trusted_dirs.contains(&dir) {
            self.session.settings.trusted_dirs.push(dir);
            // The most recent 100 are kept.
            let excess = self.session.settings.trusted_dirs.len().saturating_sub(100);
            self.session.settings.trusted_dirs.drain(..excess);
        }
        self.save_settings();
    }

    /// Parent to active: every other selected entity goes under the active one, as one step.
    pub fn parent_to_active(&mut self) {
        let Some(&active) = self.doc.selection().last() else { return };
        let ids: Vec<u64> = self.doc.selection().iter().copied().filter(|id| *id != active).collect();
        self.apply(Edit::Reparent { ids, parent: Some(active) });
    }

    /// Clear parent: every selected entity to the top level, as one step.
    pub fn clear_parent(&mut self) {
        let ids = self.doc.selection().to_vec();
        self.apply(Edit::Reparent { ids, parent: None });
    }

    pub(super) fn finish_live_edit(&mut self, ctx: &egui::Context) {
        let busy = ctx.input(|i| i.pointer.any_down()) || ctx.memory(|m| m.focused().is_some());
        // A Blender-style transform is one live edit from its key to Enter, a click or Escape,
        // whatever the pointer does meanwhile.
        if self.doc.has_live() && !busy && !self.viewport.gizmo_active && self.viewport.modal.is_none() {
            self.finish_live_edit_now();
        }
    }

    /// Records a live edit (a drag in the inspector or the gizmo) as one step.
    pub fn finish_live_edit_now(&mut self) {
        self.doc.commit_live();
    }

    /// Whether a menu, a dialog or a question is open: keys then belong to it (Escape closes it,
    /// letters go to its text fields), not to the editor's single-key shortcuts.
    pub(super) fn overlay_open(&self, ctx: &egui::Context) -> bool {
        egui::Popup::is_any_open(ctx)
            || self.dialogs.purpose.is_some()
            || self.dialogs.pending.is_some()
            || self.dialogs.outside.is_some()
            || self.dialogs.recovery.is_some()
            || self.dialogs.copy_models.is_some()
            || self.dialogs.overwrite.is_some()
    }

    /// Escape: cancels a drag in progress, or else clears the selection.
    pub(super) fn escape_key(&mut self, ctx: &egui::Context) {
        if ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape)) {
            if self.viewport.gizmo_active || self.doc.has_live() {
                self.doc.cancel_live();
            } else {
                self.doc.select(Vec::new());
            }
        }
    }

    /// G, R or S in the Blender keymap: a transform of the selection that follows the mouse.
    pub(super) fn start_modal(&mut self, ctx: &egui::Context, kind: GizmoKind) {
        let mouse = ctx.input(|i| i.pointer.hover_pos()).unwrap_or_default();
        self.finish_live_edit_now();
        self.viewport.modal = super::viewport_state::ModalTransform::start(self, kind, mouse);
    }

    /// H: hides the selection, or shows it when the active entity is hidden; one step.
    pub fn toggle_hidden(&mut self) {
        if self.doc.selection().is_empty() {
            return;
        }
        let hidden = self.active_is_hidden();
        let sets = self.doc.selection().iter().map(|&id| (id, Property::Hidden(!hidden))).collect();
        self.apply(Edit::SetMany(sets));
    }
}
