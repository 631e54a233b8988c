//! The files an export touches: what the scene reads (never a target), the entities whose
//! models are missing, the check every target passes before anything is written, and the
//! writing itself.

use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

use super::gltf::{ExportOutput, ExportProgress};
use crate::assets::library::MeshKey;
use crate::scene::{MeshComponent, Scene};

/// Every file the run read that exists: the scene, its models and their textures (canonical
/// paths).
pub fn inputs(scene: &mut Scene, scene_path: Option<&Path>) -> Vec<PathBuf> {
    let mut out: HashSet<PathBuf> = HashSet::new();
    if let Some(path) = scene_path {
        out.insert(path.to_path_buf());
    }
    let mut query = scene.world.query::<(&MeshComponent, Option<&crate::elements::PhongMaterial>)>();
    for (mesh, material) in query.iter(&scene.world) {
        if let MeshKey::Model { model, .. } = &mesh.0 {
            out.insert(model.to_path_buf());
        }
        if let Some(texture) = material.and_then(|m| m.diffuse_texture.as_ref()) {
            // A scene's texture by its path in the file; a model's by its label, where that is
            // its path.
            out.insert(PathBuf::from(&texture.texture.label));
            if let (Some(written), Some(scene)) = (&texture.path, scene_path) {
                out.insert(scene.parent().unwrap_or(Path::new(".")).join(written));
            }
        }
    }
    out.into_iter().filter_map(|p| fs::canonicalize(&p).ok()).collect()
}

/// Entities whose model file is missing (drawn as placeholders), by name.
pub fn missing_models(scene: &mut Scene) -> Vec<String> {
    let mut query = scene.world.query::<(&MeshComponent, Option<&crate::scene::Name>)>();
    let mut out: Vec<String> = query
        .iter(&scene.world)
        .filter(|(mesh, _)| mesh.0 == MeshKey::Placeholder)
        .map(|(_, name)| name.map_or_else(|| "an entity".to_owned(), |n| n.0.clone()))
        .collect();
    out.sort();
    out
}

/// Refuses a target that is a file the run reads (through links and hard links), that is not a
/// regular file, or that exists without `force`.
pub fn check_target(path: &Path, inputs: &[PathBuf], force: bool) -> Result<(), String> {
    // What every write of this run refuses: a file it read, anything but a regular file.
    crate::atomic_write::check_output(path)?;
    let Ok(metadata) = fs::metadata(path) else { return Ok(()) };
    if !metadata.is_file() {
        return Err(format!("{}: exists and is not a regular file; choose another output", path.display()));
    }
    if let Ok(canonical) = fs::canonicalize(path)
        && inputs.iter().any(|input| *input == canonical || same_file(input, &canonical))
    {
        return Err(format!(
            "{}: is a file this export reads (the scene, a model or a texture); choose another output",
            path.display()
        ));
    }
    if !force {
        return Err(format!(
            "{}: already exists; pass --force to replace it, or choose another output",
            path.display()
        ));
    }
    Ok(())
}

/// Whether two paths are one file (hard links included).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        if let (Ok(a), Ok(b)) = (fs::metadata(a), fs::metadata(b)) {
            return a.dev() == b.dev() && a.ino() == b.ino();
        }
    }
    let _ = (a, b);
    false
}

/// Where each file of `output` goes: the main one to `main`, the others into its folder.
pub fn targets(output: &ExportOutput, main: &Path) -> Vec<PathBuf> {
    let folder = main.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    output.files.iter().map(|file| file.name.as_ref().map_or_else(|| main.to_path_buf(), |n| folder.join(n))).collect()
}

/// Writes every file of `output` (to [`targets`]), each atomically, the main file last so a
/// reader never finds it before what it refers to; `progress` gets the fraction of all bytes
/// written (as 0.1 to 1, after the layout's 0 to 0.1). Stops, leaving the file being written
/// as it was, when `progress` says so.
pub fn write_files(output: &ExportOutput, main: &Path, progress: ExportProgress<'_>) -> Result<(), String> {
    let targets = targets(output, main);
    let total = output.total_len().max(1) as f64;
    let mut done = 0u64;
    let order = (1..output.files.len()).chain([0]);
    for i in order {
        let (file, path) = (&output.files[i], &targets[i]);
        let mut last_report = 0;
        crate::atomic_write::write_atomic_with(path, &mut |out| {
            file.write_to(out, &mut |at| {
                // A report every 4 MiB is plenty for a bar.
                if at - last_report < 1 << 22 && at != file.len() {
                    return Ok(());
                }
                last_report = at;
                let fraction = 0.1 + 0.9 * (done + at) as f64 / total;
                if progress("writing", fraction as f32) {
                    Ok(())
                } else {
                    Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "cancelled"))
                }
            })
        })
        .map_err(|e| format!("{}: cannot write it: {e}", path.display()))?;
        done += file.len();
    }
    Ok(())
}
