//! The Inspector panel: the active entity's name and transform, then its material, light or
//! camera section (`inspector_sections`).

use super::document::Property;
use super::inspector_fields::{euler_near, live, vec3_row};
use super::inspector_sections::{camera_section, describe_mesh, light_section, material_section};
use super::state::EditorState;
use crate::scene::components::{Camera, Light, MeshComponent, Name, PhongMaterial, Transform};
use crate::scene::model::{ModelNodeOf, ModelRoot};
use bevy_ecs::prelude::Entity;
use glam::{DQuat, EulerRot};

/// Every field of every component of the active entity.
pub fn inspector(ui: &mut egui::Ui, state: &mut EditorState) {
    let Some(&id) = state.doc.selection().last() else {
        ui.label("Nothing selected. Click an object or light in the viewport or the outliner.");
        return;
    };
    let Some(entity) = state.doc.entity(id) else { return };
    // A refused value's message goes when the selection changes.
    if state.panels.inspected != Some(id) {
        state.panels.inspector_error = None;
        state.panels.inspected = Some(id);
    }
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        if state.doc.selection().len() > 1 {
            ui.label(format!("{} selected; showing the active one", state.doc.selection().len()));
        }
        name_field(ui, state, entity, id);
        transform_section(ui, state, entity, id);
        if state.doc.world().get::<PhongMaterial>(entity).is_some() {
            material_section(ui, state, entity, id);
        }
        if state.doc.world().get::<Light>(entity).is_some() {
            light_section(ui, state, entity, id);
        }
        if state.doc.world().get::<Camera>(entity).is_some() {
            camera_section(ui, state, entity, id);
        }
        if let Some(mesh) = state.doc.world().get::<MeshComponent>(entity) {
            ui.separator();
            ui.label(format!("Mesh: {}", describe_mesh(&mesh.0)));
        }
        if let Some(root) = state.doc.world().get::<ModelRoot>(entity) {
            ui.label(format!("Model: {}", root.path));
        }
        if let Some(node) = state.doc.world().get::<ModelNodeOf>(entity) {
            ui.label(format!("Model node: {}", node.key));
        }
    });
}

pub(super) fn name_field(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let mut name = state.doc.world().get::<Name>(entity).map(|n| n.0.clone()).unwrap_or_default();
    ui.horizontal(|ui| {
        ui.label(format!("Id {id}"));
        ui.label("Name");
        // Each keystroke renames live; the whole typing is one step when the field loses focus.
        if ui.text_edit_singleline(&mut name).changed() {
            live(state, id, "Name", Property::Name(name.clone()));
        }
    });
}

pub(super) fn transform_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let Some(t) = state.doc.world().get::<Transform>(entity).copied() else { return };
    ui.separator();
    ui.strong("Transform");
    if let Some(v) = vec3_row(ui, state, id, "Position", t.translation, 0.01) {
        live(state, id, "Position", Property::Transform(Transform { translation: v, ..t }));
    }
    // Euler degrees shown (XYZ, as Blender), the quaternion stored. The angles the user typed
    // or dragged stay as they were while the rotation is theirs; after other turns (a gizmo,
    // undo), of the two Euler triples of the rotation the one nearest the angles shown before.
    let remembered = state.panels.euler_shown.filter(|(i, _, _)| *i == id);
    let euler = match remembered {
        Some((_, q, angles)) if q == t.rotation => angles,
        _ => euler_near(t.rotation, remembered.map(|(_, _, a)| a)),
    };
    state.panels.euler_shown = Some((id, t.rotation, euler));
    if let Some(v) = vec3_row(ui, state, id, "Rotation", euler, 0.5) {
        let r = v * (std::f64::consts::PI / 180.0);
        let rotation = DQuat::from_euler(EulerRot::XYZ, r.x, r.y, r.z).normalize();
        state.panels.euler_shown = Some((id, rotation, v));
        live(state, id, "Rotation", Property::Transform(Transform { rotation, ..t }));
    }
    if let Some(v) = vec3_row(ui, state, id, "Scale", t.scale, 0.01) {
        live(state, id, "Scale", Property::Transform(Transform { scale: v, ..t }));
    }
}
