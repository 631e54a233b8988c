//! The plain draw types a renderer reads: a placed camera, one mesh instance with its world
//! transform and shading, a light in world space, and the normal matrix.

use glam::{DAffine3, DMat3, DMat4, DVec3};

use super::components::{LightKind, Projection};
use crate::assets::library::MeshKey;
use crate::assets::texture::{Sampler, UvTransform};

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
    /// Index into the view's textures (`SceneView::textures`).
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
