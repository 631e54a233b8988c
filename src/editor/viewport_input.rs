//! The viewport's pointer and keys: camera control (orbit, pan, zoom, fly), held keys, box
//! selection and the right-click menu.

use super::state::EditorState;
use crate::scene::pick::pick;
use crate::scene::render_sync::DrawSlots;
use egui::{Color32, PointerButton, Pos2, Rect};
use glam::{DVec2, DVec3};

/// Keys over the viewport that act where the pointer is: T aims the selected lights at the
/// surface under it; holding I probes the pixel under it.
pub(super) fn held_keys(ui: &egui::Ui, state: &mut EditorState, response: &egui::Response, rect: Rect, aspect: f64) {
    let to_ndc = |p: Pos2| {
        DVec2::new(
            f64::from((p.x - rect.left()) / rect.width()) * 2.0 - 1.0,
            1.0 - f64::from((p.y - rect.top()) / rect.height()) * 2.0,
        )
    };
    // T over the viewport: the selected lights and cameras look at the point under the pointer.
    if !ui.ctx().egui_wants_keyboard_input()
        && response.hovered()
        && ui.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::T))
        && let Some(at) = response.hover_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let slots = state.doc.world().resource::<DrawSlots>();
        match crate::scene::pick::pick_where(slots, ray, |item| !item.mesh.is_light_mesh()) {
            Some(hit) => state.aim_selection_at(hit.point, None),
            None => state.info("nothing under the pointer to aim at"),
        }
    }
    // A hold begins with a press of I alone; Ctrl+I (import) is a chord, never the hold, even
    // when Ctrl is let go before the I.
    let (pressed_alone, chord, down) = ui.input(|i| {
        let mut alone = false;
        let mut chord = false;
        for event in &i.events {
            if let egui::Event::Key { key: egui::Key::I, pressed: true, repeat: false, modifiers, .. } = event {
                if modifiers.is_none() {
                    alone = true;
                } else {
                    chord = true;
                }
            }
        }
        (alone, chord, i.key_down(egui::Key::I))
    });
    if chord || !down {
        state.viewport.holding_i = false;
    } else if pressed_alone {
        state.viewport.holding_i = true;
    }
    let holding_i = state.viewport.holding_i && !ui.ctx().egui_wants_keyboard_input();
    if holding_i && let Some(at) = response.hover_pos() {
        let scale = ui.ctx().pixels_per_point();
        let pixel = ((at - rect.min) * scale).max(egui::Vec2::ZERO);
        let pixel = (pixel.x as u32, pixel.y as u32);
        if state.viewport.probe.as_ref().is_none_or(|p| p.pixel != pixel) {
            super::probe_panel::start(state, pixel);
        }
    }
}

/// The toolbar strip's height in points.
pub(super) const TOOLBAR_HEIGHT: f32 = 30.0;

/// A drag on empty space draws a box; on release everything drawn wholly inside it is selected
/// (Shift adds, Ctrl removes).
pub(super) fn box_select(
    ui: &egui::Ui,
    state: &mut EditorState,
    response: &egui::Response,
    rect: Rect,
    aspect: f64,
    gizmo: bool,
) {
    let modifiers = ui.input(|i| i.modifiers);
    if response.drag_started_by(PointerButton::Primary) && !gizmo && !modifiers.alt {
        // Where the button went down: a drag is noticed only once the pointer has moved a few
        // pixels, and the box must not lose them.
        state.viewport.box_start = ui.input(|i| i.pointer.press_origin()).or_else(|| response.interact_pointer_pos());
    }
    let Some(start) = state.viewport.box_start else { return };
    if gizmo || state.viewport.gizmo_active {
        state.viewport.box_start = None;
        return;
    }
    let now = ui.input(|i| i.pointer.hover_pos()).unwrap_or(start);
    let area = Rect::from_two_pos(start, now);
    let stroke = egui::Stroke::new(1.0, Color32::from_rgb(255, 160, 0));
    ui.painter_at(rect).rect_stroke(area, 0.0, stroke, egui::StrokeKind::Inside);
    ui.painter_at(rect).rect_filled(area, 0.0, Color32::from_rgba_unmultiplied(255, 160, 0, 24));
    if !response.drag_stopped() {
        return;
    }
    state.viewport.box_start = None;
    let inside = in_box(state, rect, area, aspect);
    let mut selection = if modifiers.shift || modifiers.command { state.doc.selection().to_vec() } else { Vec::new() };
    for id in inside {
        if modifiers.command {
            selection.retain(|s| *s != id);
        } else if !selection.contains(&id) {
            selection.push(id);
        }
    }
    state.doc.select(selection);
}

/// Entities whose drawing lies wholly inside `area` of the viewport `rect` on screen (each
/// corner of its box projected inside), by id: as in Godot, a box drawn around two objects on
/// the ground takes the objects and not the ground it merely overlaps.
pub fn in_box(state: &EditorState, rect: Rect, area: Rect, aspect: f64) -> Vec<u64> {
    let slots = state.doc.world().resource::<DrawSlots>();
    let mut ids = Vec::new();
    for item in slots.items.iter().flatten() {
        let (lo, hi) = slots.local_bounds(&item.mesh).unwrap_or((DVec3::ZERO, DVec3::ZERO));
        let inside = (0..8).all(|i| {
            let corner = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            // A corner behind the eye is off the screen: not inside.
            state.camera.project(item.world_from_local.transform_point3(corner), aspect).is_some_and(|at| {
                area.contains(egui::pos2(
                    rect.left() + at.x as f32 * rect.width(),
                    rect.top() + at.y as f32 * rect.height(),
                ))
            })
        });
        if inside && !ids.contains(&item.entity_id) {
            ids.push(item.entity_id);
        }
    }
    ids.sort_unstable();
    ids
}

/// The viewport's right-click menu: on what is under the cursor (selecting it first) or the
/// selection.
pub(super) fn context_menu(
    state: &mut EditorState,
    response: &egui::Response,
    aspect: f64,
    to_ndc: impl Fn(Pos2) -> DVec2,
) {
    if response.secondary_clicked()
        && let Some(at) = response.interact_pointer_pos()
    {
        let ray = state.camera.ray(to_ndc(at), aspect);
        let hit = pick(state.doc.world().resource::<DrawSlots>(), ray).map(|h| h.entity_id);
        if let Some(id) = hit
            && !state.doc.selection().contains(&id)
        {
            state.doc.select(vec![id]);
        }
    }
    response.context_menu(|ui| super::menus::entity_menu(ui, state));
}

pub(super) fn camera_input(
    ui: &egui::Ui,
    state: &mut EditorState,
    response: &egui::Response,
    aspect: f64,
    to_ndc: impl Fn(Pos2) -> DVec2,
) {
    let (modifiers, delta, scroll, hover) =
        ui.input(|i| (i.modifiers, i.pointer.delta(), i.smooth_scroll_delta.y, i.pointer.hover_pos()));
    let camera = &mut state.camera;
    if response.hovered()
        && scroll != 0.0
        && let Some(at) = hover
    {
        camera.zoom_at(to_ndc(at), (-f64::from(scroll) * 0.0025).exp(), aspect);
    }
    let middle = response.dragged_by(PointerButton::Middle);
    let alt_primary = response.dragged_by(PointerButton::Primary) && modifiers.alt;
    if (middle || alt_primary)
        && let Some(now) = hover
    {
        let before = now - delta;
        if modifiers.shift {
            camera.pan(to_ndc(before), to_ndc(now), aspect);
        } else if modifiers.command {
            camera.zoom_at(DVec2::ZERO, (f64::from(delta.y) * 0.01).exp(), aspect);
        } else {
            camera.rotate(to_ndc(before), to_ndc(now), aspect);
        }
    }
    state.viewport.flying = response.dragged_by(PointerButton::Secondary);
    if state.viewport.flying {
        camera.look(-f64::from(delta.x) * 0.004, -f64::from(delta.y) * 0.004);
        let step = camera.trackball.distance * 0.02 * if modifiers.shift { 4.0 } else { 1.0 };
        let mut local = DVec3::ZERO;
        ui.input(|i| {
            for (key, dir) in [
                (egui::Key::W, DVec3::NEG_Z),
                (egui::Key::S, DVec3::Z),
                (egui::Key::A, DVec3::NEG_X),
                (egui::Key::D, DVec3::X),
                (egui::Key::E, DVec3::Y),
                (egui::Key::Q, DVec3::NEG_Y),
            ] {
                if i.key_down(key) {
                    local += dir;
                }
            }
        });
        if local != DVec3::ZERO {
            camera.fly(local * step);
        }
        ui.ctx().request_repaint();
    }
}
