//! The editor's side panels: Outliner, Inspector, Assets, Log, Stats and History.

use std::path::{Path, PathBuf};

use bevy_ecs::prelude::Entity;
use egui::{Color32, RichText};
use glam::{DQuat, DVec3, EulerRot};

use super::app::{EditorState, Level, Pending};
use super::viewport_panel::{ViewportGpu, select};
use crate::import::is_model_path;
use crate::scene::components::{
    Attenuation, Camera, Hidden, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection, Transform,
};
use crate::scene::file::{CutoffDeg, FovDeg, NonNegative, Positive};
use crate::scene::model::{ModelNodeOf, ModelRoot};

/// An icon per kind of entity.
fn icon(state: &EditorState, entity: Entity) -> &'static str {
    let world = &state.doc.scene.world;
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
    let (roots, children) = state.doc.hierarchy();
    let mut dropped: Option<(u64, Option<u64>)> = None;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        let mut stack: Vec<(Entity, usize)> = roots.iter().rev().map(|e| (*e, 0)).collect();
        while let Some((entity, depth)) = stack.pop() {
            if let Some(kids) = children.get(&entity) {
                stack.extend(kids.iter().rev().map(|k| (*k, depth + 1)));
            }
            if let Some(drop) = outliner_row(ui, state, entity, depth) {
                dropped = Some(drop);
            }
        }
        // The rest of the panel: drop here to move to the top level.
        let rest = ui.allocate_response(ui.available_size().max(egui::vec2(0.0, 24.0)), egui::Sense::click());
        if let Some(id) = rest.dnd_release_payload::<u64>() {
            dropped = Some((*id, None));
        }
        if rest.clicked() {
            state.doc.selection.clear();
        }
    });
    if let Some((id, parent)) = dropped
        && parent != Some(id)
        && let Err(e) = state.doc.reparent(id, parent)
    {
        state.error(e.to_string());
    }
}

fn outliner_row(
    ui: &mut egui::Ui,
    state: &mut EditorState,
    entity: Entity,
    depth: usize,
) -> Option<(u64, Option<u64>)> {
    let id = state.doc.id_of(entity)?;
    let name = state.doc.scene.world.get::<Name>(entity).map_or_else(|| format!("Entity {id}"), |n| n.0.clone());
    let hidden = state.doc.scene.world.get::<Hidden>(entity).is_some();
    let selected = state.doc.selection.contains(&id);
    let icon = icon(state, entity);
    let mut dropped = None;
    ui.horizontal(|ui| {
        ui.add_space(depth as f32 * 14.0);
        let eye = if hidden { "◌" } else { "👁" };
        if ui.small_button(eye).on_hover_text(if hidden { "Show" } else { "Hide" }).clicked()
            && let Err(e) = state.doc.set_hidden(id, !hidden)
        {
            state.error(e.to_string());
        }
        ui.label(icon);
        if let Some((rename_id, text)) = &mut state.renaming
            && *rename_id == id
        {
            let edit = ui.text_edit_singleline(text);
            edit.request_focus();
            if edit.lost_focus() {
                let text = text.trim().to_owned();
                state.renaming = None;
                if ui.input(|i| !i.key_pressed(egui::Key::Escape)) && !text.is_empty() && text != name {
                    let _ = state.doc.rename(id, &text);
                }
            }
            return;
        }
        let label = if hidden { RichText::new(&name).weak() } else { RichText::new(&name) };
        let response = ui.selectable_label(selected, label).interact(egui::Sense::click_and_drag());
        if response.drag_started() {
            response.dnd_set_drag_payload(id);
        }
        if response.double_clicked() {
            state.renaming = Some((id, name.clone()));
        } else if response.clicked() {
            let modifiers = ui.input(|i| i.modifiers);
            select(&mut state.doc.selection, Some(id), modifiers.shift || modifiers.command);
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
    let Some(&id) = state.doc.selection.last() else {
        ui.label("Nothing selected. Click an object or light in the viewport or the outliner.");
        return;
    };
    let Some(entity) = state.doc.entity(id) else { return };
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        if state.doc.selection.len() > 1 {
            ui.label(format!("{} selected; showing the active one", state.doc.selection.len()));
        }
        if let Some(message) = &state.inspector_error {
            ui.colored_label(Color32::from_rgb(255, 110, 90), message);
        }
        name_field(ui, state, entity, id);
        transform_section(ui, state, entity);
        if state.doc.scene.world.get::<PhongMaterial>(entity).is_some() {
            material_section(ui, state, entity);
        }
        if state.doc.scene.world.get::<Light>(entity).is_some() {
            light_section(ui, state, entity);
        }
        if state.doc.scene.world.get::<Camera>(entity).is_some() {
            camera_section(ui, state, entity);
        }
        if let Some(mesh) = state.doc.scene.world.get::<MeshComponent>(entity) {
            ui.separator();
            ui.label(format!("Mesh: {}", describe_mesh(&mesh.0)));
        }
        if let Some(root) = state.doc.scene.world.get::<ModelRoot>(entity) {
            ui.label(format!("Model: {}", root.path));
        }
        if let Some(node) = state.doc.scene.world.get::<ModelNodeOf>(entity) {
            ui.label(format!("Model node: {}", node.key));
        }
    });
}

fn name_field(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
    let mut name = state.doc.scene.world.get::<Name>(entity).map(|n| n.0.clone()).unwrap_or_default();
    ui.horizontal(|ui| {
        ui.label(format!("Id {id}"));
        ui.label("Name");
        if ui.text_edit_singleline(&mut name).changed() {
            state.doc.set_name(entity, &name);
            state.pending_edit = Some("Rename".into());
        }
    });
}

/// A labelled number field; returns the new value when the user changed it. The label is the
/// field's accessible name, so UI tests find it by label.
fn number(ui: &mut egui::Ui, label: &str, value: f64, speed: f64) -> Option<f64> {
    let mut v = value;
    let changed = ui
        .horizontal(|ui| {
            let l = ui.label(label);
            ui.add(egui::DragValue::new(&mut v).speed(speed).max_decimals(6)).labelled_by(l.id).changed()
        })
        .inner;
    (changed && v != value).then_some(v)
}

fn vec3_row(ui: &mut egui::Ui, label: &str, value: DVec3, speed: f64) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label(label);
        for (axis, c) in ["X", "Y", "Z"].iter().zip([&mut v.x, &mut v.y, &mut v.z]) {
            ui.label(*axis);
            changed |= ui.add(egui::DragValue::new(c).speed(speed).max_decimals(5)).changed();
        }
    });
    (changed && v != value).then_some(v)
}

/// Sets a value after checking it; a refused value leaves the component alone with a message.
fn apply<T>(state: &mut EditorState, label: &str, checked: Result<T, String>, set: impl FnOnce(&mut EditorState, T)) {
    match checked {
        Ok(v) => {
            set(state, v);
            state.inspector_error = None;
            state.pending_edit = Some(label.to_owned());
        }
        Err(message) => {
            let text = format!("{label}: {message}; the value was not changed");
            state.inspector_error = Some(text);
        }
    }
}

fn transform_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity) {
    let Some(t) = state.doc.scene.world.get::<Transform>(entity).copied() else { return };
    ui.separator();
    ui.strong("Transform");
    if let Some(v) = vec3_row(ui, "Position", t.translation, 0.01) {
        state.doc.scene.world.entity_mut(entity).insert(Transform { translation: v, ..t });
        state.pending_edit = Some("Move".into());
    }
    // Euler degrees shown (XYZ, as Blender), the quaternion stored.
    let (x, y, z) = t.rotation.to_euler(EulerRot::XYZ);
    let euler = DVec3::new(x, y, z) * (180.0 / std::f64::consts::PI);
    if let Some(v) = vec3_row(ui, "Rotation", euler, 0.5) {
        let r = v * (std::f64::consts::PI / 180.0);
        let rotation = DQuat::from_euler(EulerRot::XYZ, r.x, r.y, r.z).normalize();
        state.doc.scene.world.entity_mut(entity).insert(Transform { rotation, ..t });
        state.pending_edit = Some("Rotate".into());
    }
    if let Some(v) = vec3_row(ui, "Scale", t.scale, 0.01) {
        let checked = if v.is_finite() { Ok(v) } else { Err("expected finite numbers".to_owned()) };
        apply(state, "Scale", checked, |s, v| {
            s.doc.scene.world.entity_mut(entity).insert(Transform { scale: v, ..t });
        });
    }
}

fn color_row(ui: &mut egui::Ui, label: &str, value: DVec3) -> Option<DVec3> {
    let mut v = value;
    let mut changed = false;
    ui.horizontal(|ui| {
        let l = ui.label(label);
        if v.max_element() <= 1.0 {
            let mut rgb = v.as_vec3().to_array();
            if ui.color_edit_button_rgb(&mut rgb).labelled_by(l.id).changed() {
                v = glam::Vec3::from(rgb).as_dvec3();
                changed = true;
            }
        }
        for (c, name) in [&mut v.x, &mut v.y, &mut v.z].into_iter().zip(["R", "G", "B"]) {
            ui.label(name);
            changed |= ui.add(egui::DragValue::new(c).speed(0.005).max_decimals(4)).changed();
        }
    });
    (changed && v != value).then_some(v)
}

fn check_color(v: DVec3) -> Result<DVec3, String> {
    if v.is_finite() && v.min_element() >= 0.0 { Ok(v) } else { Err(format!("expected finite values >= 0, found {v}")) }
}

fn material_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity) {
    let Some(m) = state.doc.scene.world.get::<PhongMaterial>(entity).cloned() else { return };
    ui.separator();
    ui.strong("Phong material");
    let set = |state: &mut EditorState, m: PhongMaterial| {
        state.doc.scene.world.entity_mut(entity).insert(m);
    };
    for (label, value) in
        [("Ambient k_a", m.ambient), ("Diffuse k_d", m.diffuse), ("Specular k_s", m.specular), ("Emissive", m.emissive)]
    {
        if let Some(v) = color_row(ui, label, value) {
            let mut new = m.clone();
            match label {
                "Ambient k_a" => new.ambient = v,
                "Diffuse k_d" => new.diffuse = v,
                "Specular k_s" => new.specular = v,
                _ => new.emissive = v,
            }
            apply(state, label, check_color(v).map(|_| new), set);
        }
    }
    if let Some(v) = number(ui, "Shininess", m.shininess, 0.5) {
        let checked = NonNegative::try_from(v).map(|_| PhongMaterial { shininess: v, ..m.clone() });
        apply(state, "Shininess", checked, set);
    }
    if let Some(t) = &m.diffuse_texture {
        ui.label(format!("Texture: {}", t.path.as_deref().unwrap_or(&t.texture.label)));
    }
}

fn light_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity) {
    let Some(light) = state.doc.scene.world.get::<Light>(entity).copied() else { return };
    ui.separator();
    ui.strong("Light");
    let set = |state: &mut EditorState, l: Light| {
        state.doc.scene.world.entity_mut(entity).insert(l);
    };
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
        apply(state, "Light type", Ok(Light { kind, ..light }), set);
        return;
    }
    if let Some(v) = color_row(ui, "Colour", light.color) {
        apply(state, "Light colour", check_color(v).map(|c| Light { color: c, ..light }), set);
    }
    if light.kind != LightKind::Directional {
        let a = light.attenuation;
        let fields = [("Constant k_c", a.constant), ("Linear k_l", a.linear), ("Quadratic k_q", a.quadratic)];
        for (label, value) in fields {
            if let Some(v) = number(ui, label, value, 0.005) {
                let mut new = a;
                match label {
                    "Constant k_c" => new.constant = v,
                    "Linear k_l" => new.linear = v,
                    _ => new.quadratic = v,
                }
                let checked = check_attenuation(new).map(|attenuation| Light { attenuation, ..light });
                apply(state, label, checked, set);
            }
        }
    }
    if let LightKind::Spot { cutoff_deg, exponent } = light.kind {
        if let Some(v) = number(ui, "Cutoff", cutoff_deg, 0.2) {
            let checked =
                CutoffDeg::try_from(v).map(|c| Light { kind: LightKind::Spot { cutoff_deg: c.0, exponent }, ..light });
            apply(state, "Cutoff", checked, set);
        }
        if let Some(v) = number(ui, "Exponent", exponent, 0.1) {
            let checked = NonNegative::try_from(v)
                .map(|e| Light { kind: LightKind::Spot { cutoff_deg, exponent: e.0 }, ..light });
            apply(state, "Exponent", checked, set);
        }
    }
}

/// Attenuation terms: each finite and >= 0, not all zero (that would be infinitely bright).
fn check_attenuation(a: Attenuation) -> Result<Attenuation, String> {
    for v in [a.constant, a.linear, a.quadratic] {
        NonNegative::try_from(v)?;
    }
    if a.constant == 0.0 && a.linear == 0.0 && a.quadratic == 0.0 {
        return Err("the three terms cannot all be 0 (the light would be infinitely bright)".into());
    }
    Ok(a)
}

fn camera_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity) {
    let Some(camera) = state.doc.scene.world.get::<Camera>(entity).copied() else { return };
    ui.separator();
    ui.strong("Camera");
    let set = |state: &mut EditorState, c: Camera| {
        state.doc.scene.world.entity_mut(entity).insert(c);
    };
    let mut ortho = matches!(camera.projection, Projection::Orthographic { .. });
    if ui.checkbox(&mut ortho, "Orthographic").changed() {
        let projection = if ortho {
            Projection::Orthographic { height: 5.0, near: 0.1, far: 1000.0 }
        } else {
            Projection::Perspective { fov_y_deg: 45.0, near: 0.1 }
        };
        apply(state, "Projection", Ok(Camera { projection }), set);
        return;
    }
    match camera.projection {
        Projection::Perspective { fov_y_deg, near } => {
            if let Some(v) = number(ui, "Field of view", fov_y_deg, 0.2) {
                let checked = FovDeg::try_from(v)
                    .map(|f| Camera { projection: Projection::Perspective { fov_y_deg: f.0, near } });
                apply(state, "Field of view", checked, set);
            }
            if let Some(v) = number(ui, "Near", near, 0.001) {
                let checked = Positive::try_from(v)
                    .map(|n| Camera { projection: Projection::Perspective { fov_y_deg, near: n.0 } });
                apply(state, "Near", checked, set);
            }
        }
        Projection::Orthographic { height, near, far } => {
            if let Some(v) = number(ui, "Height", height, 0.01) {
                let checked = Positive::try_from(v)
                    .map(|h| Camera { projection: Projection::Orthographic { height: h.0, near, far } });
                apply(state, "Height", checked, set);
            }
            for (label, value) in [("Near", near), ("Far", far)] {
                if let Some(v) = number(ui, label, value, 0.01) {
                    let (n, f) = if label == "Near" { (v, far) } else { (near, v) };
                    let checked = if n.is_finite() && f.is_finite() && f > n {
                        Ok(Camera { projection: Projection::Orthographic { height, near: n, far: f } })
                    } else {
                        Err(format!("expected finite near < far, found near {n} and far {f}"))
                    };
                    apply(state, label, checked, set);
                }
            }
        }
    }
    let name = state.doc.scene.world.get::<Name>(entity).map(|n| n.0.clone());
    ui.horizontal(|ui| {
        let active = state.doc.scene.settings().active_camera == name;
        if ui.add_enabled(!active && name.is_some(), egui::Button::new("Make active camera")).clicked() {
            state.doc.scene.world.resource_mut::<crate::scene::SceneSettings>().active_camera.clone_from(&name);
            state.pending_edit = Some("Set active camera".into());
        }
        if ui.button("View through").clicked() {
            let world = &state.doc.scene.world;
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
fn describe_mesh(mesh: &crate::assets::mesh::MeshKey) -> String {
    use crate::assets::mesh::MeshKey;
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
    if state.assets.as_ref().is_none_or(|(dir, _)| *dir != base) || ui.button("Refresh").clicked() {
        let mut files = Vec::new();
        for root in [base.clone(), PathBuf::from("assets")] {
            find_files(&root, 0, &mut files);
        }
        files.sort();
        files.dedup_by(|a, b| std::fs::canonicalize(&*a).ok() == std::fs::canonicalize(&*b).ok());
        state.assets = Some((base, files));
    }
    let files = state.assets.as_ref().map(|(_, f)| f.clone()).unwrap_or_default();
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
        state.log.clear();
    }
    egui::ScrollArea::vertical().auto_shrink([false, false]).stick_to_bottom(true).show(ui, |ui| {
        for line in &state.log {
            let (color, tag) = match line.level {
                Level::Info => (ui.visuals().text_color(), "info"),
                Level::Warning => (Color32::from_rgb(240, 200, 80), "warning"),
                Level::Error => (Color32::from_rgb(255, 110, 90), "error"),
            };
            ui.colored_label(color, format!("{tag}: {}", line.text));
        }
    });
}

/// Frame time, draw calls, triangles, lights and bytes uploaded by the last viewport frame.
pub fn stats(ui: &mut egui::Ui, state: &mut EditorState, gpu: Option<&ViewportGpu>) {
    let lights = state.doc.scene.world.resource::<crate::scene::render_sync::DrawSlots>().lights.len();
    egui::Grid::new("stats").num_columns(2).show(ui, |ui| {
        let mut row = |label: &str, value: String| {
            ui.label(label);
            ui.label(value);
            ui.end_row();
        };
        row("Frame (UI and viewport)", format!("{:.2} ms", state.viewport.frame_ms));
        if let Some(gpu) = gpu {
            let s = gpu.stats;
            row("Viewport CPU", format!("{:.2} ms", gpu.render_ms));
            row("Viewport frames", gpu.frames.to_string());
            row("Draw calls", s.draw_calls.to_string());
            row("Triangles", s.triangles.to_string());
            row("Visible objects", format!("{} ({} culled)", s.visible_objects, s.culled_objects));
            row("Lights", lights.to_string());
            row("Light evaluations", s.light_evaluations.to_string());
            row("Bytes uploaded", s.bytes_uploaded.to_string());
            row("Pipelines", s.pipelines.to_string());
        } else {
            row("Viewport", "no GPU adapter".into());
        }
        row("Size", format!("{} x {} px", state.viewport.size_px.0, state.viewport.size_px.1));
    });
}

/// The undo history: click an entry to go back (or forward) to it.
pub fn history(ui: &mut egui::Ui, state: &mut EditorState) {
    let current = state.doc.history.current_index();
    let labels: Vec<String> = state.doc.history.entries().iter().map(|e| e.label.clone()).collect();
    let mut jump = None;
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        for (i, label) in labels.iter().enumerate() {
            let text = if i > current { RichText::new(label).weak() } else { RichText::new(label) };
            if ui.selectable_label(i == current, text).clicked() {
                jump = Some(i);
            }
        }
    });
    if let Some(i) = jump {
        state.finish_live_edit_now();
        state.doc.jump(i);
    }
}
