//! Model import: OBJ/MTL (through `tobj`) and glTF 2.0 (through `gltf`) into a [`Model`], a
//! plain tree of nodes with meshes, Phong materials, cameras and lights that the scene turns into
//! entities. `docs/import.md` gives every mapping rule.
//!
//! Import never trusts the file: every index is checked against what it indexes, and an error
//! names the file and the place in it (line, or mesh/primitive/accessor). What can be drawn
//! anyway (a missing MTL file, a missing texture, skins and animations) becomes a warning.

pub mod gltf;
pub mod lantern_extras;
pub mod mesh_build;
mod numbers;
mod obj;
pub use obj::MAX_MTL_MATERIALS;
mod obj_mesh;
mod obj_stream;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::assets::mesh::MeshData;
use crate::elements::{Camera, Light, PhongMaterial, Transform};

/// A node of an imported model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelNode {
    /// Stable name of the node within the model, used by scene files to refer to it.
    pub key: String,
    pub name: String,
    /// Index of the parent in [`Model::nodes`] (always earlier), `None` for a top-level node.
    pub parent: Option<usize>,
    pub transform: Transform,
    /// Index into [`Model::meshes`] and the material it is drawn with.
    pub mesh: Option<(u32, PhongMaterial)>,
    pub camera: Option<Camera>,
    pub light: Option<Light>,
    /// Its mesh casts shadows (false only where a Lantern export said so).
    pub casts_shadows: bool,
}

/// An imported model: its nodes (parents before children) and the meshes they share.
#[derive(Clone, Debug, Default)]
pub struct Model {
    pub meshes: Vec<Arc<MeshData>>,
    pub nodes: Vec<ModelNode>,
    /// What was skipped or replaced, each naming the file.
    pub warnings: Vec<String>,
    /// The file was exported by Lantern (`asset.extras.lantern`): its own camera, lights and
    /// origin, so a scene made for it adds no framing.
    pub lantern: Option<lantern_extras::AssetExtras>,
}

impl Model {
    /// Triangles drawn, every instance counted.
    pub fn triangle_count(&self) -> usize {
        self.nodes.iter().filter_map(|n| n.mesh.as_ref()).map(|(m, _)| self.meshes[*m as usize].triangle_count()).sum()
    }

    /// Each node's transform from its own frame to the model's root frame.
    pub fn root_from_node(&self) -> Vec<glam::DAffine3> {
        let mut out: Vec<glam::DAffine3> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let parent = node.parent.map_or(glam::DAffine3::IDENTITY, |p| out[p]);
            out.push(parent * node.transform.to_affine());
        }
        out
    }

    /// The box over every drawn triangle's vertices in the model's root frame.
    pub fn bounds(&self) -> Option<(glam::DVec3, glam::DVec3)> {
        let mut bounds: Option<(glam::DVec3, glam::DVec3)> = None;
        for (node, root_from_node) in self.nodes.iter().zip(self.root_from_node()) {
            let Some((mesh, _)) = &node.mesh else { continue };
            let mesh = &self.meshes[*mesh as usize];
            for &i in &mesh.indices {
                let p = root_from_node.transform_point3(glam::Vec3::from(mesh.positions[i as usize]).as_dvec3());
                bounds = Some(bounds.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))));
            }
        }
        bounds
    }
}

/// Why a model could not be imported.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{path}: cannot read the model: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{path}: unknown model format; expected a .obj, .gltf or .glb file")]
    UnknownFormat { path: PathBuf },
    /// An error at a place in the file: `place` is `:LINE` for OBJ, `: mesh 0 primitive 1 ...`
    /// for glTF, or empty.
    #[error("{path}{place}: {message}")]
    Invalid { path: PathBuf, place: String, message: String },
    /// The import was cancelled (the editor's Cancel button).
    #[error("{path}: import cancelled")]
    Cancelled { path: PathBuf },
}

/// How far an import has come, and a way to stop it, shared between the thread importing and
/// whoever shows the progress (the editor's import bar, the command line's). The importer
/// reports named stages and the fraction of the whole done, to a listener if one is given, and
/// stops at the next stage once cancelled.
#[derive(Default)]
pub struct Progress {
    stage: std::sync::Mutex<&'static str>,
    /// The fraction done, as the bits of an `f32`.
    fraction: std::sync::atomic::AtomicU32,
    cancelled: std::sync::atomic::AtomicBool,
    listener: Option<ProgressListener>,
}

/// Called with each stage and fraction an import reports, on the importing thread.
pub type ProgressListener = Box<dyn Fn(&'static str, f32) + Send + Sync>;

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (stage, fraction) = self.get();
        f.debug_struct("Progress").field("stage", &stage).field("fraction", &fraction).finish_non_exhaustive()
    }
}

impl Progress {
    /// Progress that also calls `listener` with every report.
    pub fn with_listener(listener: impl Fn(&'static str, f32) + Send + Sync + 'static) -> Self {
        Self { listener: Some(Box::new(listener)), ..Self::default() }
    }

    /// Reports `stage` and `fraction` (0 to 1); refuses to go on once cancelled.
    pub fn set(&self, path: &Path, stage: &'static str, fraction: f32) -> Result<(), ImportError> {
        if let Ok(mut s) = self.stage.lock() {
            *s = stage;
        }
        let fraction = fraction.clamp(0.0, 1.0);
        self.fraction.store(fraction.to_bits(), std::sync::atomic::Ordering::Relaxed);
        if let Some(listener) = &self.listener {
            listener(stage, fraction);
        }
        if self.is_cancelled() { Err(ImportError::Cancelled { path: path.into() }) } else { Ok(()) }
    }

    /// The stage and fraction last reported.
    pub fn get(&self) -> (&'static str, f32) {
        let stage = self.stage.lock().map_or("", |s| *s);
        (stage, f32::from_bits(self.fraction.load(std::sync::atomic::Ordering::Relaxed)))
    }

    pub fn cancel(&self) {
        self.cancelled.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl ImportError {
    fn invalid(path: &Path, place: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid { path: path.into(), place: place.into(), message: message.into() }
    }
}

/// Choices about what an import may do.
#[derive(Clone, Copy, Debug, Default)]
pub struct ImportOptions {
    /// Let a model refer to files outside its own folder (`..` or absolute paths).
    pub allow_outside_paths: bool,
}

/// Most bytes a data URI may decode to.
pub const MAX_DATA_URI_BYTES: usize = 256 << 20;

/// Whether `path` names a model file this build imports.
pub fn is_model_path(path: &Path) -> bool {
    matches!(extension(path).as_deref(), Some("obj" | "gltf" | "glb"))
}

fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// Imports the model at `path`, choosing the importer by extension.
pub fn load_model(path: &Path, options: &ImportOptions) -> Result<Model, ImportError> {
    load_model_with(path, options, &Progress::default())
}

/// [`load_model`], reporting its stages to `progress` and stopping when it is cancelled.
pub fn load_model_with(path: &Path, options: &ImportOptions, progress: &Progress) -> Result<Model, ImportError> {
    progress.set(path, "reading", 0.0)?;
    if extension(path).as_deref() == Some("obj") {
        // A large file is read in blocks, each parsed as it arrives: no copy of its whole text
        // is kept.
        let mut model = obj::load(path, obj_stream::Source::File(path), *options, progress)?;
        numbers::check(path, &mut model)?;
        fit_texture_budget(path, &mut model);
        progress.set(path, "done", 1.0)?;
        return Ok(model);
    }
    let bytes = read_limited(path).map_err(|source| ImportError::Read { path: path.into(), source })?;
    progress.set(path, "parsing", 0.1)?;
    let model = load_model_bytes_with(path, &bytes, *options, progress)?;
    progress.set(path, "done", 1.0)?;
    Ok(model)
}

/// Imports model bytes as if read from `path` (which names it and locates its other files).
pub fn load_model_bytes(path: &Path, bytes: &[u8], options: &ImportOptions) -> Result<Model, ImportError> {
    load_model_bytes_with(path, bytes, *options, &Progress::default())
}

fn load_model_bytes_with(
    path: &Path,
    bytes: &[u8],
    options: ImportOptions,
    progress: &Progress,
) -> Result<Model, ImportError> {
    let mut model = match extension(path).as_deref() {
        Some("obj") => obj::load(path, obj_stream::Source::Bytes(bytes), options, progress),
        Some("gltf" | "glb") => gltf::load(path, bytes, options, progress),
        _ => Err(ImportError::UnknownFormat { path: path.into() }),
    }?;
    numbers::check(path, &mut model)?;
    fit_texture_budget(path, &mut model);
    Ok(model)
}

/// The most decoded texels (RGBA8, mip levels included) one import keeps: 1 GiB, 48 textures of
/// 4096 x 4096 with their mips. Past it, the largest textures lose their largest mip levels,
/// with a warning, so a file of many large textures cannot take memory without bound
/// (docs/robustness.md).
pub const TEXEL_BUDGET: usize = (1 << 30) / 4;

/// Brings the model's textures within [`TEXEL_BUDGET`] (each distinct texture counted once).
fn fit_texture_budget(path: &Path, model: &mut Model) {
    let mut distinct: Vec<Arc<crate::assets::texture::TextureData>> = Vec::new();
    for (_, material) in model.nodes.iter().filter_map(|n| n.mesh.as_ref()) {
        if let Some(binding) = &material.diffuse_texture
            && !distinct.iter().any(|t| Arc::ptr_eq(t, &binding.texture))
        {
            distinct.push(binding.texture.clone());
        }
    }
    let total: usize = distinct.iter().map(|t| t.texel_count()).sum();
    if total <= TEXEL_BUDGET {
        return;
    }
    let why = format!("takes the import past its budget of {} decoded MiB for textures", (TEXEL_BUDGET * 4) >> 20);
    let (fitted, warnings) = crate::assets::texture::fit_to_texels(&distinct, TEXEL_BUDGET, &why);
    for node in &mut model.nodes {
        if let Some((_, material)) = &mut node.mesh
            && let Some(binding) = &mut material.diffuse_texture
            && let Some(i) = distinct.iter().position(|t| Arc::ptr_eq(t, &binding.texture))
        {
            binding.texture = fitted[i].clone();
        }
    }
    model.warnings.extend(warnings.into_iter().map(|w| format!("{}: {w}", path.display())));
}

/// The most bytes Lantern reads from one file (a model, a buffer, an image, a scene).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// Reads a whole file, refusing what is not a regular file (a device such as `/dev/zero`, a
/// folder, a pipe) and files over [`MAX_FILE_BYTES`], before anything is allocated for it.
pub fn read_limited(path: &Path) -> std::io::Result<Vec<u8>> {
    read_limited_as(path, crate::atomic_write::ReadAs::Asset)
}

/// [`read_limited`] of a file read as `what` (a scene file may later be saved over).
pub fn read_limited_as(path: &Path, what: crate::atomic_write::ReadAs) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let (file, len) = open_limited_as(path, what)?;
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(MAX_FILE_BYTES).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Opens a regular file of at most [`MAX_FILE_BYTES`] (see [`read_limited`]); returns it and its
/// length.
pub(crate) fn open_limited(path: &Path) -> std::io::Result<(std::fs::File, u64)> {
    open_limited_as(path, crate::atomic_write::ReadAs::Asset)
}

/// [`open_limited`], noting the file as read as `what` (`atomic_write`: never written over).
fn open_limited_as(path: &Path, what: crate::atomic_write::ReadAs) -> std::io::Result<(std::fs::File, u64)> {
    // Judged before opening: opening a pipe waits for a writer.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} bytes is more than the {MAX_FILE_BYTES} Lantern reads from a file", meta.len()),
        ));
    }
    let file = std::fs::File::open(path)?;
    crate::atomic_write::note_read(path, what);
    Ok((file, meta.len()))
}

/// Whether `reference`, a path written in a file in folder `dir`, reaches outside `dir`: it is
/// absolute, climbs with `..`, or leads through a symbolic link (to a file or a folder) to a
/// target outside. Links are judged by their canonical target, so a link inside the folder
/// cannot smuggle in a file from elsewhere; a file that does not exist is judged as written.
pub fn reference_escapes(dir: &Path, reference: &str) -> bool {
    let relative = Path::new(reference);
    let written_outside = relative.is_absolute()
        || relative
            .components()
            .any(|c| matches!(c, std::path::Component::ParentDir | std::path::Component::Prefix(_)));
    if written_outside {
        return true;
    }
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    match (std::fs::canonicalize(dir), std::fs::canonicalize(dir.join(relative))) {
        (Ok(base), Ok(target)) => !target.starts_with(base),
        _ => false,
    }
}

/// Resolves `reference`, a file a model names, against the model's folder under the rule of
/// `docs/import.md`: files outside the folder (see [`reference_escapes`]) are refused unless
/// the options allow them.
fn resolve_reference(model: &Path, reference: &str, options: ImportOptions) -> Result<PathBuf, String> {
    let dir = model.parent().unwrap_or(Path::new(""));
    if !options.allow_outside_paths && reference_escapes(dir, reference) {
        return Err(format!(
            "{reference:?} is outside the model's folder (as written, or through a symbolic link); Lantern \
             only reads files beside the model or below it"
        ));
    }
    Ok(dir.join(reference))
}
