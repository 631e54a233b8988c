//! File > Export glTF: the scene as the command line's `lantern export` writes it, with the
//! result (and what a standard reader sees differently) in the status line and the Log.

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::app::EditorState;
use crate::export::files::{check_target, inputs, missing_models};
use crate::export::gltf::{Container, export};

impl EditorState {
    /// Exports to `path` (the dialog asked before replacing it); a name without `.glb` or
    /// `.gltf` gets `.glb`. Never onto the scene's own file or a file the scene reads.
    pub fn export_gltf(&mut self, path: &Path) {
        let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let (path, chosen_as_typed) = if let Some("glb" | "gltf") = extension.as_deref() {
            (path.to_path_buf(), true)
        } else {
            let mut name = path.as_os_str().to_owned();
            name.push(".glb");
            (PathBuf::from(name), false)
        };
        let container = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf")) {
            Container::Gltf { embed: false }
        } else {
            Container::Glb
        };
        let stem = path.file_stem().map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned());
        let folder = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let reads = inputs(&mut self.doc.scene, self.doc.path.as_deref());
        let missing = missing_models(&mut self.doc.scene);
        let exported = match export(&mut self.doc.scene, &stem, container, DVec3::ZERO) {
            Ok(exported) => exported,
            Err(e) => {
                self.error(format!("{}: not exported: {e}", path.display()));
                return;
            }
        };
        let mut files = vec![(path.clone(), exported.main.as_slice())];
        files.extend(exported.beside.iter().map(|(name, bytes)| (folder.join(name), bytes.as_slice())));
        for (target, _) in &files {
            // The dialog asked about the main file as typed; a name Lantern completed, and the
            // files beside, are replaced only where they are the export's own (same stem).
            let replace = chosen_as_typed || *target != path;
            if let Err(e) = check_target(target, &reads, replace) {
                self.error(format!("not exported: {e}"));
                return;
            }
        }
        for (target, bytes) in &files {
            if let Err(e) = crate::atomic_write::write_atomic(target, bytes) {
                self.error(format!("{}: not exported: {e}", target.display()));
                return;
            }
        }
        // How far a reader of the standard values is from what the viewport shows, by the
        // reference at a small size (a fraction of a second on the default scene).
        let options = crate::scene::view::ViewOptions { hide_light_meshes: true, ..Default::default() };
        let camera = self.camera.view();
        let fidelity = crate::scene::view::SceneView::extract_through(&mut self.doc.scene, &options, camera)
            .ok()
            .map(|view| crate::export::report::fidelity(&mut self.doc.scene, &view, 160, 90));
        let summary = &exported.summary;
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
        if !missing.is_empty() {
            self.warn(format!("export: left out, their models are missing: {}", missing.join(", ")));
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
}
