//! The Viewport panel: shows the renderer's texture, turns mouse and keys into camera moves,
//! picks on click, runs the transform gizmo on the selection (lights included), and builds the
//! overlay (grid, axes, selection boxes, light cones, camera frustums).

use egui::{Color32, PointerButton, Pos2, Rect, Sense};
use glam::DVec2;

use super::layout::Keymap;
use super::state::EditorState;
use super::ui_command::UiCommand;
use super::viewport_gizmo::gizmo;
use super::viewport_gpu::ViewportGpu;
use super::viewport_input::{TOOLBAR_HEIGHT, box_select, camera_input, context_menu, held_keys};
use super::viewport_state::{GizmoKind, select};
use crate::scene::pick::pick;
use crate::scene::render_sync::DrawSlots;

/// The Viewport panel.
pub fn show(ui: &mut egui::Ui, state: &mut EditorState, gpu: Option<&ViewportGpu>) {
    // The toolbar has its own strip above the picture, so the gizmo is never under it.
    let full = ui.available_rect_before_wrap();
    let bar = Rect::from_min_size(full.min, egui::vec2(full.width(), TOOLBAR_HEIGHT));
    let rect = Rect::from_min_max(egui::pos2(full.min.x, bar.max.y), full.max);
    toolbar(ui, state, bar);
    let ppp = ui.ctx().pixels_per_point();
    state.viewport.rect = rect;
    state.viewport.panel_rect = full;
    state.viewport.size_px = ((rect.width() * ppp).round() as u32, (rect.height() * ppp).round() as u32);
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    if let Some(id) = gpu.and_then(|g| g.texture_id) {
        painter.image(id, rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
    } else {
        painter.rect_filled(rect, 0.0, Color32::from_gray(20));
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "No GPU adapter: the viewport cannot be drawn (lantern render uses the reference renderer)",
            egui::FontId::proportional(14.0),
            Color32::LIGHT_GRAY,
        );
    }
    super::probe_panel::false_colour_overlay(ui, state, rect, &painter);
    marks(ui, state, gpu, rect, &painter);
    let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };

    if let Some(kind) = state.viewport.modal_pending.take() {
        // The duplicate just made follows the mouse; it and its move are one step.
        let mouse = ui.input(|i| i.pointer.hover_pos()).unwrap_or(rect.center());
        let step = state.doc.history().serial();
        state.viewport.modal = super::viewport_state::ModalTransform::start(state, kind, mouse).map(|mut m| {
            m.duplicate_step = Some(step);
            m
        });
    }
    state.viewport.interacting = state.viewport.modal.is_some()
        || state.viewport.flying
        || state.viewport.gizmo_active
        || state.viewport.handle_drag.is_some()
        || ui.input(|i| {
            (i.pointer.any_down() && i.pointer.hover_pos().is_some_and(|p| rect.contains(p)))
                || i.time_since_last_scroll() < 0.25
        })
        || response.dragged();
    if super::modal::run(ui, state, rect, aspect) {
        // A Blender-style transform has the pointer and the keys.
        return;
    }
    camera_input(ui, state, &response, aspect, to_ndc);
    // The selected light's handles (cutoff, falloff, range) come before the gizmo: a press on
    // one is theirs.
    let handles_took_it = super::light_handles::run(ui, state, &response, rect, aspect);
    let gizmo_took_it = if handles_took_it { true } else { gizmo(ui, state, rect, aspect) };

    let modifiers = ui.input(|i| i.modifiers);
    if response.clicked_by(PointerButton::Primary)
        && (state.viewport.probe_tool || modifiers.alt)
        && let Some(at) = response.interact_pointer_pos()
    {
        let scale = ui.ctx().pixels_per_point();
        let pixel = ((at - rect.min) * scale).max(egui::Vec2::ZERO);
        super::probe_panel::start(state, (pixel.x as u32, pixel.y as u32));
        return;
    }
    // Holding I (without Ctrl) over the viewport probes the pixel under the cursor as it moves.
    // Not while a text field has the keyboard: an "i" typed into the inspector is not a probe.
    held_keys(ui, state, &response, rect, aspect);
    if response.clicked_by(PointerButton::Primary)
        && !gizmo_took_it
        && let Some(at) = response.interact_pointer_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let hit = pick(state.doc.world().resource::<DrawSlots>(), ray).map(|h| h.entity_id);
        let selection = select(state.doc.selection(), hit, modifiers.shift || modifiers.command);
        state.doc.select(selection);
    }
    box_select(ui, state, &response, rect, aspect, gizmo_took_it);
    context_menu(state, &response, aspect, to_ndc);
}

/// The probed pixel's mark, what the picture is (full or a preview) in the corner, and the scene
/// camera's frame while the view looks through it.
fn marks(ui: &egui::Ui, state: &EditorState, gpu: Option<&ViewportGpu>, rect: Rect, painter: &egui::Painter) {
    if state.viewport.through_camera.is_some_and(|v| v == state.camera.view()) {
        // What a render at the Render window's size captures: the camera's vertical field of
        // view, so the frame is the viewport's height at the render's aspect, centred.
        let (w, h) = state.jobs.render.size;
        let aspect = w.max(1) as f32 / h.max(1) as f32;
        let size = if rect.height() * aspect <= rect.width() {
            egui::vec2(rect.height() * aspect, rect.height())
        } else {
            egui::vec2(rect.width(), rect.width() / aspect)
        };
        let frame = Rect::from_center_size(rect.center(), size);
        let dim = Color32::from_black_alpha(110);
        for outside in [
            Rect::from_min_max(rect.min, egui::pos2(frame.left(), rect.bottom())),
            Rect::from_min_max(egui::pos2(frame.right(), rect.top()), rect.max),
            Rect::from_min_max(egui::pos2(frame.left(), rect.top()), egui::pos2(frame.right(), frame.top())),
            Rect::from_min_max(egui::pos2(frame.left(), frame.bottom()), egui::pos2(frame.right(), rect.bottom())),
        ] {
            painter.rect_filled(outside, 0.0, dim);
        }
        painter.rect_stroke(frame, 0.0, egui::Stroke::new(1.5, Color32::from_gray(230)), egui::StrokeKind::Inside);
        let name = state.doc.scene().settings().active_camera.clone().unwrap_or_else(|| "Camera".to_owned());
        painter.text(
            frame.left_top() + egui::vec2(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            format!("{name}: {w} x {h} (Render window size)"),
            egui::FontId::proportional(12.0),
            Color32::from_gray(230),
        );
    }
    if let Some(probe) = &state.viewport.probe {
        // The probed pixel, marked where it is.
        let ppp = ui.ctx().pixels_per_point();
        let at = rect.min + egui::vec2(probe.pixel.0 as f32 + 0.5, probe.pixel.1 as f32 + 0.5) / ppp;
        let mark = [egui::Stroke::new(3.0, Color32::from_black_alpha(180)), egui::Stroke::new(1.0, Color32::WHITE)];
        for stroke in mark {
            painter.circle_stroke(at, 6.0, stroke);
            for d in [egui::vec2(1.0, 0.0), egui::vec2(0.0, 1.0)] {
                painter.line_segment([at + d * 9.0, at + d * 14.0], stroke);
                painter.line_segment([at - d * 9.0, at - d * 14.0], stroke);
            }
        }
    }
    if let Some(gpu) = gpu {
        // What the picture is: the full one with the scene's settings, or a preview while dragging.
        let mark = gpu.mark(state.doc.scene().settings().shadows);
        state.viewport.mark_shown.set(Some(gpu.shown));
        let color =
            if gpu.shown.is_full() { Color32::from_rgb(150, 210, 150) } else { Color32::from_rgb(240, 190, 90) };
        let at = rect.right_bottom() - egui::vec2(8.0, 6.0);
        let galley = painter.layout_no_wrap(mark, egui::FontId::proportional(12.0), color);
        let text_rect = egui::Align2::RIGHT_BOTTOM.anchor_size(at, galley.size());
        painter.rect_filled(text_rect.expand(3.0), 3.0, Color32::from_black_alpha(140));
        painter.galley(text_rect.min, galley, color);
    }
}

fn toolbar(ui: &mut egui::Ui, state: &mut EditorState, bar: Rect) {
    let mut child = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(bar.shrink2(egui::vec2(4.0, 2.0)))
            .layout(egui::Layout::left_to_right(egui::Align::Center)),
    );
    let ui = &mut child;
    let blender = state.viewport.keymap == Keymap::Blender;
    let v = &mut state.viewport;
    let key = |kind| {
        let command = if blender { UiCommand::MouseTransform(kind) } else { UiCommand::GizmoMode(kind) };
        command.shortcut_text(ui.ctx(), v.keymap).unwrap_or_default()
    };
    let (m, r, s) = (key(GizmoKind::Translate), key(GizmoKind::Rotate), key(GizmoKind::Scale));
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Translate, format!("Move ({m})"))
        .on_hover_text("The gizmo moves the selection");
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Rotate, format!("Rotate ({r})"))
        .on_hover_text("The gizmo rotates the selection; a light's direction turns with it");
    ui.selectable_value(&mut v.gizmo_kind, GizmoKind::Scale, format!("Scale ({s})"))
        .on_hover_text("The gizmo scales the selection");
    ui.separator();
    ui.selectable_value(&mut v.gizmo_local, false, "World").on_hover_text("Gizmo axes along the world's");
    ui.selectable_value(&mut v.gizmo_local, true, "Local").on_hover_text("Gizmo axes along the entity's own");
    ui.separator();
    let snap_before = (v.snapping, v.snap_distance, v.snap_angle_deg);
    ui.checkbox(&mut v.snapping, "Snap").on_hover_text("Snap moves to the grid and rotations to steps (or hold Ctrl)");
    ui.add(egui::DragValue::new(&mut v.snap_distance).range(0.001..=1000.0).speed(0.01).suffix(" u").max_decimals(3))
        .on_hover_text("Grid step for moves, in world units: positions snap to multiples of it");
    ui.add(egui::DragValue::new(&mut v.snap_angle_deg).range(0.1..=180.0).speed(0.5).suffix("°").max_decimals(2))
        .on_hover_text("Rotation step, in degrees");
    let snap = (v.snapping, v.snap_distance, v.snap_angle_deg);
    if snap != snap_before {
        // Remembered for the next start, as the keymap and the layout are.
        state.session.settings.snap = Some(snap);
        state.save_settings();
    }
    ui.separator();
    ui.toggle_value(&mut state.viewport.probe_tool, "Probe")
        .on_hover_text("Click a pixel to see why it has its colour: each light's terms (or Alt+click, or hold I)");
    ui.separator();
    let label = if state.camera.orthographic { "Orthographic" } else { "Perspective" };
    let key = UiCommand::ToggleOrthographic.shortcut_text(ui.ctx(), state.viewport.keymap).unwrap_or_default();
    if ui.button(label).on_hover_text(format!("{} ({key})", UiCommand::ToggleOrthographic.tooltip())).clicked() {
        let ctx = ui.ctx().clone();
        state.run_command(&ctx, UiCommand::ToggleOrthographic);
    }
}
