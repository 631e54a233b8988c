//! A scene as glTF 2.0: the hierarchy as nodes (TRS), one glTF mesh per shared mesh and
//! material (instancing kept), Phong materials as metallic-roughness with
//! `KHR_materials_specular`, base-colour textures as PNG, cameras, and lights through
//! `KHR_lights_punctual`, each light, material and node carrying `extras.lantern` so Lantern
//! reads its own files back without loss. The JSON is written with `serde_json`; the
//! standard values follow `export::mapping`.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::sync::Arc;

use base64::Engine as _;
use bevy_ecs::prelude::*;
use glam::DVec3;
use serde_json::{Value, json};

use super::binary::{Binary, Part};
use super::mapping::{self, DistanceSpan};
use crate::assets::library::{MeshKey, MeshLibrary};
use crate::assets::mesh::MeshData;
use crate::assets::texture::{Filter, Sampler, TextureData, Wrap};
use crate::elements::{Camera, Light, PhongMaterial, Projection, Transform};
use crate::import::lantern_extras::{
    self, AssetExtras, ExactNode, LightExtras, MaterialExtras, MeshExtras, NodeExtras, StandardLight, StandardMaterial,
    StandardNode,
};
use crate::scene::{CastsNoShadows, EntityId, GlobalTransform, Hidden, MeshComponent, Name, Scene};

/// How the file holds its data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// One binary `.glb`: JSON, then every buffer and image in one chunk.
    Glb,
    /// A `.gltf` JSON file, its buffer and images written beside it (`embed`: as data URIs in
    /// the JSON instead).
    Gltf { embed: bool },
}

/// What an export wrote and what it could not say exactly.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ExportSummary {
    pub nodes: usize,
    pub meshes: usize,
    pub materials: usize,
    pub textures: usize,
    pub lights: usize,
    pub cameras: usize,
    /// Triangles drawn, every instance counted.
    pub triangles: u64,
    /// Bytes of vertex and index data written (each shared mesh once).
    pub geometry_bytes: u64,
    /// Hidden entities left out (with what is under them), by name.
    pub hidden: Vec<String>,
    /// What a standard reader will see differently, one line each, naming the light or material.
    pub approximations: Vec<String>,
}

/// The files of an export, laid out but not yet written: the main one first, then those
/// beside it for a `.gltf` (its buffer and images). Mesh data is written straight from the
/// scene's meshes when a file is written ([`ExportFile::write_to`]).
#[derive(Clone, Debug)]
pub struct ExportOutput {
    pub files: Vec<ExportFile>,
    pub summary: ExportSummary,
}

/// One file of an export.
#[derive(Clone, Debug)]
pub struct ExportFile {
    /// Its name beside the main file; `None` for the main file (named by the caller).
    pub name: Option<String>,
    contents: Contents,
}

#[derive(Clone, Debug)]
enum Contents {
    Bytes(Arc<[u8]>),
    /// A `.glb`: its JSON chunk (padded) and its binary chunk.
    Glb {
        json: Vec<u8>,
        bin: Binary,
    },
    /// A `.gltf`'s buffer file.
    Bin(Binary),
}

impl ExportFile {
    /// Its length in bytes.
    pub fn len(&self) -> u64 {
        match &self.contents {
            Contents::Bytes(bytes) => bytes.len() as u64,
            Contents::Glb { json, bin } => glb_len(json.len() as u64, bin.len()),
            Contents::Bin(bin) => bin.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the file to `out`, calling `written` with the bytes done so far now and then (an
    /// error from it stops the write).
    pub fn write_to(&self, out: &mut dyn Write, written: &mut dyn FnMut(u64) -> io::Result<()>) -> io::Result<()> {
        match &self.contents {
            Contents::Bytes(bytes) => {
                out.write_all(bytes)?;
                written(bytes.len() as u64)
            }
            Contents::Glb { json, bin } => {
                let total = u32::try_from(self.len()).map_err(|_| io::Error::other("a .glb holds at most 4 GiB"))?;
                out.write_all(b"glTF")?;
                out.write_all(&2u32.to_le_bytes())?;
                out.write_all(&total.to_le_bytes())?;
                out.write_all(&(json.len() as u32).to_le_bytes())?;
                out.write_all(b"JSON")?;
                out.write_all(json)?;
                let head = 20 + json.len() as u64;
                written(head)?;
                if !bin.is_empty() {
                    out.write_all(&(bin.len() as u32).to_le_bytes())?;
                    out.write_all(b"BIN\0")?;
                    bin.write_to(out, &mut |at| written(head + 8 + at))?;
                }
                Ok(())
            }
            Contents::Bin(bin) => bin.write_to(out, written),
        }
    }

    /// The file's bytes in memory (tests, and readers that want them there).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.len() as usize);
        self.write_to(&mut out, &mut |_| Ok(())).expect("writing to memory does not fail");
        out
    }
}

impl ExportOutput {
    /// The main file's bytes.
    pub fn main_bytes(&self) -> Vec<u8> {
        self.files[0].to_bytes()
    }

    /// The files beside the main one: their names and bytes.
    pub fn beside_bytes(&self) -> Vec<(String, Vec<u8>)> {
        self.files[1..].iter().map(|f| (f.name.clone().unwrap_or_default(), f.to_bytes())).collect()
    }

    /// The bytes of every file together.
    pub fn total_len(&self) -> u64 {
        self.files.iter().map(ExportFile::len).sum()
    }
}

/// A `.glb`'s length: header, JSON chunk, binary chunk (none when empty).
fn glb_len(json: u64, bin: u64) -> u64 {
    12 + 8 + json + if bin == 0 { 0 } else { 8 + bin }
}

/// Why a scene could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("the scene's data is {bytes} bytes; a .glb holds at most 4 GiB (export as .gltf)")]
    TooLarge { bytes: u64 },
    #[error("texture {label}: cannot encode it as PNG: {message}")]
    Texture { label: String, message: String },
    #[error("cancelled")]
    Cancelled,
}

/// Called with the stage and the fraction done (0 to 1); `false` stops the export.
pub type ExportProgress<'a> = &'a (dyn Fn(&'static str, f32) -> bool + Sync);

/// What an export reads of a scene, taken at once so the file can be built and written on
/// another thread while the scene goes on changing: the entities, their meshes (shared, not
/// copied) and the scene's settings.
pub struct ExportSnapshot {
    entities: Vec<EntityData>,
    order: Vec<(usize, Option<usize>)>,
    hidden: Vec<String>,
    meshes: Vec<Option<Arc<MeshData>>>,
    /// The world box over every exported mesh.
    bounds: Option<(DVec3, DVec3)>,
    active_camera: Option<String>,
    settings: Option<Value>,
}

/// One entity as read from the world.
struct EntityData {
    entity: Entity,
    id: u64,
    /// Its name, or "Entity ID" for messages where it has none.
    name: String,
    /// Whether it has a name (a node without one is written without one).
    named: bool,
    transform: Transform,
    world_from_local: glam::DAffine3,
    parent: Option<Entity>,
    hidden: bool,
    mesh: Option<(MeshKey, PhongMaterial)>,
    casts_shadows: bool,
    light: Option<Light>,
    camera: Option<Camera>,
}

/// Exports `scene` (its world transforms brought up to date first). `stem` names the files
/// written beside a `.gltf` (`STEM.bin`, `STEM_N.png`); `origin` is subtracted from the top-level
/// nodes' translations (and recorded in `asset.extras.lantern`).
pub fn export(scene: &mut Scene, stem: &str, container: Container, origin: DVec3) -> Result<ExportOutput, ExportError> {
    ExportSnapshot::take(scene).build(stem, container, origin, &|_, _| true)
}

impl ExportSnapshot {
    /// Reads `scene` (its world transforms brought up to date first).
    pub fn take(scene: &mut Scene) -> Self {
        scene.update();
        let entities = read_entities(&mut scene.world);
        let (order, hidden) = exported_order(&entities);
        let meshes = meshes_of(&scene.world, &order, &entities);
        let bounds = lit_bounds(&order, &entities, &meshes);
        let settings = serde_json::to_value(scene.settings()).ok();
        Self {
            entities,
            order,
            hidden,
            meshes,
            bounds,
            active_camera: scene.settings().active_camera.clone(),
            settings,
        }
    }

    /// The world box over every mesh the export writes (hidden ones left out).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        self.bounds
    }

    /// Lays out the files (see [`export`]), reporting to `progress` as it goes.
    pub fn build(
        &self,
        stem: &str,
        container: Container,
        origin: DVec3,
        progress: ExportProgress<'_>,
    ) -> Result<ExportOutput, ExportError> {
        let Self { entities, order, hidden, meshes, bounds: span_bounds, active_camera, settings } = self;
        let span_bounds = *span_bounds;
        let mut writer = Writer::new(container, stem);
        writer.summary.hidden.clone_from(hidden);
        let mut nodes: Vec<Value> = Vec::with_capacity(order.len());
        let mut roots = Vec::new();
        let mut node_children: Vec<Vec<usize>> = vec![Vec::new(); order.len()];
        for (node, &(i, parent)) in order.iter().enumerate() {
            if node % 64 == 0 && !progress("laying out", node as f32 / order.len() as f32 * 0.1) {
                return Err(ExportError::Cancelled);
            }
            let e = &entities[i];
            match parent {
                Some(p) => node_children[p].push(node),
                None => roots.push(node),
            }
            let mut translation = e.transform.translation;
            if parent.is_none() {
                translation -= origin;
            }
            let mut value = if e.named { json!({ "name": e.name }) } else { json!({}) };
            let object = value.as_object_mut().expect("an object");
            if translation != DVec3::ZERO {
                object.insert("translation".into(), f32s(translation.to_array()));
            }
            let q = e.transform.rotation;
            if q != glam::DQuat::IDENTITY {
                let q = q.normalize();
                object.insert("rotation".into(), f32s([q.x, q.y, q.z, q.w]));
            }
            if e.transform.scale != DVec3::ONE {
                object.insert("scale".into(), f32s(e.transform.scale.to_array()));
            }
            if let (Some((key, material)), Some(mesh)) = (&e.mesh, &meshes[node]) {
                let gltf_mesh = writer.mesh(key, mesh, material, &e.name)?;
                object.insert("mesh".into(), json!(gltf_mesh));
                writer.summary.triangles += mesh.triangle_count() as u64;
            }
            if let Some(camera) = &e.camera {
                object.insert("camera".into(), json!(writer.camera(camera, &e.name)));
            }
            if let Some(light) = &e.light {
                let span = span_bounds.map(|(lo, hi)| distance_span(e.world_from_local.translation, lo, hi));
                let index = writer.light(light, &e.name, span);
                object.insert("extensions".into(), json!({ "KHR_lights_punctual": { "light": index } }));
            }
            let relative = Transform { translation, ..e.transform };
            let exact = exact_node(&relative, e.camera.as_ref());
            let extras = NodeExtras { id: e.id, casts_shadows: e.casts_shadows, exact };
            object.insert("extras".into(), json!({ "lantern": extras }));
            nodes.push(value);
        }
        for (node, list) in node_children.into_iter().enumerate() {
            if !list.is_empty() {
                nodes[node].as_object_mut().expect("an object").insert("children".into(), json!(list));
            }
        }
        writer.summary.nodes = nodes.len();
        if let Some(note) = precision_note(order, entities, origin, span_bounds) {
            writer.summary.approximations.push(note);
        }
        let asset = AssetExtras {
            format: lantern_extras::FORMAT,
            active_camera: active_camera.clone(),
            origin: origin.to_array(),
            settings: settings.clone(),
        };
        writer.finish(&nodes, &roots, &asset, progress)
    }
}

/// The world box over every mesh an export of `scene` would write (hidden ones left out).
pub fn drawn_bounds(scene: &mut Scene) -> Option<(DVec3, DVec3)> {
    ExportSnapshot::take(scene).bounds()
}

/// The entities an export writes, depth first with parents before children (each with the
/// index of its parent's node), and the names of the hidden ones left out: a hidden entity
/// takes its subtree with it.
fn exported_order(entities: &[EntityData]) -> (Vec<(usize, Option<usize>)>, Vec<String>) {
    let by_entity: HashMap<Entity, usize> = entities.iter().enumerate().map(|(i, e)| (e.entity, i)).collect();
    let mut children: HashMap<Option<Entity>, Vec<usize>> = HashMap::new();
    for (i, e) in entities.iter().enumerate() {
        let parent = e.parent.filter(|p| by_entity.contains_key(p));
        children.entry(parent).or_default().push(i);
    }
    for list in children.values_mut() {
        list.sort_by_key(|&i| entities[i].id);
    }
    let mut order: Vec<(usize, Option<usize>)> = Vec::new();
    let mut hidden = Vec::new();
    let mut stack: Vec<(usize, Option<usize>)> =
        children.get(&None).into_iter().flatten().rev().map(|&i| (i, None)).collect();
    while let Some((i, parent_node)) = stack.pop() {
        let e = &entities[i];
        if e.hidden {
            hidden.push(e.name.clone());
            continue;
        }
        let node = order.len();
        order.push((i, parent_node));
        for &child in children.get(&Some(e.entity)).into_iter().flatten().rev() {
            stack.push((child, Some(node)));
        }
    }
    (order, hidden)
}

/// Each exported node's mesh (none for a missing model's placeholder).
fn meshes_of(world: &World, order: &[(usize, Option<usize>)], entities: &[EntityData]) -> Vec<Option<Arc<MeshData>>> {
    let library = world.resource::<MeshLibrary>();
    order
        .iter()
        .map(|&(i, _)| entities[i].mesh.as_ref().filter(|(key, _)| *key != MeshKey::Placeholder))
        .map(|mesh| mesh.map(|(key, _)| library.get_or_make(key)))
        .collect()
}

fn read_entities(world: &mut World) -> Vec<EntityData> {
    let mut query = world.query::<(
        Entity,
        &EntityId,
        Option<&Name>,
        &Transform,
        &GlobalTransform,
        Option<&ChildOf>,
        Has<Hidden>,
        Option<&MeshComponent>,
        Option<&PhongMaterial>,
        Has<CastsNoShadows>,
        Option<&Light>,
        Option<&Camera>,
    )>();
    let mut out: Vec<EntityData> = query
        .iter(world)
        .map(|(entity, id, name, transform, global, parent, hidden, mesh, material, casts_none, light, camera)| {
            EntityData {
                entity,
                id: id.0,
                name: name.map_or_else(|| format!("Entity {}", id.0), |n| n.0.clone()),
                named: name.is_some(),
                transform: *transform,
                world_from_local: global.0,
                parent: parent.map(ChildOf::parent),
                hidden,
                mesh: mesh.map(|m| (m.0.clone(), material.cloned().unwrap_or_default())),
                casts_shadows: !casts_none,
                light: light.copied(),
                camera: camera.copied(),
            }
        })
        .collect();
    out.sort_by_key(|e| e.id);
    out
}

/// The world box over every exported mesh: what the lights' falloff is fitted over.
fn lit_bounds(
    order: &[(usize, Option<usize>)],
    entities: &[EntityData],
    meshes: &[Option<Arc<MeshData>>],
) -> Option<(DVec3, DVec3)> {
    let mut bounds: Option<(DVec3, DVec3)> = None;
    for (node, &(i, _)) in order.iter().enumerate() {
        let Some((lo, hi)) = meshes[node].as_ref().and_then(|m| m.bounds()) else { continue };
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        for corner in 0..8 {
            let local = DVec3::new(
                if corner & 1 == 0 { lo.x } else { hi.x },
                if corner & 2 == 0 { lo.y } else { hi.y },
                if corner & 4 == 0 { lo.z } else { hi.z },
            );
            let p = entities[i].world_from_local.transform_point3(local);
            bounds = Some(bounds.map_or((p, p), |(a, b)| (a.min(p), b.max(p))));
        }
    }
    bounds
}

/// Where the top-level nodes are so far from the file's origin that f32 keeps their positions
/// coarser than a millionth of the scene's size: by how much, and what to do.
fn precision_note(
    order: &[(usize, Option<usize>)],
    entities: &[EntityData],
    origin: DVec3,
    bounds: Option<(DVec3, DVec3)>,
) -> Option<String> {
    let farthest = order
        .iter()
        .filter(|(_, parent)| parent.is_none())
        .map(|&(i, _)| (entities[i].transform.translation - origin).abs().max_element())
        .fold(0.0, f64::max);
    let spacing = farthest * f64::from(f32::EPSILON);
    let size = bounds.map_or(1.0, |(lo, hi)| (hi - lo).max_element().max(1e-9));
    (spacing > size * 1e-6).then(|| {
        format!(
            "positions up to {farthest:.4e} from the file's origin: f32 keeps them to {spacing:.3e} units in a scene {size:.3e} across (--origin scene keeps them exact)"
        )
    })
}

/// The node's transform and camera in f64 with the digest of what the file says of them in f32,
/// where f32 does not hold them exactly (else `None`: the standard values are exact).
fn exact_node(transform: &Transform, camera: Option<&Camera>) -> Option<ExactNode> {
    let q = if transform.rotation == glam::DQuat::IDENTITY {
        glam::DQuat::IDENTITY
    } else {
        transform.rotation.normalize()
    };
    let to_f32 = |values: &[f64]| values.iter().map(|v| *v as f32).collect::<Vec<f32>>();
    let camera_values: Vec<f64> = match camera.map(|c| c.projection) {
        Some(Projection::Perspective { fov_y_deg, near }) => vec![fov_y_deg.to_radians(), near],
        Some(Projection::Orthographic { height, near, far }) => vec![height / 2.0, height / 2.0, near, far],
        None => Vec::new(),
    };
    let standard = StandardNode {
        translation: transform.translation.as_vec3().to_array(),
        rotation: [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
        scale: transform.scale.as_vec3().to_array(),
        camera: to_f32(&camera_values),
    };
    let exact_in_f32 = |values: &[f64]| values.iter().all(|v| f64::from(*v as f32) == *v);
    let raw = transform.rotation;
    let all_exact = exact_in_f32(&transform.translation.to_array())
        && exact_in_f32(&[raw.x, raw.y, raw.z, raw.w])
        && raw == q
        && exact_in_f32(&transform.scale.to_array())
        && camera.is_none();
    (!all_exact).then(|| ExactNode::new(transform, camera, lantern_extras::node_digest(&standard)))
}

/// From a light at `at` to the nearest and the farthest point of the box.
pub(crate) fn distance_span(at: DVec3, lo: DVec3, hi: DVec3) -> DistanceSpan {
    let near = (at.clamp(lo, hi) - at).length();
    let far_corner = DVec3::new(
        if (at.x - lo.x).abs() > (at.x - hi.x).abs() { lo.x } else { hi.x },
        if (at.y - lo.y).abs() > (at.y - hi.y).abs() { lo.y } else { hi.y },
        if (at.z - lo.z).abs() > (at.z - hi.z).abs() { lo.z } else { hi.z },
    );
    DistanceSpan { near, far: (far_corner - at).length() }
}

/// A JSON array of numbers as f32 holds them: what a reader gets back exactly.
fn f32s<const N: usize>(values: [f64; N]) -> Value {
    json!(values.iter().map(|v| f64::from(*v as f32)).collect::<Vec<_>>())
}

fn f32_of(v: f64) -> f64 {
    f64::from(v as f32)
}

/// The accessors of one mesh's geometry.
struct Geometry {
    attributes: serde_json::Map<String, Value>,
    indices: usize,
}

/// Collects buffers, accessors, meshes, materials, textures, cameras and lights.
struct Writer {
    container: Container,
    stem: String,
    bin: Binary,
    views: Vec<Value>,
    accessors: Vec<Value>,
    geometry: HashMap<MeshKey, Geometry>,
    meshes: Vec<Value>,
    mesh_of: HashMap<(MeshKey, usize), usize>,
    materials: Vec<Value>,
    material_of: HashMap<String, usize>,
    images: Vec<Value>,
    /// Each image's index by its texture's address (one image for every sampler it is used with).
    image_of: HashMap<usize, usize>,
    beside: Vec<ExportFile>,
    samplers: Vec<Value>,
    sampler_of: HashMap<String, usize>,
    textures: Vec<Value>,
    texture_of: HashMap<(usize, String), usize>,
    cameras: Vec<Value>,
    lights: Vec<Value>,
    extensions_used: std::collections::BTreeSet<&'static str>,
    summary: ExportSummary,
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

impl Writer {
    fn new(container: Container, stem: &str) -> Self {
        Self {
            container,
            stem: stem.to_owned(),
            bin: Binary::default(),
            views: Vec::new(),
            accessors: Vec::new(),
            geometry: HashMap::new(),
            meshes: Vec::new(),
            mesh_of: HashMap::new(),
            materials: Vec::new(),
            material_of: HashMap::new(),
            images: Vec::new(),
            image_of: HashMap::new(),
            beside: Vec::new(),
            samplers: Vec::new(),
            sampler_of: HashMap::new(),
            textures: Vec::new(),
            texture_of: HashMap::new(),
            cameras: Vec::new(),
            lights: Vec::new(),
            extensions_used: std::collections::BTreeSet::new(),
            summary: ExportSummary::default(),
        }
    }

    /// Appends `part` as a buffer view (4-byte aligned) and returns its index.
    fn view(&mut self, part: Part, target: Option<u32>) -> usize {
        if !matches!(part, Part::Bytes(_)) {
            self.summary.geometry_bytes += part.len();
        }
        let (offset, len) = self.bin.push(part);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": len });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.views.push(view);
        self.views.len() - 1
    }

    /// A float accessor of `count` elements of type `kind` over `part`, with the bounds
    /// `[min, max]` where given.
    fn float_accessor(&mut self, part: Part, count: usize, kind: &str, bounds: Option<[[f32; 3]; 2]>) -> usize {
        let view = self.view(part, Some(ARRAY_BUFFER));
        let mut accessor = json!({ "bufferView": view, "componentType": FLOAT, "count": count, "type": kind });
        if let Some([lo, hi]) = bounds {
            accessor["min"] = json!(lo.map(f64::from));
            accessor["max"] = json!(hi.map(f64::from));
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn geometry(&mut self, key: &MeshKey, mesh: &Arc<MeshData>) {
        if self.geometry.contains_key(key) {
            return;
        }
        let count = mesh.positions.len();
        let bounds = mesh.positions.iter().fold(None, |bounds: Option<[[f32; 3]; 2]>, p| {
            let [lo, hi] = bounds.unwrap_or([*p, *p]);
            Some([[0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k]))])
        });
        let mut attributes = serde_json::Map::new();
        attributes.insert(
            "POSITION".into(),
            json!(self.float_accessor(Part::Positions(mesh.clone()), count, "VEC3", bounds)),
        );
        attributes
            .insert("NORMAL".into(), json!(self.float_accessor(Part::UnitNormals(mesh.clone()), count, "VEC3", None)));
        if !mesh.uvs.is_empty() {
            let uvs = self.float_accessor(Part::Uvs(mesh.clone()), mesh.uvs.len(), "VEC2", None);
            attributes.insert("TEXCOORD_0".into(), json!(uvs));
        }
        if !mesh.colors.is_empty() {
            let colors = self.float_accessor(Part::Colors(mesh.clone()), mesh.colors.len(), "VEC3", None);
            attributes.insert("COLOR_0".into(), json!(colors));
        }
        let view = self.view(Part::Indices(mesh.clone()), Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(
            json!({ "bufferView": view, "componentType": UNSIGNED_INT, "count": mesh.indices.len(), "type": "SCALAR" }),
        );
        let indices = self.accessors.len() - 1;
        self.geometry.insert(key.clone(), Geometry { attributes, indices });
    }

    fn mesh(
        &mut self,
        key: &MeshKey,
        mesh: &Arc<MeshData>,
        material: &PhongMaterial,
        name: &str,
    ) -> Result<usize, ExportError> {
        let material = self.material(material, mesh.closed, name)?;
        if let Some(&index) = self.mesh_of.get(&(key.clone(), material)) {
            return Ok(index);
        }
        self.geometry(key, mesh);
        let geometry = &self.geometry[key];
        let extras = MeshExtras { closed: mesh.closed, vertices: mesh.positions.len(), indices: mesh.indices.len() };
        self.meshes.push(json!({
            "name": name,
            "extras": { "lantern": extras },
            "primitives": [{
                "attributes": geometry.attributes,
                "indices": geometry.indices,
                "material": material,
                "mode": 4,
            }],
        }));
        self.summary.meshes += 1;
        let index = self.meshes.len() - 1;
        self.mesh_of.insert((key.clone(), material), index);
        Ok(index)
    }

    fn material(&mut self, material: &PhongMaterial, closed: bool, name: &str) -> Result<usize, ExportError> {
        let texture_ptr = material.diffuse_texture.as_ref().map(|t| Arc::as_ptr(&t.texture) as usize);
        let key = format!(
            "{:?} {:?} {:?} {} {:?} {:?} {closed}",
            material.ambient,
            material.diffuse,
            material.specular,
            material.shininess,
            material.emissive,
            (texture_ptr, material.diffuse_texture.as_ref().map(|t| (t.sampler, t.uv_transform.rows))),
        );
        if let Some(&index) = self.material_of.get(&key) {
            return Ok(index);
        }
        let standard = mapping::material(material);
        for note in &standard.approximations {
            self.summary.approximations.push(format!("material of {name}: {note}"));
        }
        let base = standard.base_color.map(f32_of);
        let mut pbr = json!({
            "baseColorFactor": [base[0], base[1], base[2], 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": f32_of(standard.roughness),
        });
        let has_texture = match &material.diffuse_texture {
            Some(binding) => {
                let texture = self.texture(&binding.texture, binding.sampler)?;
                let mut info = json!({ "index": texture });
                let [[a, b, tx], [c, d, ty]] = binding.uv_transform.rows;
                if (a, b, tx, c, d, ty) != (1.0, 0.0, 0.0, 0.0, 1.0, 0.0) {
                    if b == 0.0 && c == 0.0 {
                        self.extensions_used.insert("KHR_texture_transform");
                        info["extensions"] = json!({ "KHR_texture_transform": {
                            "offset": [f32_of(tx), f32_of(ty)], "scale": [f32_of(a), f32_of(d)],
                        }});
                    } else {
                        self.summary
                            .approximations
                            .push(format!("material of {name}: a rotated or sheared texture transform is not written"));
                    }
                }
                pbr["baseColorTexture"] = info;
                true
            }
            None => false,
        };
        let specular_color = standard.specular_color.map(f32_of);
        let emissive = standard.emissive.map(f32_of);
        let mut extensions = json!({
            "KHR_materials_specular": { "specularFactor": 1.0, "specularColorFactor": specular_color },
        });
        self.extensions_used.insert("KHR_materials_specular");
        if standard.emissive_strength != 1.0 {
            extensions["KHR_materials_emissive_strength"] =
                json!({ "emissiveStrength": f32_of(standard.emissive_strength) });
            self.extensions_used.insert("KHR_materials_emissive_strength");
        }
        let digest = lantern_extras::material_digest(&StandardMaterial {
            base_color: [base[0] as f32, base[1] as f32, base[2] as f32, 1.0],
            metallic: 0.0,
            roughness: standard.roughness as f32,
            emissive: emissive.map(|c| c as f32),
            emissive_strength: standard.emissive_strength as f32,
            specular: 1.0,
            specular_color: specular_color.map(|c| c as f32),
            has_texture,
        });
        let mut value = json!({
            "name": name,
            "pbrMetallicRoughness": pbr,
            "extensions": extensions,
            "extras": { "lantern": MaterialExtras::new(material, digest) },
        });
        if emissive != [0.0; 3] {
            value["emissiveFactor"] = json!(emissive);
        }
        if !closed {
            // Lantern draws open meshes from both sides.
            value["doubleSided"] = json!(true);
        }
        self.materials.push(value);
        self.summary.materials += 1;
        let index = self.materials.len() - 1;
        self.material_of.insert(key, index);
        Ok(index)
    }

    fn texture(&mut self, texture: &Arc<TextureData>, sampler: Sampler) -> Result<usize, ExportError> {
        let sampler_key = format!("{sampler:?}");
        let sampler_index = if let Some(&i) = self.sampler_of.get(&sampler_key) {
            i
        } else {
            self.samplers.push(sampler_json(sampler));
            self.sampler_of.insert(sampler_key.clone(), self.samplers.len() - 1);
            self.samplers.len() - 1
        };
        let image_key = (Arc::as_ptr(texture) as usize, sampler_key);
        if let Some(&i) = self.texture_of.get(&image_key) {
            return Ok(i);
        }
        let image = match self.image_of.get(&image_key.0) {
            Some(&i) => i,
            None => self.image(texture)?,
        };
        self.textures.push(json!({ "source": image, "sampler": sampler_index }));
        self.summary.textures += 1;
        self.texture_of.insert(image_key, self.textures.len() - 1);
        Ok(self.textures.len() - 1)
    }

    /// `texture` as an image: the PNG or JPEG file it was decoded from (see `export::images`),
    /// else level 0 encoded as PNG.
    fn image(&mut self, texture: &Arc<TextureData>) -> Result<usize, ExportError> {
        let file = texture.encoded.as_ref().and_then(|e| Some((e.mime_type, super::images::for_gltf(e)?)));
        let (mime_type, bytes) = match file {
            Some(file) => file,
            None => ("image/png", Arc::from(encode_png(texture)?)),
        };
        let index = self.images.len();
        let mut value = json!({});
        match self.container {
            Container::Glb => {
                let view = self.view(Part::Bytes(bytes), None);
                value["bufferView"] = json!(view);
                value["mimeType"] = json!(mime_type);
            }
            Container::Gltf { embed: true } => {
                let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
                value["uri"] = json!(format!("data:{mime_type};base64,{data}"));
            }
            Container::Gltf { embed: false } => {
                let extension = if mime_type == "image/jpeg" { "jpg" } else { "png" };
                let file = format!("{}_{index}.{extension}", self.stem);
                value["uri"] = json!(uri_escape(&file));
                self.beside.push(ExportFile { name: Some(file), contents: Contents::Bytes(bytes) });
            }
        }
        self.images.push(value);
        self.image_of.insert(Arc::as_ptr(texture) as usize, index);
        Ok(index)
    }

    fn camera(&mut self, camera: &Camera, name: &str) -> usize {
        let value = match camera.projection {
            Projection::Perspective { fov_y_deg, near } => json!({
                "name": name,
                "type": "perspective",
                "perspective": { "yfov": f32_of(fov_y_deg.to_radians()), "znear": f32_of(near) },
            }),
            Projection::Orthographic { height, near, far } => json!({
                "name": name,
                "type": "orthographic",
                "orthographic": {
                    "xmag": f32_of(height / 2.0), "ymag": f32_of(height / 2.0),
                    "znear": f32_of(near), "zfar": f32_of(far),
                },
            }),
        };
        if matches!(camera.projection, Projection::Orthographic { .. }) {
            self.summary.approximations.push(format!(
                "camera {name}: orthographic xmag is written equal to ymag (Lantern fits the height; the width follows the image)"
            ));
        }
        self.cameras.push(value);
        self.summary.cameras += 1;
        self.cameras.len() - 1
    }

    fn light(&mut self, light: &Light, name: &str, span: Option<DistanceSpan>) -> usize {
        let standard = mapping::light(light, span);
        for note in &standard.approximations {
            self.summary.approximations.push(format!("light {name}: {note}"));
        }
        let lost = if light.shadows {
            "its ambient term (k_a c_l) and its shadows have"
        } else {
            "its ambient term (k_a c_l) has"
        };
        self.summary
            .approximations
            .push(format!("light {name}: {lost} no place in KHR_lights_punctual (kept in extras.lantern)"));
        let color = standard.color.map(f32_of);
        let intensity = f32_of(standard.intensity);
        let cones = standard.cones.map(|[inner, outer]| [f32_of(inner), f32_of(outer)]);
        let digest = lantern_extras::light_digest(&StandardLight {
            kind: standard.kind,
            color: color.map(|c| c as f32),
            intensity: intensity as f32,
            range: None,
            cones: cones.map_or([0.0; 2], |c| c.map(|a| a as f32)),
        });
        let mut value = json!({
            "name": name,
            "type": standard.kind,
            "color": color,
            "intensity": intensity,
            "extras": { "lantern": LightExtras::new(light, digest) },
        });
        if let Some([inner, outer]) = cones {
            value["spot"] = json!({ "innerConeAngle": inner, "outerConeAngle": outer });
        }
        self.extensions_used.insert("KHR_lights_punctual");
        self.lights.push(value);
        self.summary.lights += 1;
        self.lights.len() - 1
    }

    fn finish(
        mut self,
        nodes: &[Value],
        roots: &[usize],
        asset: &AssetExtras,
        progress: ExportProgress<'_>,
    ) -> Result<ExportOutput, ExportError> {
        if !progress("laying out", 0.1) {
            return Err(ExportError::Cancelled);
        }
        let mut root = json!({
            "asset": {
                "version": "2.0",
                "generator": concat!("Lantern ", env!("CARGO_PKG_VERSION")),
                "extras": { "lantern": asset },
            },
            "scene": 0,
            "scenes": [{ "nodes": roots }],
            "nodes": nodes,
        });
        let object = root.as_object_mut().expect("an object");
        let lists = [
            ("meshes", std::mem::take(&mut self.meshes)),
            ("materials", std::mem::take(&mut self.materials)),
            ("accessors", std::mem::take(&mut self.accessors)),
            ("bufferViews", std::mem::take(&mut self.views)),
            ("images", std::mem::take(&mut self.images)),
            ("samplers", std::mem::take(&mut self.samplers)),
            ("textures", std::mem::take(&mut self.textures)),
            ("cameras", std::mem::take(&mut self.cameras)),
        ];
        for (name, list) in lists {
            if !list.is_empty() {
                object.insert(name.into(), Value::Array(list));
            }
        }
        if !self.lights.is_empty() {
            object.insert("extensions".into(), json!({ "KHR_lights_punctual": { "lights": self.lights } }));
        }
        if !self.extensions_used.is_empty() {
            object.insert("extensionsUsed".into(), json!(self.extensions_used));
        }
        let mut beside = std::mem::take(&mut self.beside);
        let bin = std::mem::take(&mut self.bin);
        let mut glb_bin = Binary::default();
        if !bin.is_empty() {
            let mut buffer = json!({ "byteLength": bin.len() });
            match self.container {
                Container::Glb => glb_bin = bin,
                Container::Gltf { embed: true } => {
                    let data = base64::engine::general_purpose::STANDARD.encode(bin.to_vec());
                    buffer["uri"] = json!(format!("data:application/octet-stream;base64,{data}"));
                }
                Container::Gltf { embed: false } => {
                    let file = format!("{}.bin", self.stem);
                    buffer["uri"] = json!(uri_escape(&file));
                    beside.insert(0, ExportFile { name: Some(file), contents: Contents::Bin(bin) });
                }
            }
            object.insert("buffers".into(), json!([buffer]));
        }
        let mut json = serde_json::to_vec(&root).expect("JSON values serialise");
        let main = match self.container {
            Container::Glb => {
                // The JSON chunk is padded with spaces to a multiple of 4.
                json.resize(json.len().next_multiple_of(4), b' ');
                let bytes = glb_len(json.len() as u64, glb_bin.len());
                if u32::try_from(bytes).is_err() {
                    return Err(ExportError::TooLarge { bytes });
                }
                Contents::Glb { json, bin: glb_bin }
            }
            Container::Gltf { .. } => Contents::Bytes(json.into()),
        };
        let mut files = vec![ExportFile { name: None, contents: main }];
        files.extend(beside);
        Ok(ExportOutput { files, summary: self.summary })
    }
}

/// Level 0 of `texture` as a PNG file.
fn encode_png(texture: &TextureData) -> Result<Vec<u8>, ExportError> {
    let fail = |message: String| ExportError::Texture { label: texture.label.clone(), message };
    let level = texture.levels.first().ok_or_else(|| fail("it has no levels".into()))?;
    let pixels: Vec<u8> = level.texels.iter().flatten().copied().collect();
    let rgba = image::RgbaImage::from_raw(level.width, level.height, pixels)
        .ok_or_else(|| fail("its texels do not fill its size".into()))?;
    let mut png = Vec::new();
    rgba.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| fail(e.to_string()))?;
    Ok(png)
}

fn sampler_json(sampler: Sampler) -> Value {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 10497,
        Wrap::MirroredRepeat => 33648,
        Wrap::ClampToEdge => 33071,
    };
    let mag = match sampler.mag {
        Filter::Nearest => 9728,
        Filter::Linear => 9729,
    };
    let min = match (sampler.min, sampler.mipmap) {
        (Filter::Nearest, None) => 9728,
        (Filter::Linear, None) => 9729,
        (Filter::Nearest, Some(Filter::Nearest)) => 9984,
        (Filter::Linear, Some(Filter::Nearest)) => 9985,
        (Filter::Nearest, Some(Filter::Linear)) => 9986,
        (Filter::Linear, Some(Filter::Linear)) => 9987,
    };
    json!({ "magFilter": mag, "minFilter": min, "wrapS": wrap(sampler.wrap_u), "wrapT": wrap(sampler.wrap_v) })
}

/// `name` as a relative URI: every byte but the unreserved ones percent-encoded.
pub fn uri_escape(name: &str) -> String {
    let mut out = String::new();
    for byte in name.bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~".contains(&byte) {
            out.push(byte as char);
        } else {
            let _ = write!(out, "%{byte:02X}");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_escape_what_they_must() {
        assert_eq!(uri_escape("my scene#1.bin"), "my%20scene%231.bin");
        assert_eq!(uri_escape("été.png"), "%C3%A9t%C3%A9.png");
    }

    #[test]
    fn the_default_scene_exports_as_a_glb_that_gltf_reads() {
        let mut scene = crate::scene::SceneFile::from_ron_str(crate::DEFAULT_SCENE_RON, "default").unwrap().to_scene();
        let out = export(&mut scene, "default", Container::Glb, DVec3::ZERO).unwrap();
        let gltf = gltf::Gltf::from_slice(&out.main_bytes()).expect("gltf reads it");
        assert_eq!(gltf.document.lights().map(Iterator::count), Some(3));
        assert_eq!(gltf.document.cameras().count(), 1);
        assert!(out.summary.meshes >= 5, "{:?}", out.summary);
        assert_eq!(out.summary.nodes, gltf.document.nodes().count());
    }
}
