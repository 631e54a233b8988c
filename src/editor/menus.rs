//! The editor's menus: File, Edit, Create and View (Window is the app's: it holds the dock), and
//! the entity menu a right click opens. Their commands come from the table in `ui_command`.

use super::camera::AxisView;
use super::document::NewEntity;
use super::layout::Keymap;
use super::state::{DialogPurpose, EditorState, Pending};
use super::ui_command::UiCommand;

impl EditorState {
    pub(super) fn file_menu(&mut self, ui: &mut egui::Ui) {
        UiCommand::New.menu_item(ui, self);
        UiCommand::Open.menu_item(ui, self);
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
        UiCommand::Save.menu_item(ui, self);
        UiCommand::SaveAs.menu_item(ui, self);
        ui.separator();
        UiCommand::Import.menu_item(ui, self);
        UiCommand::ExportGltf.menu_item(ui, self);
        ui.separator();
        UiCommand::Quit.menu_item(ui, self);
    }

    pub(super) fn edit_menu(&mut self, ui: &mut egui::Ui) {
        UiCommand::Undo.menu_item(ui, self);
        UiCommand::Redo.menu_item(ui, self);
        ui.separator();
        entity_menu(ui, self);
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
        for view in [AxisView::Front, AxisView::Back, AxisView::Right, AxisView::Left, AxisView::Top, AxisView::Bottom]
        {
            UiCommand::View(view).menu_item(ui, self);
        }
        UiCommand::LookThroughSceneCamera.menu_item(ui, self);
        if ui
            .button("Align the scene camera to the view")
            .on_hover_text("Moves the active camera to where the viewport looks from (one undo step)")
            .clicked()
        {
            self.align_scene_camera_to_view();
            ui.close();
        }
        self.selected_view_items(ui);
        let key = UiCommand::ToggleOrthographic.shortcut_text(ui.ctx(), self.viewport.keymap).unwrap_or_default();
        ui.checkbox(&mut self.camera.orthographic, format!("Orthographic ({key})"))
            .on_hover_text(UiCommand::ToggleOrthographic.tooltip());
        let before = self.camera.axis_views_orthographic;
        ui.checkbox(&mut self.camera.axis_views_orthographic, "Axis views are orthographic").on_hover_text(
            "Front, right and top views (1, 3, 7) switch to orthographic; rotating away switches back, as in Blender",
        );
        if self.camera.axis_views_orthographic != before {
            self.session.settings.axis_views_orthographic = self.camera.axis_views_orthographic;
            self.save_settings();
        }
        UiCommand::FrameSelected.menu_item(ui, self);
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

/// The entity commands, in the Edit menu and on a right click in the viewport or the outliner.
pub fn entity_menu(ui: &mut egui::Ui, state: &mut EditorState) {
    UiCommand::FrameSelected.menu_item(ui, state);
    UiCommand::Rename.menu_item(ui, state);
    ui.separator();
    for command in [UiCommand::Duplicate, UiCommand::Copy, UiCommand::Paste, UiCommand::Delete] {
        command.menu_item(ui, state);
    }
    ui.separator();
    for command in [UiCommand::ToggleHidden, UiCommand::ParentToActive, UiCommand::ClearParent] {
        command.menu_item(ui, state);
    }
    ui.separator();
    UiCommand::DropToFloor.menu_item(ui, state);
    UiCommand::AimAtActive.menu_item(ui, state);
}
