//! The scene file, `*.lantern.ron`: RON text with a format version, stable entity ids, entities
//! in id order and default values left out, so a small edit is a small diff.
//!
//! Every number is checked while it is parsed, so an error names the line and column of the bad
//! value. `docs/scene-format.md` describes the format.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::Scene;
use super::components::{
    Attenuation, Camera, CastsNoShadows, EntityId, GlobalTransform, Hidden, Light, LightKind, MeshComponent, Name,
    PhongMaterial, Projection, SceneWarnings, TextureBinding, Transform,
};
use super::mesh_ref::{MAX_SEGMENTS, MIN_SEGMENTS, MeshRef};
use super::model::{LoadContext, ModelNodeOf, ModelRoot, NodeOverride, instantiate, node_override, spawn_missing_node};
use crate::assets::mesh::MeshKey;
use crate::assets::texture::{Sampler, UvTransform};

/// The version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Why a scene file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("{path}: cannot read the scene file: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    /// The file could not be written; the previous file, if any, is intact.
    #[error("{path}: cannot save the scene file (the previous file is unchanged): {source}")]
    Write { path: PathBuf, source: std::io::Error },
    /// The file holds nothing but white space.
    #[error(
        "{origin}:1:1: the file is empty; expected a Lantern scene such as `(format_version: {FORMAT_VERSION}, entities: [])`"
    )]
    Empty { origin: String },
    /// RON syntax, an unknown field, a wrong type or an out-of-range value.
    #[error("{origin}:{line}:{col}: {message}")]
    Parse { origin: String, line: usize, col: usize, message: String },
    /// The file is well-formed but its entities do not fit together.
    #[error("{origin}{line}: entity {id}: {message}")]
    Entity { origin: String, line: String, id: u64, message: String },
    /// A version this build cannot read.
    #[error("{origin}: format_version {found} is not supported; this Lantern reads version {FORMAT_VERSION}")]
    Version { origin: String, found: u32 },
    /// Settings refer to something the file does not have.
    #[error("{origin}: settings: {message}")]
    Settings { origin: String, message: String },
}

macro_rules! checked_f64 {
    ($(#[$doc:meta])* $name:ident, |$v:ident| $ok:expr, $expected:literal) => {
        checked_f64!($(#[$doc])* $name, |$v| $ok, $expected, crate::elements::flush_tiny);
    };
    ($(#[$doc:meta])* $name:ident, |$v:ident| $ok:expr, $expected:literal, $read:path) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(try_from = "f64", into = "f64")]
        pub struct $name(pub f64);

        impl TryFrom<f64> for $name {
            type Error = String;
            fn try_from($v: f64) -> Result<Self, String> {
                let original = $v;
                // The one rule for small numbers (`elements::MIN_MAGNITUDE`): below 1e-15 is 0.
                let $v = $read($v);
                if $ok {
                    Ok(Self($v))
                } else {
                    Err(format!(concat!("expected ", $expected, ", found {}"), number_text(original)))
                }
            }
        }

        impl From<$name> for f64 {
            fn from(value: $name) -> f64 {
                value.0
            }
        }
    };
}

pub use crate::elements::{MAX_MAGNITUDE, representable};

/// `v` as a message shows it: `200`, `0.5`, `1e39`, `NaN`.
fn number_text(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-6..1e16).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

checked_f64!(
    /// Any finite number of magnitude at most [`MAX_MAGNITUDE`].
    Finite, |v| representable(v), "a finite number, at most 1e15 in magnitude");
checked_f64!(
    /// Any finite number, however large: a quaternion's components, which are scaled to unit
    /// length on load and reach the GPU only then.
    AnyFinite, |v| v.is_finite(), "a finite number", std::convert::identity);
checked_f64!(
    /// A finite number >= 0, at most [`MAX_MAGNITUDE`].
    NonNegative, |v| representable(v) && v >= 0.0, "a finite number >= 0, at most 1e15");
checked_f64!(
    /// A finite number > 0, at most [`MAX_MAGNITUDE`].
    Positive, |v| representable(v) && v > 0.0, "a finite number of at least 1e-15, at most 1e15");
checked_f64!(
    /// A spot light's cutoff half-angle in degrees.
    CutoffDeg, |v| v > 0.0 && v <= 180.0, "a cutoff angle in degrees in [1e-15, 180]");
checked_f64!(
    /// A perspective camera's vertical field of view in degrees.
    FovDeg, |v| v > 0.0 && v < 180.0, "a vertical field of view in degrees, at least 1e-15 and below 180");

/// `(x, y, z)`.
pub type Vec3File = (Finite, Finite, Finite);
/// Linear `(r, g, b)`, each >= 0.
pub type ColorFile = (NonNegative, NonNegative, NonNegative);
/// Quaternion `(x, y, z, w)`, normalised on load.
pub type QuatFile = (AnyFinite, AnyFinite, AnyFinite, AnyFinite);

pub fn vec3_file(v: DVec3) -> Vec3File {
    (Finite(v.x), Finite(v.y), Finite(v.z))
}
fn vec3_from(v: Vec3File) -> DVec3 {
    DVec3::new(v.0.0, v.1.0, v.2.0)
}
pub fn color_file(v: DVec3) -> ColorFile {
    (NonNegative(v.x), NonNegative(v.y), NonNegative(v.z))
}
pub fn quat_file(q: DQuat) -> QuatFile {
    (AnyFinite(q.x), AnyFinite(q.y), AnyFinite(q.z), AnyFinite(q.w))
}
fn color_from(v: ColorFile) -> DVec3 {
    DVec3::new(v.0.0, v.1.0, v.2.0)
}
fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}
fn white() -> ColorFile {
    color_file(DVec3::ONE)
}
fn is_white(c: &ColorFile) -> bool {
    *c == white()
}
fn yes() -> bool {
    true
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_true(b: &bool) -> bool {
    *b
}

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub format_version: u32,
    #[serde(default, skip_serializing_if = "is_default")]
    pub settings: SceneSettings,
    #[serde(default, deserialize_with = "bounded_entities")]
    pub entities: Vec<EntityFile>,
}

/// The most entities a scene file may hold, as a glTF file's nodes
/// (`import::gltf::MAX_MODEL_NODES`): the editor and the renderers hold each in memory (about
/// 2.5 KB an entity in the world and its file), so a scene past this is refused while it is
/// read, before it takes memory (docs/robustness.md).
pub const MAX_SCENE_ENTITIES: usize = 1_000_000;

/// The entity list, refused at the first entity past [`MAX_SCENE_ENTITIES`].
fn bounded_entities<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<EntityFile>, D::Error> {
    struct Bounded;
    impl<'de> serde::de::Visitor<'de> for Bounded {
        type Value = Vec<EntityFile>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "a list of at most {MAX_SCENE_ENTITIES} entities")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
            while let Some(entity) = seq.next_element()? {
                if out.len() == MAX_SCENE_ENTITIES {
                    return Err(serde::de::Error::custom(format!(
                        "more than {MAX_SCENE_ENTITIES} entities; a scene holds at most that many"
                    )));
                }
                out.push(entity);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_seq(Bounded)
}

/// Scene-wide settings; also an ECS resource.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields)]
pub struct SceneSettings {
    /// Draw lights as meshes in final renders (the editor always draws them).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub show_light_meshes: bool,
    /// Name of the camera `render` uses; the first camera by id when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active_camera: Option<String>,
    /// Linear colour where no surface is hit.
    #[serde(default = "default_background", skip_serializing_if = "is_default_background")]
    pub background: ColorFile,
    /// How the GPU draws the shadows of lights with shadows on.
    #[serde(default, skip_serializing_if = "is_default")]
    pub shadows: ShadowSettings,
}

/// How the GPU draws shadows; the reference renderer always traces them exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShadowTechnique {
    /// A shadow ray per fragment and light through a BVH of the casters: matches the reference.
    #[default]
    Exact,
    /// A depth map per light (spot: perspective, directional: orthographic, point: cube),
    /// compared with slope-scaled bias and filtered with PCF: cheaper, approximate.
    Maps,
}

/// Shadow quality, per scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowSettings {
    #[serde(default)]
    pub technique: ShadowTechnique,
    /// Texels per side of each shadow map (and of each cube face), 256 to 4096.
    #[serde(default = "default_map_size")]
    pub map_size: u32,
    /// Width of the PCF kernel in texels: 1 (a single comparison), 3 or 5.
    #[serde(default = "default_pcf")]
    pub pcf: u32,
}

impl ShadowSettings {
    pub const MAP_SIZES: std::ops::RangeInclusive<u32> = 256..=4096;
    pub const PCF_WIDTHS: [u32; 3] = [1, 3, 5];

    /// Why these settings cannot be used, or `None`.
    pub fn problem(&self) -> Option<String> {
        if !Self::MAP_SIZES.contains(&self.map_size) {
            return Some(format!("shadows: map_size is {}; expected 256 to 4096 texels", self.map_size));
        }
        if !Self::PCF_WIDTHS.contains(&self.pcf) {
            return Some(format!("shadows: pcf is {}; expected 1, 3 or 5", self.pcf));
        }
        None
    }
}

fn default_map_size() -> u32 {
    2048
}
fn default_pcf() -> u32 {
    3
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self { technique: ShadowTechnique::Exact, map_size: default_map_size(), pcf: default_pcf() }
    }
}

fn default_background() -> ColorFile {
    color_file(DVec3::splat(0.02))
}
fn is_default_background(c: &ColorFile) -> bool {
    *c == default_background()
}

impl Default for SceneSettings {
    fn default() -> Self {
        Self {
            show_light_meshes: true,
            active_camera: None,
            background: default_background(),
            shadows: ShadowSettings::default(),
        }
    }
}

impl SceneSettings {
    pub fn background_rgb(&self) -> DVec3 {
        color_from(self.background)
    }
}

/// One entity: its id, place in the hierarchy, transform and components.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntityFile {
    pub id: u64,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<u64>,
    #[serde(default = "zero3", skip_serializing_if = "is_zero3")]
    pub translation: Vec3File,
    #[serde(default = "identity_quat", skip_serializing_if = "is_identity_quat")]
    pub rotation: QuatFile,
    #[serde(default = "one3", skip_serializing_if = "is_one3")]
    pub scale: Vec3File,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light: Option<LightFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraFile>,
    /// The entity is the root of an imported model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelFile>,
    /// Hidden in the editor and in renders, with everything below it.
    #[serde(default, skip_serializing_if = "is_default")]
    pub hidden: bool,
    /// Its mesh blocks the light of lights with shadows on (only meaningful with a mesh).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadows: bool,
}

impl EntityFile {
    /// An entity with only an id and a name, at the origin of its parent.
    pub fn new(id: u64, name: &str) -> Self {
        Self {
            id,
            name: name.to_owned(),
            parent: None,
            translation: zero3(),
            rotation: identity_quat(),
            scale: one3(),
            mesh: None,
            material: None,
            light: None,
            camera: None,
            model: None,
            hidden: false,
            casts_shadows: true,
        }
    }
}

/// An imported model: the file, and what the user changed in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Relative to the scene file's folder, with `/` separators.
    pub path: String,
    /// Model node `i` (in the order `lantern inspect` lists them) has entity id `first_id + i`,
    /// unless `nodes` gives it another; ids stay the same each time the scene is opened.
    pub first_id: u64,
    /// Keys of nodes the user deleted, with everything below them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub deleted: Vec<String>,
    /// Nodes with changed values, or with children the user added, by key.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub nodes: Vec<NodeFile>,
}

/// What the scene changes in one model node; absent values are the model's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeFile {
    /// The node's key in the model (`lantern inspect` lists them).
    pub node: String,
    /// The entity id the node has in this scene.
    pub id: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transform: Option<TransformFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialFile>,
    /// Hidden, with everything below it.
    #[serde(default, skip_serializing_if = "is_default")]
    pub hidden: bool,
    /// Its mesh blocks the light of lights with shadows on.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadows: bool,
}

/// A transform written on its own.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformFile {
    #[serde(default = "zero3", skip_serializing_if = "is_zero3")]
    pub translation: Vec3File,
    #[serde(default = "identity_quat", skip_serializing_if = "is_identity_quat")]
    pub rotation: QuatFile,
    #[serde(default = "one3", skip_serializing_if = "is_one3")]
    pub scale: Vec3File,
}

fn transform_file(t: &Transform) -> TransformFile {
    TransformFile { translation: vec3_file(t.translation), rotation: quat_file(t.rotation), scale: vec3_file(t.scale) }
}

fn transform_from(t: &TransformFile) -> Transform {
    let (x, y, z, w) = t.rotation;
    Transform {
        translation: vec3_from(t.translation),
        rotation: unit_quaternion(x.0, y.0, z.0, w.0).unwrap_or(DQuat::IDENTITY),
        scale: vec3_from(t.scale),
    }
}

fn zero3() -> Vec3File {
    vec3_file(DVec3::ZERO)
}
fn is_zero3(v: &Vec3File) -> bool {
    *v == zero3()
}
fn one3() -> Vec3File {
    vec3_file(DVec3::ONE)
}
fn is_one3(v: &Vec3File) -> bool {
    *v == one3()
}
fn identity_quat() -> QuatFile {
    (AnyFinite(0.0), AnyFinite(0.0), AnyFinite(0.0), AnyFinite(1.0))
}
fn is_identity_quat(q: &QuatFile) -> bool {
    *q == identity_quat()
}

/// Phong material; see `docs/lighting.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    #[serde(default = "default_ambient", skip_serializing_if = "is_default_ambient")]
    pub ambient: ColorFile,
    #[serde(default = "default_diffuse", skip_serializing_if = "is_default_diffuse")]
    pub diffuse: ColorFile,
    #[serde(default = "default_specular", skip_serializing_if = "is_default_specular")]
    pub specular: ColorFile,
    #[serde(default = "default_shininess", skip_serializing_if = "is_default_shininess")]
    pub shininess: NonNegative,
    #[serde(default = "black", skip_serializing_if = "is_black")]
    pub emissive: ColorFile,
    /// Image file relative to the scene's folder; its colour multiplies `k_a` and `k_d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse_texture: Option<String>,
}

fn black() -> ColorFile {
    color_file(DVec3::ZERO)
}
fn is_black(c: &ColorFile) -> bool {
    *c == black()
}

fn material_file(m: &PhongMaterial) -> MaterialFile {
    MaterialFile {
        ambient: color_file(m.ambient),
        diffuse: color_file(m.diffuse),
        specular: color_file(m.specular),
        shininess: NonNegative(m.shininess),
        emissive: color_file(m.emissive),
        diffuse_texture: m.diffuse_texture.as_ref().and_then(|t| t.path.clone()),
    }
}

fn material_from(m: &MaterialFile, context: &mut LoadContext) -> PhongMaterial {
    PhongMaterial {
        ambient: color_from(m.ambient),
        diffuse: color_from(m.diffuse),
        specular: color_from(m.specular),
        shininess: m.shininess.0,
        emissive: color_from(m.emissive),
        diffuse_texture: m.diffuse_texture.as_ref().and_then(|path| {
            Some(TextureBinding {
                texture: context.texture(path)?,
                path: Some(path.clone()),
                sampler: Sampler::default(),
                uv_transform: UvTransform::default(),
            })
        }),
    }
}

fn default_ambient() -> ColorFile {
    color_file(PhongMaterial::default().ambient)
}
fn is_default_ambient(c: &ColorFile) -> bool {
    *c == default_ambient()
}
fn default_diffuse() -> ColorFile {
    color_file(PhongMaterial::default().diffuse)
}
fn is_default_diffuse(c: &ColorFile) -> bool {
    *c == default_diffuse()
}
fn default_specular() -> ColorFile {
    color_file(PhongMaterial::default().specular)
}
fn is_default_specular(c: &ColorFile) -> bool {
    *c == default_specular()
}
fn default_shininess() -> NonNegative {
    NonNegative(PhongMaterial::default().shininess)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_default_shininess(p: &NonNegative) -> bool {
    *p == default_shininess()
}

/// `1 / (constant + linear d + quadratic d^2)`; not all three zero.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "AttenuationFields")]
pub struct AttenuationFile {
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub constant: NonNegative,
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub linear: NonNegative,
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub quadratic: NonNegative,
}

/// [`AttenuationFile`] before the all-zero check.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AttenuationFields {
    #[serde(default = "one")]
    constant: NonNegative,
    #[serde(default = "zero")]
    linear: NonNegative,
    #[serde(default = "zero")]
    quadratic: NonNegative,
}

impl TryFrom<AttenuationFields> for AttenuationFile {
    type Error = String;
    fn try_from(f: AttenuationFields) -> Result<Self, String> {
        if f.constant.0 == 0.0 && f.linear.0 == 0.0 && f.quadratic.0 == 0.0 {
            return Err("attenuation constant, linear and quadratic are all 0, which would make the light \
                        infinitely bright; use constant: 1.0 for no falloff"
                .into());
        }
        Ok(Self { constant: f.constant, linear: f.linear, quadratic: f.quadratic })
    }
}

impl Default for AttenuationFile {
    fn default() -> Self {
        Self { constant: one(), linear: zero(), quadratic: zero() }
    }
}

fn one() -> NonNegative {
    NonNegative(1.0)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_one(v: &NonNegative) -> bool {
    v.0 == 1.0
}
fn zero() -> NonNegative {
    NonNegative(0.0)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_zero(v: &NonNegative) -> bool {
    v.0 == 0.0
}

/// A light; its position and direction come from the entity's transform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LightFile {
    Directional {
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: ColorFile,
        /// A factor on the colour (`c_l` = colour x intensity); 1 when left out.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        intensity: NonNegative,
        /// Casting surfaces block its diffuse and specular terms (`docs/lighting.md`).
        #[serde(default, skip_serializing_if = "is_default")]
        shadows: bool,
        /// Muted: gives no light, its mesh still shows.
        #[serde(default, skip_serializing_if = "is_default")]
        muted: bool,
    },
    Point {
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: ColorFile,
        #[serde(default = "one", skip_serializing_if = "is_one")]
        intensity: NonNegative,
        #[serde(default, skip_serializing_if = "is_default")]
        attenuation: AttenuationFile,
        #[serde(default, skip_serializing_if = "is_default")]
        shadows: bool,
        #[serde(default, skip_serializing_if = "is_default")]
        muted: bool,
    },
    Spot {
        #[serde(default = "white", skip_serializing_if = "is_white")]
        color: ColorFile,
        #[serde(default = "one", skip_serializing_if = "is_one")]
        intensity: NonNegative,
        #[serde(default, skip_serializing_if = "is_default")]
        attenuation: AttenuationFile,
        cutoff_deg: CutoffDeg,
        #[serde(default = "zero", skip_serializing_if = "is_zero")]
        exponent: NonNegative,
        #[serde(default, skip_serializing_if = "is_default")]
        shadows: bool,
        #[serde(default, skip_serializing_if = "is_default")]
        muted: bool,
    },
}

/// A camera looking along its entity's -Z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CameraFile {
    Perspective { fov_y_deg: FovDeg, near: Positive },
    Orthographic { height: Positive, near: Finite, far: Finite },
}

impl SceneFile {
    /// Parses and checks scene text; `origin` names it in messages (usually the path).
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, SceneFileError> {
        // A byte order mark some editors write at the start of UTF-8 files is not part of the text.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(SceneFileError::Empty { origin: origin.into() });
        }
        let file: Self = ron::Options::default().from_str(text).map_err(|e| SceneFileError::Parse {
            origin: origin.into(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: e.code.to_string(),
        })?;
        file.check(text, origin)?;
        Ok(file)
    }

    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneFileError> {
        let text = crate::import::read_limited_as(path, crate::atomic_write::ReadAs::Scene)
            .and_then(|bytes| {
                String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
            })
            .map_err(|source| SceneFileError::Read { path: path.into(), source })?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// The file's text: deterministic, so save, load, save gives identical bytes.
    pub fn to_ron_string(&self) -> String {
        let config = ron::ser::PrettyConfig::new().indentor("    ").struct_names(false);
        let mut text = ron::ser::to_string_pretty(self, config).expect("scene data always serialises");
        text.push('\n');
        text
    }

    /// Saves atomically: on failure the previous file is left as it was. It may replace the
    /// scene file it was read from, never a model or texture the run read (`atomic_write`).
    pub fn save(&self, path: &Path) -> Result<(), SceneFileError> {
        crate::atomic_write::write_scene_atomic(path, self.to_ron_string().as_bytes())
            .map_err(|source| SceneFileError::Write { path: path.into(), source })
    }

    /// The first id past [`MAX_ENTITY_ID`]: the id whose line to name, and the message.
    fn id_past_max(&self) -> Option<(u64, String)> {
        let past = |what: &str, id: u64| {
            format!("{what} {id} is past the largest id, {MAX_ENTITY_ID} (2^53); expected a smaller whole number")
        };
        for entity in &self.entities {
            if entity.id > MAX_ENTITY_ID {
                return Some((entity.id, past("the id", entity.id)));
            }
            if let Some(model) = &entity.model {
                if model.first_id > MAX_ENTITY_ID {
                    return Some((entity.id, past("the model's first id", model.first_id)));
                }
                if let Some(node) = model.nodes.iter().find(|n| n.id > MAX_ENTITY_ID) {
                    return Some((node.id, past("the id", node.id)));
                }
            }
        }
        None
    }

    /// Checks what the parser cannot: ids, parents, rotations, segment counts, the active camera.
    fn check(&self, text: &str, origin: &str) -> Result<(), SceneFileError> {
        if self.format_version != FORMAT_VERSION {
            return Err(SceneFileError::Version { origin: origin.into(), found: self.format_version });
        }
        let fail_at = |id: u64, occurrence: usize, message: String| SceneFileError::Entity {
            origin: origin.into(),
            line: line_of_id(text, id, occurrence),
            id,
            message,
        };
        let fail = |id: u64, message: String| fail_at(id, 0, message);
        if let Some((id, message)) = self.id_past_max() {
            return Err(fail(id, message));
        }
        let mut parent_of = HashMap::new();
        for entity in &self.entities {
            if parent_of.insert(entity.id, entity.parent).is_some() {
                return Err(fail_at(entity.id, 1, "the id is used by an earlier entity; ids must be unique".into()));
            }
            for node in entity.model.iter().flat_map(|m| &m.nodes) {
                if parent_of.insert(node.id, Some(entity.id)).is_some() {
                    return Err(fail_at(node.id, 1, "the id is used by an earlier entity; ids must be unique".into()));
                }
            }
        }
        // Entities whose parent chain is known to end at a root: each chain is walked only up to
        // the first of them, so the check is linear in the entities however deep the tree.
        let mut reaches_root: HashSet<u64> = HashSet::new();
        for entity in &self.entities {
            if let Some(parent) = entity.parent {
                if !parent_of.contains_key(&parent) {
                    return Err(fail(entity.id, format!("parent {parent} is not an entity in this file")));
                }
                let mut walked = vec![entity.id];
                let mut on_walk = HashSet::from([entity.id]);
                let mut at = Some(parent);
                while let Some(p) = at.filter(|p| !reaches_root.contains(p)) {
                    if !on_walk.insert(p) {
                        return Err(fail(entity.id, "the parent chain loops back on itself".into()));
                    }
                    walked.push(p);
                    // An unknown parent further up is reported at its own entity.
                    at = parent_of.get(&p).copied().flatten();
                }
                reaches_root.extend(walked);
            }
            if let Some(message) = entity.light.as_ref().and_then(light_problem) {
                return Err(fail(entity.id, message));
            }
            let (x, y, z, w) = entity.rotation;
            if unit_quaternion(x.0, y.0, z.0, w.0).is_none() {
                return Err(fail(entity.id, "rotation is a zero quaternion; expected (x, y, z, w) of length 1".into()));
            }
            if let Some(MeshRef::Primitive { shape, .. }) = &entity.mesh
                && let Some(segments) = shape.segments().filter(|s| !(MIN_SEGMENTS..=MAX_SEGMENTS).contains(s))
            {
                return Err(fail(
                    entity.id,
                    format!("mesh has {segments} segments; expected {MIN_SEGMENTS} to {MAX_SEGMENTS}"),
                ));
            }
            if let Some(model) = &entity.model {
                if model.path.trim().is_empty() {
                    return Err(fail(entity.id, "model path is empty; expected a .obj, .gltf or .glb file".into()));
                }
                let mut keys = HashSet::new();
                for node in &model.nodes {
                    if !keys.insert(node.node.as_str()) {
                        return Err(fail_at(node.id, 0, format!("node {:?} is listed twice", node.node)));
                    }
                    let rotation = node.transform.map(|t| t.rotation);
                    if let Some((x, y, z, w)) = rotation
                        && unit_quaternion(x.0, y.0, z.0, w.0).is_none()
                    {
                        return Err(fail_at(
                            node.id,
                            0,
                            "rotation is a zero quaternion; expected (x, y, z, w) of length 1".into(),
                        ));
                    }
                }
            }
            if let Some(CameraFile::Orthographic { near, far, .. }) = &entity.camera
                && far.0 <= near.0
            {
                return Err(fail(entity.id, format!("orthographic far {} must be beyond near {}", far.0, near.0)));
            }
        }
        if let Some(message) = self.settings.shadows.problem() {
            return Err(SceneFileError::Settings { origin: origin.into(), message });
        }
        // A camera of a model (a glTF file's own) is named by the model: it is looked for
        // once the models are loaded (a warning there where none has the name).
        let has_models = self.entities.iter().any(|e| e.model.is_some());
        if let Some(name) = &self.settings.active_camera
            && !has_models
            && !self.entities.iter().any(|e| e.camera.is_some() && e.name == *name)
        {
            return Err(SceneFileError::Settings {
                origin: origin.into(),
                message: format!("active_camera {name:?} is not the name of a camera in this file"),
            });
        }
        Ok(())
    }

    /// Builds the scene's entities in a fresh [`Scene`], with paths relative to the current
    /// folder, and brings world transforms up to date.
    pub fn to_scene(&self) -> Scene {
        self.to_scene_with(&mut LoadContext::new("."))
    }

    /// Builds the scene with model and texture paths resolved against `base_dir` (the scene
    /// file's folder).
    pub fn to_scene_at(&self, base_dir: &Path) -> Scene {
        self.to_scene_with(&mut LoadContext::new(base_dir))
    }

    /// Builds the scene, loading models and textures through `context`. What cannot be loaded
    /// becomes a placeholder and a warning in [`SceneWarnings`]; the rest of the scene is intact.
    pub fn to_scene_with(&self, context: &mut LoadContext) -> Scene {
        let mut scene = Scene::new();
        scene.world.insert_resource(self.settings.clone());
        let mut entity_of = HashMap::new();
        let used: HashSet<u64> = self
            .entities
            .iter()
            .flat_map(|e| std::iter::once(e.id).chain(e.model.iter().flat_map(|m| m.nodes.iter().map(|n| n.id))))
            .collect();
        let mut ids = IdAllocator { used, next: 0 };
        ids.next = ids.used.iter().max().map_or(1, |m| m + 1);
        for file in &self.entities {
            let transform = transform_from(&TransformFile {
                translation: file.translation,
                rotation: file.rotation,
                scale: file.scale,
            });
            let material = file.material.as_ref().map(|m| material_from(m, context));
            let mut entity = scene.world.spawn((EntityId(file.id), transform, GlobalTransform::default()));
            if !file.name.is_empty() {
                entity.insert(Name(file.name.clone()));
            }
            if let Some(mesh) = &file.mesh {
                entity.insert(MeshComponent(MeshKey::Ref(mesh.clone())));
            }
            if let Some(m) = material {
                entity.insert(m);
            }
            if let Some(light) = &file.light {
                entity.insert(light_from_file(light));
            }
            if let Some(camera) = &file.camera {
                entity.insert(camera_from_file(camera));
            }
            if file.hidden {
                entity.insert(Hidden);
            }
            if !file.casts_shadows {
                entity.insert(CastsNoShadows);
            }
            entity_of.insert(file.id, entity.id());
        }
        for file in &self.entities {
            if let Some(model) = &file.model {
                let nodes =
                    Self::load_model_entities(&mut scene, file.id, entity_of[&file.id], model, context, &mut ids);
                entity_of.extend(nodes);
            }
        }
        for file in &self.entities {
            if let Some(parent) = file.parent {
                scene.world.entity_mut(entity_of[&file.id]).insert(ChildOf(entity_of[&parent]));
            }
        }
        if let Some(name) = &self.settings.active_camera {
            let world = &mut scene.world;
            let named = world.query::<(&Name, &Camera)>().iter(world).any(|(n, _)| n.0 == *name);
            if !named {
                context.warnings.push(format!(
                    "settings: active_camera {name:?} is not the name of a camera in this file or its models; \
                     the first camera is used"
                ));
                let settings = SceneSettings { active_camera: None, ..scene.world.resource::<SceneSettings>().clone() };
                scene.world.insert_resource(settings);
            }
        }
        scene.world.resource_mut::<SceneWarnings>().0.append(&mut context.warnings);
        scene.update();
        scene
    }

    /// Imports `model` under entity `root` and applies the file's changes; returns the entity
    /// of every node id the file names.
    fn load_model_entities(
        scene: &mut Scene,
        root_id: u64,
        root: Entity,
        model: &ModelFile,
        context: &mut LoadContext,
        ids: &mut IdAllocator,
    ) -> HashMap<u64, Entity> {
        let resolved: std::sync::Arc<Path> = context.resolve(&model.path).into();
        let overrides: HashMap<String, (u64, NodeOverride)> = model
            .nodes
            .iter()
            .map(|n| {
                let change = NodeOverride {
                    name: n.name.clone(),
                    transform: n.transform.as_ref().map(transform_from),
                    material: n.material.as_ref().map(|m| material_from(m, context)),
                };
                (n.node.clone(), (n.id, change))
            })
            .collect();
        let world = &mut scene.world;
        // Its nodes take the ids from `first_id` on: all must stay within what a file holds.
        let loaded = context.model_at(&model.path, &resolved).and_then(|imported| {
            let last = model.first_id.checked_add(imported.nodes.len().saturating_sub(1) as u64);
            if last.is_some_and(|last| last <= MAX_ENTITY_ID) {
                Ok(imported)
            } else {
                Err(format!(
                    "its {} nodes would take ids from first_id {} past the largest id, {MAX_ENTITY_ID} (2^53); \
                     expected a first_id of at most {}",
                    imported.nodes.len(),
                    model.first_id,
                    MAX_ENTITY_ID.saturating_sub(imported.nodes.len().saturating_sub(1) as u64)
                ))
            }
        });
        let (by_key, keys, missing) = match loaded {
            Ok(imported) => {
                let mut id_of = |index: usize| ids.take(model.first_id.saturating_add(index as u64));
                let by_key =
                    instantiate(world, root, root_id, &resolved, &imported, &model.deleted, &overrides, &mut id_of);
                let keys = imported.nodes.iter().map(|n| (n.key.clone(), n.parent)).collect();
                (by_key, keys, None)
            }
            Err(message) => {
                world.entity_mut(root).insert(MeshComponent(MeshKey::Placeholder));
                context.warnings.push(format!(
                    "entity {root_id}: model {:?} could not be loaded, so a placeholder stands in for it and the \
                     scene keeps its changes to the model: {message}",
                    model.path
                ));
                (HashMap::new(), Vec::new(), Some(message))
            }
        };
        let mut entity_of_id = HashMap::new();
        for node in &model.nodes {
            let entity = if let Some(&e) = by_key.get(&node.node) {
                e
            } else {
                if missing.is_none() {
                    context.warnings.push(format!(
                        "{}: node {:?} (entity {}) is no longer in the model; kept as an empty entity",
                        resolved.display(),
                        node.node,
                        node.id
                    ));
                }
                spawn_missing_node(world, root, root_id, &node.node, node.id, overrides[&node.node].1.clone())
            };
            if node.hidden {
                world.entity_mut(entity).insert(Hidden);
            }
            if !node.casts_shadows {
                world.entity_mut(entity).insert(CastsNoShadows);
            }
            entity_of_id.insert(node.id, entity);
        }
        world.entity_mut(root).insert(ModelRoot {
            path: model.path.clone(),
            resolved,
            keys,
            deleted: model.deleted.clone(),
            first_id: model.first_id,
            missing,
        });
        entity_of_id
    }

    /// The file for a scene: entities sorted by id, defaults left out, model nodes reduced to
    /// what differs from the model.
    pub fn from_scene(scene: &mut Scene) -> Self {
        let world = &mut scene.world;
        let listed: Vec<Entity> =
            world.query_filtered::<Entity, (With<EntityId>, Without<ModelNodeOf>)>().iter(world).collect();
        let world: &World = world;
        let mut entities: Vec<EntityFile> = listed.iter().filter_map(|e| entity_file(world, *e)).collect();
        // Sorted through a permutation: entity files are large, and moving each once is cheaper.
        let mut order: Vec<(u64, usize)> = entities.iter().enumerate().map(|(i, e)| (e.id, i)).collect();
        order.sort_unstable();
        let mut slots: Vec<Option<EntityFile>> = entities.drain(..).map(Some).collect();
        let entities = order.iter().filter_map(|&(_, i)| slots[i].take()).collect();
        Self { format_version: FORMAT_VERSION, settings: world.resource::<SceneSettings>().clone(), entities }
    }
}

/// The file form of one entity the scene file lists: any scene entity but a model node, whose
/// changes are written in its model root's entry. `None` for a model node or a non-scene entity.
pub fn entity_file(world: &World, entity: Entity) -> Option<EntityFile> {
    let e = world.get_entity(entity).ok()?;
    if e.contains::<ModelNodeOf>() {
        return None;
    }
    let id = e.get::<EntityId>()?.0;
    let TransformFile { translation, rotation, scale } =
        transform_file(&e.get::<Transform>().copied().unwrap_or_default());
    let model = e.get::<ModelRoot>().map(|root| model_file(world, entity, id, root));
    Some(EntityFile {
        id,
        name: e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default(),
        parent: e.get::<ChildOf>().and_then(|c| world.get::<EntityId>(c.parent())).map(|p| p.0),
        translation,
        rotation,
        scale,
        mesh: e.get::<MeshComponent>().and_then(|m| match &m.0 {
            MeshKey::Ref(r) => Some(r.clone()),
            _ => None,
        }),
        material: e.get::<PhongMaterial>().map(material_file),
        light: e.get::<Light>().map(light_to_file),
        camera: e.get::<Camera>().map(camera_to_file),
        model,
        hidden: e.contains::<Hidden>(),
        casts_shadows: !e.contains::<CastsNoShadows>(),
    })
}

/// A model root's entry: the nodes below it that differ from the model (or that the file must
/// name as a parent), and the nodes deleted.
fn model_file(world: &World, root_entity: Entity, root_id: u64, root: &ModelRoot) -> ModelFile {
    let mut present = HashSet::new();
    let mut nodes = Vec::new();
    let mut stack: Vec<Entity> = world.get::<Children>(root_entity).map(|c| c.to_vec()).unwrap_or_default();
    while let Some(entity) = stack.pop() {
        let Some(node) = world.get::<ModelNodeOf>(entity).filter(|n| n.root == root_id) else { continue };
        present.insert(node.key.clone());
        let children = world.get::<Children>(entity);
        // A node with a child the user added is written, so the child can name it as its parent.
        let pinned = children.is_some_and(|c| c.iter().any(|k| world.get::<ModelNodeOf>(k).is_none()));
        if let Some(children) = children {
            stack.extend(children.iter());
        }
        let name = world.get::<Name>(entity).map(|n| n.0.clone()).unwrap_or_default();
        let transform = world.get::<Transform>(entity).copied().unwrap_or_default();
        let material = world.get::<PhongMaterial>(entity);
        let hidden = world.get::<Hidden>(entity).is_some();
        let casts_shadows = world.get::<CastsNoShadows>(entity).is_none();
        let change = node_override(node, &name, &transform, material);
        if change != NodeOverride::default() || pinned || node.base.is_none() || hidden || !casts_shadows {
            let id = world.get::<EntityId>(entity).map_or(0, |id| id.0);
            nodes.push(NodeFile {
                node: node.key.clone(),
                id,
                name: change.name,
                transform: change.transform.as_ref().map(transform_file),
                material: change.material.as_ref().map(material_file),
                hidden,
                casts_shadows,
            });
        }
    }
    let mut deleted = root.deleted.clone();
    // A node is deleted when its entity is gone; only the top of a deleted subtree is written.
    let mut gone = vec![false; root.keys.len()];
    for (i, (key, parent)) in root.keys.iter().enumerate() {
        gone[i] = !present.contains(key);
        let parent_gone = parent.is_some_and(|p| gone[p]);
        if gone[i] && !parent_gone && !deleted.contains(key) {
            deleted.push(key.clone());
        }
    }
    nodes.sort_by_key(|n| n.id);
    ModelFile { path: root.path.clone(), first_id: root.first_id, deleted, nodes }
}

/// The largest entity id a scene file may hold: exact as a JSON number (`lantern inspect
/// --json`), and so far from `u64::MAX` that the next id after any in the file (and model nodes'
/// ids counted from a first id) cannot overflow.
pub const MAX_ENTITY_ID: u64 = 1 << 53;

/// Entity ids for model nodes: the one asked for when it is free, else a fresh one.
struct IdAllocator {
    used: HashSet<u64>,
    next: u64,
}

impl IdAllocator {
    fn take(&mut self, wanted: u64) -> u64 {
        let id = if self.used.contains(&wanted) || wanted == 0 {
            while self.used.contains(&self.next) {
                self.next += 1;
            }
            self.next
        } else {
            wanted
        };
        self.used.insert(id);
        id
    }
}

/// `(x, y, z, w)` scaled to unit length, left bit-for-bit alone when it already is (to rounding),
/// so that save, load, save writes identical bytes. It is divided by its largest component first,
/// so a squared length past f64 (1e200) or below it (1e-200) still gives the rotation meant;
/// `None` only for a true zero (or a non-finite component).
pub fn unit_quaternion(x: f64, y: f64, z: f64, w: f64) -> Option<DQuat> {
    let q = DQuat::from_xyzw(x, y, z, w);
    let largest = x.abs().max(y.abs()).max(z.abs()).max(w.abs());
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    if (q.length_squared() - 1.0).abs() < 1e-12 {
        return Some(q);
    }
    Some(DQuat::from_xyzw(x / largest, y / largest, z / largest, w / largest).normalize())
}

/// Where entity `id` is written: the 1-based line of its `occurrence`-th (0-based) `id: N`,
/// as ":LINE" for messages, or "" when it cannot be found.
fn line_of_id(text: &str, id: u64, occurrence: usize) -> String {
    let wanted = id.to_string();
    let mut lines = text.lines().enumerate().filter(|(_, line)| {
        let mut rest = line.trim_start();
        while let Some(at) = rest.find("id:") {
            let before = rest[..at].chars().next_back();
            let number: String = rest[at + 3..].trim_start().chars().take_while(char::is_ascii_digit).collect();
            if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_')) && number == wanted {
                return true;
            }
            rest = &rest[at + 3..];
        }
        false
    });
    lines.nth(occurrence).map_or_else(String::new, |(i, _)| format!(":{}", i + 1))
}

fn attenuation_from(a: AttenuationFile) -> Attenuation {
    Attenuation { constant: a.constant.0, linear: a.linear.0, quadratic: a.quadratic.0 }
}

fn attenuation_to(a: Attenuation) -> AttenuationFile {
    AttenuationFile {
        constant: NonNegative(a.constant),
        linear: NonNegative(a.linear),
        quadratic: NonNegative(a.quadratic),
    }
}

/// What is wrong with a light that each of its numbers cannot say alone: its `c_l`, colour times
/// intensity, past [`MAX_MAGNITUDE`] (the GPU's f32 must hold it).
fn light_problem(light: &LightFile) -> Option<String> {
    crate::elements::radiance_problem(light_from_file(light).radiance())
}

fn light_from_file(light: &LightFile) -> Light {
    match *light {
        LightFile::Directional { color, intensity, shadows, muted } => Light {
            kind: LightKind::Directional,
            color: color_from(color),
            intensity: intensity.0,
            attenuation: Attenuation::NONE,
            shadows,
            muted,
        },
        LightFile::Point { color, intensity, attenuation, shadows, muted } => Light {
            kind: LightKind::Point,
            color: color_from(color),
            intensity: intensity.0,
            attenuation: attenuation_from(attenuation),
            shadows,
            muted,
        },
        LightFile::Spot { color, intensity, attenuation, cutoff_deg, exponent, shadows, muted } => Light {
            kind: LightKind::Spot { cutoff_deg: cutoff_deg.0, exponent: exponent.0 },
            color: color_from(color),
            intensity: intensity.0,
            attenuation: attenuation_from(attenuation),
            shadows,
            muted,
        },
    }
}

fn light_to_file(light: &Light) -> LightFile {
    let color = color_file(light.color);
    let attenuation = attenuation_to(light.attenuation);
    let (shadows, muted) = (light.shadows, light.muted);
    let intensity = NonNegative(light.intensity);
    match light.kind {
        LightKind::Directional => LightFile::Directional { color, intensity, shadows, muted },
        LightKind::Point => LightFile::Point { color, intensity, attenuation, shadows, muted },
        LightKind::Spot { cutoff_deg, exponent } => LightFile::Spot {
            color,
            intensity,
            attenuation,
            cutoff_deg: CutoffDeg(cutoff_deg),
            exponent: NonNegative(exponent),
            shadows,
            muted,
        },
    }
}

fn camera_from_file(camera: &CameraFile) -> Camera {
    let projection = match *camera {
        CameraFile::Perspective { fov_y_deg, near } => Projection::Perspective { fov_y_deg: fov_y_deg.0, near: near.0 },
        CameraFile::Orthographic { height, near, far } => {
            Projection::Orthographic { height: height.0, near: near.0, far: far.0 }
        }
    };
    Camera { projection }
}

fn camera_to_file(camera: &Camera) -> CameraFile {
    match camera.projection {
        Projection::Perspective { fov_y_deg, near } => {
            CameraFile::Perspective { fov_y_deg: FovDeg(fov_y_deg), near: Positive(near) }
        }
        Projection::Orthographic { height, near, far } => {
            CameraFile::Orthographic { height: Positive(height), near: Finite(near), far: Finite(far) }
        }
    }
}
