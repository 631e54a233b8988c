//! The editor's menus: File, Edit, Create and View (Window is the app's: it holds the dock).

use super::app::{DialogPurpose, EditorState, Pending};
use super::camera::AxisView;
use super::document::NewEntity;

impl EditorState {
    pub(super) fn file_menu(&mut self, ui: &mut egui::Ui) {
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
        if ui.add(egui::Button::new("Import model...").shortcut_text("Ctrl+I")).clicked() {
            self.open_dialog(DialogPurpose::Import);
            ui.close();
        }
        ui.separator();
        if ui.button("Quit").clicked() {
            self.guard(Pending::Quit);
            ui.close();
        }
    }

    pub(super) fn edit_menu(&mut self, ui: &mut egui::Ui) {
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
            self.parent_to_active();
            ui.close();
        }
        if ui.add_enabled(any, egui::Button::new("Clear parent")).clicked() {
            self.clear_parent();
            ui.close();
        }
    }

    pub(super) fn create_menu(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn view_menu(&mut self, ui: &mut egui::Ui) {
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
