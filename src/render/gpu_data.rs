//! GPU-side structs. Keep in sync with `shaders/phong.wgsl`.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec4};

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

#[cfg(test)]
mod tests {
    //! Every GPU struct against its WGSL copy, parsed with naga: the size, and each field's
    //! offset and size (fields `x_0`, `x_1`... on either side are one `x` covering their bytes,
    //! so a Rust `x: [Vec4; 3]` matches WGSL's `x_0`, `x_1`, `x_2`). A field added or moved on
    //! one side alone fails here.

    use std::mem::offset_of;

    use super::*;
    use crate::render::shadow_maps::{GpuDepthView, GpuShadowView};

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
