//! The editor's probe: click (with the toolbar's Probe on, or Alt+click) a pixel of the viewport
//! and a window shows why it has its colour ([`crate::probe`]): the surface, and each light's
//! ambient, diffuse and specular terms and share. It is traced again whenever the scene or the
//! camera changes, so it follows lights as they move.

use crate::probe::{Report, share, srgb8};
use crate::reference::Probe;
use crate::scene::render_sync::DrawSlots;
use crate::scene::view::{SceneView, ViewOptions};

use super::state::EditorState;
use super::viewport_state::{FalseColourView, ProbeKey, ProbeView};

/// What the report depends on, to know when to trace again.
fn state_key(state: &EditorState) -> ProbeKey {
    let slots = state.doc.world().resource::<DrawSlots>();
    let camera = state.camera.view().world_from_view;
    let matrix = glam::DMat4::from(camera).to_cols_array().map(f64::to_bits);
    (state.doc.history().serial(), slots.cursor(), slots.lights_generation, matrix, state.viewport.size_px)
}

/// Traces `pixel` of the viewport as it is now.
fn trace(state: &mut EditorState, pixel: (u32, u32)) -> Option<Report> {
    let size = state.viewport.size_px;
    if pixel.0 >= size.0 || pixel.1 >= size.1 {
        return None;
    }
    let camera = state.camera.view();
    let view = SceneView::extract_through(state.doc.scene_for_queries(), &ViewOptions::default(), camera).ok()?;
    Some(crate::probe::probe(state.doc.scene_for_queries(), &view, pixel, size))
}

/// Where the Probe window goes for a probe of `pixel` (physical pixels of a picture of
/// `size_px`, shown in `rect`): the right corner on the other side of the picture's middle row,
/// as the window's pivot, its corner and the id of that corner's window.
fn probe_corner(rect: egui::Rect, pixel: (u32, u32), size_px: (u32, u32)) -> (egui::Align2, egui::Pos2, &'static str) {
    const MARGIN: f32 = 8.0;
    if pixel.1.saturating_mul(2) >= size_px.1 {
        (egui::Align2::RIGHT_TOP, rect.right_top() + egui::vec2(-MARGIN, MARGIN), "lantern_probe_top")
    } else {
        (egui::Align2::RIGHT_BOTTOM, rect.right_bottom() - egui::vec2(MARGIN, MARGIN), "lantern_probe_bottom")
    }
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
    // In the viewport's right corner away from the probed pixel: clear of the picture's centre,
    // of the legend (lower left) and of the pixel and its marker. Each corner is its own window
    // id, so a window the user moved stays where they put it for pixels on that side.
    let (pivot, corner, id) = probe_corner(state.viewport.rect, probe.pixel, state.viewport.size_px);
    let window = egui::Window::new("Probe").id(egui::Id::new(id)).open(&mut open).resizable(true);
    window.pivot(pivot).default_pos(corner).show(ctx, |ui| {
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

/// Pixels the false-colour views trace, at most: the reference renderer takes about a second
/// for this many on the development machine, so the view is traced at a reduced size.
const FALSE_COLOUR_PIXELS: u32 = 120_000;

/// Draws the chosen false-colour view over the viewport, tracing it again when the scene or the
/// camera changed, with its legend in the corner.
pub fn false_colour_overlay(ui: &egui::Ui, state: &mut EditorState, rect: egui::Rect, painter: &egui::Painter) {
    let Some(kind) = state.viewport.false_colour else {
        state.viewport.false_colour_image = None;
        return;
    };
    let key = state_key(state);
    let (w, h) = state.viewport.size_px;
    let scale = (f64::from(FALSE_COLOUR_PIXELS) / f64::from((w * h).max(1))).sqrt().min(1.0);
    let size = (((f64::from(w) * scale) as u32).max(1), ((f64::from(h) * scale) as u32).max(1));
    let stale = state
        .viewport
        .false_colour_image
        .as_ref()
        .is_none_or(|v| v.kind != kind || v.made_for != key || v.size != size);
    // Traced again once a drag ends (about a second each: during a drag it would stop the frame).
    let traced = state.viewport.false_colour_image.is_some();
    if stale && !(traced && state.viewport.interacting) {
        let camera = state.camera.view();
        let Ok(view) = SceneView::extract_through(state.doc.scene_for_queries(), &ViewOptions::default(), camera)
        else {
            return;
        };
        let (image, legend) = crate::probe::false_colour_image(state.doc.scene_for_queries(), &view, size, kind);
        let pixels = egui::ColorImage::from_rgb([size.0 as usize, size.1 as usize], image.as_raw());
        let texture = ui.ctx().load_texture("lantern_false_colour", pixels, egui::TextureOptions::NEAREST);
        state.viewport.false_colour_image = Some(FalseColourView { kind, made_for: key, size, texture, legend });
    }
    let Some(view) = &state.viewport.false_colour_image else { return };
    let uv = egui::Rect::from_min_max(egui::Pos2::ZERO, egui::pos2(1.0, 1.0));
    painter.image(view.texture.id(), rect, uv, egui::Color32::WHITE);
    let mut at = rect.left_bottom() + egui::vec2(10.0, -10.0 - 18.0 * view.legend.len() as f32);
    for ([r, g, b], meaning) in &view.legend {
        let swatch = egui::Rect::from_min_size(at, egui::vec2(14.0, 14.0));
        painter.rect_filled(swatch.expand(1.0), 2.0, egui::Color32::BLACK);
        painter.rect_filled(swatch, 2.0, egui::Color32::from_rgb(*r, *g, *b));
        painter.text(
            at + egui::vec2(20.0, 7.0),
            egui::Align2::LEFT_CENTER,
            meaning,
            egui::FontId::proportional(13.0),
            egui::Color32::WHITE,
        );
        at.y += 18.0;
    }
}

#[cfg(test)]
mod tests {
    use super::probe_corner;

    #[test]
    fn the_probe_window_goes_to_the_side_away_from_the_pixel() {
        let rect = egui::Rect::from_min_size(egui::pos2(100.0, 50.0), egui::vec2(800.0, 600.0));
        let size_px = (800, 600);
        let (pivot, corner, low_id) = probe_corner(rect, (400, 500), size_px);
        assert_eq!(pivot, egui::Align2::RIGHT_TOP, "a pixel in the lower half puts the window at the top");
        assert_eq!(corner, egui::pos2(892.0, 58.0));
        let (pivot, corner, high_id) = probe_corner(rect, (790, 10), size_px);
        assert_eq!(pivot, egui::Align2::RIGHT_BOTTOM);
        assert_eq!(corner, egui::pos2(892.0, 642.0));
        assert_ne!(low_id, high_id, "each corner remembers its own position");
    }
}
