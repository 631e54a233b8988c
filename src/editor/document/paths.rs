//! Paths in a document: model paths rebased when the scene file moves, the models outside its
//! folder, and the folder a scene file's paths are relative to.

use super::super::edit::Property;
use super::super::edit_ops::Op;
use crate::scene::SceneFile;
use crate::scene::components::{EntityId, PhongMaterial};
use crate::scene::model::ModelRoot;
use std::path::{Path, PathBuf};

use super::Document;

impl Document {
    /// Rewrites the paths the live scene and the history hold.
    pub(super) fn rebase_live(&mut self, rebase: &dyn Fn(&mut String)) {
        let world = &mut self.scene.world;
        for mut root in world.query::<&mut ModelRoot>().iter_mut(world) {
            rebase(&mut root.path);
        }
        for mut material in world.query::<&mut PhongMaterial>().iter_mut(world) {
            if material.diffuse_texture.as_ref().is_some_and(|t| t.path.is_some()) {
                let texture = material.diffuse_texture.as_mut().and_then(|t| t.path.as_mut());
                if let Some(p) = texture {
                    rebase(p);
                }
            }
        }
        let texture = |m: &mut PhongMaterial| {
            if let Some(p) = m.diffuse_texture.as_mut().and_then(|t| t.path.as_mut()) {
                rebase(p);
            }
        };
        for op in self.history.ops_mut() {
            match op {
                Op::Set { value: Property::Material(m), .. } => texture(m),
                Op::Spawn(records) => {
                    for r in records {
                        if let Some(root) = &mut r.model_root {
                            rebase(&mut root.path);
                        }
                        if let Some(m) = &mut r.material {
                            texture(m);
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// Model roots whose file is outside the scene's folder (`..` or absolute): id and path.
    pub fn models_outside(&mut self) -> Vec<(u64, String)> {
        let world = &mut self.scene.world;
        let mut out: Vec<(u64, String)> = world
            .query::<(&EntityId, &ModelRoot)>()
            .iter(world)
            .filter(|(_, root)| {
                let p = Path::new(&root.path);
                p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir))
            })
            .map(|(id, root)| (id.0, root.path.clone()))
            .collect();
        out.sort();
        out
    }
}

/// A function rewriting a path relative to `from` to one relative to `to`.
pub(super) fn rebaser(from: &Path, to: &Path) -> impl Fn(&mut String) + use<> {
    let (from, to) = (from.to_path_buf(), canonical(to));
    move |path: &mut String| {
        let absolute = canonical(&from.join(&*path));
        if let Some(relative) = pathdiff::diff_paths(&absolute, &to) {
            *path = relative.to_string_lossy().replace('\\', "/");
        }
    }
}

/// Rewrites the model and texture paths of `file`.
pub(super) fn rebase_file(file: &mut SceneFile, rebase: &dyn Fn(&mut String)) {
    for entity in &mut file.entities {
        if let Some(model) = &mut entity.model {
            rebase(&mut model.path);
            for node in &mut model.nodes {
                if let Some(texture) = node.material.as_mut().and_then(|m| m.diffuse_texture.as_mut()) {
                    rebase(texture);
                }
            }
        }
        if let Some(texture) = entity.material.as_mut().and_then(|m| m.diffuse_texture.as_mut()) {
            rebase(texture);
        }
    }
}

pub(super) fn current_dir() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

pub fn folder_of(path: &Path) -> PathBuf {
    path.parent().filter(|p| !p.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

pub(super) fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}
