//! Imported models inside a scene: a root entity that names the model file, and one entity per
//! model node below it, each remembering the values it was imported with so that a scene file
//! stores only what the user changed.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy_ecs::prelude::*;

use super::components::{
    EntityId, GlobalTransform, MeshComponent, Name, PhongMaterial, SceneWarnings, TextureBinding, Transform,
};
use crate::assets::library::{MeshKey, MeshLibrary};
use crate::assets::texture::TextureData;
use crate::import::{ImportOptions, Model, Progress, load_model_with};

/// The root entity of an imported model.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct ModelRoot {
    /// The path as the scene file writes it: relative to the scene's folder.
    pub path: String,
    /// The file it was loaded from; the key of its meshes in the [`MeshLibrary`].
    pub resolved: Arc<Path>,
    /// Every node key the model had when it was loaded, with the index of its parent node
    /// (empty when the file is missing).
    pub keys: Vec<(String, Option<usize>)>,
    /// Nodes the user deleted (with their subtrees), kept when the model changes or goes missing.
    pub deleted: Vec<String>,
    /// Node `i` has entity id `first_id + i` unless the scene file says otherwise.
    pub first_id: u64,
    /// Why the model could not be loaded; the scene keeps everything else and a placeholder.
    pub missing: Option<String>,
}

/// The values a model node was imported with.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeBase {
    pub name: String,
    pub transform: Transform,
    pub material: Option<PhongMaterial>,
}

/// Which of a model node's values the scene file overrides.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeOverride {
    pub name: Option<String>,
    pub transform: Option<Transform>,
    pub material: Option<PhongMaterial>,
}

/// An entity made from a node of the model under entity `root`.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct ModelNodeOf {
    pub root: u64,
    pub key: String,
    /// The node's values in the model; `None` when the node is no longer in the model (the
    /// entity then keeps what the scene file said, and saving writes it back).
    pub base: Option<NodeBase>,
    /// What the scene file overrode when it was loaded, written back for a missing node.
    pub loaded_override: NodeOverride,
}

/// Loads the files a scene refers to, each once, and collects warnings.
pub struct LoadContext {
    /// The scene file's folder: model and texture paths are relative to it.
    pub base_dir: PathBuf,
    pub import: ImportOptions,
    pub warnings: Vec<String>,
    models: HashMap<PathBuf, Result<Arc<Model>, String>>,
    textures: HashMap<PathBuf, Option<Arc<TextureData>>>,
    /// Paths refused by [`LoadContext::refuse_outside`], as the scene file writes them.
    pub refused: Vec<String>,
    /// Folders whose files a scene may name from outside its own folder: the editor's user
    /// imported from or saved to them (canonical paths).
    pub trusted: Vec<PathBuf>,
    /// Told of each model import's stage and fraction, by file (a command's progress bar).
    pub import_progress: Option<ImportListener>,
}

/// Called with a model's path, the import's stage and its fraction done.
pub type ImportListener = Arc<dyn Fn(&Path, &'static str, f32) + Send + Sync>;

impl LoadContext {
    pub fn new(base_dir: impl Into<PathBuf>) -> Self {
        Self {
            base_dir: base_dir.into(),
            import: ImportOptions::default(),
            warnings: Vec::new(),
            models: HashMap::new(),
            textures: HashMap::new(),
            refused: Vec::new(),
            trusted: Vec::new(),
            import_progress: None,
        }
    }

    /// Where a path written in the scene file points.
    pub fn resolve(&self, path: &str) -> PathBuf {
        let path = Path::new(path);
        let joined = if path.is_absolute() { path.to_path_buf() } else { self.base_dir.join(path) };
        std::fs::canonicalize(&joined).unwrap_or(joined)
    }

    /// Why the scene may not read `written` (a path as the scene file writes it): it is
    /// absolute, climbs out of the scene's folder with `..`, or leads out of it through a
    /// symbolic link, and the import options do not allow that (see `docs/robustness.md`). The refusal is also kept in [`LoadContext::refused`].
    pub fn refuse_outside(&mut self, written: &str) -> Option<String> {
        let escapes = crate::import::reference_escapes(&self.base_dir, written);
        if !escapes || self.import.allow_outside_paths || self.is_trusted(written) {
            return None;
        }
        self.refused.push(written.to_owned());
        Some(format!(
            "{written:?} is outside the scene's folder (as written, or through a symbolic link), so it is not read; open the scene allowing files \
             outside its folder (`--allow-outside-paths`, or the editor's question) to read it"
        ))
    }

    /// Whether `written` resolves into one of the trusted folders.
    pub fn is_trusted(&self, written: &str) -> bool {
        let resolved = self.resolve(written);
        self.trusted.iter().any(|dir| resolved.starts_with(dir))
    }

    /// The model at `resolved` (written as `written` in the scene file), imported once; its
    /// warnings go to the context's list. A model supplied with [`LoadContext::preload`] (one
    /// the user chose) is always allowed.
    pub fn model_at(&mut self, written: &str, resolved: &Path) -> Result<Arc<Model>, String> {
        if let Some(loaded) = self.models.get(resolved) {
            return loaded.clone();
        }
        if let Some(refusal) = self.refuse_outside(written) {
            return Err(refusal);
        }
        self.model(resolved)
    }

    /// The model at `resolved`, imported once; its warnings go to the context's list.
    pub fn model(&mut self, resolved: &Path) -> Result<Arc<Model>, String> {
        if let Some(loaded) = self.models.get(resolved) {
            return loaded.clone();
        }
        let progress = match &self.import_progress {
            Some(listener) => {
                let (listener, path) = (listener.clone(), resolved.to_path_buf());
                Progress::with_listener(move |stage, fraction| listener(&path, stage, fraction))
            }
            None => Progress::default(),
        };
        let loaded = load_model_with(resolved, &self.import, &progress).map(Arc::new).map_err(|e| e.to_string());
        if let Ok(model) = &loaded {
            self.warnings.extend(model.warnings.iter().cloned());
        }
        self.models.insert(resolved.to_path_buf(), loaded.clone());
        loaded
    }

    /// Supplies an already imported model, so it is not read again.
    pub fn preload(&mut self, resolved: PathBuf, model: Arc<Model>) {
        self.warnings.extend(model.warnings.iter().cloned());
        self.models.insert(resolved, Ok(model));
    }

    /// The texture a scene file names, or `None` with a warning.
    pub fn texture(&mut self, path: &str) -> Option<Arc<TextureData>> {
        if let Some(refusal) = self.refuse_outside(path) {
            self.warnings.push(format!("texture: {refusal}; drawn without it"));
            return None;
        }
        let resolved = self.resolve(path);
        if let Some(t) = self.textures.get(&resolved) {
            return t.clone();
        }
        let loaded = crate::import::read_limited(&resolved)
            .map_err(|e| e.to_string())
            .and_then(|bytes| TextureData::decode(&bytes, path.to_owned()).map_err(|e| e.to_string()));
        let texture = match loaded {
            Ok(t) => Some(Arc::new(t)),
            Err(message) => {
                self.warnings.push(format!("{}: texture: {message}; drawn without it", resolved.display()));
                None
            }
        };
        self.textures.insert(resolved, texture.clone());
        texture
    }
}

/// Builds the entities of `model` under `root`. Nodes in `deleted` (and their subtrees) are
/// left out; `overrides` (by node key) set ids and changed values; other nodes get the id
/// `id_of(node index)`. Returns the entity of each node key made.
#[expect(clippy::too_many_arguments, reason = "one call site, each argument a distinct input")]
#[expect(clippy::implicit_hasher, reason = "one call site, with the standard hasher")]
pub fn instantiate(
    world: &mut World,
    root: Entity,
    root_id: u64,
    resolved: &Arc<Path>,
    model: &Model,
    deleted: &[String],
    overrides: &HashMap<String, (u64, NodeOverride)>,
    id_of: &mut dyn FnMut(usize) -> u64,
) -> HashMap<String, Entity> {
    register_meshes(world, resolved, model);
    let deleted: HashSet<&str> = deleted.iter().map(String::as_str).collect();
    let mut made: Vec<Option<Entity>> = Vec::with_capacity(model.nodes.len());
    let mut by_key = HashMap::new();
    for (index, node) in model.nodes.iter().enumerate() {
        let parent = match node.parent {
            Some(p) => made[p],
            None => Some(root),
        };
        let Some(parent) = parent.filter(|_| !deleted.contains(node.key.as_str())) else {
            made.push(None);
            continue;
        };
        let (id, change) = overrides.get(&node.key).cloned().unwrap_or_else(|| (id_of(index), NodeOverride::default()));
        let base = NodeBase {
            name: node.name.clone(),
            transform: node.transform,
            material: node.mesh.as_ref().map(|(_, m)| m.clone()),
        };
        let mut entity = world.spawn((
            EntityId(id),
            Name(change.name.clone().unwrap_or_else(|| base.name.clone())),
            change.transform.unwrap_or(base.transform),
            GlobalTransform::default(),
            ChildOf(parent),
        ));
        if let Some((mesh, material)) = &node.mesh {
            entity.insert((
                MeshComponent(MeshKey::Model { model: resolved.clone(), index: *mesh }),
                change.material.clone().map_or_else(|| material.clone(), |m| keep_model_texture(m, material)),
            ));
        }
        if let Some(camera) = node.camera {
            entity.insert(camera);
        }
        if let Some(light) = node.light {
            entity.insert(light);
        }
        if !node.casts_shadows && node.mesh.is_some() {
            entity.insert(super::CastsNoShadows);
        }
        entity.insert(ModelNodeOf { root: root_id, key: node.key.clone(), base: Some(base), loaded_override: change });
        made.push(Some(entity.id()));
        by_key.insert(node.key.clone(), entity.id());
    }
    by_key
}

/// Puts the meshes of `model` (loaded from `resolved`) in the world's [`MeshLibrary`], replacing
/// any it had from that file.
pub fn register_meshes(world: &mut World, resolved: &Arc<Path>, model: &Model) {
    let mut library = world.resource_mut::<MeshLibrary>();
    library.remove_model(resolved);
    for (index, mesh) in model.meshes.iter().enumerate() {
        library.insert(MeshKey::Model { model: resolved.clone(), index: index as u32 }, mesh.clone());
    }
}

/// A material override from the scene file keeps the model's texture unless it names its own.
fn keep_model_texture(mut changed: PhongMaterial, model: &PhongMaterial) -> PhongMaterial {
    if changed.diffuse_texture.is_none() {
        changed.diffuse_texture.clone_from(&model.diffuse_texture);
    }
    changed
}

/// Spawns a stand-in for a node the scene file mentions but the model no longer has: an empty
/// entity under the root with the file's values, so children the user added keep their parent.
pub fn spawn_missing_node(
    world: &mut World,
    root: Entity,
    root_id: u64,
    key: &str,
    id: u64,
    change: NodeOverride,
) -> Entity {
    let mut entity = world.spawn((
        EntityId(id),
        Name(change.name.clone().unwrap_or_else(|| format!("{key} (missing)"))),
        change.transform.unwrap_or_default(),
        GlobalTransform::default(),
        ChildOf(root),
    ));
    if let Some(material) = &change.material {
        entity.insert(material.clone());
    }
    entity.insert(ModelNodeOf { root: root_id, key: key.to_owned(), base: None, loaded_override: change });
    entity.id()
}

/// What the scene file should store for a model node entity: the values that differ from the
/// model's, or for a missing node the values the file had (updated to the current ones).
pub fn node_override(
    node: &ModelNodeOf,
    name: &str,
    transform: &Transform,
    material: Option<&PhongMaterial>,
) -> NodeOverride {
    if let Some(base) = &node.base {
        NodeOverride {
            name: (name != base.name).then(|| name.to_owned()),
            transform: (*transform != base.transform).then_some(*transform),
            material: material.filter(|m| Some(*m) != base.material.as_ref()).map(|m| without_model_texture(m, base)),
        }
    } else {
        let kept = &node.loaded_override;
        NodeOverride {
            name: kept.name.as_ref().map(|_| name.to_owned()),
            transform: kept.transform.map(|_| *transform),
            material: kept.material.as_ref().and(material).cloned(),
        }
    }
}

fn without_model_texture(material: &PhongMaterial, base: &NodeBase) -> PhongMaterial {
    let mut m = material.clone();
    let model_texture = base.material.as_ref().and_then(|b| b.diffuse_texture.as_ref());
    if m.diffuse_texture.as_ref().is_some_and(|t: &TextureBinding| t.path.is_none())
        || m.diffuse_texture.as_ref() == model_texture
    {
        m.diffuse_texture = None;
    }
    m
}

/// Records a warning on the scene.
pub fn warn(world: &mut World, message: String) {
    tracing::warn!("{message}");
    world.get_resource_or_insert_with(SceneWarnings::default).0.push(message);
}
