//! GPU-side structs. Keep in sync with `shaders/phong.wgsl`.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3, Vec4};

use crate::assets::texture::TextureData;
use crate::scene::components::{LightKind, Projection};
use crate::scene::view::{CameraView, DrawItem, DrawShading, LightView, normal_matrix};
use crate::shading::cos_cutoff;

/// An f64 split into a high f32 and the f32 remainder, so `hi + lo` carries ~48 bits.
pub fn split_f64(v: DVec3) -> (glam::Vec3, glam::Vec3) {
    let hi = v.as_vec3();
    let lo = (v - hi.as_dvec3()).as_vec3();
    (hi, lo)
}

/// Per-frame data (`Frame` in the shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    pub clip_from_camera_relative: [[f32; 4]; 4],
    pub camera_position_hi: Vec4,
    pub camera_position_lo: Vec4,
    pub camera_back: Vec4,
    pub counts: [u32; 4],
}
const _: () = assert!(size_of::<GpuFrame>().is_multiple_of(16));

/// Per-object data (`Object` in the shader): transform and material, independent of the camera.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuObject {
    pub world_from_local: [Vec4; 3],
    pub translation_hi: Vec4,
    pub translation_lo: Vec4,
    pub normal_from_local: [Vec4; 3],
    pub ambient: Vec4,
    pub diffuse: Vec4,
    pub specular: Vec4,
    pub emissive: Vec4,
    /// Offset of level 0 in the texel buffer, width, height, and [`texture_flags`].
    pub texture: [u32; 4],
    /// Rows of the texture-coordinate transform (`KHR_texture_transform`).
    pub uv_row_0: Vec4,
    pub uv_row_1: Vec4,
    /// Bit `i`: light `i` (of the first 256) may reach this object; the rest are always evaluated.
    pub light_mask: [u32; 8],
}
const _: () = assert!(size_of::<GpuObject>().is_multiple_of(16));

/// Bit 16 of [`GpuObject::texture`]'s flags: the object samples a texture.
pub const TEXTURE_ENABLED: u32 = 1 << 16;

/// Packs sampler state and the mip level count as the shader reads them: bits 0-7 levels,
/// 8-9 wrap u, 10-11 wrap v (0 repeat, 1 mirrored repeat, 2 clamp), 12 magnification linear,
/// 13 minification linear, 14-15 mipmaps (0 none, 1 nearest, 2 linear), 16 enabled.
pub fn texture_flags(levels: u32, sampler: &crate::assets::texture::Sampler) -> u32 {
    use crate::assets::texture::{Filter, Wrap};
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 0,
        Wrap::MirroredRepeat => 1,
        Wrap::ClampToEdge => 2,
    };
    let linear = |f: Filter| u32::from(f == Filter::Linear);
    let mipmap = match sampler.mipmap {
        None => 0,
        Some(Filter::Nearest) => 1,
        Some(Filter::Linear) => 2,
    };
    levels.min(255)
        | wrap(sampler.wrap_u) << 8
        | wrap(sampler.wrap_v) << 10
        | linear(sampler.mag) << 12
        | linear(sampler.min) << 13
        | mipmap << 14
        | TEXTURE_ENABLED
}

/// One view as the Phong shader samples it (`ShadowView` in `shaders/phong.wgsl`; `render::shadow_maps`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowView {
    pub clip_from_origin: [[f32; 4]; 4],
    /// xyz: the camera's position minus the view's origin; w: 1 orthographic, 0 perspective.
    pub camera_from_origin: Vec4,
    /// x: the normal offset, in world units (orthographic) or per unit of distance (perspective).
    pub params: Vec4,
}

/// One view as the depth pass draws it (`DepthView` in `shaders/shadow_depth.wgsl`; `render::shadow_maps`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuDepthView {
    pub clip_from_origin: [[f32; 4]; 4],
    pub origin_hi: Vec4,
    pub origin_lo: Vec4,
}

/// Light kinds as the shader numbers them.
pub const LIGHT_DIRECTIONAL: f32 = 0.0;
pub const LIGHT_POINT: f32 = 1.0;
pub const LIGHT_SPOT: f32 = 2.0;

/// One light (`Light` in the shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    pub color: Vec4,
    pub position_hi: Vec4,
    pub position_lo: Vec4,
    pub direction: Vec4,
    pub spot: Vec4,
}
const _: () = assert!(size_of::<GpuLight>().is_multiple_of(16));

/// One vertex of a mesh buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub color: [f32; 3],
}

/// How a light is mapped, as the shader reads `spot.z` and `spot.w` of its `Light`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightMap {
    /// No map (shadows off, or past the budget).
    None,
    /// One view, the layer given.
    Single(u32),
    /// Six cube faces from the layer given: +X, -X, +Y, -Y, +Z, -Z.
    Cube(u32),
}

impl LightMap {
    pub(crate) fn views(self) -> u32 {
        match self {
            LightMap::None => 0,
            LightMap::Single(_) => 1,
            LightMap::Cube(_) => 6,
        }
    }
}

/// The frame uniform; `tlas` is the top-level shadow BVH's first quad and node count.
pub(crate) fn gpu_frame(camera: &CameraView, light_count: usize, aspect: f64, tlas: [u32; 2]) -> GpuFrame {
    let view_from_world_rotation = DMat4::from_mat3(camera.world_from_view_rotation().transpose());
    let clip_from_camera_relative = (camera.clip_from_view(aspect) * view_from_world_rotation).as_mat4();
    let (hi, lo) = split_f64(camera.position());
    let orthographic = matches!(camera.projection, Projection::Orthographic { .. });
    let back = camera.world_from_view_rotation().z_axis.as_vec3();
    GpuFrame {
        clip_from_camera_relative: clip_from_camera_relative.to_cols_array_2d(),
        camera_position_hi: hi.extend(0.0),
        camera_position_lo: lo.extend(0.0),
        camera_back: back.extend(if orthographic { 1.0 } else { 0.0 }),
        counts: [light_count as u32, tlas[0], tlas[1], 0],
    }
}

/// One draw's GPU data: transform, normal matrix, material, texture and light mask.
pub fn gpu_object(
    draw: &DrawItem,
    textures: &[Arc<TextureData>],
    texel_offsets: &[u32],
    light_mask: [u32; 8],
) -> GpuObject {
    let linear = draw.world_from_local.matrix3;
    let normal = normal_matrix(linear);
    let (hi, lo) = split_f64(draw.world_from_local.translation);
    let det_sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    let column = |c: DVec3| c.as_vec3().extend(0.0);
    let mut texture = [0; 4];
    let mut uv_rows = [Vec4::X, Vec4::Y];
    let (unlit, ambient, diffuse, specular, emissive) = match draw.shading {
        DrawShading::Phong { ambient, diffuse, specular, shininess, emissive, texture: sampled } => {
            if let Some(t) = sampled
                && let Some(data) = textures.get(t.index as usize)
            {
                texture = [
                    texel_offsets[t.index as usize],
                    data.width(),
                    data.height(),
                    texture_flags(data.levels.len() as u32, &t.sampler),
                ];
                uv_rows = t.uv_transform.rows.map(|r| DVec3::from(r).as_vec3().extend(0.0));
            }
            (0.0, column(ambient), column(diffuse), specular.as_vec3().extend(shininess as f32), column(emissive))
        }
        DrawShading::Unlit { color } => (1.0, Vec4::ZERO, column(color), Vec4::ZERO, Vec4::ZERO),
    };
    GpuObject {
        world_from_local: [column(linear.x_axis), column(linear.y_axis), column(linear.z_axis)],
        translation_hi: hi.extend(det_sign),
        translation_lo: lo.extend(unlit),
        normal_from_local: [column(normal.x_axis), column(normal.y_axis), column(normal.z_axis)],
        ambient,
        diffuse,
        specular,
        emissive,
        texture,
        uv_row_0: uv_rows[0],
        uv_row_1: uv_rows[1],
        light_mask,
    }
}

/// One light's GPU data, with the shadow map views it starts at (when the technique is maps).
pub fn gpu_light(light: &LightView, map: LightMap) -> GpuLight {
    let (kind, cos, exponent) = match light.kind {
        LightKind::Directional => (LIGHT_DIRECTIONAL, 0.0, 0.0),
        LightKind::Point => (LIGHT_POINT, 0.0, 0.0),
        LightKind::Spot { cutoff_deg, exponent } => (LIGHT_SPOT, cos_cutoff(cutoff_deg), exponent),
    };
    let (hi, lo) = split_f64(light.position);
    GpuLight {
        color: light.color.as_vec3().extend(kind),
        position_hi: hi.extend(light.constant as f32),
        position_lo: lo.extend(light.linear as f32),
        direction: light.direction.as_vec3().extend(light.quadratic as f32),
        spot: match (light.shadows, map) {
            (false, _) => Vec4::new(cos as f32, exponent as f32, 0.0, -1.0),
            (true, LightMap::None) => Vec4::new(cos as f32, exponent as f32, 1.0, -1.0),
            (true, LightMap::Single(first)) => Vec4::new(cos as f32, exponent as f32, 1.0, first as f32),
            (true, LightMap::Cube(first)) => Vec4::new(cos as f32, exponent as f32, 2.0, first as f32),
        },
    }
}

#[cfg(test)]
mod tests {
    //! Every GPU struct against its WGSL copy, parsed with naga: the size, and each field's
    //! offset and size (fields `x_0`, `x_1`... on either side are one `x` covering their bytes,
    //! so a Rust `x: [Vec4; 3]` matches WGSL's `x_0`, `x_1`, `x_2`). A field added or moved on
    //! one side alone fails here.

    use std::mem::offset_of;

    use super::*;

    /// (name, offset, size) of each field, in order.
    type Layout = Vec<(String, usize, usize)>;

    macro_rules! rust_layout {
        ($t:ty { $($field:ident),* $(,)? }) => {{
            let value = <$t as Zeroable>::zeroed();
            let layout: Layout =
                vec![$((stringify!($field).to_owned(), offset_of!($t, $field), size_of_val(&value.$field))),*];
            (layout, size_of::<$t>())
        }};
    }

    /// The struct `name` of `source` as naga lays it out, and its size.
    fn wgsl_layout(source: &str, name: &str) -> (Layout, usize) {
        let module = naga::front::wgsl::parse_str(source).expect("the shader parses");
        let ty = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).map(|(_, t)| t);
        let Some(naga::TypeInner::Struct { members, span }) = ty.map(|t| &t.inner) else {
            panic!("no struct {name} in the shader");
        };
        let layout = members
            .iter()
            .map(|m| {
                let size = module.types[m.ty].inner.size(module.to_ctx()) as usize;
                (m.name.clone().unwrap_or_default(), m.offset as usize, size)
            })
            .collect();
        (layout, *span as usize)
    }

    /// Fields `x_0`, `x_1`... that follow each other merged into one `x` covering their bytes.
    fn merge_numbered(layout: Layout) -> Layout {
        let mut merged: Layout = Vec::new();
        for (field, offset, size) in layout {
            let base = match field.rsplit_once('_') {
                Some((base, index)) if index.parse::<u32>().is_ok() => base.to_owned(),
                _ => field,
            };
            match merged.last_mut() {
                Some((last, at, total)) if *last == base && *at + *total == offset => *total += size,
                _ => merged.push((base, offset, size)),
            }
        }
        merged
    }

    const PHONG: &str = include_str!("../../shaders/phong.wgsl");
    const DEPTH: &str = include_str!("../../shaders/shadow_depth.wgsl");

    #[test]
    fn every_gpu_struct_has_the_layout_of_its_wgsl_struct() {
        let object = rust_layout!(GpuObject {
            world_from_local,
            translation_hi,
            translation_lo,
            normal_from_local,
            ambient,
            diffuse,
            specular,
            emissive,
            texture,
            uv_row_0,
            uv_row_1,
            light_mask,
        });
        let cases = [
            (
                "Frame",
                PHONG,
                rust_layout!(GpuFrame {
                    clip_from_camera_relative,
                    camera_position_hi,
                    camera_position_lo,
                    camera_back,
                    counts,
                }),
            ),
            ("Object", PHONG, object.clone()),
            ("Object", DEPTH, object),
            ("Light", PHONG, rust_layout!(GpuLight { color, position_hi, position_lo, direction, spot })),
            ("ShadowView", PHONG, rust_layout!(GpuShadowView { clip_from_origin, camera_from_origin, params })),
            ("DepthView", DEPTH, rust_layout!(GpuDepthView { clip_from_origin, origin_hi, origin_lo })),
        ];
        for (name, source, (rust, rust_size)) in cases {
            let (wgsl, wgsl_size) = wgsl_layout(source, name);
            assert_eq!(
                merge_numbered(rust),
                merge_numbered(wgsl),
                "{name}: fields (name, offset, size) differ from the shader's"
            );
            assert_eq!(rust_size, wgsl_size, "{name}: size differs from the shader's");
        }
    }
}
