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
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuObject {
    pub world_from_local: [Vec4; 3],
    pub translation_hi: Vec4,
    pub translation_lo: Vec4,
    pub normal_from_local: [Vec4; 3],
    pub ambient: Vec4,
    pub diffuse: Vec4,
    pub specular: Vec4,
}
const _: () = assert!(size_of::<GpuObject>().is_multiple_of(16));

/// Light kinds as the shader numbers them.
pub const LIGHT_DIRECTIONAL: f32 = 0.0;
pub const LIGHT_POINT: f32 = 1.0;
pub const LIGHT_SPOT: f32 = 2.0;

/// One light (`Light` in the shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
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
}
