//! Shadow maps: the depth of every caster as one light view sees it (src/render/shadow_maps.rs).
//!
//! Positions are made relative to the view's origin (the light, or the middle of a directional
//! light's box) from high and low f32 parts, as the Phong pass makes them relative to the camera.
//! Keep `Object` in sync with shaders/phong.wgsl and src/render/gpu_data.rs.

struct DepthView {
    clip_from_origin: mat4x4<f32>,
    origin_hi: vec4<f32>,
    origin_lo: vec4<f32>,
}

struct Object {
    world_from_local_0: vec4<f32>,
    world_from_local_1: vec4<f32>,
    world_from_local_2: vec4<f32>,
    translation_hi: vec4<f32>,
    translation_lo: vec4<f32>,
    normal_from_local_0: vec4<f32>,
    normal_from_local_1: vec4<f32>,
    normal_from_local_2: vec4<f32>,
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    specular: vec4<f32>,
    emissive: vec4<f32>,
    texture: vec4<u32>,
    uv_row_0: vec4<f32>,
    uv_row_1: vec4<f32>,
    light_mask_0: vec4<u32>,
    light_mask_1: vec4<u32>,
}

@group(0) @binding(0) var<uniform> view: DepthView;
@group(0) @binding(1) var<storage, read> objects: array<Object>;
// The object slot of each instance: the casters inside this view.
@group(0) @binding(2) var<storage, read> instance_slots: array<u32>;

@vertex
fn vs_depth(@location(0) position: vec3<f32>, @builtin(instance_index) instance: u32) -> @builtin(position) vec4<f32> {
    let o = objects[instance_slots[instance]];
    let linear = mat3x3<f32>(o.world_from_local_0.xyz, o.world_from_local_1.xyz, o.world_from_local_2.xyz);
    let translation = (o.translation_hi.xyz - view.origin_hi.xyz) + (o.translation_lo.xyz - view.origin_lo.xyz);
    return view.clip_from_origin * vec4<f32>(linear * position + translation, 1.0);
}

// The clear pass of a map patched in place (src/render/shadow_cache.rs): one quad per damaged
// region, `[x0, y_bottom, x1, y_top]` in normalised device coordinates, written at the far
// plane (reverse-Z: 0) whatever is there.
@vertex
fn vs_clear(@builtin(vertex_index) corner: u32, @location(0) rect: vec4<f32>) -> @builtin(position) vec4<f32> {
    let x = select(rect.x, rect.z, corner == 1u || corner == 2u || corner == 4u);
    let y = select(rect.y, rect.w, corner == 2u || corner == 4u || corner == 5u);
    return vec4<f32>(x, y, 0.0, 1.0);
}
