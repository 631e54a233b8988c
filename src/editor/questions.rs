//! The questions the editor asks beside the file dialog: unsaved edits to recover, models
//! outside the scene's folder to copy beside it after a save, and files outside the opened
//! scene's folder to allow.

use super::document::Document;
use super::state::EditorState;

impl EditorState {
    /// Offers back the edits a previous session autosaved and did not save.
    pub(super) fn recovery_question(&mut self, ctx: &egui::Context) {
        let Some(recovery) = self.dialogs.recovery.clone() else { return };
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
                self.dialogs.recovery = None;
                match self.doc.recover(&recovery.scene) {
                    Ok(()) => self.info("recovered the autosaved changes; save to keep them"),
                    Err(e) => self.error(format!("the recovery file could not be read: {e}")),
                }
            }
            Some(false) => {
                self.dialogs.recovery = None;
                super::autosave::Recovery::remove(&self.session.config_dir, recovery.original.as_deref());
            }
            None => {}
        }
    }

    /// After a save that refers to models outside the scene's folder: offers to copy each
    /// model's folder into `models/` beside the scene, so the scene travels with its models.
    pub(super) fn copy_question(&mut self, ctx: &egui::Context) {
        let Some(models) = self.dialogs.copy_models.clone() else { return };
        let Some(scene) = self.doc.path.clone() else {
            self.dialogs.copy_models = None;
            return;
        };
        let target = super::document::folder_of(&scene).join("models");
        let mut answer = None;
        egui::Modal::new(egui::Id::new("lantern_copy_models")).show(ctx, |ui| {
            ui.heading("Models outside the scene's folder");
            ui.label("The scene refers to models outside its folder:");
            for (_, path) in &models {
                ui.monospace(path);
            }
            ui.label(format!(
                "Copy each model's folder into {} so the scene and its models move together?",
                target.display()
            ));
            ui.horizontal(|ui| {
                if ui.button("Copy into the scene's folder").clicked() {
                    answer = Some(true);
                }
                if ui.button("Keep the paths").clicked() {
                    answer = Some(false);
                }
            });
        });
        match answer {
            Some(true) => {
                self.dialogs.copy_models = None;
                self.copy_models_beside(&scene, &models);
            }
            Some(false) => self.dialogs.copy_models = None,
            None => {}
        }
    }

    /// Copies each model's folder into `models/` beside the scene and points the scene at the
    /// copies (one step), then saves again. Nothing is overwritten: a taken name gets a number.
    pub fn copy_models_beside(&mut self, scene: &std::path::Path, models: &[(u64, String)]) {
        let base = super::document::folder_of(scene);
        let mut sets = Vec::new();
        for (id, written) in models {
            let source = base.join(written);
            let (Some(folder), Some(file)) = (source.parent(), source.file_name()) else { continue };
            let name = folder.file_name().map_or_else(|| "model".to_owned(), |n| n.to_string_lossy().into_owned());
            let mut dest = base.join("models").join(&name);
            let mut n = 2;
            while dest.exists() {
                dest = base.join("models").join(format!("{name} {n}"));
                n += 1;
            }
            match copy_folder(folder, &dest) {
                Ok(()) => {
                    let relative = pathdiff::diff_paths(dest.join(file), &base).unwrap_or_else(|| dest.join(file));
                    let path = relative.to_string_lossy().replace('\\', "/");
                    sets.push((*id, super::document::Property::ModelPath(path)));
                }
                Err(e) => self.error(format!("{}: not copied: {e}", folder.display())),
            }
        }
        if !sets.is_empty() && self.apply(super::document::Edit::SetMany(sets)).is_some() {
            self.save_to(scene);
            self.notify(format!("copied the models into {}", base.join("models").display()));
        }
    }

    /// Asks whether to read the files outside the scene's folder that it refers to.
    pub(super) fn outside_question(&mut self, ctx: &egui::Context) {
        let Some(paths) = self.dialogs.outside.clone() else { return };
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
                self.dialogs.outside = None;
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
            Some(false) => self.dialogs.outside = None,
            None => {}
        }
    }
}

/// The most files and bytes a model folder copied beside a scene may hold.
pub(super) const COPY_LIMIT: (usize, u64) = (2000, 1 << 30);

/// Copies the folder `from` (files and subfolders, no links) to the new folder `to`, refusing
/// folders over [`COPY_LIMIT`] before copying anything.
pub(super) fn copy_folder(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<()> {
    let mut files = Vec::new();
    let mut bytes = 0u64;
    let mut stack = vec![from.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir)? {
            let entry = entry?;
            let kind = entry.file_type()?;
            if kind.is_dir() {
                stack.push(entry.path());
            } else if kind.is_file() {
                bytes += entry.metadata()?.len();
                files.push(entry.path());
            }
            if files.len() > COPY_LIMIT.0 || bytes > COPY_LIMIT.1 {
                return Err(std::io::Error::other(format!(
                    "the folder holds more than {} files or {} bytes; copy the model by hand",
                    COPY_LIMIT.0, COPY_LIMIT.1
                )));
            }
        }
    }
    for file in files {
        let relative = file.strip_prefix(from).map_err(std::io::Error::other)?;
        let dest = to.join(relative);
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::copy(&file, &dest)?;
    }
    Ok(())
}
