//! What a scene's and a model's objects are made of, as plain data: transforms, Phong
//! materials, lights and cameras, and the rule for the numbers in them. The importer produces
//! them and the scene holds them as ECS components; this layer knows neither.
//!
//! Transforms are f64 so that a scene far from the origin keeps its precision until the renderer
//! subtracts the camera position.

use std::sync::Arc;

use bevy_ecs::prelude::Component;
use glam::{DAffine3, DQuat, DVec3};

use crate::assets::texture::{Sampler, TextureData, UvTransform};

/// The largest magnitude a number in a scene may have. The GPU computes in f32 (largest
/// 3.4e38): a light's colour over the smallest attenuation denominator (1e-6), times a material
/// term, summed over 256 lights, stays finite below this, so the GPU and the f64 reference draw
/// the same (docs/robustness.md, "Numbers").
pub const MAX_MAGNITUDE: f64 = 1e15;

/// Finite and within [`MAX_MAGNITUDE`].
pub fn representable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// The smallest magnitude a number in a scene has other than 0: a smaller one is read as 0
/// ([`flush_tiny`]), everywhere a number enters a scene (scene files, imports, the inspector).
/// With both bounds, a product or quotient of two scene numbers lies within 1e-30 to 1e30, well
/// inside f32's normal range (1.2e-38 to 3.4e38), so no number means something else on the GPU
/// than in the f64 reference: a near plane of 1e-46 would be 0 in f32 (docs/robustness.md).
pub const MIN_MAGNITUDE: f64 = 1e-15;

/// `v`, or 0 where its magnitude is below [`MIN_MAGNITUDE`] (a difference under one part in 1e15
/// of the largest length a scene holds).
pub fn flush_tiny(v: f64) -> f64 {
    if v.abs() < MIN_MAGNITUDE { 0.0 } else { v }
}

/// [`flush_tiny`] of each component.
pub fn flush_tiny_vec(v: DVec3) -> DVec3 {
    DVec3::new(flush_tiny(v.x), flush_tiny(v.y), flush_tiny(v.z))
}

/// Transform relative to the parent (or the world for roots): scale, then rotate, then translate.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self { translation: DVec3::ZERO, rotation: DQuat::IDENTITY, scale: DVec3::ONE };

    pub fn from_translation(translation: DVec3) -> Self {
        Self { translation, ..Self::IDENTITY }
    }

    /// `parent_from_local` as an affine matrix.
    pub fn to_affine(&self) -> DAffine3 {
        DAffine3::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// RGB colour or reflectance, linear, each channel >= 0.
pub type Rgb = DVec3;

/// Classic Phong material: `k_a`, `k_d`, `k_s` and shininess `p`, plus an emitted colour
/// (see `docs/lighting.md`).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct PhongMaterial {
    pub ambient: Rgb,
    pub diffuse: Rgb,
    pub specular: Rgb,
    pub shininess: f64,
    /// Added to the lit colour, independent of lights (glTF and MTL emission).
    pub emissive: Rgb,
    /// Texture whose colour multiplies `k_a` and `k_d`.
    pub diffuse_texture: Option<TextureBinding>,
}

impl Default for PhongMaterial {
    fn default() -> Self {
        Self {
            ambient: DVec3::splat(0.1),
            diffuse: DVec3::splat(0.8),
            specular: DVec3::splat(0.2),
            shininess: 32.0,
            emissive: DVec3::ZERO,
            diffuse_texture: None,
        }
    }
}

/// A texture as a material uses it.
#[derive(Clone, Debug)]
pub struct TextureBinding {
    pub texture: Arc<TextureData>,
    /// The path as the scene file writes it (relative to the scene); `None` for a texture that
    /// belongs to an imported model and is found again through the model.
    pub path: Option<String>,
    pub sampler: Sampler,
    pub uv_transform: UvTransform,
}

impl PartialEq for TextureBinding {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.texture, &other.texture)
            && self.path == other.path
            && self.sampler == other.sampler
            && self.uv_transform == other.uv_transform
    }
}

/// Distance attenuation `1 / (constant + linear d + quadratic d^2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f64,
    pub linear: f64,
    pub quadratic: f64,
}

impl Default for Attenuation {
    fn default() -> Self {
        Self::NONE
    }
}

impl Attenuation {
    /// No falloff with distance.
    pub const NONE: Self = Self { constant: 1.0, linear: 0.0, quadratic: 0.0 };
}

/// The three light types of the course notes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Light from infinitely far along the entity's forward axis.
    Directional,
    /// Light from the entity's position in all directions.
    Point,
    /// Light from the entity's position in a cone around its forward axis.
    Spot {
        /// Half-angle of the cone in degrees, in (0, 180].
        cutoff_deg: f64,
        /// Falloff exponent `f` in `(-L.d)^f`, >= 0.
        exponent: f64,
    },
}

/// Why a light's `c_l` (colour times intensity) cannot be used, or `None`: each channel must stay
/// within [`MAX_MAGNITUDE`], as every number the GPU uses.
pub fn radiance_problem(radiance: DVec3) -> Option<String> {
    radiance.to_array().iter().any(|c| !representable(*c)).then(|| {
        format!(
            "light: colour x intensity is ({:e}, {:e}, {:e}); expected each channel at most 1e15 \
             (lower the intensity or the colour)",
            radiance.x, radiance.y, radiance.z
        )
    })
}

/// A light source. Its position and direction come from the entity's `GlobalTransform` (in `scene::components`):
/// direction is the rotation applied to [`Light::FORWARD_LOCAL`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// The light's colour; the light model's `c_l` is `color * intensity`.
    pub color: Rgb,
    /// A factor on the colour: power apart from hue (1 in files that do not say).
    pub intensity: f64,
    /// Ignored for directional lights.
    pub attenuation: Attenuation,
    /// Surfaces that cast shadows block this light's diffuse and specular terms
    /// (see `docs/lighting.md`); off by default, as in the course notes' model.
    pub shadows: bool,
    /// Muted by the user: it gives no light (its mesh still shows), and stays so in the file.
    pub muted: bool,
}

impl Light {
    /// The axis a light shines along in its own frame (as in Godot and three.js: -Z).
    pub const FORWARD_LOCAL: DVec3 = DVec3::NEG_Z;

    /// The light model's `c_l`: the colour times the intensity.
    pub fn radiance(&self) -> DVec3 {
        self.color * self.intensity
    }
}

/// How a camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with an infinite far plane. The field of view is kept in degrees, as the
    /// user typed it, so saving never changes it by a rounding step.
    Perspective { fov_y_deg: f64, near: f64 },
    /// Orthographic: `height` world units fit the image vertically.
    Orthographic { height: f64, near: f64, far: f64 },
}

impl Projection {
    /// Every number it holds.
    pub fn numbers(&self) -> Vec<f64> {
        match *self {
            Self::Perspective { fov_y_deg, near } => vec![fov_y_deg, near],
            Self::Orthographic { height, near, far } => vec![height, near, far],
        }
    }
}

/// A camera looks along its entity's local -Z with +Y up.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub projection: Projection,
}

impl Default for Camera {
    fn default() -> Self {
        Self { projection: Projection::Perspective { fov_y_deg: 50.0, near: 0.05 } }
    }
}
