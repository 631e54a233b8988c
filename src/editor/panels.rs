//! The editor's side panels: Outliner, Inspector, Assets, Log, Stats and History.

use std::path::{Path, PathBuf};

use egui::{Color32, RichText};

use super::state::{EditorState, Level, Pending};
use super::viewport_gpu::ViewportGpu;
use crate::import::is_model_path;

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
