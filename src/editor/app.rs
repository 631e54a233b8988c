//! The editor's state and its top level: menus, shortcuts, dialogs and the dock of panels.
//! The window (`super::window`) and the UI tests both drive [`EditorApp::ui`]; the viewport
//! is rendered by [`EditorApp::render_viewport`] with whatever wgpu device the caller has.

use std::path::{Path, PathBuf};
use std::time::Instant;

use egui::{Key, KeyboardShortcut, Modifiers};
use egui_dock::{DockArea, DockState};
use egui_file_dialog::FileDialog;

use super::camera::{AxisView, ViewportCamera};
use super::document::{Clipboard, Document, NewEntity};
use super::layout::{self, EditorSettings, Tab};
use super::viewport_panel::{GizmoKind, ViewportGpu, ViewportUi};
use crate::import::is_model_path;

/// How bad a log line is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// One line of the Log panel.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub level: Level,
    pub text: String,
}

/// What the file dialog is open for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DialogPurpose {
    Open,
    SaveAs,
    Import,
}

/// An action that would lose unsaved changes, waiting for the user's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    New,
    Open(PathBuf),
    Quit,
}

/// Everything the panels share.
pub struct EditorState {
    pub doc: Document,
    pub camera: ViewportCamera,
    pub viewport: ViewportUi,
    pub clipboard: Clipboard,
    pub log: Vec<LogLine>,
    pub settings: EditorSettings,
    pub config_dir: PathBuf,
    pub layout_name: String,
    /// The inspector's messages for refused values, by field.
    pub inspector_error: Option<String>,
    /// A live edit in progress (a drag in the inspector or a gizmo): committed as one step when
    /// the pointer is released and no field has focus.
    pub pending_edit: Option<String>,
    /// The outliner's rename in progress: entity id and text.
    pub renaming: Option<(u64, String)>,
    /// An unsaved-changes question being asked.
    pub pending: Option<Pending>,
    /// Set when the editor should close (the window obeys).
    pub quit: bool,
    /// A layout name being typed in Window > Save layout.
    layout_name_edit: Option<String>,
    /// Model and scene files for the Assets panel, found when the folder changes.
    pub assets: Option<(PathBuf, Vec<PathBuf>)>,
    file_dialog: FileDialog,
    dialog_purpose: Option<DialogPurpose>,
    /// A new layout the dock should switch to at the end of the frame.
    layout_request: Option<DockState<Tab>>,
    /// Files outside the opened scene's folder that were not read, waiting for the user to allow them.
    pub outside_question: Option<Vec<String>>,
    pub autosave: super::autosave::Autosave,
    /// Unsaved edits from a session that ended without saving, waiting for the user's answer.
    pub recovery_question: Option<super::autosave::Recovery>,
}

/// The editor: its state and the dock layout of its panels.
pub struct EditorApp {
    pub dock: DockState<Tab>,
    pub state: EditorState,
    pub gpu: Option<ViewportGpu>,
}

impl EditorApp {
    /// The editor on `doc`, with settings from `config_dir` (the last layout comes back).
    pub fn new(doc: Document, config_dir: PathBuf) -> Self {
        let settings = EditorSettings::load(&config_dir);
        let wanted = if settings.layout.is_empty() { "default".to_owned() } else { settings.layout.clone() };
        let mut log = Vec::new();
        let (dock, layout_name) = match layout::load_layout(&config_dir, &wanted) {
            Ok(dock) => (dock, wanted),
            Err(message) => {
                log.push(LogLine { level: Level::Warning, text: format!("{message}; using the default layout") });
                (layout::default_layout(), "default".to_owned())
            }
        };
        let mut state = EditorState {
            camera: ViewportCamera::default(),
            viewport: ViewportUi::default(),
            clipboard: Clipboard::default(),
            log,
            settings,
            config_dir,
            layout_name,
            inspector_error: None,
            pending_edit: None,
            renaming: None,
            pending: None,
            quit: false,
            layout_name_edit: None,
            assets: None,
            file_dialog: FileDialog::new(),
            dialog_purpose: None,
            layout_request: None,
            outside_question: None,
            autosave: super::autosave::Autosave::default(),
            recovery_question: None,
            doc,
        };
        state.document_opened();
        Self { dock, state, gpu: None }
    }

    /// The window title: the file's name, a star when there are unsaved changes.
    pub fn title(&self) -> String {
        let name = self
            .state
            .doc
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or_else(|| "Untitled".to_owned(), |n| n.to_string_lossy().into_owned());
        let star = if self.state.doc.is_dirty() { "*" } else { "" };
        format!("{name}{star} - Lantern")
    }

    /// The window asks to close: closes, or asks about unsaved changes first.
    pub fn request_quit(&mut self) {
        self.state.guard(Pending::Quit);
    }

    /// One frame of the user interface.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.state.dropped_files(&ctx);
        self.state.shortcuts(&ctx);
        egui::Panel::top("lantern_menu").show_inside(ui, |ui| self.menu_bar(ui));
        egui::CentralPanel::default().frame(egui::Frame::NONE).show_inside(ui, |ui| {
            let mut viewer = Panels { state: &mut self.state, gpu: self.gpu.as_ref() };
            DockArea::new(&mut self.dock)
                .show_leaf_collapse_buttons(false)
                .show_close_buttons(false)
                .show_leaf_close_all_buttons(false)
                .show_inside(ui, &mut viewer);
        });
        self.state.dialogs(&ctx);
        self.state.finish_live_edit(&ctx);
        self.state.autosave_tick(&ctx, Instant::now());
        if let Some(error) = self.state.doc.take_error() {
            self.state.error(error);
        }
        if let Some(dock) = self.state.layout_request.take() {
            self.dock = dock;
        }
    }

    /// Draws the viewport if anything it shows changed; returns whether it drew.
    pub fn render_viewport(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        egui_renderer: &mut egui_wgpu::Renderer,
    ) -> bool {
        let gpu = self.gpu.get_or_insert_with(|| ViewportGpu::new(device));
        gpu.render(device, queue, egui_renderer, &mut self.state)
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| self.state.file_menu(ui));
            ui.menu_button("Edit", |ui| self.state.edit_menu(ui));
            ui.menu_button("Create", |ui| self.state.create_menu(ui));
            ui.menu_button("View", |ui| self.state.view_menu(ui));
            ui.menu_button("Window", |ui| self.window_menu(ui));
        });
    }

    fn window_menu(&mut self, ui: &mut egui::Ui) {
        let state = &mut self.state;
        ui.label("Layouts");
        for name in layout::layout_names(&state.config_dir) {
            let current = name == state.layout_name;
            if ui.selectable_label(current, &name).clicked() {
                state.switch_layout(&name);
                ui.close();
            }
        }
        ui.separator();
        if let Some(mut name) = state.layout_name_edit.take() {
            let mut save = false;
            ui.horizontal(|ui| {
                ui.label("Name");
                let edit = ui.text_edit_singleline(&mut name);
                let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                save = ui.button("Save").clicked() || enter;
            });
            if save {
                match layout::save_layout(&state.config_dir, &name, &self.dock) {
                    Ok(path) => {
                        state.info(format!("layout {name:?} saved to {}", path.display()));
                        state.layout_name = name;
                        state.remember_layout();
                        ui.close();
                    }
                    Err(message) => {
                        state.error(message);
                        state.layout_name_edit = Some(name);
                    }
                }
            } else {
                state.layout_name_edit = Some(name);
            }
        } else if ui.button("Save layout as...").clicked() {
            state.layout_name_edit = Some(state.layout_name.clone());
        }
        if ui.button("Reset layout").clicked() {
            self.dock = layout::default_layout();
            state.layout_name = "default".into();
            state.remember_layout();
            ui.close();
        }
    }
}

impl EditorState {
    pub fn info(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { level: Level::Info, text: text.into() });
    }

    pub fn warn(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { level: Level::Warning, text: text.into() });
    }

    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        tracing::warn!("{text}");
        self.log.push(LogLine { level: Level::Error, text });
    }

    /// After a document was opened or replaced: log its warnings, frame its camera.
    fn document_opened(&mut self) {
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

    fn save_settings(&mut self) {
        if let Err(e) = self.settings.save(&self.config_dir) {
            let dir = self.config_dir.display().to_string();
            self.warn(format!("{dir}: could not save the editor settings: {e}"));
        }
    }

    fn remember_layout(&mut self) {
        self.settings.layout.clone_from(&self.layout_name);
        self.save_settings();
    }

    fn switch_layout(&mut self, name: &str) {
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

    fn run_pending(&mut self, action: Pending) {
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
        if !self.doc.undo() {
            self.info("nothing to undo");
        }
    }

    pub fn redo(&mut self) {
        self.finish_live_edit_now();
        if !self.doc.redo() {
            self.info("nothing to redo");
        }
    }

    /// Where new entities appear: the viewport's pivot.
    fn spawn_point(&self) -> glam::DVec3 {
        self.camera.trackball.pivot
    }

    pub fn create(&mut self, kind: NewEntity) {
        self.finish_live_edit_now();
        let at = self.spawn_point();
        self.doc.create(kind, at);
    }

    pub fn import(&mut self, path: &Path) {
        self.finish_live_edit_now();
        let at = self.spawn_point();
        match self.doc.import_model(path, at) {
            Ok(_) => {
                self.info(format!("imported {}", path.display()));
                let warnings: Vec<String> = self.doc.scene.warnings().to_vec();
                for w in warnings {
                    self.warn(w);
                }
            }
            Err(e) => self.error(format!("could not import {}: {e}", path.display())),
        }
    }

    pub fn delete_selection(&mut self) {
        let ids = self.doc.selection.clone();
        if let Err(e) = self.doc.delete(&ids) {
            self.info(e.to_string());
        }
    }

    pub fn duplicate_selection(&mut self) {
        let ids = self.doc.selection.clone();
        if let Err(e) = self.doc.duplicate(&ids) {
            self.error(e.to_string());
        }
    }

    pub fn copy_selection(&mut self) {
        let ids = self.doc.selection.clone();
        match self.doc.copy(&ids) {
            Ok(clipboard) => self.clipboard = clipboard,
            Err(e) => self.error(e.to_string()),
        }
    }

    pub fn paste(&mut self) {
        let clipboard = self.clipboard.clone();
        if let Err(e) = self.doc.paste(&clipboard, "Paste") {
            self.info(e.to_string());
        }
    }

    /// Records a live edit (inspector drag, gizmo drag) as one step once it is over.
    fn finish_live_edit(&mut self, ctx: &egui::Context) {
        let busy = ctx.input(|i| i.pointer.any_down()) || ctx.memory(|m| m.focused().is_some());
        if self.pending_edit.is_some() && !busy && !self.viewport.gizmo_active {
            self.finish_live_edit_now();
        }
    }

    pub fn finish_live_edit_now(&mut self) {
        if let Some(label) = self.pending_edit.take() {
            self.doc.commit(label);
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let typing = ctx.memory(|m| m.focused().is_some()) && ctx.egui_wants_keyboard_input();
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
            if self.viewport.gizmo_active || self.pending_edit.is_some() {
                self.pending_edit = None;
                self.doc.revert_uncommitted();
            } else {
                self.doc.selection.clear();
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

    fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().filter_map(|f| f.path.clone()).collect());
        for path in dropped {
            if is_model_path(&path) {
                self.import(&path);
            } else {
                self.guard(Pending::Open(path));
            }
        }
    }

    fn open_dialog(&mut self, purpose: DialogPurpose) {
        let dir = self.doc.base_dir().to_path_buf();
        let mut dialog = FileDialog::new().initial_directory(dir);
        dialog = match purpose {
            DialogPurpose::Open => dialog
                .title("Open scene or model")
                .add_file_filter_extensions("Scenes and models", vec!["ron", "obj", "gltf", "glb"]),
            DialogPurpose::Import => {
                dialog.title("Import model").add_file_filter_extensions("Models", vec!["obj", "gltf", "glb"])
            }
            DialogPurpose::SaveAs => dialog.title("Save scene as").default_file_name("scene.lantern.ron"),
        };
        match purpose {
            DialogPurpose::SaveAs => dialog.save_file(),
            _ => dialog.pick_file(),
        }
        self.file_dialog = dialog;
        self.dialog_purpose = Some(purpose);
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        if self.dialog_purpose.is_some() {
            self.file_dialog.update(ctx);
            if let Some(path) = self.file_dialog.take_picked() {
                match self.dialog_purpose.take() {
                    Some(DialogPurpose::Open) => self.guard(Pending::Open(path)),
                    Some(DialogPurpose::Import) => self.import(&path),
                    Some(DialogPurpose::SaveAs) => {
                        // A save the unsaved-changes question asked for carries on with the action.
                        if self.save_to(&path)
                            && let Some(pending) = self.pending.take()
                        {
                            self.run_pending(pending);
                        }
                    }
                    None => {}
                }
            } else if !matches!(self.file_dialog.state(), egui_file_dialog::DialogState::Open) {
                // Cancelled: a save the unsaved-changes question asked for cancels its action too.
                if self.dialog_purpose.take() == Some(DialogPurpose::SaveAs) {
                    self.pending = None;
                }
            }
            // The question waits while its Save as dialog is open.
            return;
        }
        self.outside_question(ctx);
        self.recovery_question(ctx);
        let Some(pending) = self.pending.clone() else { return };
        let mut answer = None;
        egui::Modal::new(egui::Id::new("lantern_unsaved")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            let what = match &pending {
                Pending::New => "starting a new scene".to_owned(),
                Pending::Open(path) => format!("opening {}", path.display()),
                Pending::Quit => "closing Lantern".to_owned(),
            };
            ui.label(format!("The scene has changes that are not saved. Save them before {what}?"));
            ui.horizontal(|ui| {
                if ui.button("Save").clicked() {
                    answer = Some("save");
                }
                if ui.button("Don't save").clicked() {
                    answer = Some("discard");
                }
                if ui.button("Cancel").clicked() {
                    answer = Some("cancel");
                }
            });
        });
        match answer {
            Some("save") => {
                if self.doc.path.is_some() && self.save() {
                    self.pending = None;
                    self.run_pending(pending);
                } else if self.doc.path.is_none() {
                    self.open_dialog(DialogPurpose::SaveAs);
                }
            }
            Some("discard") => {
                self.pending = None;
                super::autosave::Recovery::remove(&self.config_dir, self.doc.path.as_deref());
                self.run_pending(pending);
            }
            Some("cancel") => self.pending = None,
            _ => {}
        }
    }

    /// Writes the recovery file once the document has unsaved changes and has been idle for a
    /// few seconds; `now` is passed in so tests can move time on.
    pub fn autosave_tick(&mut self, ctx: &egui::Context, now: Instant) {
        let state = self.doc.history.current().snapshot.clone();
        let (write, wait) = self.autosave.tick(&state, self.doc.is_dirty(), now);
        if let Some(wait) = wait {
            ctx.request_repaint_after(wait);
        }
        if !write {
            return;
        }
        let recovery = super::autosave::Recovery {
            original: self.doc.path.clone(),
            base_dir: self.doc.base_dir().to_path_buf(),
            saved_at_unix_s: super::autosave::now_unix_s(),
            scene: state.to_string(),
        };
        match super::autosave::write(&self.config_dir, &recovery) {
            Ok(_) => self.autosave.written(state),
            Err(e) => {
                self.autosave.written(state);
                self.warn(format!("autosave failed: {e}"));
            }
        }
    }

    /// Offers back the edits a previous session autosaved and did not save.
    fn recovery_question(&mut self, ctx: &egui::Context) {
        let Some(recovery) = self.recovery_question.clone() else { return };
        let mut answer = None;
        egui::Modal::new(egui::Id::new("lantern_recovery")).show(ctx, |ui| {
            ui.heading("Recover unsaved changes?");
            let what =
                recovery.original.as_ref().map_or_else(|| "an untitled scene".to_owned(), |p| p.display().to_string());
            let ago = super::autosave::now_unix_s().saturating_sub(recovery.saved_at_unix_s);
            ui.label(format!("Lantern closed with unsaved changes to {what}, autosaved {ago} s ago."));
            ui.horizontal(|ui| {
                if ui.button("Recover").clicked() {
                    answer = Some(true);
                }
                if ui.button("Discard").clicked() {
                    answer = Some(false);
                }
            });
        });
        match answer {
            Some(true) => {
                self.recovery_question = None;
                match self.doc.recover(&recovery.scene) {
                    Ok(()) => self.info("recovered the autosaved changes; save to keep them"),
                    Err(e) => self.error(format!("the recovery file could not be read: {e}")),
                }
            }
            Some(false) => {
                self.recovery_question = None;
                super::autosave::Recovery::remove(&self.config_dir, recovery.original.as_deref());
            }
            None => {}
        }
    }

    /// Asks whether to read the files outside the scene's folder that it refers to.
    fn outside_question(&mut self, ctx: &egui::Context) {
        let Some(paths) = self.outside_question.clone() else { return };
        let mut answer = None;
        egui::Modal::new(egui::Id::new("lantern_outside")).show(ctx, |ui| {
            ui.heading("Files outside the scene's folder");
            ui.label("The scene refers to files outside its folder, which were not read:");
            for path in &paths {
                ui.monospace(path);
            }
            ui.label("Read them only if you trust where this scene came from.");
            ui.horizontal(|ui| {
                if ui.button("Read them").clicked() {
                    answer = Some(true);
                }
                if ui.button("Keep placeholders").clicked() {
                    answer = Some(false);
                }
            });
        });
        match answer {
            Some(true) => {
                self.outside_question = None;
                let Some(path) = self.doc.path.clone() else { return };
                match Document::open_with(&path, crate::import::ImportOptions { allow_outside_paths: true }) {
                    Ok(doc) => {
                        self.doc = doc;
                        self.info(format!("reopened {} reading files outside its folder", path.display()));
                        self.document_opened();
                    }
                    Err(e) => self.error(format!("could not open {}: {e}", path.display())),
                }
            }
            Some(false) => self.outside_question = None,
            None => {}
        }
    }

    fn file_menu(&mut self, ui: &mut egui::Ui) {
        if ui.button("New").clicked() {
            self.guard(Pending::New);
            ui.close();
        }
        if ui.button("Open...").clicked() {
            self.open_dialog(DialogPurpose::Open);
            ui.close();
        }
        ui.menu_button("Open recent", |ui| {
            if self.settings.recent.is_empty() {
                ui.label("No recent files");
            }
            for path in self.settings.recent.clone() {
                if ui.button(path.display().to_string()).clicked() {
                    self.guard(Pending::Open(path));
                    ui.close();
                }
            }
        });
        if ui.button("Save").clicked() {
            self.save();
            ui.close();
        }
        if ui.button("Save as...").clicked() {
            self.open_dialog(DialogPurpose::SaveAs);
            ui.close();
        }
        ui.separator();
        if ui.button("Import model...").clicked() {
            self.open_dialog(DialogPurpose::Import);
            ui.close();
        }
        ui.separator();
        if ui.button("Quit").clicked() {
            self.guard(Pending::Quit);
            ui.close();
        }
    }

    fn edit_menu(&mut self, ui: &mut egui::Ui) {
        let undo = self.doc.history.undo_label().map(|l| format!("Undo {l}"));
        let redo = self.doc.history.redo_label().map(|l| format!("Redo {l}"));
        if ui.add_enabled(undo.is_some(), egui::Button::new(undo.unwrap_or_else(|| "Undo".into()))).clicked() {
            self.undo();
            ui.close();
        }
        if ui.add_enabled(redo.is_some(), egui::Button::new(redo.unwrap_or_else(|| "Redo".into()))).clicked() {
            self.redo();
            ui.close();
        }
        ui.separator();
        let any = !self.doc.selection.is_empty();
        if ui.add_enabled(any, egui::Button::new("Duplicate")).clicked() {
            self.duplicate_selection();
            ui.close();
        }
        if ui.add_enabled(any, egui::Button::new("Copy")).clicked() {
            self.copy_selection();
            ui.close();
        }
        if ui.add_enabled(!self.clipboard.is_empty(), egui::Button::new("Paste")).clicked() {
            self.paste();
            ui.close();
        }
        if ui.add_enabled(any, egui::Button::new("Delete")).clicked() {
            self.delete_selection();
            ui.close();
        }
        ui.separator();
        let two = self.doc.selection.len() >= 2;
        if ui.add_enabled(two, egui::Button::new("Parent to active")).clicked() {
            let active = *self.doc.selection.last().expect("two selected");
            for id in self.doc.selection.clone() {
                if id != active
                    && let Err(e) = self.doc.reparent(id, Some(active))
                {
                    self.error(e.to_string());
                }
            }
            ui.close();
        }
        if ui.add_enabled(any, egui::Button::new("Clear parent")).clicked() {
            for id in self.doc.selection.clone() {
                if let Err(e) = self.doc.reparent(id, None) {
                    self.error(e.to_string());
                }
            }
            ui.close();
        }
    }

    fn create_menu(&mut self, ui: &mut egui::Ui) {
        for (label, kind) in NewEntity::ALL {
            if ui.button(label).clicked() {
                self.create(kind);
                ui.close();
            }
        }
        ui.separator();
        if ui.button("Model...").clicked() {
            self.open_dialog(DialogPurpose::Import);
            ui.close();
        }
    }

    fn view_menu(&mut self, ui: &mut egui::Ui) {
        for (label, view) in
            [("Front (1)", AxisView::Front), ("Right (3)", AxisView::Right), ("Top (7)", AxisView::Top)]
        {
            if ui.button(label).clicked() {
                self.camera.axis_view(view);
                ui.close();
            }
        }
        ui.checkbox(&mut self.camera.orthographic, "Orthographic (5)");
        if ui.button("Focus selection (F)").clicked() {
            self.focus_selection();
            ui.close();
        }
        ui.separator();
        ui.label("Rotate with");
        ui.radio_value(&mut self.camera.rotate_mode, super::camera::RotateMode::Orbit, "Orbit (turntable)");
        ui.radio_value(
            &mut self.camera.rotate_mode,
            super::camera::RotateMode::Trackball,
            "Trackball (virtual sphere)",
        );
    }
}

/// The dock's view of the panels.
struct Panels<'a> {
    state: &'a mut EditorState,
    gpu: Option<&'a ViewportGpu>,
}

impl egui_dock::TabViewer for Panels<'_> {
    type Tab = Tab;

    fn title(&mut self, tab: &mut Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn id(&mut self, tab: &mut Tab) -> egui::Id {
        egui::Id::new(("lantern_tab", tab.title()))
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut Tab) {
        match tab {
            Tab::Viewport => super::viewport_panel::show(ui, self.state, self.gpu),
            Tab::Outliner => super::panels::outliner(ui, self.state),
            Tab::Inspector => super::panels::inspector(ui, self.state),
            Tab::Assets => super::panels::assets(ui, self.state),
            Tab::Log => super::panels::log(ui, self.state),
            Tab::Stats => super::panels::stats(ui, self.state, self.gpu),
            Tab::History => super::panels::history(ui, self.state),
        }
    }

    fn is_closeable(&self, _tab: &Tab) -> bool {
        false
    }

    fn scroll_bars(&self, tab: &Tab) -> [bool; 2] {
        if *tab == Tab::Viewport { [false, false] } else { [true, true] }
    }

    fn clear_background(&self, tab: &Tab) -> bool {
        *tab != Tab::Viewport
    }
}
