//! The editor's dialogs and questions: the file dialog, unsaved changes, recovery, files
//! outside the scene's folder, the import in progress, and the status line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use egui::Color32;
use egui_file_dialog::FileDialog;

use super::state::{DialogPurpose, EditorState, Level, Pending};
use crate::import::is_model_path;

/// The file dialog's fixed size in a window of `screen` points: most of it, within bounds a
/// file list reads well in (the window's size where it is smaller).
fn dialog_size(screen: egui::Vec2) -> egui::Vec2 {
    let wanted = egui::vec2((screen.x * 0.7).clamp(560.0, 1000.0), (screen.y * 0.65).clamp(340.0, 640.0));
    if screen.x > 0.0 && screen.y > 0.0 {
        wanted.min(screen - egui::vec2(16.0, 48.0)).max(egui::vec2(340.0, 170.0))
    } else {
        wanted
    }
}

/// `path` named as a scene file: whatever was typed ("myscene", "myscene.ron", "myscene.lantern")
/// ends in `.lantern.ron`.
pub fn scene_file_path(path: &Path) -> PathBuf {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else { return path.to_path_buf() };
    if name.ends_with(".lantern.ron") {
        return path.to_path_buf();
    }
    let stem = name.strip_suffix(".ron").unwrap_or(&name);
    let stem = stem.strip_suffix(".lantern").unwrap_or(stem);
    path.with_file_name(format!("{stem}.lantern.ron"))
}

impl EditorState {
    pub(super) fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().filter_map(|f| f.path.clone()).collect());
        for path in dropped {
            if is_model_path(&path) {
                self.import(&path);
            } else {
                self.guard(Pending::Open(path));
            }
        }
    }

    pub(super) fn open_dialog(&mut self, purpose: DialogPurpose) {
        // Import and Open open where they were last used; Save as beside the scene's file, as
        // other editors do (else where it was last used); each else beside the scene.
        let scene_dir = self.doc.path.as_deref().and_then(Path::parent).map(Path::to_path_buf);
        let dir = match purpose {
            DialogPurpose::Import => self.session.settings.last_import_dir.clone(),
            DialogPurpose::Open => self.session.settings.last_open_dir.clone(),
            DialogPurpose::SaveAs => scene_dir.or_else(|| self.session.settings.last_save_dir.clone()),
            DialogPurpose::SaveRender(_) | DialogPurpose::ExportGltf => {
                self.session.settings.last_save_dir.clone().or(scene_dir)
            }
        }
        .filter(|d| d.is_dir())
        .unwrap_or_else(|| self.doc.base_dir().to_path_buf());
        // One size for the dialog's whole life: egui-file-dialog's resizable window, with its
        // panels inside, grew by a few pixels a frame until it filled the screen, and its buttons
        // moved away from the pointer.
        let size = dialog_size(self.dialogs.screen_size);
        let mut dialog =
            FileDialog::new().initial_directory(dir).resizable(false).default_size(size).min_size(size).max_size(size);
        dialog = match purpose {
            DialogPurpose::Open => dialog
                .title("Open scene or model")
                .add_file_filter_extensions("Scenes and models", vec!["ron", "obj", "gltf", "glb"])
                .default_file_filter("Scenes and models"),
            DialogPurpose::Import => dialog
                .title("Import model")
                .add_file_filter_extensions("Models (.obj, .gltf, .glb)", vec!["obj", "gltf", "glb"])
                .default_file_filter("Models (.obj, .gltf, .glb)"),
            DialogPurpose::SaveAs => {
                let name = self.doc.path.as_deref().and_then(Path::file_name).map(|n| n.to_string_lossy().into_owned());
                // The list shows scene files; whatever name is typed gets `.lantern.ron` (the
                // dialog selects the name up to its last dot, so typing over it gives "name.ron").
                dialog
                    .title("Save scene as")
                    .add_save_extension("Lantern scenes (.lantern.ron)", "ron")
                    .default_save_extension("Lantern scenes (.lantern.ron)")
                    .default_file_name(name.as_deref().unwrap_or("scene.lantern.ron"))
            }
            DialogPurpose::SaveRender(_) => dialog,
            DialogPurpose::ExportGltf => {
                let stem = self.doc.path.as_deref().and_then(Path::file_name).map_or_else(
                    || "scene".to_owned(),
                    |n| n.to_string_lossy().trim_end_matches(".ron").trim_end_matches(".lantern").to_owned(),
                );
                dialog
                    .title("Export glTF")
                    .add_save_extension("glTF binary (.glb)", "glb")
                    .add_save_extension("glTF with files beside (.gltf)", "gltf")
                    .default_save_extension("glTF binary (.glb)")
                    .default_file_name(&format!("{stem}.glb"))
            }
        };
        if let DialogPurpose::SaveRender(extension) = purpose {
            let stem = self.doc.path.as_deref().and_then(Path::file_name).map_or_else(
                || "render".to_owned(),
                |n| n.to_string_lossy().trim_end_matches(".ron").trim_end_matches(".lantern").to_owned(),
            );
            dialog = dialog
                .title("Save the render as")
                .add_save_extension(&format!("{} images", extension.to_uppercase()), extension)
                .default_save_extension(&format!("{} images", extension.to_uppercase()))
                .default_file_name(&format!("{stem}.{extension}"));
        }
        match purpose {
            DialogPurpose::SaveAs | DialogPurpose::SaveRender(_) | DialogPurpose::ExportGltf => dialog.save_file(),
            _ => dialog.pick_file(),
        }
        self.dialogs.file = dialog;
        self.dialogs.purpose = Some(purpose);
    }

    pub(super) fn dialogs(&mut self, ctx: &egui::Context) {
        self.dialogs.screen_size = ctx.content_rect().size();
        if self.dialogs.purpose.is_some() {
            self.dialogs.file.update(ctx);
            if let Some(path) = self.dialogs.file.take_picked() {
                // The frames that take the dialog off the screen are drawn before any heavy
                // work the choice starts (a model added, drawn in full): it vanishes at once.
                self.dialogs.closed_at_frame = Some(ctx.cumulative_frame_nr());
                ctx.request_repaint();
                let folder = path.parent().map(std::path::Path::to_path_buf);
                match self.dialogs.purpose {
                    Some(DialogPurpose::Open) => self.session.settings.last_open_dir = folder,
                    Some(DialogPurpose::SaveAs | DialogPurpose::SaveRender(_) | DialogPurpose::ExportGltf) => {
                        self.session.settings.last_save_dir = folder;
                    }
                    Some(DialogPurpose::Import) => self.session.settings.last_import_dir = folder,
                    None => {}
                }
                self.save_settings();
                match self.dialogs.purpose.take() {
                    Some(DialogPurpose::Open) => self.guard(Pending::Open(path)),
                    Some(DialogPurpose::Import) => self.import(&path),
                    Some(DialogPurpose::SaveRender(extension)) => self.save_render(&path, extension),
                    Some(DialogPurpose::ExportGltf) => self.export_gltf(&path),
                    Some(DialogPurpose::SaveAs) => {
                        let scene = scene_file_path(&path);
                        if scene != path && scene.exists() {
                            // The dialog asked about the name as typed, not this one.
                            self.dialogs.overwrite = Some(scene);
                        } else {
                            self.save_as_now(&scene);
                        }
                    }
                    None => {}
                }
            } else if !matches!(self.dialogs.file.state(), egui_file_dialog::DialogState::Open) {
                // Cancelled: a save the unsaved-changes question asked for cancels its action too.
                if self.dialogs.purpose.take() == Some(DialogPurpose::SaveAs) {
                    self.dialogs.pending = None;
                }
            }
            // The question waits while its Save as dialog is open.
            return;
        }
        self.overwrite_question(ctx);
        self.outside_question(ctx);
        self.recovery_question(ctx);
        self.copy_question(ctx);
        let Some(pending) = self.dialogs.pending.clone() else { return };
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
                    self.dialogs.pending = None;
                    self.run_pending(pending);
                } else if self.doc.path.is_none() {
                    self.open_dialog(DialogPurpose::SaveAs);
                }
            }
            Some("discard") => {
                self.dialogs.pending = None;
                self.remove_recovery();
                // These changes are thrown away: no autosave may write them again before the
                // action runs (a quit ends this frame, after the autosave's tick).
                self.session.autosave.written(self.doc.history().serial());
                self.run_pending(pending);
            }
            Some("cancel") => self.dialogs.pending = None,
            _ => {}
        }
    }

    /// Saves to `path` from Save as; a save the unsaved-changes question asked for carries on
    /// with its action.
    fn save_as_now(&mut self, path: &Path) {
        if self.save_to(path)
            && let Some(pending) = self.dialogs.pending.take()
        {
            self.run_pending(pending);
        }
    }

    /// Save as named a file that exists once `.lantern.ron` was added: replace it?
    fn overwrite_question(&mut self, ctx: &egui::Context) {
        let Some(path) = self.dialogs.overwrite.clone() else { return };
        let mut answer = None;
        egui::Modal::new(egui::Id::new("lantern_overwrite")).show(ctx, |ui| {
            let name =
                path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            ui.heading(format!("Replace {name}?"));
            ui.label(format!("{} already exists. Replacing it loses what it holds.", path.display()));
            ui.horizontal(|ui| {
                if ui.button("Replace").clicked() {
                    answer = Some(true);
                }
                if ui.button("Cancel").clicked() {
                    answer = Some(false);
                }
            });
        });
        match answer {
            Some(true) => {
                self.dialogs.overwrite = None;
                self.save_as_now(&path);
            }
            Some(false) => {
                self.dialogs.overwrite = None;
                self.dialogs.pending = None;
            }
            None => {}
        }
    }

    /// Writes the recovery file once the document has unsaved changes and has been idle for a
    /// few seconds; `now` is passed in so tests can move time on. The scene file is gathered
    /// here and serialised and written on the autosave thread.
    pub fn autosave_tick(&mut self, ctx: &egui::Context, now: Instant) {
        for result in self.session.autosave_writer.finished() {
            if let Err(e) = result {
                self.warn(format!("autosave failed: {e}"));
            }
        }
        if self.quit {
            // Closing: what was to be kept is saved or written, and "Don't save" removed the rest.
            return;
        }
        if self.doc.has_live() {
            // A drag in progress: wait until it is a step. Its end is input, which brings a
            // frame, so no frame is asked for here.
            return;
        }
        let state = self.doc.history().serial();
        let dirty = self.doc.is_dirty();
        if self.session.autosave.stale(dirty) {
            // Back at the saved state: the recovery file would offer edits that are not unsaved.
            // Removed once no write of it is under way (else that write would bring it back).
            if self.session.autosave_writer.busy() {
                ctx.request_repaint_after(std::time::Duration::from_millis(50));
            } else {
                self.remove_recovery();
            }
        }
        let (write, wait) = self.session.autosave.tick(state, dirty, now);
        if let Some(wait) = wait {
            ctx.request_repaint_after(wait);
        }
        if !write || self.session.autosave_writer.busy() {
            return;
        }
        let recovery = super::autosave::Recovery {
            original: self.doc.path.clone(),
            base_dir: self.doc.base_dir().to_path_buf(),
            saved_at_unix_s: super::autosave::now_unix_s(),
            scene: String::new(),
        };
        let file = self.doc.file_snapshot();
        self.session.autosave_writer.write(&self.session.config_dir, recovery, file);
        self.session.autosave.written(state);
    }

    /// Removes the document's recovery file, after any write of it under way.
    pub(super) fn remove_recovery(&mut self) {
        self.flush_autosave();
        super::autosave::Recovery::remove(&self.session.config_dir, self.doc.path.as_deref());
        self.session.autosave.reset();
    }

    /// Before the editor exits: waits for autosaves being written, and removes the recovery file
    /// where nothing is unsaved (a quit after "Don't save" removed it already).
    pub fn before_exit(&mut self) {
        self.flush_autosave();
        if !self.doc.is_dirty() {
            self.remove_recovery();
        }
    }

    /// Waits for autosaves being written (before exiting, and in tests).
    pub fn flush_autosave(&mut self) {
        for result in self.session.autosave_writer.flush() {
            if let Err(e) = result {
                self.warn(format!("autosave failed: {e}"));
            }
        }
    }

    /// The running import: its file, stage and fraction with a Cancel button, in a window over
    /// the viewport; when it is done, the model is added (or the reason it was not is shown).
    pub(super) fn import_progress(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.jobs.import_job else { return };
        let dialog_just_closed = self.dialogs.closed_at_frame.is_some_and(|at| ctx.cumulative_frame_nr() <= at + 1);
        if dialog_just_closed {
            // The dialog's frames first (see `dialogs`); the model is added in the next one.
            ctx.request_repaint();
        } else if let Some(outcome) = job.poll() {
            let job = self.jobs.import_job.take().expect("polled above");
            self.finish_import(&job, outcome);
            return;
        }
        let (stage, fraction) = job.status();
        let window = JobWindow {
            title: "Importing",
            id: "lantern_import",
            offset: 40.0,
            cancel_hint: "Stop the import; the scene is not changed",
        };
        if window.show(ctx, &job.path, stage, fraction, job.started) {
            job.cancel();
        }
        // Keep polling while the worker runs.
        ctx.request_repaint_after(std::time::Duration::from_millis(50));
    }

    /// The status line: the last error or message, where the user is looking.
    pub(super) fn status_line(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            match &self.messages.status {
                Some((level, text)) => {
                    let color = match level {
                        Level::Error => Color32::from_rgb(255, 110, 90),
                        Level::Warning => Color32::from_rgb(240, 200, 80),
                        Level::Info => ui.visuals().text_color(),
                    };
                    ui.colored_label(color, text);
                }
                None => {
                    ui.weak("Ready");
                }
            }
            if self.messages.status.is_some() && ui.small_button("✖").on_hover_text("Dismiss").clicked() {
                self.messages.status = None;
            }
        });
    }
}

/// The window of a job running on a worker (an import, an export): its file, stage, time and
/// fraction, with a Cancel button, over the viewport.
pub(super) struct JobWindow {
    pub title: &'static str,
    pub id: &'static str,
    /// Above the window's bottom edge, in points (two jobs may run at once).
    pub offset: f32,
    pub cancel_hint: &'static str,
}

impl JobWindow {
    /// Shows the window; returns whether Cancel was clicked.
    pub fn show(
        &self,
        ctx: &egui::Context,
        path: &Path,
        stage: &str,
        fraction: f32,
        started: std::time::Instant,
    ) -> bool {
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        let seconds = started.elapsed().as_secs_f32();
        let mut cancel = false;
        egui::Window::new(self.title)
            .id(egui::Id::new(self.id))
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_BOTTOM, egui::vec2(0.0, -self.offset))
            .show(ctx, |ui| {
                ui.label(format!("{name}: {stage} ({seconds:.1} s)"));
                ui.add(egui::ProgressBar::new(fraction).show_percentage().desired_width(320.0));
                if ui.button("Cancel").on_hover_text(self.cancel_hint).clicked() {
                    cancel = true;
                }
            });
        cancel
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::scene_file_path;

    #[test]
    fn a_saved_scene_keeps_its_double_extension_whatever_is_typed() {
        for typed in ["myscene", "myscene.ron", "myscene.lantern", "myscene.lantern.ron"] {
            assert_eq!(scene_file_path(&Path::new("/s").join(typed)), Path::new("/s/myscene.lantern.ron"), "{typed}");
        }
        assert_eq!(scene_file_path(Path::new("/s/a.b")), Path::new("/s/a.b.lantern.ron"));
    }
}
