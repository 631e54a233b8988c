//! What Lantern's glTF export writes into `extras.lantern` beside the standard values, so its
//! own files come back without loss (`docs/export.md`): the exact Phong values of each light and
//! material, and a digest of the standard values written with them. The importer takes the
//! exact values only while the digest matches what the file's standard values are now; where
//! another tool changed them since, it derives the light or material from them, as for any
//! glTF file, and says so.

use serde::{Deserialize, Serialize};

use crate::elements::{Attenuation, Camera, Light, LightKind, PhongMaterial, Projection, Transform};

/// The version of this schema; a file with another is read by its standard values only.
pub const FORMAT: u32 = 1;

/// `asset.extras.lantern`: the file was written by Lantern.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AssetExtras {
    pub format: u32,
    /// The scene camera `render` used, by name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active_camera: Option<String>,
    /// World coordinates of the file's origin: node translations are relative to it.
    #[serde(default)]
    pub origin: [f64; 3],
    /// The scene's settings (background, shadow technique) as its scene file writes them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<serde_json::Value>,
}

/// A node's `extras.lantern`: the entity it was, and what glTF has no place for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeExtras {
    pub id: u64,
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadows: bool,
    /// The transform and camera in f64, where f32 (the format's) does not hold them exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact: Option<ExactNode>,
}

/// A node's transform (relative to its parent, or to the file's origin at the top) and camera
/// exactly, with [`node_digest`] of the standard values written beside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactNode {
    pub translation: [f64; 3],
    /// x, y, z, w.
    pub rotation: [f64; 4],
    pub scale: [f64; 3],
    /// `[fov_y_deg, near]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perspective: Option<[f64; 2]>,
    /// `[height, near, far]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orthographic: Option<[f64; 3]>,
    pub digest: String,
}

impl ExactNode {
    pub fn new(transform: &Transform, camera: Option<&Camera>, digest: String) -> Self {
        let q = transform.rotation;
        let (perspective, orthographic) = match camera.map(|c| c.projection) {
            Some(Projection::Perspective { fov_y_deg, near }) => (Some([fov_y_deg, near]), None),
            Some(Projection::Orthographic { height, near, far }) => (None, Some([height, near, far])),
            None => (None, None),
        };
        Self {
            translation: transform.translation.to_array(),
            rotation: [q.x, q.y, q.z, q.w],
            scale: transform.scale.to_array(),
            perspective,
            orthographic,
            digest,
        }
    }

    /// The transform, checked as a scene file's is.
    pub fn transform(&self) -> Result<Transform, String> {
        let finite = |values: &[f64]| values.iter().all(|v| crate::elements::representable(*v));
        if !finite(&self.translation) || !finite(&self.rotation) || !finite(&self.scale) {
            return Err("a transform value is not a finite number within range".into());
        }
        let rotation = glam::DQuat::from_array(self.rotation);
        if rotation.length_squared() < 1e-24 {
            return Err("the rotation is not a rotation (zero length)".into());
        }
        Ok(Transform {
            translation: glam::DVec3::from_array(self.translation),
            rotation: rotation.normalize(),
            scale: glam::DVec3::from_array(self.scale),
        })
    }

    /// The camera, where the node has one, with the ranges a scene file accepts.
    pub fn camera(&self) -> Result<Option<Camera>, String> {
        let projection = match (self.perspective, self.orthographic) {
            (Some([fov_y_deg, near]), None) if fov_y_deg > 0.0 && fov_y_deg < 180.0 && near > 0.0 && near < 1e15 => {
                Projection::Perspective { fov_y_deg, near }
            }
            (None, Some([height, near, far]))
                if height > 0.0 && height < 1e15 && near < far && far < 1e15 && near > -1e15 =>
            {
                Projection::Orthographic { height, near, far }
            }
            (None, None) => return Ok(None),
            _ => return Err("the camera's values are out of range".into()),
        };
        Ok(Some(Camera { projection }))
    }
}

fn yes() -> bool {
    true
}

#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_true(value: &bool) -> bool {
    *value
}

/// A mesh's `extras.lantern`: whether Lantern draws it as a closed surface (back faces never
/// seen, so skipped), which its topology need not show (a sphere's poles and seams), for the
/// vertex and index counts written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshExtras {
    pub closed: bool,
    pub vertices: usize,
    pub indices: usize,
}

/// A `KHR_lights_punctual` light's `extras.lantern`: the light exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightExtras {
    /// "directional", "point" or "spot".
    pub kind: String,
    pub color: [f64; 3],
    pub intensity: f64,
    /// `k_c`, `k_l`, `k_q`.
    pub attenuation: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cutoff_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    pub shadows: bool,
    pub muted: bool,
    /// [`light_digest`] of the standard values written beside.
    pub digest: String,
}

impl LightExtras {
    pub fn new(light: &Light, digest: String) -> Self {
        let (kind, cutoff_deg, exponent) = match light.kind {
            LightKind::Directional => ("directional", None, None),
            LightKind::Point => ("point", None, None),
            LightKind::Spot { cutoff_deg, exponent } => ("spot", Some(cutoff_deg), Some(exponent)),
        };
        let a = light.attenuation;
        Self {
            kind: kind.to_owned(),
            color: light.color.to_array(),
            intensity: light.intensity,
            attenuation: [a.constant, a.linear, a.quadratic],
            cutoff_deg,
            exponent,
            shadows: light.shadows,
            muted: light.muted,
            digest,
        }
    }

    /// The light, or why these values are not one (a hand-edited file).
    pub fn light(&self) -> Result<Light, String> {
        let kind = match (self.kind.as_str(), self.cutoff_deg, self.exponent) {
            ("directional", _, _) => LightKind::Directional,
            ("point", _, _) => LightKind::Point,
            ("spot", Some(cutoff_deg), Some(exponent)) => LightKind::Spot { cutoff_deg, exponent },
            (kind, _, _) => return Err(format!("light kind {kind:?} with cutoff and exponent as given")),
        };
        let [constant, linear, quadratic] = self.attenuation;
        let light = Light {
            kind,
            color: self.color.into(),
            intensity: self.intensity,
            attenuation: Attenuation { constant, linear, quadratic },
            shadows: self.shadows,
            muted: self.muted,
        };
        let mut numbers = vec![self.intensity, constant, linear, quadratic];
        numbers.extend(self.color);
        numbers.extend(self.cutoff_deg);
        numbers.extend(self.exponent);
        if numbers.iter().any(|n| !crate::elements::representable(*n) || *n < 0.0) {
            return Err("a number that is negative, not finite or past 1e15".to_owned());
        }
        Ok(light)
    }
}

/// A material's `extras.lantern`: the Phong values exactly (the texture is the standard one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialExtras {
    pub ambient: [f64; 3],
    pub diffuse: [f64; 3],
    pub specular: [f64; 3],
    pub shininess: f64,
    pub emissive: [f64; 3],
    /// [`material_digest`] of the standard values written beside.
    pub digest: String,
}

impl MaterialExtras {
    pub fn new(material: &PhongMaterial, digest: String) -> Self {
        Self {
            ambient: material.ambient.to_array(),
            diffuse: material.diffuse.to_array(),
            specular: material.specular.to_array(),
            shininess: material.shininess,
            emissive: material.emissive.to_array(),
            digest,
        }
    }

    /// The material with `texture` (the file's standard base-colour texture), or why these
    /// values are not one.
    pub fn material(&self, texture: Option<crate::elements::TextureBinding>) -> Result<PhongMaterial, String> {
        let mut numbers = vec![self.shininess];
        for rgb in [self.ambient, self.diffuse, self.specular, self.emissive] {
            numbers.extend(rgb);
        }
        if numbers.iter().any(|n| !crate::elements::representable(*n) || *n < 0.0) {
            return Err("a number that is negative, not finite or past 1e15".to_owned());
        }
        Ok(PhongMaterial {
            ambient: self.ambient.into(),
            diffuse: self.diffuse.into(),
            specular: self.specular.into(),
            shininess: self.shininess,
            emissive: self.emissive.into(),
            diffuse_texture: texture,
        })
    }
}

/// The standard values of a `KHR_lights_punctual` light, as a reader holds them (f32).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandardLight {
    /// "directional", "point" or "spot".
    pub kind: &'static str,
    pub color: [f32; 3],
    pub intensity: f32,
    pub range: Option<f32>,
    /// Inner and outer cone angles (spot lights; 0 otherwise).
    pub cones: [f32; 2],
}

/// The standard values of a material, as a reader holds them (f32).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandardMaterial {
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    pub emissive: [f32; 3],
    pub emissive_strength: f32,
    pub specular: f32,
    pub specular_color: [f32; 3],
    pub has_texture: bool,
}

/// The standard values of a node, as a reader holds them (f32): translation, rotation (x, y,
/// z, w), scale, and its camera's `[yfov, znear]` or `[xmag, ymag, znear, zfar]`.
#[derive(Clone, Debug, PartialEq)]
pub struct StandardNode {
    pub translation: [f32; 3],
    pub rotation: [f32; 4],
    pub scale: [f32; 3],
    pub camera: Vec<f32>,
}

/// A digest of a node's standard values: equal while nobody changed them.
pub fn node_digest(node: &StandardNode) -> String {
    let mut bits: Vec<u32> =
        node.translation.iter().chain(&node.rotation).chain(&node.scale).map(|v| v.to_bits()).collect();
    bits.extend(node.camera.iter().map(|v| v.to_bits()));
    digest(b"node", &bits)
}

/// A digest of a light's standard values: equal while nobody changed them.
pub fn light_digest(light: &StandardLight) -> String {
    let mut bits = vec![light.intensity.to_bits(), light.range.map_or(u32::MAX, f32::to_bits)];
    bits.extend(light.color.map(f32::to_bits));
    bits.extend(light.cones.map(f32::to_bits));
    digest(light.kind.as_bytes(), &bits)
}

/// A digest of a material's standard values: equal while nobody changed them.
pub fn material_digest(material: &StandardMaterial) -> String {
    let mut bits = vec![
        material.metallic.to_bits(),
        material.roughness.to_bits(),
        material.emissive_strength.to_bits(),
        material.specular.to_bits(),
        u32::from(material.has_texture),
    ];
    bits.extend(material.base_color.map(f32::to_bits));
    bits.extend(material.emissive.map(f32::to_bits));
    bits.extend(material.specular_color.map(f32::to_bits));
    digest(b"material", &bits)
}

/// FNV-1a (64 bits) over a tag and numbers' bits, as hex: not for security, only to see that
/// values are still the ones written.
fn digest(tag: &[u8], bits: &[u32]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in tag.iter().copied().chain(bits.iter().flat_map(|b| b.to_le_bytes())) {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("fnv1a64:{hash:016x}")
}

/// The `lantern` member of a JSON `extras` object, read as `T`: `None` without one, an error
/// where it does not fit `T`.
pub fn read<T: serde::de::DeserializeOwned>(extras: Option<&str>) -> Option<Result<T, String>> {
    let value: serde_json::Value = serde_json::from_str(extras?).ok()?;
    let lantern = value.get("lantern")?;
    Some(serde_json::from_value(lantern.clone()).map_err(|e| e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digests_change_with_any_standard_value() {
        let light =
            StandardLight { kind: "spot", color: [1.0, 0.5, 0.25], intensity: 3.0, range: None, cones: [0.2, 0.5] };
        let base = light_digest(&light);
        assert_eq!(base, light_digest(&light.clone()));
        assert_ne!(base, light_digest(&StandardLight { intensity: 3.000_001, ..light }));
        assert_ne!(base, light_digest(&StandardLight { kind: "point", ..light }));
        assert_ne!(base, light_digest(&StandardLight { cones: [0.2, 0.51], ..light }));
        let material = StandardMaterial {
            base_color: [0.8, 0.8, 0.8, 1.0],
            metallic: 0.0,
            roughness: 0.5,
            emissive: [0.0; 3],
            emissive_strength: 1.0,
            specular: 1.0,
            specular_color: [0.2; 3],
            has_texture: false,
        };
        let base = material_digest(&material);
        assert_ne!(base, material_digest(&StandardMaterial { has_texture: true, ..material }));
        assert_ne!(base, material_digest(&StandardMaterial { roughness: 0.4, ..material }));
    }

    #[test]
    fn exact_values_come_back_and_bad_ones_are_refused() {
        let light = Light {
            kind: LightKind::Spot { cutoff_deg: 30.0, exponent: 7.5 },
            color: glam::DVec3::new(0.1, 0.2, 0.3),
            intensity: 2.0,
            attenuation: Attenuation { constant: 1.0, linear: 0.25, quadratic: 0.125 },
            shadows: true,
            muted: true,
        };
        let extras = LightExtras::new(&light, "d".into());
        let text = serde_json::json!({ "lantern": extras }).to_string();
        let back: LightExtras = read(Some(&text)).unwrap().unwrap();
        assert_eq!(back.light().unwrap(), light);
        let bad = LightExtras { intensity: -1.0, ..extras };
        assert!(bad.light().is_err());
        assert!(read::<LightExtras>(Some(r#"{"other": 1}"#)).is_none());
        assert!(read::<LightExtras>(Some(r#"{"lantern": {"kind": 3}}"#)).unwrap().is_err());
    }
}
