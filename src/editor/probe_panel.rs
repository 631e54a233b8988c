//! The editor's probe: click (with the toolbar's Probe on, or Alt+click) a pixel of the viewport
//! and a window shows why it has its colour ([`crate::probe`]): the surface, and each light's
//! ambient, diffuse and specular terms and share. It is traced again whenever the scene or the
//! camera changes, so it follows lights as they move.

use crate::probe::{Report, share, srgb8};
use crate::reference::Probe;
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::{SceneView, ViewOptions};

use super::app::EditorState;

/// A probed pixel and what was found there.
pub struct ProbeView {
    /// Physical pixels from the viewport's top-left.
    pub pixel: (u32, u32),
    pub report: Option<Report>,
    /// The scene and camera the report was made for: history serial, lights generation, camera.
    made_for: (u64, u64, [u64; 16]),
}

/// What the report depends on, to know when to trace again.
fn state_key(state: &EditorState) -> (u64, u64, [u64; 16]) {
    let slots = state.doc.scene.world.resource::<DrawSlots>();
    let camera = state.camera.view().world_from_view;
    let matrix = glam::DMat4::from(camera).to_cols_array().map(f64::to_bits);
    (state.doc.history.serial(), slots.lights_generation, matrix)
}

/// Traces `pixel` of the viewport as it is now.
fn trace(state: &mut EditorState, pixel: (u32, u32)) -> Option<Report> {
    let size = state.viewport.size_px;
    if pixel.0 >= size.0 || pixel.1 >= size.1 {
        return None;
    }
    let camera = state.camera.view();
    let view = SceneView::extract_through(&mut state.doc.scene, &ViewOptions::default(), camera).ok()?;
    Some(crate::probe::probe(&mut state.doc.scene, &view, pixel, size))
}

/// Probes `pixel` and opens the window.
pub fn start(state: &mut EditorState, pixel: (u32, u32)) {
    let report = trace(state, pixel);
    let made_for = state_key(state);
    state.viewport.probe = Some(ProbeView { pixel, report, made_for });
}

/// The Probe window, traced again when the scene or the camera changed.
pub fn show(ctx: &egui::Context, state: &mut EditorState) {
    let Some(probe) = &state.viewport.probe else { return };
    let key = state_key(state);
    if probe.made_for != key {
        let pixel = probe.pixel;
        let report = trace(state, pixel);
        state.viewport.probe = Some(ProbeView { pixel, report, made_for: key });
    }
    let Some(probe) = &state.viewport.probe else { return };
    let mut open = true;
    // Over the viewport's lower right corner, clear of its toolbar and of the pixel's row.
    let corner = state.viewport.rect.right_bottom() - egui::vec2(8.0, 8.0);
    let window = egui::Window::new("Probe").id(egui::Id::new("lantern_probe")).open(&mut open).resizable(true);
    window.pivot(egui::Align2::RIGHT_BOTTOM).default_pos(corner).show(ctx, |ui| {
        let (x, y) = probe.pixel;
        let Some(report) = &probe.report else {
            ui.label(format!("Pixel {x},{y}: outside the viewport"));
            return;
        };
        let color = report.color();
        ui.label(format!("Pixel {x},{y}: {}", report.what()));
        if let Some((_, name)) = &report.entity {
            ui.label(format!("Entity: {name}"));
        }
        let v = |c: glam::DVec3| format!("{:.4} {:.4} {:.4}", c.x, c.y, c.z);
        if let Probe::Surface(s) = &report.probe {
            egui::Grid::new("probe_lights").striped(true).show(ui, |ui| {
                for title in ["Light", "L.n", "Ambient", "Diffuse", "Specular", "Share", "Note"] {
                    ui.strong(title);
                }
                ui.end_row();
                for row in &report.rows {
                    let t = &row.terms;
                    ui.label(&row.name);
                    ui.label(format!("{:.3}", t.n_dot_l));
                    ui.label(v(t.ambient));
                    ui.label(v(t.diffuse));
                    ui.label(v(t.specular));
                    ui.label(format!("{:.1}%", share(t.total(), color) * 100.0));
                    let note = match (t.reaches, t.shadowed, row.skipped) {
                        (false, ..) => "does not reach",
                        (true, true, _) => "in shadow",
                        (true, false, true) => "skipped by the GPU",
                        _ => "",
                    };
                    ui.label(note);
                    ui.end_row();
                }
            });
            if s.emissive != glam::DVec3::ZERO {
                ui.label(format!("Emission: {}", v(s.emissive)));
            }
        }
        ui.separator();
        let [r, g, b] = srgb8(color);
        ui.label(format!("Total (linear): {}   sRGB: {r} {g} {b}", v(color)));
        ui.weak("The f64 reference's terms; they add up to its colour exactly.");
    });
    if !open {
        state.viewport.probe = None;
    }
}
