//! The editor's actions: what menus, shortcuts and panels ask for, each turned into an
//! [`Edit`] for the document's gate or into a change of view state.

use std::path::Path;

use egui::{Key, KeyboardShortcut, Modifiers};
use glam::DVec3;

use super::app::{DialogPurpose, EditorState, Level, LogLine, Pending};
use super::camera::{AxisView, ViewportCamera};
use super::document::{Document, Edit, EditSummary, NewEntity};
use super::import_job::{ImportJob, ImportOutcome};
use super::layout;
use super::viewport_panel::GizmoKind;
use crate::import::is_model_path;

impl EditorState {
    pub fn info(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { level: Level::Info, text: text.into() });
    }

    pub fn warn(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { level: Level::Warning, text: text.into() });
    }

    /// An error: in the Log, and in the status line where the user is looking.
    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        tracing::warn!("{text}");
        self.status = Some((Level::Error, text.clone()));
        self.log.push(LogLine { level: Level::Error, text });
    }

    /// A message for the status line (and the Log).
    pub fn notify(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.status = Some((Level::Info, text.clone()));
        self.log.push(LogLine { level: Level::Info, text });
    }

    /// Applies an edit through the document's gate; a refusal is shown to the user.
    pub fn apply(&mut self, edit: Edit) -> Option<EditSummary> {
        self.finish_live_edit_now();
        match self.doc.apply(edit) {
            Ok(summary) => {
                self.inspector_error = None;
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
        let warnings: Vec<String> = self.doc.scene.warnings().to_vec();
        for warning in warnings {
            self.warn(warning);
        }
        if let Ok(view) = crate::scene::view::find_camera(&mut self.doc.scene, None) {
            let (_, bounds) = self.doc.scene.mesh_stats();
            let distance = bounds.map_or(5.0, |(lo, hi)| {
                let center = (lo + hi) / 2.0;
                (center - view.position()).length().max(1e-3)
            });
            self.camera = ViewportCamera::from_view(&view, distance);
        }
        if let Some(path) = self.doc.path.clone() {
            self.settings.add_recent(&path);
            self.save_settings();
        }
        self.autosave = super::autosave::Autosave::default();
        self.recovery_question = super::autosave::Recovery::find(&self.config_dir, self.doc.path.as_deref());
        let refused = self.doc.refused().to_vec();
        self.outside_question = (!refused.is_empty() && self.doc.path.is_some()).then_some(refused);
        self.assets = None;
    }

    pub(super) fn save_settings(&mut self) {
        if let Err(e) = self.settings.save(&self.config_dir) {
            let dir = self.config_dir.display().to_string();
            self.warn(format!("{dir}: could not save the editor settings: {e}"));
        }
    }

    pub(super) fn remember_layout(&mut self) {
        self.settings.layout.clone_from(&self.layout_name);
        self.save_settings();
    }

    pub(super) fn switch_layout(&mut self, name: &str) {
        match layout::load_layout(&self.config_dir, name) {
            Ok(dock) => {
                self.layout_request = Some(dock);
                name.clone_into(&mut self.layout_name);
                self.remember_layout();
            }
            Err(message) => self.error(message),
        }
    }

    /// Runs `action` now, or asks first when it would lose unsaved changes.
    pub fn guard(&mut self, action: Pending) {
        if self.doc.is_dirty() {
            self.pending = Some(action);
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
        match Document::open(path) {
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
                self.info(format!("saved {}", path.display()));
                super::autosave::Recovery::remove(&self.config_dir, was.as_deref());
                super::autosave::Recovery::remove(&self.config_dir, Some(path));
                self.autosave.reset();
                self.settings.add_recent(path);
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
        self.inspector_error = None;
        if !self.doc.undo() {
            self.info("nothing to undo");
        }
    }

    pub fn redo(&mut self) {
        self.finish_live_edit_now();
        self.inspector_error = None;
        if !self.doc.redo() {
            self.info("nothing to redo");
        }
    }

    /// Where new entities appear: the viewport's pivot.
    fn spawn_point(&self) -> glam::DVec3 {
        self.camera.trackball.pivot
    }

    pub fn create(&mut self, kind: NewEntity) {
        let position = self.spawn_point();
        self.apply(Edit::Create { kind, position });
    }

    /// Starts importing a model on a worker thread; it is added as one step when it is ready
    /// (see `dialogs::import_progress`).
    pub fn import(&mut self, path: &Path) {
        self.finish_live_edit_now();
        if let Some(job) = &self.import_job {
            let busy = job.path.display().to_string();
            self.error(format!("{}: not imported; {busy} is still being imported", path.display()));
            return;
        }
        if !is_model_path(path) {
            self.error(format!("{}: not a model file; expected .obj, .gltf or .glb", path.display()));
            return;
        }
        if let Some(dir) = path.parent() {
            self.settings.last_import_dir = Some(dir.to_path_buf());
            self.save_settings();
        }
        let position = self.spawn_point();
        self.import_job = Some(ImportJob::start(path, self.doc.import_options(), position));
    }

    /// Adds a finished import to the scene as one step, selects it and frames it.
    pub fn finish_import(&mut self, job: &ImportJob, outcome: ImportOutcome) {
        match outcome {
            ImportOutcome::Loaded(model) => {
                let warnings = model.warnings.clone();
                let edit = Edit::AddModel { path: job.path.clone(), model, position: job.position };
                if let Some(summary) = self.apply(edit) {
                    let ms = job.started.elapsed().as_millis();
                    self.notify(format!("imported {} in {ms} ms", job.path.display()));
                    for w in warnings {
                        self.warn(w);
                    }
                    self.doc.select(summary.created);
                    self.focus_after_update = true;
                }
            }
            ImportOutcome::Failed(message) => self.error(format!("could not import: {message}")),
            ImportOutcome::Cancelled => {
                self.notify(format!("import of {} cancelled; nothing changed", job.path.display()));
            }
        }
    }

    pub fn delete_selection(&mut self) {
        let ids = self.doc.selection.clone();
        if ids.is_empty() {
            return;
        }
        self.apply(Edit::Delete(ids));
    }

    pub fn duplicate_selection(&mut self) {
        let ids = self.doc.selection.clone();
        if ids.is_empty() {
            return;
        }
        self.apply(Edit::Duplicate { ids, offset: DVec3::ZERO });
    }

    pub fn copy_selection(&mut self) {
        let ids = self.doc.selection.clone();
        match self.doc.copy(&ids) {
            Ok(clipboard) => self.clipboard = clipboard,
            Err(e) => self.error(e.to_string()),
        }
    }

    pub fn paste(&mut self) {
        if self.clipboard.is_empty() {
            self.info("the clipboard is empty");
            return;
        }
        self.apply(Edit::Paste { clipboard: self.clipboard.clone(), offset: DVec3::ZERO });
    }

    /// Parent to active: every other selected entity goes under the active one, as one step.
    pub fn parent_to_active(&mut self) {
        let Some(&active) = self.doc.selection.last() else { return };
        let ids: Vec<u64> = self.doc.selection.iter().copied().filter(|id| *id != active).collect();
        self.apply(Edit::Reparent { ids, parent: Some(active) });
    }

    /// Clear parent: every selected entity to the top level, as one step.
    pub fn clear_parent(&mut self) {
        let ids = self.doc.selection.clone();
        self.apply(Edit::Reparent { ids, parent: None });
    }

    pub(super) fn finish_live_edit(&mut self, ctx: &egui::Context) {
        let busy = ctx.input(|i| i.pointer.any_down()) || ctx.memory(|m| m.focused().is_some());
        if self.doc.has_live() && !busy && !self.viewport.gizmo_active {
            self.finish_live_edit_now();
        }
    }

    /// Records a live edit (a drag in the inspector or the gizmo) as one step.
    pub fn finish_live_edit_now(&mut self) {
        self.doc.commit_live();
    }

    /// Whether a menu, a dialog or a question is open: keys then belong to it (Escape closes it,
    /// letters go to its text fields), not to the editor's single-key shortcuts.
    fn overlay_open(&self, ctx: &egui::Context) -> bool {
        egui::Popup::is_any_open(ctx)
            || self.dialog_purpose.is_some()
            || self.pending.is_some()
            || self.outside_question.is_some()
            || self.recovery_question.is_some()
    }

    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        // A text field has the keyboard, or a menu or dialog is open: no single-key shortcut
        // takes a key from it (typed paths and names keep every character).
        let typing = ctx.egui_wants_keyboard_input() || self.overlay_open(ctx);
        let ctrl = Modifiers::COMMAND;
        let ctrl_shift = Modifiers::COMMAND | Modifiers::SHIFT;
        let pressed =
            |mods: Modifiers, key: Key| ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(mods, key)));
        // File and history shortcuts work everywhere.
        if pressed(ctrl_shift, Key::S) {
            self.open_dialog(DialogPurpose::SaveAs);
        }
        if pressed(ctrl, Key::S) {
            self.save();
        }
        if pressed(ctrl, Key::O) {
            self.open_dialog(DialogPurpose::Open);
        }
        if pressed(ctrl, Key::I) {
            self.open_dialog(DialogPurpose::Import);
        }
        if pressed(ctrl, Key::N) {
            self.guard(Pending::New);
        }
        if typing {
            return;
        }
        if pressed(ctrl_shift, Key::Z) || pressed(ctrl, Key::Y) {
            self.redo();
        }
        if pressed(ctrl, Key::Z) {
            self.undo();
        }
        if pressed(ctrl, Key::D) {
            self.duplicate_selection();
        }
        if pressed(ctrl, Key::C) {
            self.copy_selection();
        }
        if pressed(ctrl, Key::V) {
            self.paste();
        }
        if pressed(Modifiers::NONE, Key::Delete) || pressed(Modifiers::NONE, Key::X) {
            self.delete_selection();
        }
        if pressed(Modifiers::NONE, Key::W) && !self.viewport.flying {
            self.viewport.gizmo_kind = GizmoKind::Translate;
        }
        if pressed(Modifiers::NONE, Key::E) && !self.viewport.flying {
            self.viewport.gizmo_kind = GizmoKind::Rotate;
        }
        if pressed(Modifiers::NONE, Key::R) && !self.viewport.flying {
            self.viewport.gizmo_kind = GizmoKind::Scale;
        }
        if pressed(Modifiers::NONE, Key::F) && !self.viewport.flying {
            self.focus_selection();
        }
        if pressed(Modifiers::NONE, Key::Num1) {
            self.camera.axis_view(AxisView::Front);
        }
        if pressed(Modifiers::NONE, Key::Num3) {
            self.camera.axis_view(AxisView::Right);
        }
        if pressed(Modifiers::NONE, Key::Num7) {
            self.camera.axis_view(AxisView::Top);
        }
        if pressed(Modifiers::NONE, Key::Num5) {
            self.camera.orthographic = !self.camera.orthographic;
        }
        if pressed(Modifiers::NONE, Key::Escape) {
            if self.viewport.gizmo_active || self.doc.has_live() {
                self.doc.cancel_live();
            } else {
                self.doc.select(Vec::new());
            }
        }
    }

    /// F: frames the selection (or everything when nothing is selected).
    pub fn focus_selection(&mut self) {
        let ids = self.doc.selection.clone();
        if let Some((lo, hi)) = super::viewport_panel::bounds_of(&mut self.doc, &ids) {
            self.camera.focus(lo, hi);
        }
    }
}
