//! The Inspector's sections of a material, a light and a camera, and what it says of a mesh.

use super::document::{Edit, Property};
use super::inspector_fields::{color_row, live, number};
use super::state::EditorState;
use crate::scene::components::{
    Camera, CastsNoShadows, Light, LightKind, MeshComponent, Name, PhongMaterial, Projection,
};
use bevy_ecs::prelude::Entity;

pub(super) fn material_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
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

pub(super) fn light_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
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
    let solo = state.doc.solo();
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

pub(super) fn camera_section(ui: &mut egui::Ui, state: &mut EditorState, entity: Entity, id: u64) {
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
pub(super) fn describe_mesh(mesh: &crate::assets::library::MeshKey) -> String {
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
