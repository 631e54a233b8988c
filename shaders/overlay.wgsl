// Editor overlay: coloured lines (grid, axes, selection boxes, camera frustums) drawn over the
// Phong pass. Positions are relative to the camera, as in phong.wgsl, so lines far from the
// origin keep their precision.

struct Frame {
    clip_from_relative: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = frame.clip_from_relative * vec4<f32>(in.position, 1.0);
    out.color = in.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
