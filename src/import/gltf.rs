//! glTF 2.0 import (`.gltf` with external or data-URI buffers, `.glb`): the default scene's node
//! tree, meshes shared between nodes, metallic-roughness materials mapped to Phong, base-colour
//! textures, cameras and `KHR_lights_punctual` lights.
//!
//! The `gltf` crate parses and validates the JSON; it does not check that accessors fit their
//! buffers or that indices fit their vertices, so this module checks both before reading.

use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::sync::Arc;

use base64::Engine as _;
use glam::{DQuat, DVec2, DVec3, Vec3};

use super::Progress;
use super::lantern_extras::{
    self, AssetExtras, LightExtras, MaterialExtras, MeshExtras, NodeExtras, StandardLight, StandardMaterial,
    StandardNode,
};
use super::{ImportError, ImportOptions, MAX_DATA_URI_BYTES, Model, ModelNode, resolve_reference};
use crate::assets::mesh::MeshData;
use crate::assets::texture::{Filter, Sampler, TextureData, UvTransform, Wrap};
use crate::elements::{Attenuation, Camera, Light, LightKind, PhongMaterial, Projection, TextureBinding, Transform};

/// Most triangles a model may draw, every node's mesh counted (docs/robustness.md).
pub const MAX_MODEL_TRIANGLES: u64 = 100_000_000;
/// Most nodes a glTF file may have.
pub const MAX_MODEL_NODES: usize = 1_000_000;

/// Bytes an accessor without a bufferView may always declare, however small the file's buffers.
const VIEWLESS_ACCESSOR_MIN_BYTES: usize = 1 << 20;

/// Ambient reflectance as a fraction of the base colour (glTF has no ambient term).
pub const AMBIENT_FRACTION: f64 = 0.1;
/// Spot light exponent rule: the factor `(-L.d)^f` is this at the middle of the glTF cone edge.
pub const SPOT_FACTOR_AT_MID_EDGE: f64 = 0.5;

struct Loader<'a> {
    path: &'a Path,
    progress: &'a Progress,
    options: ImportOptions,
    document: gltf::Document,
    buffers: Vec<Arc<[u8]>>,
    /// Each file (or data URI) read, by what it is: read once however many buffers or images
    /// name it.
    read: std::cell::RefCell<HashMap<String, Arc<[u8]>>>,
    /// Decoded images by index, or why one could not be.
    textures: HashMap<usize, Result<Arc<TextureData>, String>>,
    failed_textures_warned: HashSet<usize>,
    warnings: Vec<String>,
}

pub(super) fn load(
    path: &Path,
    bytes: &[u8],
    options: ImportOptions,
    progress: &Progress,
) -> Result<Model, ImportError> {
    let describe = |e: gltf::Error| ImportError::invalid(path, "", describe_gltf_error(&e));
    // gltf subtracts the 12-byte header from the declared length without checking it.
    if bytes.starts_with(b"glTF") {
        let declared = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        if declared.is_none_or(|length| length < 12 || length > bytes.len()) {
            return Err(ImportError::invalid(
                path,
                ": GLB header",
                match declared {
                    Some(length) => {
                        format!("declares {length} bytes, but the file has {} (at least 12 are needed)", bytes.len())
                    }
                    None => format!("is cut short: the file has {} bytes, and the header needs 12", bytes.len()),
                },
            ));
        }
    }
    // gltf's own validation indexes a primitive's POSITION accessor before checking that it
    // exists (a panic on a bad index): those indices are checked here first.
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(describe)?;
    let accessors = unchecked.document.accessors().len();
    for mesh in unchecked.document.as_json().meshes.iter().enumerate() {
        for (p, primitive) in mesh.1.primitives.iter().enumerate() {
            if let Some((semantic, index)) = primitive.attributes.iter().find(|(_, i)| i.value() >= accessors) {
                return Err(ImportError::invalid(
                    path,
                    format!(": mesh {} primitive {p}", mesh.0),
                    format!(
                        "attribute {semantic:?} refers to accessor {}, but the file has {accessors}",
                        index.value()
                    ),
                ));
            }
        }
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(describe)?;
    let gltf::Gltf { document, blob } = gltf;
    progress.set(path, "reading buffers", 0.2)?;
    let mut loader = Loader {
        path,
        progress,
        options,
        document,
        buffers: Vec::new(),
        read: std::cell::RefCell::new(HashMap::new()),
        textures: HashMap::new(),
        failed_textures_warned: HashSet::new(),
        warnings: Vec::new(),
    };
    loader.load_buffers(blob)?;
    loader.check_views()?;
    progress.set(path, "meshes and textures", 0.3)?;
    loader.build()
}

fn describe_gltf_error(error: &gltf::Error) -> String {
    match error {
        gltf::Error::Validation(errors) => {
            let list: Vec<String> = errors.iter().take(5).map(|(path, e)| format!("{path}: {e}")).collect();
            format!("invalid glTF: {}", list.join("; "))
        }
        other => format!("not a readable glTF file: {other}"),
    }
}

/// The bytes of a `data:` URI, refusing anything over [`MAX_DATA_URI_BYTES`].
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let (header, data) = uri.split_once(',').ok_or("a data URI without a comma")?;
    if !header.ends_with(";base64") {
        return Err("a data URI that is not base64".into());
    }
    if data.len() / 4 * 3 > MAX_DATA_URI_BYTES {
        return Err(format!("a data URI of about {} bytes; the limit is {MAX_DATA_URI_BYTES}", data.len() / 4 * 3));
    }
    base64::engine::general_purpose::STANDARD.decode(data.trim()).map_err(|e| format!("bad base64 in a data URI: {e}"))
}

impl Loader<'_> {
    fn fail(&self, place: impl std::fmt::Display, message: impl Into<String>) -> ImportError {
        ImportError::invalid(self.path, format!(": {place}"), message)
    }

    /// The bytes `uri` names, read (or decoded) once: a second buffer or image naming the same
    /// file or data shares them.
    fn read_uri(&self, uri: &str) -> Result<Arc<[u8]>, String> {
        let key = uri_key(self.path, uri, self.options)?;
        if let Some(bytes) = self.read.borrow().get(&key) {
            return Ok(bytes.clone());
        }
        let bytes: Arc<[u8]> = if uri.starts_with("data:") {
            decode_data_uri(uri)?.into()
        } else {
            let decoded = percent_encoding::percent_decode_str(uri).decode_utf8_lossy();
            let file = resolve_reference(self.path, &decoded, self.options)?;
            super::read_limited(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?.into()
        };
        self.read.borrow_mut().insert(key, bytes.clone());
        Ok(bytes)
    }

    /// What image `index` is decoded from, so images of one source decode once: its file (or
    /// data URI), or its buffer view.
    fn image_key(&self, index: usize) -> Option<String> {
        let json = self.document.as_json().images.get(index)?;
        match (&json.buffer_view, &json.uri) {
            (Some(view), _) => Some(format!("view {}", view.value())),
            (None, Some(uri)) => uri_key(self.path, uri, self.options).ok(),
            (None, None) => None,
        }
    }

    fn load_buffers(&mut self, mut blob: Option<Vec<u8>>) -> Result<(), ImportError> {
        for buffer in self.document.buffers() {
            let place = format!("buffer {}", buffer.index());
            let data: Arc<[u8]> = match buffer.source() {
                gltf::buffer::Source::Bin => blob
                    .take()
                    .ok_or_else(|| self.fail(&place, "refers to the GLB binary chunk, which is missing"))?
                    .into(),
                gltf::buffer::Source::Uri(uri) => self.read_uri(uri).map_err(|m| self.fail(&place, m))?,
            };
            if data.len() < buffer.length() {
                return Err(self.fail(place, format!("declares {} bytes but holds {}", buffer.length(), data.len())));
            }
            self.buffers.push(data);
        }
        Ok(())
    }

    fn check_views(&self) -> Result<(), ImportError> {
        for view in self.document.views() {
            let length = self.buffers[view.buffer().index()].len();
            if view.offset().checked_add(view.length()).is_none_or(|end| end > length) {
                return Err(self.fail(
                    format!("bufferView {}", view.index()),
                    format!(
                        "bytes {}..{} lie outside buffer {} of {length} bytes",
                        view.offset(),
                        view.offset().saturating_add(view.length()),
                        view.buffer().index()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that every element of `accessor` lies inside its buffer view, or, without one,
    /// that the file's buffers could hold it.
    fn check_accessor(&self, accessor: &gltf::Accessor, place: &str) -> Result<(), ImportError> {
        let place = format!("{place} accessor {}", accessor.index());
        // The specification requires at least one element (gltf's readers subtract one).
        if accessor.count() == 0 || accessor.sparse().is_some_and(|s| s.count() == 0) {
            return Err(self.fail(place, "has count 0; an accessor has at least one element"));
        }
        let element = accessor.size();
        let fits = |view: &gltf::buffer::View, offset: usize, count: usize, element: usize| {
            let stride = view.stride().unwrap_or(element).max(element);
            count == 0
                || stride
                    .checked_mul(count - 1)
                    .and_then(|s| s.checked_add(offset))
                    .and_then(|s| s.checked_add(element))
                    .is_some_and(|end| end <= view.length())
        };
        if let Some(view) = accessor.view()
            && let Some(stride) = view.stride()
            && stride < element
        {
            return Err(self.fail(
                place,
                format!("bufferView {} has byteStride {stride}, less than its {element}-byte elements", view.index()),
            ));
        }
        if let Some(view) = accessor.view()
            && !fits(&view, accessor.offset(), accessor.count(), element)
        {
            return Err(self.fail(
                place,
                format!(
                    "{} elements of {element} bytes from offset {} do not fit bufferView {} of {} bytes",
                    accessor.count(),
                    accessor.offset(),
                    view.index(),
                    view.length()
                ),
            ));
        }
        // Without a bufferView the elements are zeros (with any sparse ones replaced) that gltf
        // allocates from the declared count: bounded by what the file's buffers hold, so a file
        // of a few bytes cannot ask for gigabytes.
        if accessor.view().is_none() {
            let backed = self.buffers.iter().map(|b| b.len()).sum::<usize>().max(VIEWLESS_ACCESSOR_MIN_BYTES);
            if accessor.count().checked_mul(element).is_none_or(|bytes| bytes > backed) {
                return Err(self.fail(
                    place,
                    format!(
                        "declares {} elements of {element} bytes with no bufferView, more than the {backed} bytes \
                         the file's buffers hold",
                        accessor.count()
                    ),
                ));
            }
        }
        if let Some(sparse) = accessor.sparse() {
            let count = sparse.count();
            let index_size = sparse.indices().index_type().size();
            if !fits(&sparse.indices().view(), sparse.indices().offset(), count, index_size)
                || !fits(&sparse.values().view(), sparse.values().offset(), count, element)
            {
                return Err(self.fail(place, "its sparse indices or values do not fit their buffer views"));
            }
        }
        Ok(())
    }

    /// The accessor has a type the specification allows for its use (`None`: indices). gltf's
    /// readers assume it does (a panic otherwise), so this is checked before reading.
    fn check_type(
        &self,
        accessor: &gltf::Accessor,
        semantic: Option<&gltf::Semantic>,
        place: &str,
    ) -> Result<(), ImportError> {
        use gltf::Semantic as S;
        use gltf::accessor::{DataType as D, Dimensions as N};
        let (n, d, normalized) = (accessor.dimensions(), accessor.data_type(), accessor.normalized());
        let ok = match semantic {
            None => n == N::Scalar && matches!(d, D::U8 | D::U16 | D::U32),
            Some(S::Positions | S::Normals) => n == N::Vec3 && d == D::F32,
            Some(S::Tangents) => n == N::Vec4 && d == D::F32,
            Some(S::TexCoords(_)) => n == N::Vec2 && (d == D::F32 || (normalized && matches!(d, D::U8 | D::U16))),
            Some(S::Colors(_)) => {
                matches!(n, N::Vec3 | N::Vec4) && (d == D::F32 || (normalized && matches!(d, D::U8 | D::U16)))
            }
            // Joints and weights are not read (skins stay in the rest pose).
            Some(_) => true,
        };
        if ok {
            return Ok(());
        }
        let what = semantic.map_or_else(|| "indices".to_owned(), |s| format!("{s:?}"));
        Err(self.fail(
            format!("{place} accessor {}", accessor.index()),
            format!("{what} cannot be {n:?} of {d:?}{}", if normalized { " (normalized)" } else { "" }),
        ))
    }

    /// Refuses, before any node is built, a file whose nodes would draw more than
    /// [`MAX_MODEL_TRIANGLES`] (every node with a mesh counted, from the accessors' declared
    /// counts) or that has more than [`MAX_MODEL_NODES`] nodes: a few megabytes of nodes sharing
    /// one mesh can otherwise ask for billions of triangles.
    fn check_size(&self) -> Result<(), ImportError> {
        let nodes = self.document.nodes().len();
        if nodes > MAX_MODEL_NODES {
            return Err(
                self.fail("nodes", format!("the file has {nodes} nodes; Lantern imports at most {MAX_MODEL_NODES}"))
            );
        }
        let per_mesh: Vec<u64> = self
            .document
            .meshes()
            .map(|mesh| {
                mesh.primitives()
                    .filter(|p| p.mode() == gltf::mesh::Mode::Triangles)
                    .map(|p| {
                        let Some(accessor) = p.indices().or_else(|| p.get(&gltf::Semantic::Positions)) else {
                            return Ok(0);
                        };
                        // A count its data cannot hold is reported as such, naming the accessor.
                        self.check_accessor(&accessor, &format!("mesh {} primitive {}", mesh.index(), p.index()))?;
                        Ok(accessor.count() as u64 / 3)
                    })
                    .sum::<Result<u64, ImportError>>()
            })
            .collect::<Result<_, _>>()?;
        let drawn: u64 = self.document.nodes().filter_map(|n| n.mesh()).map(|m| per_mesh[m.index()]).sum();
        if drawn > MAX_MODEL_TRIANGLES {
            let instances = self.document.nodes().filter(|n| n.mesh().is_some()).count();
            return Err(self.fail(
                "nodes",
                format!(
                    "{instances} nodes draw {drawn} triangles in all (meshes counted once per node); Lantern \
                     imports at most {MAX_MODEL_TRIANGLES}"
                ),
            ));
        }
        Ok(())
    }

    fn build(mut self) -> Result<Model, ImportError> {
        self.check_size()?;
        self.decode_textures();
        let mut model = Model::default();
        let document = self.document.clone();
        model.lantern = self.lantern_asset();
        let from_lantern = model.lantern.is_some();
        // Mesh index -> (first model mesh, material per primitive) so nodes share meshes.
        let mut meshes: HashMap<usize, Vec<(u32, PhongMaterial)>> = HashMap::new();
        let scene = document.default_scene().or_else(|| document.scenes().next());
        let Some(scene) = scene else {
            self.warnings.push(format!("{}: the file has no scene; nothing to draw", self.path.display()));
            model.warnings = self.warnings;
            return Ok(model);
        };
        if document.scenes().len() > 1 {
            self.warnings.push(format!(
                "{}: {} scenes; imported scene {} (the default)",
                self.path.display(),
                document.scenes().len(),
                scene.index()
            ));
        }
        let mut visited = HashSet::new();
        let mut stack: Vec<(gltf::Node, Option<usize>)> = scene.nodes().map(|n| (n, None)).collect();
        stack.reverse();
        let node_count = document.nodes().len().max(1) as f32;
        while let Some((node, parent)) = stack.pop() {
            self.progress.set(self.path, "meshes and textures", 0.3 + 0.7 * visited.len() as f32 / node_count)?;
            if !visited.insert(node.index()) {
                return Err(self.fail(
                    format!("node {}", node.index()),
                    "appears twice in the scene's hierarchy; a node may have one parent only",
                ));
            }
            let index = model.nodes.len();
            let transform = self.node_transform(&node);
            let name = node_name(&node, from_lantern);
            let key = format!("node{}", node.index());
            let node_extras = if from_lantern {
                lantern_extras::read::<NodeExtras>(node.extras().as_ref().map(|raw| raw.get())).and_then(Result::ok)
            } else {
                None
            };
            let light = node.light().map(|l| self.light(&l, from_lantern));
            let (transform, camera) = self.exact_node(&node, &name, transform, node_extras.as_ref());
            let mut this = ModelNode {
                key: key.clone(),
                name: name.clone(),
                parent,
                transform,
                mesh: None,
                camera,
                light,
                casts_shadows: node_extras.is_none_or(|x| x.casts_shadows),
            };
            let mut primitive_nodes = Vec::new();
            if let Some(mesh) = node.mesh() {
                if let std::collections::hash_map::Entry::Vacant(slot) = meshes.entry(mesh.index()) {
                    slot.insert(self.mesh(&mesh, &mut model)?);
                }
                let parts = &meshes[&mesh.index()];
                match parts.as_slice() {
                    [single] => this.mesh = Some(single.clone()),
                    parts => {
                        for (p, part) in parts.iter().enumerate() {
                            primitive_nodes.push(ModelNode {
                                key: format!("{key}/p{p}"),
                                name: format!("{name} primitive {p}"),
                                parent: Some(index),
                                transform: Transform::IDENTITY,
                                mesh: Some(part.clone()),
                                camera: None,
                                light: None,
                                casts_shadows: this.casts_shadows,
                            });
                        }
                    }
                }
            }
            model.nodes.push(this);
            model.nodes.extend(primitive_nodes);
            for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((child, Some(index)));
            }
        }
        let path = self.path.display();
        if document.skins().len() > 0 {
            self.warnings
                .push(format!("{path}: {} skins: drawn in the rest pose, not animated", document.skins().len()));
        }
        if document.animations().len() > 0 {
            self.warnings.push(format!("{path}: {} animations: not played", document.animations().len()));
        }
        model.warnings = self.warnings;
        Ok(model)
    }

    /// A node's transform as translation, rotation and scale; where its matrix is not one (it
    /// shears, or is singular), the decomposition the gltf crate gives, with a warning.
    fn node_transform(&mut self, node: &gltf::Node) -> Transform {
        let (t, r, s) = node.transform().decomposed();
        self.warn_if_not_trs(node, (t, r, s));
        let rotation = DQuat::from_xyzw(r[0].into(), r[1].into(), r[2].into(), r[3].into());
        Transform {
            translation: Vec3::from(t).as_dvec3(),
            rotation: if rotation.length_squared() > 1e-24 { rotation.normalize() } else { DQuat::IDENTITY },
            scale: Vec3::from(s).as_dvec3(),
        }
    }

    fn warn_if_not_trs(&mut self, node: &gltf::Node, (t, r, s): ([f32; 3], [f32; 4], [f32; 3])) {
        let gltf::scene::Transform::Matrix { matrix } = node.transform() else { return };
        let given = glam::Mat4::from_cols_array_2d(&matrix);
        let rebuilt = glam::Mat4::from_scale_rotation_translation(
            Vec3::from(s),
            glam::Quat::from_array(r).normalize(),
            Vec3::from(t),
        );
        let size = given.to_cols_array().iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-30);
        let off = (given - rebuilt).to_cols_array().iter().fold(0.0f32, |m, v| m.max(v.abs()));
        // NaN (a singular matrix's decomposition) counts as off.
        if off.is_nan() || off > 1e-4 * size {
            self.warnings.push(format!(
                "{}: node {}: its matrix is not a translation, rotation and scale (it shears, or is singular); \
                 drawn by its nearest decomposition, off by up to {off:.3e} in a matrix entry",
                self.path.display(),
                node.index()
            ));
        }
    }

    /// A node's transform and camera: the exact ones of `extras.lantern` while the standard
    /// values are still those Lantern wrote beside them, else the standard ones (`transform`
    /// as read) and a warning.
    fn exact_node(
        &mut self,
        node: &gltf::Node,
        name: &str,
        transform: Transform,
        extras: Option<&NodeExtras>,
    ) -> (Transform, Option<Camera>) {
        let standard_camera = node.camera().map(|c| camera(&c));
        let Some(exact) = extras.and_then(|x| x.exact.as_ref()) else { return (transform, standard_camera) };
        if exact.digest != lantern_extras::node_digest(&standard_node(node)) {
            self.warnings.push(format!(
                "{}: node {} ({name}): its transform or camera changed since Lantern wrote it; read by its standard values",
                self.path.display(),
                node.index()
            ));
            return (transform, standard_camera);
        }
        match exact.transform().and_then(|t| Ok((t, exact.camera()?))) {
            Ok((exact_transform, exact_camera)) => (exact_transform, exact_camera.or(standard_camera)),
            Err(e) => {
                self.warnings.push(format!(
                    "{}: node {}: extras.lantern: {e}; read by its standard values",
                    self.path.display(),
                    node.index()
                ));
                (transform, standard_camera)
            }
        }
    }

    /// `asset.extras.lantern`: whether Lantern wrote the file, in a format this build reads.
    fn lantern_asset(&mut self) -> Option<AssetExtras> {
        let asset_extras = self.document.as_json().asset.extras.as_ref().map(|raw| raw.get());
        match lantern_extras::read::<AssetExtras>(asset_extras) {
            Some(Ok(asset)) if asset.format == lantern_extras::FORMAT => Some(asset),
            Some(Ok(asset)) => {
                self.warnings.push(format!(
                    "{}: written by a Lantern of another format ({}); read by its standard values",
                    self.path.display(),
                    asset.format
                ));
                None
            }
            Some(Err(e)) => {
                self.warnings
                    .push(format!("{}: asset.extras.lantern: {e}; read by its standard values", self.path.display()));
                None
            }
            None => None,
        }
    }

    /// Builds every drawable primitive of `mesh` into `model.meshes`.
    fn mesh(&mut self, mesh: &gltf::Mesh, model: &mut Model) -> Result<Vec<(u32, PhongMaterial)>, ImportError> {
        let mut parts = Vec::new();
        for primitive in mesh.primitives() {
            let place = format!("mesh {} primitive {}", mesh.index(), primitive.index());
            let Some(mut data) = self.primitive(&primitive, &place)? else {
                continue;
            };
            if model.lantern.is_some()
                && let Some(Ok(extras)) =
                    lantern_extras::read::<MeshExtras>(mesh.extras().as_ref().map(|raw| raw.get()))
                && (extras.vertices, extras.indices) == (data.positions.len(), data.indices.len())
            {
                // Lantern's own primitives are closed without being closed surfaces by topology.
                data.closed = extras.closed;
            }
            // Without a material, Lantern's default (grey, plastic) rather than glTF's default
            // (white metal), which the Phong model would draw nearly black.
            let gltf_material = primitive.material();
            let material = if gltf_material.index().is_none() {
                PhongMaterial::default()
            } else {
                self.material(&gltf_material, &place)
            };
            let index = model.meshes.len() as u32;
            model.meshes.push(Arc::new(data));
            parts.push((index, material));
        }
        Ok(parts)
    }

    fn primitive(&mut self, primitive: &gltf::Primitive, place: &str) -> Result<Option<MeshData>, ImportError> {
        use gltf::mesh::Mode;
        let mode = primitive.mode();
        if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            self.warnings
                .push(format!("{}: {place}: {mode:?} skipped; Lantern draws only triangles", self.path.display()));
            return Ok(None);
        }
        for (semantic, accessor) in primitive.attributes() {
            self.check_accessor(&accessor, place)?;
            self.check_type(&accessor, Some(&semantic), place)?;
        }
        if let Some(indices) = primitive.indices() {
            self.check_accessor(&indices, place)?;
            self.check_type(&indices, None, place)?;
        }
        if primitive.morph_targets().len() > 0 {
            self.warnings.push(format!(
                "{}: {place}: {} morph targets ignored; the base shape is drawn",
                self.path.display(),
                primitive.morph_targets().len()
            ));
        }
        let buffers = &self.buffers;
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|b| &b[..]));
        let position_accessor =
            primitive.get(&gltf::Semantic::Positions).ok_or_else(|| self.fail(place, "has no POSITION attribute"))?;
        let positions: Vec<[f32; 3]> = reader
            .read_positions()
            .ok_or_else(|| self.fail(format!("{place} accessor {}", position_accessor.index()), "cannot be read"))?
            .collect();
        let count = positions.len();
        let read_or_fail = |semantic: gltf::Semantic, len: usize| -> Result<(), ImportError> {
            if let Some(a) = primitive.get(&semantic)
                && len != count
            {
                return Err(self.fail(
                    format!("{place} accessor {}", a.index()),
                    format!("{semantic:?} has {len} elements but POSITION has {count}"),
                ));
            }
            Ok(())
        };
        let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
        let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
        let colors: Option<Vec<[f32; 3]>> = reader.read_colors(0).map(|c| c.into_rgb_f32().collect());
        read_or_fail(gltf::Semantic::Normals, normals.as_ref().map_or(count, Vec::len))?;
        read_or_fail(gltf::Semantic::TexCoords(0), uvs.as_ref().map_or(count, Vec::len))?;
        read_or_fail(gltf::Semantic::Colors(0), colors.as_ref().map_or(count, Vec::len))?;

        let indices: Vec<u32> = match primitive.indices() {
            Some(accessor) => {
                let read: Vec<u32> = reader
                    .read_indices()
                    .ok_or_else(|| self.fail(format!("{place} accessor {}", accessor.index()), "cannot be read"))?
                    .into_u32()
                    .collect();
                if let Some((at, bad)) = read.iter().enumerate().find(|(_, i)| **i as usize >= count) {
                    return Err(self.fail(
                        format!("{place} accessor {}", accessor.index()),
                        format!("index {bad} at position {at} is out of range for {count} vertices"),
                    ));
                }
                read
            }
            None => (0..count as u32).collect(),
        };
        let triangles: Vec<u32> = match mode {
            Mode::TriangleStrip => (2..indices.len())
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [indices[i - 2], indices[i - 1], indices[i]]
                    } else {
                        [indices[i - 1], indices[i - 2], indices[i]]
                    }
                })
                .collect(),
            Mode::TriangleFan => (2..indices.len()).flat_map(|i| [indices[0], indices[i - 1], indices[i]]).collect(),
            _ => indices[..indices.len() / 3 * 3].to_vec(),
        };
        let mut mesh = MeshData {
            positions,
            normals: normals.clone().unwrap_or_default(),
            uvs: uvs.unwrap_or_default(),
            colors: colors.unwrap_or_default(),
            indices: triangles,
            closed: false,
        };
        let repaired = super::mesh_build::repair_normals(&mut mesh);
        if repaired > 0 {
            self.warnings.push(format!(
                "{}: {place}: {repaired} vertices have zero-length or non-finite normals; the normal of their \
                 faces is used",
                self.path.display()
            ));
        }
        if normals.is_none() {
            // The glTF specification: without normals, use flat normals.
            mesh = mesh.to_flat();
        }
        mesh.closed = mesh.is_closed_surface();
        Ok(Some(mesh))
    }

    /// Metallic-roughness to Phong, by the rule in `docs/import.md`.
    fn material(&mut self, material: &gltf::Material, place: &str) -> PhongMaterial {
        let pbr = material.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let base = DVec3::new(r.into(), g.into(), b.into()).max(DVec3::ZERO);
        let metallic = f64::from(pbr.metallic_factor()).clamp(0.0, 1.0);
        let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
        let emissive_strength = f64::from(material.emissive_strength().unwrap_or(1.0));
        let emissive = Vec3::from(material.emissive_factor()).as_dvec3() * emissive_strength;
        let diffuse_texture = pbr.base_color_texture().and_then(|info| self.texture_binding(&info, place));
        if material.alpha_mode() != gltf::material::AlphaMode::Opaque {
            self.warnings.push(format!(
                "{}: {place}: alpha mode {:?} drawn opaque",
                self.path.display(),
                material.alpha_mode()
            ));
        }
        if let Some(extras) = lantern_extras::read::<MaterialExtras>(material.extras().as_ref().map(|raw| raw.get())) {
            let what = format!("{}: {place}: material {:?}", self.path.display(), material.name().unwrap_or(""));
            match extras {
                Ok(extras) if extras.digest == lantern_extras::material_digest(&standard_material(material)) => {
                    match extras.material(diffuse_texture.clone()) {
                        Ok(exact) => return exact,
                        Err(e) => {
                            self.warnings
                                .push(format!("{what}: extras.lantern: {e}; derived from its standard values"));
                        }
                    }
                }
                Ok(_) => self.warnings.push(format!(
                    "{what}: its standard values changed since Lantern wrote it: derived from them, not restored"
                )),
                Err(e) => self.warnings.push(format!("{what}: extras.lantern: {e}; derived from its standard values")),
            }
        }
        PhongMaterial {
            ambient: base * AMBIENT_FRACTION,
            diffuse: base * (1.0 - metallic),
            specular: DVec3::splat(0.04).lerp(base, metallic),
            shininess: shininess_from_roughness(roughness),
            emissive: emissive.max(DVec3::ZERO),
            diffuse_texture,
        }
    }

    /// A `KHR_lights_punctual` light: exactly as Lantern wrote it where the file says so and
    /// its standard values are still those (`lantern_extras`), else by the rule of
    /// [`light`].
    fn light(&mut self, gltf_light: &gltf::khr_lights_punctual::Light, from_lantern: bool) -> Light {
        if from_lantern
            && let Some(extras) = lantern_extras::read::<LightExtras>(gltf_light.extras().as_ref().map(|raw| raw.get()))
        {
            let what = format!("{}: light {:?}", self.path.display(), gltf_light.name().unwrap_or(""));
            match extras.map(|x| (lantern_extras::light_digest(&standard_light(gltf_light)) == x.digest, x.light())) {
                Ok((true, Ok(exact))) => return exact,
                Ok((false, _)) => self.warnings.push(format!(
                    "{what}: its standard values changed since Lantern wrote it: derived from them, not restored"
                )),
                Ok((true, Err(e))) | Err(e) => {
                    self.warnings.push(format!("{what}: extras.lantern: {e}; derived from its standard values"));
                }
            }
        }
        light(gltf_light)
    }

    /// Decodes, in parallel, every image a drawn primitive's material uses as its base colour
    /// (the only texture the Phong model reads), before the nodes are built.
    fn decode_textures(&mut self) {
        use rayon::prelude::*;
        let mut used: Vec<usize> = self
            .document
            .nodes()
            .filter_map(|n| n.mesh())
            .flat_map(|m| m.primitives().collect::<Vec<_>>())
            .filter(|p| {
                use gltf::mesh::Mode;
                matches!(p.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)
            })
            .filter_map(|p| p.material().pbr_metallic_roughness().base_color_texture())
            .map(|info| info.texture().source().index())
            .collect();
        used.sort_unstable();
        used.dedup();
        // One decode per source: images naming the same file, data or buffer view share it.
        let mut first_of: HashMap<String, usize> = HashMap::new();
        let mut same_as: Vec<(usize, usize)> = Vec::new();
        let mut distinct = Vec::new();
        for index in used {
            let key = self.image_key(index);
            if let Some(&first) = key.as_ref().and_then(|k| first_of.get(k)) {
                same_as.push((index, first));
                continue;
            }
            if let Some(key) = key {
                first_of.insert(key, index);
            }
            distinct.push(index);
        }
        let sources: Vec<ImageSource> =
            distinct.into_iter().map(|index| (index, self.image_bytes(index), self.image_label(index))).collect();
        let decoded: Vec<(usize, Result<Arc<TextureData>, String>)> = sources
            .into_par_iter()
            .map(|(index, bytes, label)| {
                let data = bytes.and_then(|b| TextureData::decode(&b, label).map_err(|e| e.to_string()));
                (index, data.map(Arc::new))
            })
            .collect();
        self.textures.extend(decoded);
        for (index, first) in same_as {
            let shared = self.textures[&first].clone();
            self.textures.insert(index, shared);
        }
    }

    fn image_label(&self, index: usize) -> String {
        let image = self.document.images().nth(index);
        image.and_then(|i| i.name().map(str::to_owned)).unwrap_or_else(|| format!("image {index}"))
    }

    /// The encoded bytes of image `index`, from its buffer view or its URI.
    fn image_bytes(&self, index: usize) -> Result<Arc<[u8]>, String> {
        let Some(image) = self.document.images().nth(index) else {
            return Err(format!("image {index} does not exist"));
        };
        // `Image::source` unwraps what the specification requires (a mimeType with a
        // bufferView, else a uri); a file without them would panic there.
        let json = &self.document.as_json().images[index];
        let well_formed = match &json.buffer_view {
            Some(view) => json.mime_type.is_some() && view.value() < self.document.views().len(),
            None => json.uri.is_some(),
        };
        if !well_formed {
            return Err("needs a uri, or a bufferView with a mimeType".to_owned());
        }
        match image.source() {
            gltf::image::Source::View { view, .. } => {
                let start = view.offset();
                Ok(self.buffers[view.buffer().index()][start..start + view.length()].into())
            }
            gltf::image::Source::Uri { uri, .. } => self.read_uri(uri),
        }
    }

    fn texture_binding(&mut self, info: &gltf::texture::Info, place: &str) -> Option<TextureBinding> {
        let texture = info.texture();
        let image = texture.source();
        if !self.textures.contains_key(&image.index()) {
            let data = self.image_bytes(image.index()).and_then(|b| {
                TextureData::decode(&b, self.image_label(image.index())).map(Arc::new).map_err(|e| e.to_string())
            });
            self.textures.insert(image.index(), data);
        }
        let texture_data = match &self.textures[&image.index()] {
            Ok(data) => data.clone(),
            Err(message) => {
                // Warned once, at the first primitive that uses it.
                if self.failed_textures_warned.insert(image.index()) {
                    self.warnings.push(format!(
                        "{}: {place}: image {}: {message}; drawn without the texture",
                        self.path.display(),
                        image.index()
                    ));
                }
                return None;
            }
        };
        let mut tex_coord = info.tex_coord();
        let mut uv_transform = UvTransform::default();
        if let Some(t) = info.texture_transform() {
            let [ox, oy] = t.offset();
            let [sx, sy] = t.scale();
            uv_transform = UvTransform::from_offset_rotation_scale(
                DVec2::new(ox.into(), oy.into()),
                t.rotation().into(),
                DVec2::new(sx.into(), sy.into()),
            );
            tex_coord = t.tex_coord().unwrap_or(tex_coord);
        }
        if tex_coord != 0 {
            self.warnings.push(format!(
                "{}: {place}: texture uses TEXCOORD_{tex_coord}; Lantern reads TEXCOORD_0",
                self.path.display()
            ));
        }
        Some(TextureBinding { texture: texture_data, path: None, sampler: sampler(&texture.sampler()), uv_transform })
    }
}

/// The Phong exponent with the highlight width of GGX roughness `r`: Blinn-Phong's
/// `2 / alpha^2 - 2` with `alpha = r^2`, divided by 4 because `R.e` spreads twice the angle
/// of `N.H`, clamped to [1, 10000].
pub fn shininess_from_roughness(roughness: f64) -> f64 {
    let alpha = (roughness * roughness).max(1e-4);
    ((2.0 / (alpha * alpha) - 2.0) / 4.0).clamp(1.0, 1e4)
}

fn sampler(s: &gltf::texture::Sampler) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::Repeat => Wrap::Repeat,
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min, mipmap) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler { wrap_u: wrap(s.wrap_s()), wrap_v: wrap(s.wrap_t()), mag, min, mipmap }
}

fn camera(camera: &gltf::Camera) -> Camera {
    let projection = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => Projection::Perspective {
            fov_y_deg: f64::from(p.yfov()).to_degrees().clamp(1e-3, 179.0),
            near: f64::from(p.znear()).max(1e-6),
        },
        gltf::camera::Projection::Orthographic(o) => {
            let near = f64::from(o.znear());
            Projection::Orthographic {
                height: (2.0 * f64::from(o.ymag())).abs().max(1e-6),
                near,
                far: f64::from(o.zfar()).max(near + 1e-6),
            }
        }
    };
    Camera { projection }
}

/// A node's name; one without is "Node N", except where Lantern wrote it (an entity without a
/// name).
fn node_name(node: &gltf::Node, from_lantern: bool) -> String {
    match node.name() {
        Some(name) => name.to_owned(),
        None if from_lantern => String::new(),
        None => format!("Node {}", node.index()),
    }
}

/// A node's standard values as `lantern_extras` digests them.
fn standard_node(node: &gltf::Node) -> StandardNode {
    let (translation, rotation, scale) = node.transform().decomposed();
    let camera = match node.camera().as_ref().map(gltf::Camera::projection) {
        Some(gltf::camera::Projection::Perspective(p)) => vec![p.yfov(), p.znear()],
        Some(gltf::camera::Projection::Orthographic(o)) => vec![o.xmag(), o.ymag(), o.znear(), o.zfar()],
        None => Vec::new(),
    };
    StandardNode { translation, rotation, scale, camera }
}

/// A material's standard values as `lantern_extras` digests them.
fn standard_material(material: &gltf::Material) -> StandardMaterial {
    let pbr = material.pbr_metallic_roughness();
    let specular = material.specular();
    StandardMaterial {
        base_color: pbr.base_color_factor(),
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        emissive: material.emissive_factor(),
        emissive_strength: material.emissive_strength().unwrap_or(1.0),
        specular: specular.as_ref().map_or(1.0, gltf::material::Specular::specular_factor),
        specular_color: specular.as_ref().map_or([1.0; 3], gltf::material::Specular::specular_color_factor),
        has_texture: pbr.base_color_texture().is_some(),
    }
}

/// A light's standard values as `lantern_extras` digests them.
fn standard_light(light: &gltf::khr_lights_punctual::Light) -> StandardLight {
    use gltf::khr_lights_punctual::Kind;
    let (kind, cones) = match light.kind() {
        Kind::Directional => ("directional", [0.0; 2]),
        Kind::Point => ("point", [0.0; 2]),
        Kind::Spot { inner_cone_angle, outer_cone_angle } => ("spot", [inner_cone_angle, outer_cone_angle]),
    };
    StandardLight { kind, color: light.color(), intensity: light.intensity(), range: light.range(), cones }
}

fn light(light: &gltf::khr_lights_punctual::Light) -> Light {
    use gltf::khr_lights_punctual::Kind;
    // A physically based reader's Lambertian diffuse is `base / pi` times the irradiance, where
    // Phong's is `k_d` times it: `c_l = colour x intensity / pi` lights a surface as such a
    // reader does (and is the inverse of the export's `intensity = pi c_l`, docs/export.md).
    let color = Vec3::from(light.color()).as_dvec3().max(DVec3::ZERO) * f64::from(light.intensity()).max(0.0)
        / std::f64::consts::PI;
    // Inverse-square falloff as glTF asks, with k_c = 1 keeping the light finite at distance 0.
    let attenuation = Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 };
    match light.kind() {
        Kind::Directional => Light {
            kind: LightKind::Directional,
            color,
            intensity: 1.0,
            attenuation: Attenuation::NONE,
            shadows: false,
            muted: false,
        },
        Kind::Point => {
            Light { kind: LightKind::Point, color, intensity: 1.0, attenuation, shadows: false, muted: false }
        }
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            let (cutoff_deg, exponent) = spot_from_cones(inner_cone_angle.into(), outer_cone_angle.into());
            Light {
                kind: LightKind::Spot { cutoff_deg, exponent },
                color,
                intensity: 1.0,
                attenuation,
                shadows: false,
                muted: false,
            }
        }
    }
}

/// glTF's inner and outer cone angles (radians) to cutoff (degrees) and exponent: the cutoff
/// is the outer angle; the exponent makes `cos(angle)^f` equal [`SPOT_FACTOR_AT_MID_EDGE`]
/// halfway between inner and outer.
pub fn spot_from_cones(inner_rad: f64, outer_rad: f64) -> (f64, f64) {
    let outer = outer_rad.clamp(1e-4, std::f64::consts::FRAC_PI_2);
    let inner = inner_rad.clamp(0.0, outer);
    let mid_cos = f64::midpoint(inner, outer).cos();
    let exponent = if mid_cos < 1.0 { SPOT_FACTOR_AT_MID_EDGE.ln() / mid_cos.ln() } else { 0.0 };
    (outer.to_degrees(), exponent.clamp(0.0, 1e4))
}

/// An image to decode: its index, its bytes (or why there are none) and its label.
type ImageSource = (usize, Result<Arc<[u8]>, String>, String);

/// What a URI names, as a key: a file by its canonical path (so two spellings of one file are
/// one), a data URI by its text.
fn uri_key(model: &Path, uri: &str, options: ImportOptions) -> Result<String, String> {
    if uri.starts_with("data:") {
        return Ok(uri.to_owned());
    }
    let decoded = percent_encoding::percent_decode_str(uri).decode_utf8_lossy();
    let file = resolve_reference(model, &decoded, options)?;
    Ok(format!("file {}", std::fs::canonicalize(&file).unwrap_or(file).display()))
}
