//! The viewport's transform gizmo: move, rotate and scale handles on the selection, snapped,
//! each drag one live edit of the document.

use super::document::{Edit, Property};
use super::placement::snap_to;
use super::state::EditorState;
use super::viewport_state::{GizmoKind, keep_unchanged};
use crate::scene::components::Transform;
use bevy_ecs::prelude::ChildOf;
use egui::{PointerButton, Pos2, Rect};
use glam::{DAffine3, DQuat, DVec3};
use transform_gizmo_egui::math::Transform as GizmoTransform;
use transform_gizmo_egui::{GizmoConfig, GizmoInteraction, GizmoMode, GizmoOrientation};

/// Runs the gizmo on the selection; returns whether it has the pointer (so a click is not a pick).
pub(super) fn gizmo(ui: &egui::Ui, state: &mut EditorState, rect: Rect, aspect: f64) -> bool {
    let ids = state.doc.selection().to_vec();
    let mut targets = Vec::new();
    for &id in &ids {
        if let Some(world) = state.doc.world_from_local(id) {
            let (scale, rotation, translation) = world.to_scale_rotation_translation();
            targets.push((id, GizmoTransform::from_scale_rotation_translation(scale, rotation, translation)));
        }
    }
    // The gizmo adds each frame's pointer motion to the transforms it is given. During a drag it
    // is given the unsnapped ones it made last frame, so a snapped move follows the pointer: the
    // scene gets the grid point nearest the unsnapped position, all along the drag.
    if state.viewport.gizmo_active
        && let Some(unsnapped) = &state.viewport.gizmo_unsnapped
        && unsnapped.iter().map(|(id, _)| *id).eq(targets.iter().map(|(id, _)| *id))
    {
        targets.clone_from(unsnapped);
    }
    if targets.is_empty() || state.viewport.flying {
        state.viewport.gizmo_active = false;
        return false;
    }
    let (view_from_world, projection) = state.camera.gizmo_matrices(aspect);
    let modes = match state.viewport.gizmo_kind {
        GizmoKind::Translate => GizmoMode::all_translate(),
        GizmoKind::Rotate => GizmoMode::all_rotate(),
        GizmoKind::Scale => GizmoMode::all_scale(),
    };
    let (modifiers, cursor, pressed, down) = ui.input(|i| {
        (i.modifiers, i.pointer.hover_pos(), i.pointer.button_pressed(PointerButton::Primary), i.pointer.primary_down())
    });
    let snapping = state.viewport.snapping || modifiers.command;
    let grid = (snapping && state.viewport.gizmo_kind == GizmoKind::Translate).then_some(state.viewport.snap_distance);
    let gizmo = &mut state.viewport.gizmo;
    gizmo.update_config(GizmoConfig {
        view_matrix: view_from_world.into(),
        projection_matrix: projection.into(),
        viewport: rect,
        modes,
        orientation: if state.viewport.gizmo_local { GizmoOrientation::Local } else { GizmoOrientation::Global },
        // Moves snap to the grid below (absolute); rotations and scales by the gizmo's steps.
        snapping: snapping && state.viewport.gizmo_kind != GizmoKind::Translate,
        snap_angle: state.viewport.snap_angle_deg.to_radians() as f32,
        snap_distance: state.viewport.snap_distance as f32,
        snap_scale: state.viewport.snap_scale as f32,
        pixels_per_point: ui.ctx().pixels_per_point(),
        ..GizmoConfig::default()
    });
    let cursor = cursor.unwrap_or_default();
    let hovered = rect.contains(cursor) && !modifiers.alt;
    let gizmo_targets: Vec<GizmoTransform> = targets.iter().map(|(_, t)| *t).collect();
    let result = gizmo.update(
        GizmoInteraction {
            cursor_pos: (cursor.x, cursor.y),
            hovered,
            drag_started: pressed && hovered,
            dragging: down,
        },
        &gizmo_targets,
    );
    let focused = gizmo.is_focused();
    // Clipped to the whole panel, the toolbar's strip included: a gizmo near the picture's top
    // edge is drawn whole (over the toolbar) rather than cut.
    draw_gizmo(ui, state.viewport.panel_rect.union(rect), gizmo.draw());

    if let Some((_, new)) = result {
        if !state.viewport.gizmo_active {
            state.viewport.gizmo_drag_start = targets.iter().map(|(id, t)| (*id, DVec3::from(t.translation))).collect();
        }
        let new_targets = new.clone();
        let sets = gizmo_sets(state, &targets, new, grid);
        if let Err(e) = state.doc.apply_live(Edit::SetMany(sets)) {
            state.error(e.to_string());
        }
        state.viewport.gizmo_unsnapped = Some(targets.iter().map(|(id, _)| *id).zip(new_targets).collect());
        state.viewport.gizmo_active = true;
    } else if !down {
        state.viewport.gizmo_active = false;
        state.viewport.gizmo_unsnapped = None;
    }
    focused || state.viewport.gizmo_active
}

/// The local transforms the gizmo's `new` world transforms of `targets` give, moves snapped to
/// the `grid` step: each coordinate the drag moved from where it began lands on a multiple of
/// the step, exactly; the others keep their values bit for bit.
pub(super) fn gizmo_sets(
    state: &EditorState,
    targets: &[(u64, GizmoTransform)],
    new: Vec<GizmoTransform>,
    grid: Option<f64>,
) -> Vec<(u64, Property)> {
    let mut sets = Vec::with_capacity(targets.len());
    for ((id, before), new) in targets.iter().zip(new) {
        let mut translation = DVec3::from(new.translation);
        if let Some(step) = grid {
            let start = state
                .viewport
                .gizmo_drag_start
                .iter()
                .find(|(i, _)| i == id)
                .map_or(DVec3::from(before.translation), |(_, t)| *t);
            for axis in 0..3 {
                if (translation[axis] - start[axis]).abs() > 1e-9 * start[axis].abs().max(1.0) {
                    translation[axis] = snap_to(translation[axis], step);
                }
            }
        }
        let world_from_local = DAffine3::from_scale_rotation_translation(
            DVec3::from(new.scale),
            DQuat::from(new.rotation).normalize(),
            translation,
        );
        let Some(entity) = state.doc.entity(*id) else { continue };
        let world = state.doc.world();
        let old = world.get::<Transform>(entity).copied().unwrap_or_default();
        let parent = world.get::<ChildOf>(entity).map(ChildOf::parent);
        let world_from_parent = parent.map_or(DAffine3::IDENTITY, |p| super::edit_ops::world_from_local(world, p));
        let (scale, rotation, translation) =
            (world_from_parent.inverse() * world_from_local).to_scale_rotation_translation();
        let new = Transform { translation, rotation: rotation.normalize(), scale };
        sets.push((*id, Property::Transform(keep_unchanged(old, new))));
    }
    sets
}

/// The gizmo's triangles, painted over the viewport.
pub(super) fn draw_gizmo(ui: &egui::Ui, rect: Rect, draw: transform_gizmo_egui::GizmoDrawData) {
    let mesh = egui::Mesh {
        indices: draw.indices,
        vertices: draw
            .vertices
            .into_iter()
            .zip(draw.colors)
            .map(|(pos, [r, g, b, a])| egui::epaint::Vertex {
                pos: pos.into(),
                uv: Pos2::ZERO,
                color: egui::Rgba::from_rgba_premultiplied(r, g, b, a).into(),
            })
            .collect(),
        ..Default::default()
    };
    ui.painter_at(rect).add(mesh);
}
