//! The editor's side panels: Outliner, Inspector, Assets, Log, Stats and History.

use std::path::{Path, PathBuf};

use bevy_ecs::prelude::Entity;
use egui::{Color32, RichText};
use glam::{DQuat, DVec3, EulerRot};

use super::document::{Edit, Property};
use super::state::{EditorState, Level, Pending};
use super::viewport_panel::ViewportGpu;
use super::viewport_state::select;
use crate::import::is_model_path;
use crate::scene::components::{
    Camera, CastsNoShadows, Hidden, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection, Transform,
};
use crate::scene::model::{ModelNodeOf, ModelRoot};

/// An icon per kind of entity.
fn icon(state: &EditorState, entity: Entity) -> &'static str {
    let world = state.doc.world();
    if let Some(light) = world.get::<Light>(entity) {
        return match light.kind {
            LightKind::Directional => "☀",
            LightKind::Point => "💡",
            LightKind::Spot { .. } => "🔦",
        };
    }
    if world.get::<Camera>(entity).is_some() {
        "📷"
    } else if world.get::<ModelRoot>(entity).is_some() {
        "📦"
    } else if world.get::<MeshComponent>(entity).is_some() {
        "◼"
    } else {
        "○"
    }
}

/// The hierarchy: click selects (Shift/Ctrl toggles), double-click renames, the eye hides, and
/// dragging a row onto another makes it a child (onto the empty space below: top level).
pub fn outliner(ui: &mut egui::Ui, state: &mut EditorState) {
    // The rows, made again only when the document changed (a step, an undo, another file):
    // not every frame, whatever the scene's size.
    // Search by name: matching rows with the rows above them, so the hierarchy still reads.
    ui.horizontal(|ui| {
        let label =
            ui.label("Search").on_hover_text("Show only the entities whose name contains this (and what holds them)");
        let field = egui::TextEdit::singleline(&mut state.panels.outliner_filter)
            .hint_text("name, any case")
            .desired_width(f32::INFINITY);
        // Escape in the field clears it (the field takes the key and gives up the focus, so the
        // key is read before it).
        let escape = ui.input(|i| {
            i.raw.events.iter().any(|e| matches!(e, egui::Event::Key { key: egui::Key::Escape, pressed: true, .. }))
        });
        let response = ui.add(field).labelled_by(label.id);
        let focused_before = std::mem::replace(&mut state.panels.outliner_search_focused, response.has_focus());
        if escape && (focused_before || response.has_focus()) {
            state.panels.outliner_filter.clear();
        }
    });
    let key = (state.doc.instance(), state.doc.state_serial(), state.panels.outliner_filter.clone());
    if state.panels.outliner_rows.as_ref().is_none_or(|(k, _)| *k != key) {
        let (roots, children) = state.doc.hierarchy();
        let mut rows = Vec::new();
        let mut stack: Vec<(Entity, usize)> = roots.iter().rev().map(|e| (*e, 0)).collect();
        while let Some((entity, depth)) = stack.pop() {
            if let Some(kids) = children.get(&entity) {
                stack.extend(kids.iter().rev().map(|k| (*k, depth + 1)));
            }
            rows.push((entity, depth));
        }
        let rows = filtered_rows(state, rows, &key.2);
        state.panels.outliner_rows = Some((key, rows));
    }
    // Taken out for the frame and put back, not copied.
    let (key, rows) = state.panels.outliner_rows.take().unwrap_or_default();
    let mut dropped: Option<(u64, Option<u64>)> = None;
    let row_height = ui.spacing().interact_size.y.max(ui.text_style_height(&egui::TextStyle::Body)) + 2.0;
    // Only the rows in view are laid out.
    egui::ScrollArea::vertical().auto_shrink([false, false]).show_rows(ui, row_height, rows.len() + 1, |ui, range| {
        for i in range {
            if let Some(&(entity, depth)) = rows.get(i) {
                if let Some(drop) = outliner_row(ui, state, entity, depth) {
                    dropped = Some(drop);
                }
                continue;
            }
            // The last row: drop here to move to the top level; a click clears the selection.
            let rest = ui.allocate_response(egui::vec2(ui.available_width(), row_height), egui::Sense::click());
            ui.painter().text(
                rest.rect.left_center(),
                egui::Align2::LEFT_CENTER,
                "drop here: top level",
                egui::TextStyle::Small.resolve(ui.style()),
                ui.visuals().weak_text_color(),
            );
            if let Some(id) = rest.dnd_release_payload::<u64>() {
                dropped = Some((*id, None));
            }
            if rest.clicked() {
                state.doc.select(Vec::new());
            }
        }
    });
    if state.panels.outliner_rows.is_none() {
        state.panels.outliner_rows = Some((key, rows));
    }
    if let Some((id, parent)) = dropped
        && parent != Some(id)
    {
        state.apply(Edit::Reparent { ids: vec![id], parent });
    }
}

impl EditorState {
    /// The names of the outliner's rows as last laid out (for tests).
    pub fn outliner_rows_shown(&self) -> Vec<String> {
        let Some((_, rows)) = &self.panels.outliner_rows else { return Vec::new() };
        rows.iter()
            .map(|(entity, _)| self.doc.world().get::<Name>(*entity).map_or_else(String::new, |n| n.0.clone()))
            .collect()
    }
}

/// The outliner's rows (depth first) whose name contains `filter` (any case), with every row
/// above each of them; all rows when `filter` is empty.
fn filtered_rows(state: &EditorState, rows: Vec<(Entity, usize)>, filter: &str) -> Vec<(Entity, usize)> {
    let filter = filter.trim().to_lowercase();
    if filter.is_empty() {
        return rows;
    }
    let world = state.doc.world();
    let mut keep = vec![false; rows.len()];
    // The rows above the current one, by depth.
    let mut path: Vec<usize> = Vec::new();
    for (i, &(entity, depth)) in rows.iter().enumerate() {
        path.truncate(depth);
        let name = world.get::<Name>(entity).map(|n| n.0.to_lowercase()).unwrap_or_default();
        if name.contains(&filter) {
            keep[i] = true;
            for &above in &path {
                keep[above] = true;
            }
        }
        path.push(i);
    }
    rows.into_iter().zip(keep).filter_map(|(row, keep)| keep.then_some(row)).collect()
}

/// A light row's mute (saved, one undo step) and solo (view state only) toggles.
fn light_toggles(ui: &mut egui::Ui, state: &mut EditorState, id: u64, light: Light) {
    let mute = egui::Button::new(RichText::new("M").small()).selected(light.muted);
    let hint = if light.muted { "Unmute: give light again" } else { "Mute: give no light (saved; Ctrl+Z undoes)" };
    if ui.add(mute).on_hover_text(hint).clicked() {
        state.apply(Edit::Set { id, value: Property::Light(Light { muted: !light.muted, ..light }) });
    }
    let solo = state.doc.world().resource::<crate::scene::components::SoloLight>().0;
    let soloed = solo == Some(id);
    let hint = if soloed {
        "End solo: every light lights the view"
    } else {
        "Solo: only this light lights the view (not saved)"
    };
    if ui.add(egui::Button::new(RichText::new("S").small()).selected(soloed)).on_hover_text(hint).clicked() {
        state.doc.set_solo(if soloed { None } else { Some(id) });
    }
}

fn outliner_row(
    ui: &mut egui::Ui,
    state: &mut EditorState,
    entity: Entity,
    depth: usize,
) -> Option<(u64, Option<u64>)> {
    let id = state.doc.id_of(entity)?;
    let name = state.doc.world().get::<Name>(entity).map_or_else(|| format!("Entity {id}"), |n| n.0.clone());
    let hidden = state.doc.world().get::<Hidden>(entity).is_some();
    let selected = state.doc.selection().contains(&id);
    let icon = icon(state, entity);
    let mut dropped = None;
    ui.horizontal(|ui| {
        ui.add_space(depth as f32 * 14.0);
        let eye = if hidden { "◌" } else { "👁" };
        if ui.small_button(eye).on_hover_text(if hidden { "Show" } else { "Hide" }).clicked() {
            state.apply(Edit::Set { id, value: Property::Hidden(!hidden) });
        }
        if let Some(&light) = state.doc.world().get::<Light>(entity) {
            light_toggles(ui, state, id, light);
        }
        ui.label(icon);
        if let Some((rename_id, text)) = &mut state.panels.renaming
            && *rename_id == id
        {
            let edit = ui.text_edit_singleline(text);
            edit.request_focus();
            if edit.lost_focus() {
                let text = text.trim().to_owned();
                state.panels.renaming = None;
                if ui.input(|i| !i.key_pressed(egui::Key::Escape)) && !text.is_empty() && text != name {
                    state.apply(Edit::Set { id, value: Property::Name(text) });
                }
            }
            return;
        }
        let label = if hidden { RichText::new(&name).weak() } else { RichText::new(&name) };
        let response = ui.selectable_label(selected, label).interact(egui::Sense::click_and_drag());
        if response.drag_started() {
            response.dnd_set_drag_payload(id);
        }
        if response.secondary_clicked() && !state.doc.selection().contains(&id) {
            state.doc.select(vec![id]);
        }
        response.context_menu(|ui| super::menus::entity_menu(ui, state));
        if response.double_clicked() {
            state.panels.renaming = Some((id, name.clone()));
        } else if response.clicked() {
            let modifiers = ui.input(|i| i.modifiers);
            let selection = select(state.doc.selection(), Some(id), modifiers.shift || modifiers.command);
            state.doc.select(selection);
        }
        if let Some(child) = response.dnd_release_payload::<u64>()
            && *child != id
        {
            dropped = Some((*child, Some(id)));
        }
    });
    dropped
}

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

fn name_field(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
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

/// Where a refused value's message is kept: the entity and the field's label.
fn field_key(id: u64, label: &str) -> String {
    format!("{id}/{label}")
}

/// Applies a value from a field as part of a live edit (a drag, or a typed value on Enter);
/// a refused value changes nothing and its message goes next to the field.
fn live(state: &mut EditorState, id: u64, label: &str, value: Property) {
    match state.doc.apply_live(Edit::Set { id, value }) {
        Ok(()) => state.panels.inspector_error = None,
        Err(e) => {
            state.panels.inspector_error =
                Some((field_key(id, label), format!("{label}: {e}; the value was not changed")));
        }
    }
}

/// Shows the message for a refused value beside the field's row, floating, so no field moves.
/// How long a refused value's message floats below its field before it waits for the pointer.
const MESSAGE_SECONDS: f64 = 4.0;

fn field_message(ui: &egui::Ui, state: &EditorState, id: u64, label: &str, row: egui::Rect) {
    let Some((field, message)) = &state.panels.inspector_error else { return };
    if *field != field_key(id, label) {
        return;
    }
    // Shown for a few seconds, then only while the pointer is on the row (its label stays red):
    // it floats over the field below, which the user may want to use next.
    let now = ui.input(|i| i.time);
    let since_id = egui::Id::new(("lantern_field_message_since", field, message));
    let since = ui.ctx().data_mut(|d| *d.get_temp_mut_or_insert_with(since_id, || now));
    let left = MESSAGE_SECONDS - (now - since);
    if left <= 0.0 && !ui.rect_contains_pointer(row) {
        return;
    }
    if left > 0.0 {
        ui.ctx().request_repaint_after(std::time::Duration::from_secs_f64(left));
    }
    egui::Area::new(egui::Id::new(("lantern_field_message", field)))
        .order(egui::Order::Tooltip)
        .fixed_pos(row.left_bottom() + egui::vec2(0.0, 2.0))
        .interactable(false)
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_max_width(row.width().max(200.0));
                ui.colored_label(Color32::from_rgb(255, 110, 90), message);
            });
        });
}

/// What a field means and its unit, shown when the pointer rests on it.
fn hint(label: &str) -> &'static str {
    match label {
        "Position" => "Position relative to the parent, in world units",
        "Rotation" => "Rotation as Euler angles X, Y, Z in degrees (stored as a quaternion)",
        "Scale" => "Scale factors along the entity's own axes",
        "Ambient k_a" => "Ambient reflectance k_a, linear RGB, each >= 0",
        "Diffuse k_d" => "Diffuse reflectance k_d, linear RGB, each >= 0",
        "Specular k_s" => "Specular reflectance k_s, linear RGB, each >= 0",
        "Emissive" => "Emitted colour, linear RGB, added whatever the lights",
        "Shininess" => "Phong exponent p in max(R.e, 0)^p, >= 0",
        "Colour" => "The light's colour, linear RGB, each >= 0; c_l = colour x intensity",
        "Intensity" => {
            "A factor on the colour, >= 0: the light model's c_l is colour x intensity (power apart from hue)"
        }
        "Constant k_c" => "Attenuation 1 / (k_c + k_l d + k_q d^2): constant term, >= 0",
        "Linear k_l" => "Attenuation 1 / (k_c + k_l d + k_q d^2): linear term per world unit, >= 0",
        "Quadratic k_q" => "Attenuation 1 / (k_c + k_l d + k_q d^2): quadratic term per square world unit, >= 0",
        "Cutoff" => "Half-angle of the spot's cone, in degrees, in (0, 180]",
        "Exponent" => "Spot falloff exponent f in (-L.d)^f, >= 0 (0: a hard edge)",
        "Field of view" => "Vertical field of view, in degrees, in (0, 180)",
        "Near" => "Near clipping distance, in world units, > 0",
        "Far" => "Far clipping distance, in world units, beyond Near",
        "Height" => "World units that fit the image vertically, > 0",
        _ => "",
    }
}

/// A labelled number field; returns the new value when the user changed it: while dragging,
/// or once when a typed value is confirmed (Enter or leaving the field), never per keystroke.
/// The label is the field's accessible name, so UI tests find it by label.
fn number(ui: &mut egui::Ui, state: &EditorState, id: u64, label: &str, value: f64, speed: f64) -> Option<f64> {
    let mut v = value;
    let response = ui.horizontal(|ui| {
        let refused = state.panels.inspector_error.as_ref().is_some_and(|(f, _)| *f == field_key(id, label));
        let text =
            if refused { RichText::new(label).color(Color32::from_rgb(255, 110, 90)) } else { RichText::new(label) };
        let l = ui.label(text).on_hover_text(hint(label));
        ui.add(egui::DragValue::new(&mut v).speed(speed).max_decimals(6).update_while_editing(false))
            .labelled_by(l.id)
            .on_hover_text(hint(label))
    });
    field_message(ui, state, id, label, response.response.rect);
    // The scene's rule for small numbers: below 1e-15 is 0 (`elements::MIN_MAGNITUDE`).
    let v = crate::elements::flush_tiny(v);
    (response.inner.changed() && v != value).then_some(v)
}

fn vec3_row(ui: &mut egui::Ui, state: &EditorState, id: u64, label: &str, value: DVec3, speed: f64) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    let row = ui.horizontal(|ui| {
        ui.label(label).on_hover_text(hint(label));
        for (axis, c) in ["X", "Y", "Z"].iter().zip([&mut v.x, &mut v.y, &mut v.z]) {
            let l = ui.label(*axis);
            let unit = match label {
                "Position" => "in world units, relative to the parent",
                "Rotation" => "in degrees (Euler XYZ)",
                _ => "a factor along the entity's own axis",
            };
            changed |= ui
                .add(egui::DragValue::new(c).speed(speed).max_decimals(5).update_while_editing(false))
                .labelled_by(l.id)
                .on_hover_text(format!("{label} {axis}: {unit}; drag, or type and press Enter"))
                .changed();
        }
    });
    field_message(ui, state, id, label, row.response.rect);
    let v = crate::elements::flush_tiny_vec(v);
    (changed && v != value).then_some(v)
}

/// Euler XYZ degrees of `q`: of the two triples that give it, (x, y, z) and (x + 180, 180 - y,
/// z + 180), the one nearest `previous` (each angle within 180 of it), else the one with Y in
/// [-90, 90]; rounding noise (-0.0, 1e-14) shown as 0.
pub fn euler_near(q: DQuat, previous: Option<DVec3>) -> DVec3 {
    let (x, y, z) = q.to_euler(EulerRot::XYZ);
    let a = DVec3::new(x, y, z) * (180.0 / std::f64::consts::PI);
    let b = DVec3::new(a.x + 180.0, 180.0 - a.y, a.z + 180.0);
    let wrap = |v: f64, near: f64| v - ((v - near) / 360.0).round() * 360.0;
    let clean = |v: DVec3| {
        v.to_array()
            .map(|c| {
                let r = (c * 1e9).round() / 1e9;
                if r == 0.0 { 0.0 } else { r }
            })
            .into()
    };
    let Some(p) = previous else {
        return clean(DVec3::new(wrap(a.x, 0.0), a.y, wrap(a.z, 0.0)));
    };
    let near = |v: DVec3| DVec3::new(wrap(v.x, p.x), wrap(v.y, p.y), wrap(v.z, p.z));
    let (a, b) = (near(a), near(b));
    let best = if (b - p).length_squared() < (a - p).length_squared() - 1e-9 { b } else { a };
    clean(best)
}

fn transform_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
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

/// A colour with a picker and three number fields. Only channels the user changed take a new
/// value: the picker works in f32, and a channel it merely round-tripped keeps its f64 value.
fn color_row(ui: &mut egui::Ui, state: &EditorState, id: u64, label: &str, value: DVec3) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    let row = ui.horizontal(|ui| {
        let l = ui.label(label).on_hover_text(hint(label));
        if v.max_element() <= 1.0 {
            let shown = v.as_vec3().to_array();
            let mut rgb = shown;
            let picker = ui.color_edit_button_rgb(&mut rgb).labelled_by(l.id).on_hover_text(
                "Pick a colour: the picker shows it as display sRGB (0-255, hex); the R G B fields beside it are the \
                 linear values the light model uses (0.5 linear is 188 in sRGB)",
            );
            if picker.changed() {
                v = picked_colour(v, shown, rgb);
                changed = v != value;
            }
        }
        // Narrow enough that B fits beside the picker in the inspector's default width.
        let width = ((ui.available_width() - 3.0 * 14.0) / 3.0).clamp(36.0, 60.0);
        for (c, name) in [&mut v.x, &mut v.y, &mut v.z].into_iter().zip(["R", "G", "B"]) {
            ui.label(name).on_hover_text("Linear, as the light model uses it");
            let field = egui::DragValue::new(c).speed(0.005).max_decimals(4).update_while_editing(false);
            changed |= ui
                .add_sized([width, ui.spacing().interact_size.y], field)
                .on_hover_text(format!("{label} {name}, linear (the picker shows display sRGB)"))
                .changed();
        }
    });
    field_message(ui, state, id, label, row.response.rect);
    let v = crate::elements::flush_tiny_vec(v);
    (changed && v != value).then_some(v)
}

/// The colour after the picker reported `picked` for a colour it was shown as `shown` (the
/// f32 form of `value`): channels the picker left alone keep their f64 value exactly.
pub fn picked_colour(value: DVec3, shown: [f32; 3], picked: [f32; 3]) -> DVec3 {
    let mut v = value;
    for (channel, (new, old)) in picked.iter().zip(shown).enumerate() {
        if *new != old {
            // The shortest decimal of the picker's f32 (0.21404114, not 0.21404114365577698):
            // what was picked, not its binary noise.
            v[channel] = new.to_string().parse::<f64>().unwrap_or(f64::from(*new));
        }
    }
    v
}

fn material_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let Some(m) = state.doc.world().get::<PhongMaterial>(entity).cloned() else { return };
    ui.separator();
    if state.doc.world().get::<MeshComponent>(entity).is_some() {
        let mut casts = state.doc.world().get::<CastsNoShadows>(entity).is_none();
        let toggle = ui.checkbox(&mut casts, "Casts shadows").on_hover_text(
            "The mesh blocks the light of lights with Shadows on; untick for glass, helpers or a ground that \
             should not darken what is below it",
        );
        if toggle.changed() {
            state.apply(Edit::Set { id, value: Property::CastsShadows(casts) });
        }
    }
    ui.strong("Phong material");
    for (label, value) in
        [("Ambient k_a", m.ambient), ("Diffuse k_d", m.diffuse), ("Specular k_s", m.specular), ("Emissive", m.emissive)]
    {
        if let Some(v) = color_row(ui, state, id, label, value) {
            let mut new = m.clone();
            match label {
                "Ambient k_a" => new.ambient = v,
                "Diffuse k_d" => new.diffuse = v,
                "Specular k_s" => new.specular = v,
                _ => new.emissive = v,
            }
            live(state, id, label, Property::Material(Box::new(new)));
        }
    }
    if let Some(v) = number(ui, state, id, "Shininess", m.shininess, 0.5) {
        live(state, id, "Shininess", Property::Material(Box::new(PhongMaterial { shininess: v, ..m.clone() })));
    }
    if let Some(t) = &m.diffuse_texture {
        ui.label(format!("Texture: {}", t.path.as_deref().unwrap_or(&t.texture.label)));
    }
}

fn light_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let Some(light) = state.doc.world().get::<Light>(entity).copied() else { return };
    ui.separator();
    ui.strong("Light");
    let mut kind = light.kind;
    ui.horizontal(|ui| {
        ui.label("Type");
        let spot = match light.kind {
            LightKind::Spot { .. } => light.kind,
            _ => LightKind::Spot { cutoff_deg: 30.0, exponent: 2.0 },
        };
        ui.selectable_value(&mut kind, LightKind::Directional, "Directional");
        ui.selectable_value(&mut kind, LightKind::Point, "Point");
        ui.selectable_value(&mut kind, spot, "Spot");
    });
    if kind != light.kind {
        state.apply(Edit::Set { id, value: Property::Light(Light { kind, ..light }) });
        return;
    }
    if let Some(v) = color_row(ui, state, id, "Colour", light.color) {
        live(state, id, "Colour", Property::Light(Light { color: v, ..light }));
    }
    ui.horizontal(|ui| {
        if let Some(v) = number(ui, state, id, "Intensity", light.intensity, 0.01) {
            live(state, id, "Intensity", Property::Light(Light { intensity: v, ..light }));
        }
        // A colour from a temperature, as lamps are sold: one step.
        ui.menu_button("K", |ui| {
            let key = egui::Id::new(("lantern_kelvin", id));
            let mut kelvin = ui.ctx().data_mut(|d| *d.get_temp_mut_or_insert_with(key, || 6500.0_f64));
            ui.label("Colour temperature");
            ui.add(egui::Slider::new(&mut kelvin, 1000.0..=20000.0).logarithmic(true).suffix(" K").max_decimals(0));
            ui.ctx().data_mut(|d| d.insert_temp(key, kelvin));
            let rgb = crate::shading::blackbody_linear_rgb(kelvin);
            let swatch = egui::Rgba::from_rgb(rgb.x as f32, rgb.y as f32, rgb.z as f32);
            let (rect, _) = ui.allocate_exact_size(egui::vec2(120.0, 16.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, swatch);
            if ui.button("Set the colour").on_hover_text("The colour of a black body at this temperature, brightest channel 1; the intensity stays").clicked() {
                state.apply(Edit::Set { id, value: Property::Light(Light { color: rgb, ..light }) });
                ui.close();
            }
        })
        .response
        .on_hover_text("Set the colour from a colour temperature in kelvin (candle 1900 K, tungsten 2700-3200 K, daylight 5500-6500 K)");
    });
    let mut shadows = light.shadows;
    let toggle = ui
        .checkbox(&mut shadows, "Shadows")
        .on_hover_text("Surfaces that cast shadows block this light's diffuse and specular light (its ambient stays)");
    if toggle.changed() {
        state.apply(Edit::Set { id, value: Property::Light(Light { shadows, ..light }) });
    }
    let mut muted = light.muted;
    let toggle = ui
        .checkbox(&mut muted, "Muted")
        .on_hover_text("A muted light gives no light; its mesh still shows. Saved in the scene, undone with Ctrl+Z");
    if toggle.changed() {
        state.apply(Edit::Set { id, value: Property::Light(Light { muted, ..light }) });
    }
    let solo = state.doc.world().resource::<crate::scene::components::SoloLight>().0;
    let mut soloed = solo == Some(id);
    let toggle = ui
        .checkbox(&mut soloed, "Solo")
        .on_hover_text("Only this light lights the view; not saved and no undo step (the outliner's S)");
    if toggle.changed() {
        state.doc.set_solo(soloed.then_some(id));
    }
    if light.kind != LightKind::Directional {
        let a = light.attenuation;
        let fields = [("Constant k_c", a.constant), ("Linear k_l", a.linear), ("Quadratic k_q", a.quadratic)];
        for (label, value) in fields {
            if let Some(v) = number(ui, state, id, label, value, 0.005) {
                let mut new = a;
                match label {
                    "Constant k_c" => new.constant = v,
                    "Linear k_l" => new.linear = v,
                    _ => new.quadratic = v,
                }
                live(state, id, label, Property::Light(Light { attenuation: new, ..light }));
            }
        }
    }
    if let LightKind::Spot { cutoff_deg, exponent } = light.kind {
        if let Some(v) = number(ui, state, id, "Cutoff", cutoff_deg, 0.2) {
            let kind = LightKind::Spot { cutoff_deg: v, exponent };
            live(state, id, "Cutoff", Property::Light(Light { kind, ..light }));
        }
        if let Some(v) = number(ui, state, id, "Exponent", exponent, 0.1) {
            let kind = LightKind::Spot { cutoff_deg, exponent: v };
            live(state, id, "Exponent", Property::Light(Light { kind, ..light }));
        }
    }
}

fn camera_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let Some(camera) = state.doc.world().get::<Camera>(entity).copied() else { return };
    ui.separator();
    ui.strong("Camera");
    let mut ortho = matches!(camera.projection, Projection::Orthographic { .. });
    if ui.checkbox(&mut ortho, "Orthographic").changed() {
        let projection = if ortho {
            Projection::Orthographic { height: 5.0, near: 0.1, far: 1000.0 }
        } else {
            Projection::Perspective { fov_y_deg: 45.0, near: 0.1 }
        };
        state.apply(Edit::Set { id, value: Property::Camera(Camera { projection }) });
        return;
    }
    let set = |state: &mut EditorState, label: &str, projection: Projection| {
        live(state, id, label, Property::Camera(Camera { projection }));
    };
    match camera.projection {
        Projection::Perspective { fov_y_deg, near } => {
            if let Some(v) = number(ui, state, id, "Field of view", fov_y_deg, 0.2) {
                set(state, "Field of view", Projection::Perspective { fov_y_deg: v, near });
            }
            if let Some(v) = number(ui, state, id, "Near", near, 0.001) {
                set(state, "Near", Projection::Perspective { fov_y_deg, near: v });
            }
        }
        Projection::Orthographic { height, near, far } => {
            if let Some(v) = number(ui, state, id, "Height", height, 0.01) {
                set(state, "Height", Projection::Orthographic { height: v, near, far });
            }
            if let Some(v) = number(ui, state, id, "Near", near, 0.01) {
                set(state, "Near", Projection::Orthographic { height, near: v, far });
            }
            if let Some(v) = number(ui, state, id, "Far", far, 0.01) {
                set(state, "Far", Projection::Orthographic { height, near, far: v });
            }
        }
    }
    let name = state.doc.world().get::<Name>(entity).map(|n| n.0.clone());
    ui.horizontal(|ui| {
        let active = state.doc.scene().settings().active_camera == name;
        if ui.add_enabled(!active && name.is_some(), egui::Button::new("Make active camera")).clicked() {
            state.apply(Edit::SetActiveCamera(name.clone()));
        }
        if ui.button("View through").clicked() {
            let world = state.doc.world();
            if let Some(g) = world.get::<crate::scene::components::GlobalTransform>(entity) {
                let (_, rotation, translation) = g.0.to_scale_rotation_translation();
                let view = crate::scene::view::CameraView {
                    world_from_view: glam::DAffine3::from_rotation_translation(rotation, translation),
                    projection: camera.projection,
                };
                state.camera = super::camera::ViewportCamera::from_view(&view, state.camera.trackball.distance);
            }
        }
    });
}

/// A mesh as the inspector names it.
fn describe_mesh(mesh: &crate::assets::library::MeshKey) -> String {
    use crate::assets::library::MeshKey;
    use crate::scene::mesh_ref::{MeshRef, Shading, Shape};
    match mesh {
        MeshKey::Ref(MeshRef::Primitive { shape, shading }) => {
            let shape = match shape {
                Shape::Plane => "plane".to_owned(),
                Shape::Cube => "cube".to_owned(),
                Shape::Sphere { segments } => format!("sphere, {segments} segments"),
                Shape::Cylinder { segments } => format!("cylinder, {segments} segments"),
                Shape::Cone { segments } => format!("cone, {segments} segments"),
                Shape::Arrow { segments } => format!("arrow, {segments} segments"),
            };
            let shading = if *shading == Shading::Flat { "flat" } else { "smooth" };
            format!("{shape} ({shading})")
        }
        MeshKey::Model { model, index } => {
            format!(
                "mesh {index} of {}",
                model.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
            )
        }
        MeshKey::Placeholder => "placeholder (the model could not be loaded)".to_owned(),
        MeshKey::LightPoint | MeshKey::LightSpot | MeshKey::LightDirectional => "light mesh".to_owned(),
    }
}

/// Model and scene files under the scene's folder and `assets/`.
pub fn assets(ui: &mut egui::Ui, state: &mut EditorState) {
    let base = state.doc.base_dir().to_path_buf();
    if state.panels.assets.as_ref().is_none_or(|(dir, _)| *dir != base) || ui.button("Refresh").clicked() {
        let mut files = Vec::new();
        for root in [base.clone(), PathBuf::from("assets")] {
            find_files(&root, 0, &mut files);
        }
        files.sort();
        files.dedup_by(|a, b| std::fs::canonicalize(&*a).ok() == std::fs::canonicalize(&*b).ok());
        state.panels.assets = Some((base, files));
    }
    let files = state.panels.assets.as_ref().map(|(_, f)| f.clone()).unwrap_or_default();
    ui.label(format!("{} files; double-click a model to import it, a scene to open it", files.len()));
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        for path in files {
            let kind = if is_model_path(&path) { "📦" } else { "🗋" };
            let response = ui.selectable_label(false, format!("{kind} {}", path.display()));
            if response.double_clicked() {
                if is_model_path(&path) {
                    state.import(&path);
                } else {
                    state.guard(Pending::Open(path.clone()));
                }
            }
        }
    });
}

fn find_files(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    if depth > 5 || out.len() > 2000 {
        return;
    }
    let Ok(read) = std::fs::read_dir(dir) else { return };
    for entry in read.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || name == "target" {
            continue;
        }
        if path.is_dir() {
            find_files(&path, depth + 1, out);
        } else if is_model_path(&path) || name.ends_with(".lantern.ron") {
            out.push(path);
        }
    }
}

/// Warnings and errors from loading, importing and editing.
pub fn log(ui: &mut egui::Ui, state: &mut EditorState) {
    if ui.button("Clear").clicked() {
        state.messages.log.clear();
    }
    egui::ScrollArea::vertical().auto_shrink([false, false]).stick_to_bottom(true).show(ui, |ui| {
        for line in &state.messages.log {
            let (color, tag) = match line.level {
                Level::Info => (ui.visuals().text_color(), "info"),
                Level::Warning => (Color32::from_rgb(240, 200, 80), "warning"),
                Level::Error => (Color32::from_rgb(255, 110, 90), "error"),
            };
            ui.colored_label(color, format!("{tag}: {}", line.text));
        }
    });
}

/// Frame time, draw calls, triangles, lights and bytes uploaded by the last viewport frame,
/// each with what it measures on hover.
pub fn stats(ui: &mut egui::Ui, state: &mut EditorState, gpu: Option<&ViewportGpu>) {
    let fps = state.viewport.frames_in_last_second(std::time::Instant::now());
    if fps > 0 {
        // Once, when these frames are more than a second old: the rate then reads 0 instead of
        // the drag's.
        ui.ctx().request_repaint_after(std::time::Duration::from_millis(1100));
    }
    let lights = state.doc.world().resource::<crate::scene::render_sync::DrawSlots>().lights.len();
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        egui::Grid::new("stats").num_columns(2).striped(true).show(ui, |ui| {
            let mut row = |label: &str, value: String, what: &str| {
                ui.label(label).on_hover_text(what);
                ui.label(value).on_hover_text(what);
                ui.end_row();
            };
            row(
                "Last UI frame",
                format!("{:.2} ms", state.viewport.frame_ms),
                "Wall time of the last window frame: the panels, the viewport if it was drawn, and egui's drawing",
            );
            row(
                "Frame rate",
                format!("{fps} fps"),
                "Window frames drawn in the last second (an idle editor draws none, so this falls to 0)",
            );
            if let Some(gpu) = gpu {
                let s = gpu.stats;
                row(
                    "Last viewport draw",
                    format!("{:.2} ms", gpu.render_ms),
                    "Wall time of the last frame that drew the viewport: uploads, command recording and the GPU's \
                     work until it finished; frames that do not redraw the viewport keep showing it",
                );
                row(
                    "Viewport GPU time",
                    gpu.gpu_ms.map_or_else(|| "no timestamps".to_owned(), |ms| format!("{ms:.2} ms")),
                    "The GPU's time for the last viewport frame's passes, from timestamp queries (where the adapter \
                     has none, the draw time above includes the GPU's work)",
                );
                row(
                    "UI outside the viewport",
                    gpu.budget.ui_ms().map_or_else(|| "-".to_owned(), |ms| format!("{ms:.1} ms")),
                    "What a window frame costs besides the viewport (panels, egui's drawing), averaged; the frame \
                     budget leaves room for it",
                );
                row(
                    "Picture",
                    gpu.mark(state.doc.scene().settings().shadows),
                    "What the viewport shows: the full picture with the scene's own settings, or a preview at a lower \
                     render scale (or without shadows) while you drag, orbit or fly, so frames keep to the budget",
                );
                row(
                    "Frame budget",
                    format!("{:.0} ms", gpu.budget.budget_ms),
                    "While interacting, viewport frames are drawn at the render scale that fits this budget, measured \
                     on the scene in hand; the full picture follows when input stops (View > Frame budget)",
                );
                row(
                    "Viewport draws",
                    gpu.frames.to_string(),
                    "Frames the viewport was drawn in (an idle editor draws none)",
                );
                row("Draw calls", s.draw_calls.to_string(), "Instanced draws: one per mesh and pipeline in view");
                row("Triangles", s.triangles.to_string(), "Triangles drawn, every visible instance counted");
                row(
                    "Objects",
                    format!("{} ({} culled)", s.visible_objects, s.culled_objects),
                    "Objects in view, and outside the view (not drawn)",
                );
                row("Lights", lights.to_string(), "Lights shining (hidden lights not counted)");
                row(
                    "Light evaluations",
                    s.light_evaluations.to_string(),
                    "Lights evaluated summed over the visible objects: lights that cannot reach an object are skipped",
                );
                row(
                    "Bytes uploaded",
                    s.bytes_uploaded.to_string(),
                    "Bytes written to the GPU by the last viewport draw",
                );
                row("Slots uploaded", s.slots_uploaded.to_string(), "Objects whose GPU data the last draw wrote");
                row(
                    "Pipelines",
                    s.pipelines.to_string(),
                    "Render pipelines built so far (each light and material variant once)",
                );
            } else {
                row("Viewport", "no GPU adapter".into(), "The viewport needs a GPU adapter (lavapipe works)");
            }
            row(
                "Size",
                format!("{} x {} px", state.viewport.size_px.0, state.viewport.size_px.1),
                "The viewport's size in pixels",
            );
        });
    });
}

/// The undo history: click an entry to go back (or forward) to it.
pub fn history(ui: &mut egui::Ui, state: &mut EditorState) {
    let current = state.doc.history().current_index();
    let labels: Vec<String> = state.doc.history().labels().map(str::to_owned).collect();
    let mut jump = None;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        for (i, label) in labels.iter().enumerate() {
            let text = if i > current { RichText::new(label).weak() } else { RichText::new(label) };
            let row = ui.selectable_label(i == current, text);
            if row.clicked() {
                jump = Some(i);
            }
            // The list follows the current step as steps are made, undone and redone.
            if i == current && state.panels.history_seen != Some((current, labels.len())) {
                row.scroll_to_me(Some(egui::Align::Center));
            }
        }
        state.panels.history_seen = Some((current, labels.len()));
    });
    if let Some(i) = jump {
        state.finish_live_edit_now();
        state.panels.inspector_error = None;
        state.doc.jump(i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_colour_the_picker_did_not_change_keeps_its_f64_value() {
        let value = DVec3::new(0.9, 0.15, 0.12);
        let shown = value.as_vec3().to_array();
        assert_eq!(picked_colour(value, shown, shown), value, "opened and closed: not rewritten through f32");
        let picked = [shown[0], 0.5, shown[2]];
        assert_eq!(picked_colour(value, shown, picked), DVec3::new(0.9, 0.5, 0.12), "only the changed channel");
    }
}

#[cfg(test)]
mod euler_tests {
    use glam::{DQuat, DVec3, EulerRot};

    use super::euler_near;

    #[test]
    fn euler_angles_stay_near_what_was_shown() {
        // A 120-degree turn about Y from no rotation reads (0, 120, 0), not (-180, 60, -180).
        let q = DQuat::from_rotation_y(120f64.to_radians());
        let e = euler_near(q, Some(DVec3::ZERO));
        assert!((e - DVec3::new(0.0, 120.0, 0.0)).length() < 1e-6, "{e}");
        // No -0.0 or rounding noise.
        let e = euler_near(DQuat::IDENTITY, None);
        assert_eq!(e.to_array().map(f64::to_bits), [0.0f64; 3].map(f64::to_bits));
        // Whatever is shown gives the same rotation back.
        for previous in [None, Some(DVec3::new(170.0, 10.0, -170.0)), Some(DVec3::new(0.0, 200.0, 0.0))] {
            let q = DQuat::from_euler(EulerRot::XYZ, 0.3, 2.0, -1.1);
            let r = euler_near(q, previous) * (std::f64::consts::PI / 180.0);
            let back = DQuat::from_euler(EulerRot::XYZ, r.x, r.y, r.z);
            assert!(back.dot(q).abs() > 1.0 - 1e-12, "{previous:?}");
        }
    }
}
