//! What a renderer needs from a scene, extracted once per frame as plain f64 data: the camera,
//! every draw with its world transform and shading, every light in world space, and the meshes.
//!
//! The GPU renderer and the reference renderer both draw a [`SceneView`], so they cannot disagree
//! about what is in the picture.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DAffine3, DMat3, DMat4, DVec3};

use super::components::{Camera, GlobalTransform, LightKind, Name, Projection};
use super::render_sync::DrawSlots;
use super::{EntityId, Scene, SceneSettings, ShadowSettings};
use crate::assets::mesh::{MeshData, MeshKey};
use crate::assets::texture::{Sampler, TextureData, UvTransform};

/// A camera placed in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// Rigid (rotation and translation only): the camera entity's scale is ignored.
    pub world_from_view: DAffine3,
    pub projection: Projection,
}

impl CameraView {
    /// The camera position in world space.
    pub fn position(&self) -> DVec3 {
        self.world_from_view.translation
    }

    /// Rotation from the camera's axes (x right, y up, -z forward) to the world's.
    pub fn world_from_view_rotation(&self) -> DMat3 {
        self.world_from_view.matrix3
    }

    /// Reverse-Z projection: depth 1 at the near plane, 0 at infinity (perspective) or `far`.
    pub fn clip_from_view(&self, aspect: f64) -> DMat4 {
        match self.projection {
            Projection::Perspective { fov_y_deg, near } => {
                DMat4::perspective_infinite_reverse_rh(fov_y_deg.to_radians(), aspect, near)
            }
            Projection::Orthographic { height, near, far } => {
                let (half_h, half_w) = (height / 2.0, height / 2.0 * aspect);
                DMat4::orthographic_rh(-half_w, half_w, -half_h, half_h, far, near)
            }
        }
    }
}

/// How a draw is shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DrawShading {
    /// The Phong light model with this material.
    Phong {
        ambient: DVec3,
        diffuse: DVec3,
        specular: DVec3,
        shininess: f64,
        emissive: DVec3,
        texture: Option<DrawTexture>,
    },
    /// A flat colour, not lit (light meshes, placeholders).
    Unlit { color: DVec3 },
}

/// A texture as one draw samples it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawTexture {
    /// Index into [`SceneView::textures`].
    pub index: u32,
    pub sampler: Sampler,
    pub uv_transform: UvTransform,
}

/// Colour of placeholders for missing models: a warning magenta.
pub const PLACEHOLDER_COLOR: DVec3 = DVec3::new(1.0, 0.0, 1.0);

/// One mesh instance to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawItem {
    pub mesh: MeshKey,
    pub world_from_local: DAffine3,
    pub shading: DrawShading,
    /// The scene entity it belongs to (stable id), for picking and edge classification.
    pub entity_id: u64,
    /// It blocks the light of lights with shadows on: a lit mesh without
    /// [`super::components::CastsNoShadows`]. Light meshes and placeholders never cast.
    pub casts_shadows: bool,
}

impl DrawItem {
    /// Whether its triangles block shadow rays: it casts shadows and its transform can be
    /// inverted in f32 (a mesh scaled to nothing in some axis casts no shadow, in both
    /// renderers: the GPU traces shadow rays in the mesh's own frame).
    pub fn blocks_shadow_rays(&self) -> bool {
        let m = self.world_from_local.matrix3;
        self.casts_shadows
            && m.determinant() != 0.0
            && m.as_mat3().determinant() != 0.0
            && m.as_mat3().inverse().to_cols_array().iter().all(|v| v.is_finite())
    }
}

/// A light in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightView {
    pub kind: LightKind,
    pub color: DVec3,
    pub constant: f64,
    pub linear: f64,
    pub quadratic: f64,
    pub position: DVec3,
    /// Unit vector the light shines along (directional and spot).
    pub direction: DVec3,
    /// Casting surfaces block its diffuse and specular terms.
    pub shadows: bool,
}

/// Everything a renderer draws for one frame.
#[derive(Clone, Debug)]
pub struct SceneView {
    pub camera: CameraView,
    pub draws: Vec<DrawItem>,
    pub lights: Vec<LightView>,
    /// The entity id of each of `lights`.
    pub light_ids: Vec<u64>,
    pub background: DVec3,
    pub meshes: HashMap<MeshKey, Arc<MeshData>>,
    /// Every texture a draw samples, each once.
    pub textures: Vec<Arc<TextureData>>,
    /// How the GPU draws shadows (the reference traces them exactly).
    pub shadows: ShadowSettings,
}

impl SceneView {
    /// Whether any light has shadows on and anything casts them: otherwise no renderer spends
    /// anything on shadows.
    pub fn has_shadows(&self) -> bool {
        self.lights.iter().any(|l| l.shadows) && self.draws.iter().any(|d| d.casts_shadows)
    }
}

/// Choices made when extracting a view.
#[derive(Clone, Debug, Default)]
pub struct ViewOptions {
    /// Camera entity name; the scene's active camera, else the first camera by id, when `None`.
    pub camera: Option<String>,
    /// Leave out light meshes even if the scene shows them.
    pub hide_light_meshes: bool,
    /// Light entity names: only these give light (solo); every light when empty. Their meshes,
    /// and the other lights' meshes, still show.
    pub only_lights: Vec<String>,
}

/// Why no view could be extracted.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("the scene has no camera named {0:?}")]
    NoSuchCamera(String),
    #[error("the scene has no camera; add an entity with a camera component")]
    NoCamera,
    #[error("the scene has no light named {0:?}")]
    NoSuchLight(String),
    #[error("{count} lights are named {name:?} (ids {ids}); rename them so each name picks one light")]
    SharedLightName { name: String, count: usize, ids: String },
}

/// The normal matrix of `m`: the cofactor matrix, which equals `det(m) * inverse(m)^T`, times
/// the sign of the determinant. It maps normals like the inverse-transpose (right for
/// non-uniform and mirrored scale), needs no division, and stays meaningful when `m` is
/// singular: a mesh flattened to a plane gets that plane's normal. Only the direction matters;
/// it is scaled so its largest entry is 1 (0 when the matrix has rank below 2).
pub fn normal_matrix(m: DMat3) -> DMat3 {
    let (c0, c1, c2) = (m.x_axis, m.y_axis, m.z_axis);
    let cofactor = DMat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
    let sign = if m.determinant() < 0.0 { -1.0 } else { 1.0 };
    let largest = cofactor.x_axis.abs().max(cofactor.y_axis.abs()).max(cofactor.z_axis.abs()).max_element();
    if largest > 0.0 && largest.is_finite() { cofactor * (sign / largest) } else { DMat3::ZERO }
}

impl SceneView {
    /// Extracts the view of `scene`, building the meshes it uses in its [`MeshLibrary`](crate::assets::mesh::MeshLibrary).
    pub fn extract(scene: &mut Scene, options: &ViewOptions) -> Result<Self, ViewError> {
        scene.update();
        let settings = scene.world.resource::<SceneSettings>().clone();
        let camera = find_camera(scene, options.camera.as_deref().or(settings.active_camera.as_deref()))?;
        Self::extract_updated(scene, options, camera)
    }

    /// [`SceneView::extract`] seen through `camera` instead of one of the scene's (the editor's
    /// viewport camera).
    pub fn extract_through(scene: &mut Scene, options: &ViewOptions, camera: CameraView) -> Result<Self, ViewError> {
        scene.update();
        Self::extract_updated(scene, options, camera)
    }

    /// The view of a scene already updated this frame.
    fn extract_updated(scene: &mut Scene, options: &ViewOptions, camera: CameraView) -> Result<Self, ViewError> {
        let settings = scene.world.resource::<SceneSettings>().clone();
        let world = &mut scene.world;

        let slots = world.resource::<DrawSlots>();
        let show_light_meshes = settings.show_light_meshes && !options.hide_light_meshes;
        let mut draws: Vec<DrawItem> =
            slots.items.iter().flatten().filter(|d| show_light_meshes || !d.mesh.is_light_mesh()).cloned().collect();
        // Slot order is an ECS detail; renderers see draws in a stable order (objects before
        // the light mesh of the same entity).
        draws.sort_by_key(|d| (d.entity_id, d.mesh.is_light_mesh()));
        let meshes = draws.iter().map(|d| (d.mesh.clone(), slots.meshes[&d.mesh].clone())).collect();
        let lights = slots.lights.clone();
        let light_ids = slots.light_ids.clone();
        let textures = slots.textures.clone();
        let mut view = Self {
            camera,
            draws,
            lights,
            light_ids,
            background: settings.background_rgb(),
            meshes,
            textures,
            shadows: settings.shadows,
        };
        if !options.only_lights.is_empty() {
            let named: Vec<(u64, String)> = world
                .query::<(&EntityId, &Name, &crate::scene::components::Light)>()
                .iter(world)
                .map(|(id, name, _)| (id.0, name.0.clone()))
                .collect();
            for wanted in &options.only_lights {
                let mut ids: Vec<u64> = named.iter().filter(|(_, name)| name == wanted).map(|(id, _)| *id).collect();
                ids.sort_unstable();
                match ids.len() {
                    0 => return Err(ViewError::NoSuchLight(wanted.clone())),
                    1 => {}
                    count => {
                        let ids = ids.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
                        return Err(ViewError::SharedLightName { name: wanted.clone(), count, ids });
                    }
                }
            }
            let kept: Vec<u64> =
                named.into_iter().filter(|(_, name)| options.only_lights.contains(name)).map(|(id, _)| id).collect();
            view.retain_lights(|id| kept.contains(&id));
        }
        Ok(view)
    }

    /// Keeps only the lights whose entity id `keep` accepts (solo, `render --only-light`): the
    /// others give no light, and their meshes still show.
    pub fn retain_lights(&mut self, keep: impl Fn(u64) -> bool) {
        let (lights, ids) =
            self.lights.iter().zip(&self.light_ids).filter(|(_, id)| keep(**id)).map(|(l, id)| (*l, *id)).unzip();
        self.lights = lights;
        self.light_ids = ids;
    }

    /// Total triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.draws.iter().map(|d| self.meshes[&d.mesh].triangle_count()).sum()
    }
}

/// The camera named `name`, or the first camera by id, placed in the world.
pub fn find_camera(scene: &mut Scene, name: Option<&str>) -> Result<CameraView, ViewError> {
    let world = &mut scene.world;
    let mut cameras: Vec<(u64, Option<String>, DAffine3, Camera)> = world
        .query::<(&EntityId, Option<&Name>, &GlobalTransform, &Camera)>()
        .iter(world)
        .map(|(id, name, global, camera)| (id.0, name.map(|n| n.0.clone()), global.0, *camera))
        .collect();
    cameras.sort_by_key(|c| c.0);
    let chosen = match name {
        Some(name) => cameras
            .into_iter()
            .find(|c| c.1.as_deref() == Some(name))
            .ok_or_else(|| ViewError::NoSuchCamera(name.into()))?,
        None => cameras.into_iter().next().ok_or(ViewError::NoCamera)?,
    };
    let (_, rotation, translation) = chosen.2.to_scale_rotation_translation();
    Ok(CameraView {
        world_from_view: DAffine3::from_rotation_translation(rotation, translation),
        projection: chosen.3.projection,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_matrix_matches_the_inverse_transpose_for_invertible_matrices() {
        let m = DMat3::from_cols_array(&[2.0, 0.3, -0.1, 0.5, -3.0, 0.2, 0.1, 0.4, 0.7]);
        for m in [m, -m, DMat3::from_diagonal(DVec3::new(1e6, 1.0, 1e-6))] {
            let expected = m.inverse().transpose();
            let got = normal_matrix(m);
            for n in [DVec3::X, DVec3::new(0.3, -0.5, 0.8), DVec3::Z] {
                let (a, b) = ((expected * n).normalize(), (got * n).normalize());
                assert!(a.abs_diff_eq(b, 1e-12), "{m}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_flattened_mesh_gets_the_normal_of_its_plane() {
        let m = DMat3::from_diagonal(DVec3::new(1.0, 0.0, 1.0));
        let n = (normal_matrix(m) * DVec3::new(0.6, 0.8, 0.0)).normalize();
        assert!(n.abs_diff_eq(DVec3::Y, 1e-12), "{n}");
    }
}
