//! The Outliner panel: the scene's hierarchy with search, icons, visibility, mute and solo
//! toggles, renaming in place, selection by click, and reparenting by drag and drop.

use super::document::{Edit, Property};
use super::state::EditorState;
use super::viewport_state::select;
use crate::scene::components::{Camera, Hidden, Light, LightKind, MeshComponent, Name};
use crate::scene::model::ModelRoot;
use bevy_ecs::prelude::Entity;
use egui::RichText;

/// An icon per kind of entity.
pub(super) fn icon(state: &EditorState, entity: Entity) -> &'static str {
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
pub(super) fn filtered_rows(state: &EditorState, rows: Vec<(Entity, usize)>, filter: &str) -> Vec<(Entity, usize)> {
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
pub(super) fn light_toggles(ui: &mut egui::Ui, state: &mut EditorState, id: u64, light: Light) {
    let mute = egui::Button::new(RichText::new("M").small()).selected(light.muted);
    let hint = if light.muted { "Unmute: give light again" } else { "Mute: give no light (saved; Ctrl+Z undoes)" };
    if ui.add(mute).on_hover_text(hint).clicked() {
        state.apply(Edit::Set { id, value: Property::Light(Light { muted: !light.muted, ..light }) });
    }
    let solo = state.doc.solo();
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

pub(super) fn outliner_row(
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
