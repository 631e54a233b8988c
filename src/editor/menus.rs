//! The editor's menus: File, Edit, Create and View (Window is the app's: it holds the dock).

use super::camera::AxisView;
use super::document::NewEntity;
use super::layout::Keymap;
use super::state::{DialogPurpose, EditorState, Pending};

impl EditorState {
    pub(super) fn file_menu(&mut self, ui: &mut egui::Ui) {
        if ui.add(egui::Button::new("New").shortcut_text("Ctrl+N")).clicked() {
            self.guard(Pending::New);
            ui.close();
        }
        if ui.add(egui::Button::new("Open...").shortcut_text("Ctrl+O")).clicked() {
            self.open_dialog(DialogPurpose::Open);
            ui.close();
        }
        ui.menu_button("Open recent", |ui| {
            if self.session.settings.recent.is_empty() {
                ui.label("No recent files");
            }
            for path in self.session.settings.recent.clone() {
                if ui.button(path.display().to_string()).clicked() {
                    self.guard(Pending::Open(path));
                    ui.close();
                }
            }
        });
        if ui.add(egui::Button::new("Save").shortcut_text("Ctrl+S")).clicked() {
            self.save();
            ui.close();
        }
        if ui.add(egui::Button::new("Save as...").shortcut_text("Ctrl+Shift+S")).clicked() {
            self.open_dialog(DialogPurpose::SaveAs);
            ui.close();
        }
        ui.separator();
        if ui.add(egui::Button::new("Import model...").shortcut_text("Ctrl+I")).clicked() {
            self.open_dialog(DialogPurpose::Import);
            ui.close();
        }
        if ui
            .button("Export glTF...")
            .on_hover_text("The scene as glTF 2.0 (.glb, or .gltf with its files beside it) for other tools")
            .clicked()
        {
            self.open_dialog(DialogPurpose::ExportGltf);
            ui.close();
        }
        ui.separator();
        if ui.button("Quit").clicked() {
            self.guard(Pending::Quit);
            ui.close();
        }
    }

    pub(super) fn edit_menu(&mut self, ui: &mut egui::Ui) {
        let undo = self.doc.history().undo_label().map(|l| format!("Undo {l}"));
        let redo = self.doc.history().redo_label().map(|l| format!("Redo {l}"));
        let item = |ui: &mut egui::Ui, enabled: bool, label: String, shortcut: &str| {
            ui.add_enabled(enabled, egui::Button::new(label).shortcut_text(shortcut)).clicked()
        };
        if item(ui, undo.is_some(), undo.clone().unwrap_or_else(|| "Undo".into()), "Ctrl+Z") {
            self.undo();
            ui.close();
        }
        if item(ui, redo.is_some(), redo.clone().unwrap_or_else(|| "Redo".into()), "Ctrl+Shift+Z") {
            self.redo();
            ui.close();
        }
        ui.separator();
        super::viewport_panel::entity_menu(ui, self);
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

    /// The scene's shadow technique and quality (saved in the scene, one undo step each).
    fn shadow_menu(&mut self, ui: &mut egui::Ui) {
        use crate::scene::{ShadowSettings, ShadowTechnique};
        let current = self.doc.scene().settings().shadows;
        let mut chosen = current;
        ui.label("For lights with Shadows on (inspector)");
        ui.radio_value(&mut chosen.technique, ShadowTechnique::Exact, "Exact (ray traced, as the reference)")
            .on_hover_text("A shadow ray per pixel and light: matches `lantern accuracy`'s reference");
        ui.radio_value(&mut chosen.technique, ShadowTechnique::Maps, "Shadow maps (faster, approximate)");
        ui.add_enabled_ui(chosen.technique == ShadowTechnique::Maps, |ui| {
            ui.separator();
            ui.label("Map size");
            for size in [512, 1024, 2048, 4096] {
                ui.radio_value(&mut chosen.map_size, size, format!("{size} x {size}"));
            }
            ui.separator();
            ui.label("Filter (PCF)");
            for pcf in ShadowSettings::PCF_WIDTHS {
                let label = if pcf == 1 { "Off (one sample)".to_owned() } else { format!("{pcf} x {pcf}") };
                ui.radio_value(&mut chosen.pcf, pcf, label);
            }
        });
        if chosen != current {
            self.apply(crate::editor::edit::Edit::SetShadowSettings(chosen));
        }
    }

    pub(super) fn view_menu(&mut self, ui: &mut egui::Ui) {
        let views = [
            ("Front", "1", AxisView::Front),
            ("Back", "Ctrl+1", AxisView::Back),
            ("Right", "3", AxisView::Right),
            ("Left", "Ctrl+3", AxisView::Left),
            ("Top", "7", AxisView::Top),
            ("Bottom", "Ctrl+7", AxisView::Bottom),
        ];
        for (label, shortcut, view) in views {
            if ui.add(egui::Button::new(label).shortcut_text(shortcut)).clicked() {
                self.camera.axis_view(view);
                ui.close();
            }
        }
        if ui.add(egui::Button::new("Look through the scene camera").shortcut_text("0")).clicked() {
            self.look_through_scene_camera();
            ui.close();
        }
        if ui
            .button("Align the scene camera to the view")
            .on_hover_text("Moves the active camera to where the viewport looks from (one undo step)")
            .clicked()
        {
            self.align_scene_camera_to_view();
            ui.close();
        }
        self.selected_view_items(ui);
        ui.checkbox(&mut self.camera.orthographic, "Orthographic (5)");
        let before = self.camera.axis_views_orthographic;
        ui.checkbox(&mut self.camera.axis_views_orthographic, "Axis views are orthographic").on_hover_text(
            "Front, right and top views (1, 3, 7) switch to orthographic; rotating away switches back, as in Blender",
        );
        if self.camera.axis_views_orthographic != before {
            self.session.settings.axis_views_orthographic = self.camera.axis_views_orthographic;
            self.save_settings();
        }
        if ui.add(egui::Button::new("Frame selected").shortcut_text("F")).clicked() {
            self.focus_selection();
            ui.close();
        }
        ui.separator();
        ui.menu_button("Shadows", |ui| self.shadow_menu(ui));
        ui.menu_button("Light view", |ui| {
            use crate::probe::FalseColour;
            let v = &mut self.viewport;
            ui.selectable_value(&mut v.false_colour, None, "Lit").on_hover_text("The shaded picture");
            ui.selectable_value(&mut v.false_colour, Some(FalseColour::BrightestLight), "Brightest light")
                .on_hover_text("Each pixel in the colour of the light adding most there (legend in the corner)");
            ui.selectable_value(&mut v.false_colour, Some(FalseColour::Exposure), "Exposure")
                .on_hover_text("Red where the picture clips (over 1), blue where it is black (under one 8-bit step)");
        });
        ui.separator();
        ui.checkbox(&mut self.viewport.show_all_light_ranges, "Every light's range and cones")
            .on_hover_text("Selected lights always show theirs");
        ui.checkbox(&mut self.viewport.show_overlay, "Overlays").on_hover_text(
            "The grid, axes, selection boxes, light gizmos and camera frames over the picture; off, the viewport \
             shows what `lantern render` draws",
        );
        ui.separator();
        ui.label("Rotate with");
        ui.radio_value(&mut self.camera.rotate_mode, super::camera::RotateMode::Orbit, "Orbit (turntable)");
        ui.radio_value(
            &mut self.camera.rotate_mode,
            super::camera::RotateMode::Trackball,
            "Trackball (virtual sphere)",
        );
        ui.separator();
        ui.label("Keys");
        let before = self.viewport.keymap;
        ui.radio_value(&mut self.viewport.keymap, Keymap::Gizmo, "W E R: gizmo modes (Godot, three.js)");
        ui.radio_value(
            &mut self.viewport.keymap,
            Keymap::Blender,
            "G R S: move, rotate, scale with the mouse (Blender)",
        );
        if self.viewport.keymap != before {
            self.session.settings.keymap = self.viewport.keymap;
            self.save_settings();
        }
        ui.separator();
        self.frame_budget_item(ui);
    }

    /// View > Look through the selected, Align the selected to the view.
    fn selected_view_items(&mut self, ui: &mut egui::Ui) {
        let one = self.doc.selection().last().is_some();
        if ui
            .add_enabled(one, egui::Button::new("Look through the selected"))
            .on_hover_text("The viewport looks from the active light or camera, along its direction")
            .clicked()
        {
            self.look_through_selected();
            ui.close();
        }
        if ui
            .add_enabled(one, egui::Button::new("Align the selected to the view"))
            .on_hover_text(
                "The active light or camera moves and turns to where the viewport looks from (one undo step)",
            )
            .clicked()
        {
            self.align_selected_to_view();
            ui.close();
        }
    }

    /// View > Frame budget: milliseconds a frame may take while interacting (remembered).
    fn frame_budget_item(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let mut budget = self.viewport.frame_budget_ms;
            let on = budget > 0.0;
            ui.label("Frame budget").on_hover_text(
                "While you drag, orbit or fly, viewport frames are drawn at the render scale (and, if need be, \
                 without shadows) that keeps each frame within this many milliseconds, measured on the scene in \
                 hand; the full picture follows when input stops. 0: always the full picture",
            );
            let field = ui.add(egui::DragValue::new(&mut budget).range(0.0..=1000.0).speed(1.0).suffix(" ms"));
            if field.changed() && budget.is_finite() {
                self.viewport.frame_budget_ms = budget;
                self.session.settings.frame_budget_ms = Some(budget);
                self.save_settings();
            }
            if !on {
                ui.weak("(off)");
            }
        });
    }
}
