//! The Render window (Render > Render image, F12): a scene camera at a chosen size, rendered on a
//! worker with the scene's exact settings, with progress and Cancel; the picture is shown in the
//! window with Save PNG and Save EXR.

use egui::Color32;

use super::render_job::{RenderJob, RenderOutcome};
use super::state::{DialogPurpose, EditorState, Rendered};
use super::ui_command::UiCommand;
use crate::scene::view::{SceneView, ViewOptions};

/// The largest side a render may have (the reference renderer has no GPU limit; this keeps the
/// picture's memory sane: 16384^2 RGBA f32 is 4 GiB).
pub const MAX_SIDE: u32 = 16384;

impl EditorState {
    /// F12: opens the Render window and starts rendering at once.
    pub fn render_image(&mut self) {
        self.jobs.render.open = true;
        self.start_render();
    }

    /// Starts rendering the chosen camera at the chosen size, unless a render is running.
    pub fn start_render(&mut self) {
        if self.jobs.render.job.is_some() {
            return;
        }
        let options = ViewOptions {
            camera: self.jobs.render.camera.clone(),
            hide_light_meshes: !self.jobs.render.light_meshes,
            ..ViewOptions::default()
        };
        match SceneView::extract(self.doc.scene_for_queries(), &options) {
            Ok(view) => {
                let camera = self.jobs.render.camera.clone().unwrap_or_else(|| {
                    self.doc.scene().settings().active_camera.clone().unwrap_or_else(|| "the first camera".to_owned())
                });
                let (w, h) = self.jobs.render.size;
                let size = (w.clamp(1, MAX_SIDE), h.clamp(1, MAX_SIDE));
                self.jobs.render.job = Some(RenderJob::start(view, size, camera));
            }
            Err(e) => self.error(format!("cannot render: {e}")),
        }
    }

    /// The Render window, polled while its render runs.
    pub(super) fn render_window(&mut self, ctx: &egui::Context) {
        self.poll_render(ctx);
        if !self.jobs.render.open {
            return;
        }
        let mut open = true;
        egui::Window::new("Render")
            .id(egui::Id::new("lantern_render"))
            .open(&mut open)
            .resizable(true)
            .default_width(520.0)
            .show(ctx, |ui| self.render_window_contents(ui));
        if !open {
            self.jobs.render.open = false;
            if let Some(job) = &self.jobs.render.job {
                job.cancel();
            }
        }
    }

    fn poll_render(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.jobs.render.job else { return };
        let Some(outcome) = job.poll() else {
            // Polled while the worker runs: its progress and its picture when it is done.
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
            return;
        };
        let job = self.jobs.render.job.take().expect("polled above");
        match outcome {
            RenderOutcome::Done { image, by, ms } => {
                let srgb = image.to_srgb8();
                let pixels = egui::ColorImage::from_rgba_unmultiplied(
                    [srgb.width() as usize, srgb.height() as usize],
                    srgb.as_raw(),
                );
                let texture = ctx.load_texture("lantern_render", pixels, egui::TextureOptions::LINEAR);
                self.notify(format!("rendered {} at {}x{} in {ms:.0} ms ({by})", job.camera, job.size.0, job.size.1));
                self.jobs.render.result = Some(Rendered { image, by, ms, camera: job.camera, texture });
            }
            RenderOutcome::Failed(message) => self.error(format!("the render failed: {message}")),
            RenderOutcome::Cancelled => self.info("render cancelled"),
        }
    }

    fn render_window_contents(&mut self, ui: &mut egui::Ui) {
        if let Some(job) = &self.jobs.render.job {
            let (stage, fraction) = job.status();
            let seconds = job.started.elapsed().as_secs_f32();
            ui.label(format!("{} at {}x{}: {stage} ({seconds:.1} s)", job.camera, job.size.0, job.size.1));
            match fraction {
                Some(f) => ui.add(egui::ProgressBar::new(f).show_percentage().desired_width(320.0)),
                None => ui.add(egui::ProgressBar::new(0.0).animate(true).desired_width(320.0)),
            };
            if ui.button("Cancel").on_hover_text("Stop the render; nothing is saved").clicked() {
                job.cancel();
            }
            return;
        }
        let cameras = self.camera_names();
        ui.horizontal(|ui| {
            ui.label("Camera");
            let shown = self.jobs.render.camera.clone().unwrap_or_else(|| "active camera".to_owned());
            egui::ComboBox::from_id_salt("lantern_render_camera").selected_text(shown).show_ui(ui, |ui| {
                ui.selectable_value(&mut self.jobs.render.camera, None, "active camera");
                for name in cameras {
                    ui.selectable_value(&mut self.jobs.render.camera, Some(name.clone()), name);
                }
            });
        });
        ui.horizontal(|ui| {
            let l = ui.label("Width");
            ui.add(egui::DragValue::new(&mut self.jobs.render.size.0).range(1..=MAX_SIDE).update_while_editing(false))
                .labelled_by(l.id)
                .on_hover_text("Width in pixels");
            let l = ui.label("Height");
            ui.add(egui::DragValue::new(&mut self.jobs.render.size.1).range(1..=MAX_SIDE).update_while_editing(false))
                .labelled_by(l.id)
                .on_hover_text("Height in pixels");
        });
        ui.checkbox(&mut self.jobs.render.light_meshes, "Light meshes")
            .on_hover_text("Draw the lights' markers (sphere, cone, arrow) in the picture, as `lantern render` does");
        if ui
            .add(egui::Button::new("Render").shortcut_text(
                UiCommand::RenderImage.shortcut_text(ui.ctx(), self.viewport.keymap).unwrap_or_default(),
            ))
            .on_hover_text("The camera's picture with the scene's own settings, as `lantern render` draws it")
            .clicked()
        {
            self.start_render();
        }
        let Some(result) = &self.jobs.render.result else { return };
        ui.separator();
        let size = result.texture.size_vec2();
        let width = ui.available_width().clamp(120.0, 960.0);
        ui.image((result.texture.id(), size * (width / size.x)));
        ui.label(format!(
            "{}: {}x{} in {:.0} ms, {}",
            result.camera, result.image.width, result.image.height, result.ms, result.by
        ));
        ui.horizontal(|ui| {
            if ui.button("Save PNG...").on_hover_text("8-bit sRGB, as shown").clicked() {
                self.open_dialog(DialogPurpose::SaveRender("png"));
            }
            if ui.button("Save EXR...").on_hover_text("Linear float RGBA, for exact comparisons").clicked() {
                self.open_dialog(DialogPurpose::SaveRender("exr"));
            }
        });
        ui.colored_label(Color32::GRAY, "Saved files are written whole or not at all");
    }

    /// The names of the scene's cameras, sorted.
    fn camera_names(&mut self) -> Vec<String> {
        let world = &mut self.doc.scene_for_queries().world;
        let mut names: Vec<String> = world
            .query_filtered::<&crate::scene::components::Name, bevy_ecs::query::With<crate::scene::components::Camera>>(
            )
            .iter(world)
            .map(|n| n.0.clone())
            .collect();
        names.sort();
        names
    }

    /// Saves the last render to `path` (with the chosen format's extension when it has none).
    pub fn save_render(&mut self, path: &std::path::Path, extension: &str) {
        let Some(result) = &self.jobs.render.result else { return };
        let path = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case(extension)) {
            path.to_path_buf()
        } else {
            let mut name = path.as_os_str().to_owned();
            name.push(format!(".{extension}"));
            std::path::PathBuf::from(name)
        };
        if self.doc.path.as_deref().is_some_and(|scene| same_file(scene, &path)) {
            self.error(format!("{}: not saved; that is the scene's own file", path.display()));
            return;
        }
        match result.image.save(&path) {
            Ok(()) => self.notify(format!("saved {}", path.display())),
            Err(e) => self.error(format!("could not save the render: {e}")),
        }
    }
}

/// Whether `a` and `b` name the same file (through links), or the same path where neither exists.
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
