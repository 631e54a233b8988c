//! The files an export touches: what the scene reads (never a target), the entities whose
//! models are missing, and the check every target passes before anything is written.

use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

use crate::assets::mesh::MeshKey;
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
