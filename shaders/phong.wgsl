//! Lantern's Phong pass: per-fragment evaluation of the light model in docs/lighting.md.
//!
//! Positions reach the GPU as high/low f32 pairs of their f64 world values and are made relative
//! to the camera here, so a scene far from the origin keeps its precision while per-object data
//! stays independent of the camera (moving the camera uploads nothing per object).
//!
//! Keep in sync with src/render/gpu_data.rs and src/shading.rs.

struct Frame {
    // Projection times the view rotation: maps camera-relative world positions to clip space.
    clip_from_camera_relative: mat4x4<f32>,
    camera_position_hi: vec4<f32>,
    camera_position_lo: vec4<f32>,
    // xyz: world direction from the scene towards an orthographic camera; w: 1 orthographic, 0 perspective.
    camera_back: vec4<f32>,
    // x: number of lights.
    counts: vec4<u32>,
}

struct Object {
    // Columns of the linear part of world_from_local.
    world_from_local_0: vec4<f32>,
    world_from_local_1: vec4<f32>,
    world_from_local_2: vec4<f32>,
    // xyz: translation, high part; w: sign of the determinant (-1 mirrored, else 1).
    translation_hi: vec4<f32>,
    // xyz: translation, low part; w: 1 unlit (light meshes), 0 Phong.
    translation_lo: vec4<f32>,
    // Columns of the normal matrix (cofactor, scaled), see scene::view::normal_matrix.
    normal_from_local_0: vec4<f32>,
    normal_from_local_1: vec4<f32>,
    normal_from_local_2: vec4<f32>,
    ambient: vec4<f32>,
    // rgb: k_d, or the colour of an unlit object.
    diffuse: vec4<f32>,
    // rgb: k_s; w: shininess p.
    specular: vec4<f32>,
}

struct Light {
    // rgb: colour; w: kind (0 directional, 1 point, 2 spot).
    color: vec4<f32>,
    // xyz: position, high part; w: constant attenuation.
    position_hi: vec4<f32>,
    // xyz: position, low part; w: linear attenuation.
    position_lo: vec4<f32>,
    // xyz: unit direction the light shines along; w: quadratic attenuation.
    direction: vec4<f32>,
    // x: cos(cutoff); y: exponent f.
    spot: vec4<f32>,
}

const LIGHT_DIRECTIONAL: f32 = 0.0;
const LIGHT_POINT: f32 = 1.0;
// Smallest attenuation denominator: keeps a light at distance 0 finite.
const ATTENUATION_DENOMINATOR_MIN: f32 = 1e-6;

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> objects: array<Object>;
@group(0) @binding(2) var<storage, read> lights: array<Light>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip_position: vec4<f32>,
    // World position relative to the camera.
    @location(0) camera_relative_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) @interpolate(flat) object_index: u32,
}

/// `v / |v|`, or zero for a zero (or non-finite-length) vector: never NaN from a zero normal.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let length_squared = dot(v, v);
    if length_squared > 0.0 && length_squared < 3.0e38 {
        return v * inverseSqrt(length_squared);
    }
    return vec3<f32>(0.0);
}

/// `x^p` for x >= 0 with 0^0 = 1 and nothing from a negative base.
fn pow_safe(x: f32, p: f32) -> f32 {
    if p == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    return exp2(p * log2(x));
}

@vertex
fn vs_main(in: VertexIn, @builtin(instance_index) object_index: u32) -> VertexOut {
    let o = objects[object_index];
    let linear = mat3x3<f32>(o.world_from_local_0.xyz, o.world_from_local_1.xyz, o.world_from_local_2.xyz);
    let normal_from_local =
        mat3x3<f32>(o.normal_from_local_0.xyz, o.normal_from_local_1.xyz, o.normal_from_local_2.xyz);
    let translation = (o.translation_hi.xyz - frame.camera_position_hi.xyz)
        + (o.translation_lo.xyz - frame.camera_position_lo.xyz);
    let position = linear * in.position + translation;
    var out: VertexOut;
    out.clip_position = frame.clip_from_camera_relative * vec4<f32>(position, 1.0);
    out.camera_relative_position = position;
    out.world_normal = normalize_or_zero(normal_from_local * in.normal);
    out.object_index = object_index;
    return out;
}

/// The light model of docs/lighting.md at one point (camera-relative position `p`).
fn shade(o: Object, p: vec3<f32>, n: vec3<f32>, e: vec3<f32>) -> vec3<f32> {
    var color = vec3<f32>(0.0);
    for (var i = 0u; i < frame.counts.x; i++) {
        let light = lights[i];
        let kind = light.color.w;
        var l: vec3<f32>;
        var radiance = light.color.rgb;
        if kind == LIGHT_DIRECTIONAL {
            l = -light.direction.xyz;
        } else {
            let light_position = (light.position_hi.xyz - frame.camera_position_hi.xyz)
                + (light.position_lo.xyz - frame.camera_position_lo.xyz);
            let to_light = light_position - p;
            let d = length(to_light);
            l = normalize_or_zero(to_light);
            let denominator = light.position_hi.w + light.position_lo.w * d + light.direction.w * d * d;
            radiance /= max(denominator, ATTENUATION_DENOMINATOR_MIN);
            if kind != LIGHT_POINT {
                let cos_angle = dot(-l, light.direction.xyz);
                if cos_angle <= light.spot.x {
                    continue;
                }
                radiance *= pow_safe(clamp(cos_angle, 0.0, 1.0), light.spot.y);
            }
        }
        let n_dot_l = dot(n, l);
        var specular = vec3<f32>(0.0);
        if n_dot_l > 0.0 {
            let r = 2.0 * n_dot_l * n - l;
            specular = o.specular.rgb * pow_safe(max(dot(r, e), 0.0), o.specular.w);
        }
        color += radiance * (o.diffuse.rgb * max(n_dot_l, 0.0) + specular + o.ambient.rgb);
    }
    return color;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    let o = objects[in.object_index];
    if o.translation_lo.w != 0.0 {
        return vec4<f32>(o.diffuse.rgb, 1.0);
    }
    var n = normalize_or_zero(in.world_normal);
    // Two-sided: seen from behind (winding flipped back for mirrored objects), the normal turns round.
    let outside = front_facing != (o.translation_hi.w < 0.0);
    if !outside {
        n = -n;
    }
    var e: vec3<f32>;
    if frame.camera_back.w != 0.0 {
        e = frame.camera_back.xyz;
    } else {
        e = normalize_or_zero(-in.camera_relative_position);
    }
    return vec4<f32>(shade(o, in.camera_relative_position, n, e), 1.0);
}
