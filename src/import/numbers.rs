//! The numbers an import hands on are ones the GPU's f32 arithmetic holds
//! ([`MAX_MAGNITUDE`]): a mesh vertex or node transform past it is refused with its place, a
//! material, light or camera value past it is replaced, with a warning. So `import` never writes
//! a scene `render` refuses, and the GPU and the f64 reference draw the same.

use std::path::Path;

use glam::DVec3;

use super::{ImportError, Model};
use crate::assets::texture::UvTransform;
use crate::elements::PhongMaterial;
use crate::elements::{MAX_MAGNITUDE, MIN_MAGNITUDE, flush_tiny, flush_tiny_vec, representable};

/// The first vertex with a component that is not [`representable`], and that component.
fn first_bad<const N: usize>(values: &[[f32; N]]) -> Option<(usize, f32)> {
    values
        .iter()
        .enumerate()
        .find_map(|(i, v)| v.iter().copied().find(|c| !representable(f64::from(*c))).map(|c| (i, c)))
}

fn bad_vec(v: DVec3) -> Option<f64> {
    v.to_array().into_iter().find(|c| !representable(*c))
}

/// Refuses meshes and node transforms past [`MAX_MAGNITUDE`]; replaces material, light and
/// camera values past it, with one warning per kind.
pub(super) fn check(path: &Path, model: &mut Model) -> Result<(), ImportError> {
    let expected = "expected finite numbers of magnitude at most 1e15 (what the GPU's f32 arithmetic holds)";
    for (m, mesh) in model.meshes.iter().enumerate() {
        let found = [
            ("position", first_bad(&mesh.positions)),
            ("texture coordinate", first_bad(&mesh.uvs)),
            ("colour", first_bad(&mesh.colors)),
        ];
        for (what, bad) in found {
            if let Some((vertex, value)) = bad {
                return Err(ImportError::invalid(
                    path,
                    format!(": mesh {m}"),
                    format!("vertex {vertex} has a {what} of {value}; {expected}"),
                ));
            }
        }
    }
    // Vertex colours multiply k_a and k_d: the one rule for small numbers holds for them too.
    for mesh in &mut model.meshes {
        let tiny = |c: &f32| *c != 0.0 && f64::from(c.abs()) < MIN_MAGNITUDE;
        if mesh.colors.iter().flatten().any(tiny) {
            for c in std::sync::Arc::make_mut(mesh).colors.iter_mut().flatten() {
                if tiny(c) {
                    *c = 0.0;
                }
            }
        }
    }
    let (mut materials, mut uv_transforms, mut lights, mut cameras) = (0usize, 0usize, 0usize, 0usize);
    let default = PhongMaterial::default();
    for node in &mut model.nodes {
        let t = node.transform;
        let q = t.rotation;
        if let Some(value) = bad_vec(t.translation)
            .or_else(|| bad_vec(t.scale))
            .or_else(|| [q.x, q.y, q.z, q.w].into_iter().find(|c| !c.is_finite()))
        {
            return Err(ImportError::invalid(
                path,
                format!(": node {} ({:?})", node.key, node.name),
                format!("its transform holds {value}; {expected}"),
            ));
        }
        if let Some((_, material)) = &mut node.mesh {
            for (value, fallback) in [
                (&mut material.ambient, default.ambient),
                (&mut material.diffuse, default.diffuse),
                (&mut material.specular, default.specular),
                (&mut material.emissive, DVec3::ZERO),
            ] {
                if bad_vec(*value).is_some() {
                    *value = fallback;
                    materials += 1;
                }
            }
            if !representable(material.shininess) {
                material.shininess = default.shininess;
                materials += 1;
            }
            if let Some(texture) = &mut material.diffuse_texture
                && texture.uv_transform.rows.iter().flatten().any(|v| !representable(*v))
            {
                texture.uv_transform = UvTransform::default();
                uv_transforms += 1;
            }
        }
        if let Some(light) = &mut node.light
            && bad_vec(light.color).is_some()
        {
            light.color = light.color.map(|c| if c.is_nan() { 0.0 } else { c.clamp(0.0, MAX_MAGNITUDE) });
            lights += 1;
        }
        if let Some(camera) = &node.camera
            && !camera.projection.numbers().iter().all(|v| representable(*v) && (*v == 0.0 || v.abs() >= MIN_MAGNITUDE))
        {
            node.camera = None;
            cameras += 1;
        }
        flush_node(node);
    }
    let file = path.display();
    for (count, message) in [
        (materials, "material values were NaN or past 1e15 (what the GPU holds); the defaults are used for them"),
        (uv_transforms, "texture transforms held values past 1e15; those textures are drawn untransformed"),
        (lights, "light colours were NaN or past 1e15; they are clamped to 0 to 1e15"),
        (cameras, "cameras held values past 1e15 or below 1e-15; they are left out"),
    ] {
        if count > 0 {
            model.warnings.push(format!("{file}: {count} {message}"));
        }
    }
    Ok(())
}

/// The one rule for small numbers (`elements::MIN_MAGNITUDE`): below 1e-15 is 0, in the
/// node's transform, material and light, as in a scene file.
fn flush_node(node: &mut super::ModelNode) {
    let t = &mut node.transform;
    t.translation = flush_tiny_vec(t.translation);
    t.scale = flush_tiny_vec(t.scale);
    if let Some((_, material)) = &mut node.mesh {
        for c in [&mut material.ambient, &mut material.diffuse, &mut material.specular, &mut material.emissive] {
            *c = flush_tiny_vec(*c);
        }
        material.shininess = flush_tiny(material.shininess);
    }
    if let Some(light) = &mut node.light {
        light.color = flush_tiny_vec(light.color);
        light.intensity = flush_tiny(light.intensity);
        let a = &mut light.attenuation;
        (a.constant, a.linear, a.quadratic) = (flush_tiny(a.constant), flush_tiny(a.linear), flush_tiny(a.quadratic));
        if let crate::elements::LightKind::Spot { exponent, .. } = &mut light.kind {
            *exponent = flush_tiny(*exponent);
        }
    }
}
