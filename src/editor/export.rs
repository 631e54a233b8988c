//! File > Export glTF: the scene as the command line's `lantern export` writes it, on a worker
//! thread with a progress window, the result (and what a standard reader sees differently) in
//! the status line and the Log.

use std::path::Path;

use super::export_job::{ExportDone, ExportJob, ExportRequest, with_extension};
use super::state::EditorState;
use crate::export::files::{inputs, missing_models};
use crate::export::gltf::{Container, ExportSnapshot};
use crate::export::report::Readers;

impl EditorState {
    /// Starts exporting to `path` (the dialog asked before replacing it); a name without `.glb`
    /// or `.gltf` gets `.glb`. Never onto the scene's own file or a file the scene reads.
    pub fn export_gltf(&mut self, path: &Path) {
        self.finish_live_edit_now();
        if let Some(job) = &self.jobs.export_job {
            let busy = job.path.display().to_string();
            self.error(format!("{}: not exported; {busy} is still being written", path.display()));
            return;
        }
        let (path, replace_main) = with_extension(path);
        let container = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf")) {
            Container::Gltf { embed: false }
        } else {
            Container::Glb
        };
        let scene_path = self.doc.path.clone();
        let reads = inputs(self.doc.scene_for_queries(), scene_path.as_deref());
        let missing = missing_models(self.doc.scene_for_queries());
        if !missing.is_empty() {
            self.warn(format!("export: left out, their models are missing: {}", missing.join(", ")));
        }
        let snapshot = ExportSnapshot::take(self.doc.scene_for_queries());
        // How far a reader of the standard values is from what the viewport shows, by the
        // reference at a small size, traced by the worker after the file is written.
        let options = crate::scene::view::ViewOptions { hide_light_meshes: true, ..Default::default() };
        let report =
            crate::scene::view::SceneView::extract_through(self.doc.scene_for_queries(), &options, self.camera.view())
                .ok()
                .map(|view| {
                    let readers = Readers::new(self.doc.scene(), &view, snapshot.bounds());
                    (view, readers)
                });
        let request = ExportRequest { path, container, reads, replace_main, report };
        self.jobs.export_job = Some(ExportJob::start(snapshot, request));
    }

    /// The result of a finished export, in the status line and the Log.
    pub(super) fn finish_export(&mut self, path: &Path, done: ExportDone) {
        let ExportDone { summary, fidelity } = done;
        if let Some(report) = &fidelity {
            for light in &report.lights {
                self.info(format!(
                    "export: a reader of the standard values, {} alone: max {} steps, mean {:.2}",
                    light.name, light.max_steps, light.mean_steps
                ));
            }
        }
        for note in &summary.approximations {
            self.info(format!("export: {note}"));
        }
        if !summary.hidden.is_empty() {
            self.info(format!("export: left out, hidden: {}", summary.hidden.join(", ")));
        }
        let reader = fidelity.map_or_else(String::new, |r| {
            format!(
                "; a glTF reader's picture: max {} steps, mean {:.2} from this view",
                r.all.max_steps, r.all.mean_steps
            )
        });
        self.notify(format!(
            "exported {} ({} nodes, {} lights, {} meshes{reader}; {} approximations in the Log)",
            path.display(),
            summary.nodes,
            summary.lights,
            summary.meshes,
            summary.approximations.len()
        ));
    }

    /// The running export: its file, stage and fraction with a Cancel button; when it is done,
    /// its result.
    pub(super) fn export_progress(&mut self, ctx: &egui::Context) {
        let Some(job) = &self.jobs.export_job else { return };
        if let Some(outcome) = job.poll() {
            let path = job.path.clone();
            self.jobs.export_job = None;
            match outcome {
                Ok(done) => self.finish_export(&path, done),
                Err(message) => self.error(message),
            }
            return;
        }
        let (stage, fraction) = job.status();
        let window = super::dialogs::JobWindow {
            title: "Exporting",
            id: "lantern_export",
            offset: 120.0,
            cancel_hint: "Stop the export; the file being written is left as it was",
        };
        if window.show(ctx, &job.path, stage, fraction, job.started) {
            job.cancel();
        }
        // Keep polling while the worker runs.
        ctx.request_repaint_after(std::time::Duration::from_millis(50));
    }
}
