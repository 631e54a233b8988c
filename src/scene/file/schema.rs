//! The scene file's serde form: entities, models and their nodes, transforms, materials,
//! lights and cameras, with default values left out when written.

use bevy_ecs::prelude::*;
use glam::DVec3;

use super::{
    AnyFinite, ColorFile, CutoffDeg, Deserialize, Finite, FovDeg, NonNegative, Positive, QuatFile, Serialize, Vec3File,
    color_file, is_default, is_true, is_white, vec3_file, white, yes,
};
use crate::assets::mesh_ref::MeshRef;
use crate::scene::components::PhongMaterial;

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

pub(super) fn zero3() -> Vec3File {
    vec3_file(DVec3::ZERO)
}
pub(super) fn is_zero3(v: &Vec3File) -> bool {
    *v == zero3()
}
pub(super) fn one3() -> Vec3File {
    vec3_file(DVec3::ONE)
}
pub(super) fn is_one3(v: &Vec3File) -> bool {
    *v == one3()
}
pub(super) fn identity_quat() -> QuatFile {
    (AnyFinite(0.0), AnyFinite(0.0), AnyFinite(0.0), AnyFinite(1.0))
}
pub(super) fn is_identity_quat(q: &QuatFile) -> bool {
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

pub(super) fn black() -> ColorFile {
    color_file(DVec3::ZERO)
}
pub(super) fn is_black(c: &ColorFile) -> bool {
    *c == black()
}

pub(super) fn default_ambient() -> ColorFile {
    color_file(PhongMaterial::default().ambient)
}
pub(super) fn is_default_ambient(c: &ColorFile) -> bool {
    *c == default_ambient()
}
pub(super) fn default_diffuse() -> ColorFile {
    color_file(PhongMaterial::default().diffuse)
}
pub(super) fn is_default_diffuse(c: &ColorFile) -> bool {
    *c == default_diffuse()
}
pub(super) fn default_specular() -> ColorFile {
    color_file(PhongMaterial::default().specular)
}
pub(super) fn is_default_specular(c: &ColorFile) -> bool {
    *c == default_specular()
}
pub(super) fn default_shininess() -> NonNegative {
    NonNegative(PhongMaterial::default().shininess)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
pub(super) fn is_default_shininess(p: &NonNegative) -> bool {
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

pub(super) fn one() -> NonNegative {
    NonNegative(1.0)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
pub(super) fn is_one(v: &NonNegative) -> bool {
    v.0 == 1.0
}
pub(super) fn zero() -> NonNegative {
    NonNegative(0.0)
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
pub(super) fn is_zero(v: &NonNegative) -> bool {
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
