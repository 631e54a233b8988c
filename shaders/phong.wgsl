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
    // x: number of lights; y: first vec4 of the top-level BVH's nodes in `shadow_tlas` (after
    // the instances); z: its node count (0: nothing casts shadows).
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
    // rgb: emitted colour, added to the lit colour.
    emissive: vec4<f32>,
    // x: first texel of level 0 in `texels`; y, z: width, height; w: flags (see texture_flags in gpu_data.rs).
    texture: vec4<u32>,
    // Rows of the texture-coordinate transform: uv' = (dot(row_0.xyz, (u, v, 1)), dot(row_1.xyz, (u, v, 1))).
    uv_row_0: vec4<f32>,
    uv_row_1: vec4<f32>,
    // Bit i of the 256: light i may reach this object (see src/render/culling.rs). Lights past
    // 256 are always evaluated.
    light_mask_0: vec4<u32>,
    light_mask_1: vec4<u32>,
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
    // x: cos(cutoff); y: exponent f; z: shadows: 0 off, 1 on (one shadow map view), 2 on (a
    // cube of six views); w: the first shadow map view, -1 for none.
    spot: vec4<f32>,
}

// One shadow map view (src/render/shadow_maps.rs).
struct ShadowView {
    clip_from_origin: mat4x4<f32>,
    // xyz: the camera's position minus the view's origin; w: 1 orthographic.
    camera_from_origin: vec4<f32>,
    // x: normal offset of the lookup, world units (orthographic) or per unit of distance.
    params: vec4<f32>,
}

const LIGHT_DIRECTIONAL: f32 = 0.0;
const LIGHT_POINT: f32 = 1.0;
// Smallest attenuation denominator: keeps a light at distance 0 finite.
const ATTENUATION_DENOMINATOR_MIN: f32 = 1e-6;
/// Where a pixel's sums of light terms stop growing (`shading::LIGHT_SUM_MAX`): each term is
/// finite in f32 (at most 1e15 / 1e-6 x 1e15), but a sum over many lights is not; times a
/// surface colour of at most 1e15 the colour stays finite (docs/robustness.md).
const LIGHT_SUM_MAX: f32 = 1e22;

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> objects: array<Object>;
@group(0) @binding(2) var<storage, read> lights: array<Light>;
// Every texture's mip chain, level after level, rows top to bottom, RGBA8 with sRGB colour.
@group(0) @binding(3) var<storage, read> texels: array<u32>;
// The object slot of each instance: batches list their visible objects here.
@group(0) @binding(4) var<storage, read> instance_slots: array<u32>;

// Exact shadows (src/render/shadow.rs): every casting mesh's BVH in its own frame (nodes in
// depth-first order, two vec4 each: min and max, with in w the skip link (interior) or first
// triangle (leaf), and the triangle count, 0 for interior; triangles: three vec4 of corners),
// and the casting instances (five vec4 each: the columns of local_from_world with the mesh's
// node base, triangle base and node count in w, then the translation's high and low parts)
// followed by the top-level BVH over them (two vec4 per node in world f32: min with the skip
// link or first instance, max with the instance count).
// Floats are stored as their bits.
@group(1) @binding(0) var<storage, read> shadow_blas: array<vec4<u32>>;
@group(1) @binding(1) var<storage, read> shadow_tlas: array<vec4<u32>>;
// Shadow maps: the views, their depth (reverse-Z) and a comparison sampler.
@group(1) @binding(2) var<uniform> shadow_views: array<ShadowView, 128>;
@group(1) @binding(3) var shadow_maps: texture_depth_2d_array;
@group(1) @binding(4) var shadow_sampler: sampler_comparison;

// Pipeline specialisations (src/render/phong.rs): features the draw's material has and light
// types the frame has. Off, their code is compiled out.
override SPECULAR: bool = true;
override TEXTURE: bool = true;
override DIRECTIONAL_LIGHTS: bool = true;
override POINT_LIGHTS: bool = true;
override SPOT_LIGHTS: bool = true;
// Some light has shadows on and something casts them: exact shadow rays, or shadow maps
// filtered over (2 PCF_RADIUS + 1)^2 taps.
override SHADOWS: bool = false;
override SHADOW_MAPS: bool = false;
override PCF_RADIUS: u32 = 1u;
// Benchmarks only (`lantern bench shadows --counters`): fs_main writes the exact shadows'
// counters of its pixel instead of its colour (`bench::shadow_counters`). Off (every pipeline
// that draws), they are compiled out.
override SHADOW_COUNTERS: bool = false;
// x: shadow rays traced + 512 x those blocked; y: rays the skip rule left out; z: top-level
// nodes visited; w: bottom-level nodes visited.
var<private> counters: vec4<f32>;

const TEXTURE_ENABLED: u32 = 65536u;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
}

struct VertexOut {
    // Invariant: the depth prepass and the shading pass compute the same depth bit for bit.
    @builtin(position) @invariant clip_position: vec4<f32>,
    // World position relative to the camera.
    @location(0) camera_relative_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) @interpolate(flat) object_index: u32,
    @location(3) uv: vec2<f32>,
    @location(4) color: vec3<f32>,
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

/// A vertex in camera-relative world space.
struct Placed {
    clip_position: vec4<f32>,
    position: vec3<f32>,
    normal: vec3<f32>,
}

fn place(o: Object, in: VertexIn) -> Placed {
    let linear = mat3x3<f32>(o.world_from_local_0.xyz, o.world_from_local_1.xyz, o.world_from_local_2.xyz);
    let normal_from_local =
        mat3x3<f32>(o.normal_from_local_0.xyz, o.normal_from_local_1.xyz, o.normal_from_local_2.xyz);
    let translation = (o.translation_hi.xyz - frame.camera_position_hi.xyz)
        + (o.translation_lo.xyz - frame.camera_position_lo.xyz);
    let position = linear * in.position + translation;
    let clip = frame.clip_from_camera_relative * vec4<f32>(position, 1.0);
    return Placed(clip, position, normalize_or_zero(normal_from_local * in.normal));
}

/// The unit vector from a camera-relative point towards the eye.
fn eye_vector(p: vec3<f32>) -> vec3<f32> {
    if frame.camera_back.w != 0.0 {
        return frame.camera_back.xyz;
    }
    return normalize_or_zero(-p);
}

@vertex
fn vs_main(in: VertexIn, @builtin(instance_index) instance: u32) -> VertexOut {
    let object_index = instance_slots[instance];
    let placed = place(objects[object_index], in);
    var out: VertexOut;
    out.clip_position = placed.clip_position;
    out.camera_relative_position = placed.position;
    out.world_normal = placed.normal;
    out.object_index = object_index;
    out.uv = in.uv;
    out.color = in.color;
    return out;
}

// Texture sampling, done here rather than by a hardware sampler so the f64 reference can follow
// the same arithmetic (src/assets/texture.rs, docs/import.md).

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

/// Folds texel index `i` into 0..size: 0 repeat, 1 mirrored repeat, 2 clamp to edge.
fn wrap_index(i: i32, size: i32, mode: u32) -> i32 {
    if mode == 2u {
        return clamp(i, 0, size - 1);
    }
    if mode == 1u {
        let period = 2 * size;
        let m = ((i % period) + period) % period;
        return select(period - 1 - m, m, m < size);
    }
    return ((i % size) + size) % size;
}

struct Level {
    offset: u32,
    width: u32,
    height: u32,
}

fn texture_level(t: vec4<u32>, level: u32) -> Level {
    var l = Level(t.x, t.y, t.z);
    for (var i = 0u; i < level; i++) {
        l.offset += l.width * l.height;
        l.width = max(l.width / 2u, 1u);
        l.height = max(l.height / 2u, 1u);
    }
    return l;
}

fn fetch(t: vec4<u32>, level: Level, x: i32, y: i32) -> vec3<f32> {
    let xi = wrap_index(x, i32(level.width), (t.w >> 8u) & 3u);
    let yi = wrap_index(y, i32(level.height), (t.w >> 10u) & 3u);
    let c = unpack4x8unorm(texels[level.offset + u32(yi) * level.width + u32(xi)]);
    return vec3<f32>(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z));
}

fn sample_level(t: vec4<u32>, level_index: u32, uv: vec2<f32>, linear: bool) -> vec3<f32> {
    let level = texture_level(t, level_index);
    let texel = uv * vec2<f32>(f32(level.width), f32(level.height));
    if !linear {
        return fetch(t, level, i32(floor(texel.x)), i32(floor(texel.y)));
    }
    let f = texel - 0.5;
    let base = floor(f);
    let w = f - base;
    let x = i32(base.x);
    let y = i32(base.y);
    let top = mix(fetch(t, level, x, y), fetch(t, level, x + 1, y), w.x);
    let bottom = mix(fetch(t, level, x, y + 1), fetch(t, level, x + 1, y + 1), w.x);
    return mix(top, bottom, w.y);
}

/// Linear RGB of texture `t` at `uv` with level of detail `lod` (log2 texels per pixel).
fn sample_texture(t: vec4<u32>, uv: vec2<f32>, lod: f32) -> vec3<f32> {
    let levels = t.w & 255u;
    let mag_linear = (t.w & 4096u) != 0u;
    let min_linear = (t.w & 8192u) != 0u;
    let mipmap = (t.w >> 14u) & 3u;
    if lod <= 0.0 || levels == 1u {
        return sample_level(t, 0u, uv, select(min_linear, mag_linear, lod <= 0.0));
    }
    let last = f32(levels - 1u);
    if mipmap == 0u {
        return sample_level(t, 0u, uv, min_linear);
    }
    if mipmap == 1u {
        return sample_level(t, u32(min(floor(lod + 0.5), last)), uv, min_linear);
    }
    let clamped = min(lod, last);
    let lower = floor(clamped);
    let a = sample_level(t, u32(lower), uv, min_linear);
    let w = clamped - lower;
    if w == 0.0 {
        return a;
    }
    return mix(a, sample_level(t, u32(lower) + 1u, uv, min_linear), w);
}

// Shadow rays (docs/lighting.md, "Shadows"): from the point moved off the surface along its
// normal by SHADOW_OFFSET_RELATIVE times its distance to the camera, to the light.
const SHADOW_OFFSET_RELATIVE: f32 = 0.000244140625; // 2^-12, as in src/shading.rs

fn floats(v: vec4<u32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(v.xyz);
}

/// `1 / d` with zero components made tiny first, so slab tests see no `0 * inf`.
fn safe_inverse(d: vec3<f32>) -> vec3<f32> {
    return 1.0 / select(d, vec3<f32>(1e-30), d == vec3<f32>(0.0));
}

/// Whether the ray `o + t d` meets the box for some t in [0, t_max]; the far side is widened
/// by a few ulps so rounding never loses a box the ray grazes.
fn ray_meets_box(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, inv_d: vec3<f32>, t_max: f32) -> bool {
    let t0 = (lo - o) * inv_d;
    let t1 = (hi - o) * inv_d;
    let near = max(max(min(t0.x, t1.x), min(t0.y, t1.y)), min(t0.z, t1.z));
    let far = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), max(t0.z, t1.z));
    return max(near, 0.0) <= min(far * 1.000001, t_max);
}

/// Möller-Trumbore, both faces: a hit with t in (0, t_max).
fn ray_meets_triangle(o: vec3<f32>, d: vec3<f32>, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32) -> bool {
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det == 0.0 {
        return false;
    }
    let inv_det = 1.0 / det;
    let s = o - v0;
    let u = dot(s, p) * inv_det;
    if u < 0.0 || u > 1.0 {
        return false;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = dot(e2, q) * inv_det;
    return t > 0.0 && t < t_max;
}

/// Whether a mesh's BVH (`node_count` nodes from `node_base`, triangles from `triangle_base`)
/// blocks the ray, given in the mesh's own frame. Stackless: nodes are in depth-first order, a
/// hit interior node goes on to its first child (the next node), a missed one to its skip link
/// (in `w`), and a leaf to the next node.
fn mesh_blocks(node_base: u32, triangle_base: u32, node_count: u32, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {
    let inv_d = safe_inverse(d);
    var node = 0u;
    while node < node_count {
        let a = shadow_blas[node_base + 2u * node];
        let b = shadow_blas[node_base + 2u * node + 1u];
        let hit = ray_meets_box(floats(a), floats(b), o, inv_d, t_max);
        if SHADOW_COUNTERS {
            counters.w += 1.0;
        }
        if b.w == 0u {
            node = select(a.w, node + 1u, hit);
            continue;
        }
        if hit {
            for (var k = a.w; k < a.w + b.w; k++) {
                let at = triangle_base + 3u * k;
                let v0 = floats(shadow_blas[at]);
                let v1 = floats(shadow_blas[at + 1u]);
                let v2 = floats(shadow_blas[at + 2u]);
                if ray_meets_triangle(o, d, v0, v1, v2, t_max) {
                    return true;
                }
            }
        }
        node += 1u;
    }
    return false;
}

/// A high and low pair of world positions, made relative to the camera.
fn camera_relative(hi: vec4<u32>, lo: vec4<u32>) -> vec3<f32> {
    return (floats(hi) - frame.camera_position_hi.xyz) + (floats(lo) - frame.camera_position_lo.xyz);
}

/// Whether casting instance `k` blocks the camera-relative ray `o + t d`, t in (0, t_max).
fn instance_blocks(k: u32, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {
    let at = 5u * k;
    let c0 = shadow_tlas[at];
    let c1 = shadow_tlas[at + 1u];
    let c2 = shadow_tlas[at + 2u];
    let local_from_world = mat3x3<f32>(floats(c0), floats(c1), floats(c2));
    let translation = camera_relative(shadow_tlas[at + 3u], shadow_tlas[at + 4u]);
    return mesh_blocks(c0.w, c1.w, c2.w, local_from_world * (o - translation), local_from_world * d, t_max);
}

/// Whether any casting surface meets the camera-relative ray `o + t d` with t in (0, t_max):
/// the top-level BVH, stackless as in [`mesh_blocks`]. Its boxes are in world f32, widened on
/// the CPU to hold the rounding of the ray's world origin computed here.
fn ray_blocked(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {
    let inv_d = safe_inverse(d);
    let world_origin = frame.camera_position_hi.xyz + (frame.camera_position_lo.xyz + o);
    var node = 0u;
    while node < frame.counts.z {
        let at = frame.counts.y + 2u * node;
        let lo = shadow_tlas[at];
        let hi = shadow_tlas[at + 1u];
        let hit = ray_meets_box(floats(lo), floats(hi), world_origin, inv_d, t_max);
        if SHADOW_COUNTERS {
            counters.z += 1.0;
        }
        if hi.w == 0u {
            node = select(lo.w, node + 1u, hit);
            continue;
        }
        if hit {
            for (var k = lo.w; k < lo.w + hi.w; k++) {
                if instance_blocks(k, o, d, t_max) {
                    return true;
                }
            }
        }
        node += 1u;
    }
    return false;
}

/// Whether the light at camera-relative `light_position` (or along `l` for a directional one)
/// is blocked at point `p` with normal `n`.
fn in_shadow(kind: f32, light_position: vec3<f32>, p: vec3<f32>, n: vec3<f32>, l: vec3<f32>) -> bool {
    let origin = p + n * (SHADOW_OFFSET_RELATIVE * length(p));
    if kind == LIGHT_DIRECTIONAL {
        return ray_blocked(origin, l, 3.0e38);
    }
    return ray_blocked(origin, light_position - origin, 1.0);
}

/// How much of a mapped light reaches camera-relative point `p` with normal `n`, 0 to 1.
fn map_visibility(light: Light, light_position: vec3<f32>, p: vec3<f32>, n: vec3<f32>) -> f32 {
    if light.spot.w < 0.0 {
        return 1.0;
    }
    var index = u32(light.spot.w);
    if light.spot.z == 2.0 {
        // Cube faces +X, -X, +Y, -Y, +Z, -Z: the one the major axis points through.
        let v = p - light_position;
        let a = abs(v);
        if a.x >= a.y && a.x >= a.z {
            index += select(1u, 0u, v.x > 0.0);
        } else if a.y >= a.z {
            index += select(3u, 2u, v.y > 0.0);
        } else {
            index += select(5u, 4u, v.z > 0.0);
        }
    }
    let view = shadow_views[index];
    let from_origin = p + view.camera_from_origin.xyz;
    let scale = select(length(from_origin), 1.0, view.camera_from_origin.w != 0.0);
    let clip = view.clip_from_origin * vec4<f32>(from_origin + n * (view.params.x * scale), 1.0);
    if clip.w <= 0.0 {
        return 1.0;
    }
    let ndc = clip.xyz / clip.w;
    if abs(ndc.x) > 1.0 || abs(ndc.y) > 1.0 || ndc.z < 0.0 || ndc.z > 1.0 {
        return 1.0;
    }
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let texel = 1.0 / f32(textureDimensions(shadow_maps).x);
    let r = i32(PCF_RADIUS);
    var lit = 0.0;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            let at = uv + vec2<f32>(f32(dx), f32(dy)) * texel;
            lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, at, index, ndc.z);
        }
    }
    let taps = f32((2 * r + 1) * (2 * r + 1));
    return lit / taps;
}

/// The light sums at a point, before the surface colour (texture times vertex colour), which
/// multiplies k_a and k_d, is applied: colour = emissive + surface * diffuse_ambient + specular.
struct Lit {
    diffuse_ambient: vec3<f32>,
    specular: vec3<f32>,
}

/// Adds light `i` at camera-relative point `p` with normal `n` seen along `e`, for a surface
/// colour `surface` (zero where it is not known yet: per vertex). A shadowed light's ray is
/// skipped where its diffuse and specular terms, with those skipped before (`skipped`), fit in
/// half an 8-bit step of what the point has for certain so far (docs/lighting.md, "Skipped
/// shadow rays"): the step only widens as more light is added, so the bound holds at the end.
fn add_light(
    lit: ptr<function, Lit>, o: Object, i: u32, p: vec3<f32>, n: vec3<f32>, e: vec3<f32>,
    surface: vec3<f32>, skipped: ptr<function, vec3<f32>>,
) {
    let light = lights[i];
    let kind = light.color.w;
    var l: vec3<f32>;
    var radiance = light.color.rgb;
    var light_position = vec3<f32>(0.0);
    if kind == LIGHT_DIRECTIONAL {
        if !DIRECTIONAL_LIGHTS {
            return;
        }
        l = -light.direction.xyz;
    } else {
        if (kind == LIGHT_POINT && !POINT_LIGHTS) || (kind != LIGHT_POINT && !SPOT_LIGHTS) {
            return;
        }
        light_position = (light.position_hi.xyz - frame.camera_position_hi.xyz)
            + (light.position_lo.xyz - frame.camera_position_lo.xyz);
        let to_light = light_position - p;
        let d = length(to_light);
        l = normalize_or_zero(to_light);
        let denominator = light.position_hi.w + light.position_lo.w * d + light.direction.w * d * d;
        radiance /= max(denominator, ATTENUATION_DENOMINATOR_MIN);
        if kind != LIGHT_POINT {
            let cos_angle = dot(-l, light.direction.xyz);
            if cos_angle <= light.spot.x {
                return;
            }
            radiance *= pow_safe(clamp(cos_angle, 0.0, 1.0), light.spot.y);
        }
    }
    let n_dot_l = dot(n, l);
    (*lit).diffuse_ambient += radiance * o.ambient.rgb;
    var specular = vec3<f32>(0.0);
    if SPECULAR && n_dot_l > 0.0 {
        let r = 2.0 * n_dot_l * n - l;
        specular = radiance * o.specular.rgb * pow_safe(max(dot(r, e), 0.0), o.specular.w);
    }
    let diffuse = radiance * o.diffuse.rgb * max(n_dot_l, 0.0);
    // A shadow ray matters only for a shadowed light lighting the side the normal faces.
    if SHADOWS && n_dot_l > 0.0 && light.spot.z != 0.0 {
        let most = surface * diffuse + specular;
        let lower = o.emissive.rgb + surface * (*lit).diffuse_ambient + (*lit).specular;
        if all(*skipped + most <= 0.5 * srgb_step_widths(lower)) {
            *skipped += most;
            if SHADOW_COUNTERS {
                counters.y += 1.0;
            }
        } else if in_shadow(kind, light_position, p, n, l) {
            if SHADOW_COUNTERS {
                counters.x += 513.0;
            }
            return;
        } else if SHADOW_COUNTERS {
            counters.x += 1.0;
        }
    }
    // The share of the light a shadow map lets through scales its diffuse and specular terms.
    var visible = 1.0;
    if SHADOW_MAPS && n_dot_l > 0.0 && light.spot.z != 0.0 {
        visible = map_visibility(light, light_position, p, n);
    }
    (*lit).specular += visible * specular;
    (*lit).diffuse_ambient += visible * diffuse;
}

/// [`srgb_step_width`] of each channel.
fn srgb_step_widths(v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(srgb_step_width(v.x), srgb_step_width(v.y), srgb_step_width(v.z));
}

/// The linear width of one 8-bit sRGB step at linear value `v` (infinite from 1 up: clipped).
fn srgb_step_width(v: f32) -> f32 {
    if v >= 1.0 {
        return 3.0e38;
    }
    if v <= 0.0031308 {
        return 1.0 / (255.0 * 12.92);
    }
    return pow(v, 0.5833333) / 112.09;
}

/// The light model of docs/lighting.md at one point: the lights in the object's mask, then any
/// past the first 256.
/// The sums kept within [`LIGHT_SUM_MAX`] after each light, so they never become infinite.
fn bound_sums(lit: ptr<function, Lit>) {
    (*lit).diffuse_ambient = min((*lit).diffuse_ambient, vec3<f32>(LIGHT_SUM_MAX));
    (*lit).specular = min((*lit).specular, vec3<f32>(LIGHT_SUM_MAX));
}

fn light_sums(o: Object, p: vec3<f32>, n: vec3<f32>, e: vec3<f32>, surface: vec3<f32>) -> Lit {
    var lit = Lit(vec3<f32>(0.0), vec3<f32>(0.0));
    var skipped = vec3<f32>(0.0);
    let count = frame.counts.x;
    let masked = min(count, 256u);
    for (var word = 0u; word * 32u < masked; word++) {
        var bits: u32;
        if word < 4u {
            bits = o.light_mask_0[word];
        } else {
            bits = o.light_mask_1[word - 4u];
        }
        while bits != 0u {
            let i = word * 32u + firstTrailingBit(bits);
            bits &= bits - 1u;
            if i < masked {
                add_light(&lit, o, i, p, n, e, surface, &skipped);
                bound_sums(&lit);
            }
        }
    }
    for (var i = 256u; i < count; i++) {
        add_light(&lit, o, i, p, n, e, surface, &skipped);
        bound_sums(&lit);
    }
    return lit;
}

/// The texture's colour at this fragment, or white: `mesh_uv` is the interpolated texture
/// coordinate and `d_dx`, `d_dy` its screen derivatives, both before the object's transform.
fn texture_color(o: Object, mesh_uv: vec2<f32>, d_dx: vec2<f32>, d_dy: vec2<f32>) -> vec3<f32> {
    if !TEXTURE || (o.texture.w & TEXTURE_ENABLED) == 0u {
        return vec3<f32>(1.0);
    }
    let uv_linear = mat2x2<f32>(vec2<f32>(o.uv_row_0.x, o.uv_row_1.x), vec2<f32>(o.uv_row_0.y, o.uv_row_1.y));
    let uv = uv_linear * mesh_uv + vec2<f32>(o.uv_row_0.z, o.uv_row_1.z);
    let size = vec2<f32>(f32(o.texture.y), f32(o.texture.z));
    let duv_dx = (uv_linear * d_dx) * size;
    let duv_dy = (uv_linear * d_dy) * size;
    let rho_squared = max(dot(duv_dx, duv_dx), dot(duv_dy, duv_dy));
    var lod = -1.0;
    if rho_squared > 0.0 {
        lod = 0.5 * log2(rho_squared);
    }
    return sample_texture(o.texture, uv, lod);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    let o = objects[in.object_index];
    // Derivatives first, in uniform control flow: fine (per-pixel) differences across the 2x2
    // quad, which the reference reproduces exactly. They are taken of the interpolated input
    // only: helper invocations may not load from storage buffers (llvmpipe returns zero), so a
    // value computed from `o` would be wrong in them.
    let duv_dx = dpdxFine(in.uv);
    let duv_dy = dpdyFine(in.uv);
    if o.translation_lo.w != 0.0 {
        return select(vec4<f32>(o.diffuse.rgb, 1.0), vec4<f32>(0.0), SHADOW_COUNTERS);
    }
    let surface = in.color * texture_color(o, in.uv, duv_dx, duv_dy);
    var n = normalize_or_zero(in.world_normal);
    // Two-sided: seen from behind (winding flipped back for mirrored objects), the normal turns round.
    let outside = front_facing != (o.translation_hi.w < 0.0);
    if !outside {
        n = -n;
    }
    let p = in.camera_relative_position;
    let lit = light_sums(o, p, n, eye_vector(p), surface);
    if SHADOW_COUNTERS {
        // 1 marks a shaded pixel (the benchmark clears to 0).
        return vec4<f32>(1.0, 0.0, 0.0, 0.0) + counters;
    }
    return vec4<f32>(o.emissive.rgb + surface * lit.diffuse_ambient + lit.specular, 1.0);
}

// Gouraud shading (a quality setting): the light sums at the vertices, for both sides of the
// surface, interpolated; texture and vertex colour still per fragment.

/// The depth prepass of exact shadows: depth only (the pipeline writes no colour), so the
/// shading pass then runs its shadow rays once per pixel, for the surface that is seen. Its
/// position is `vs_main`'s, invariant in both.
struct DepthOut {
    @builtin(position) @invariant clip_position: vec4<f32>,
}

@vertex
fn vs_depth(in: VertexIn, @builtin(instance_index) instance: u32) -> DepthOut {
    return DepthOut(place(objects[instance_slots[instance]], in).clip_position);
}

@fragment
fn fs_depth() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}

struct GouraudOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) @interpolate(flat) object_index: u32,
    @location(1) uv: vec2<f32>,
    @location(2) color: vec3<f32>,
    @location(3) front_diffuse_ambient: vec3<f32>,
    @location(4) front_specular: vec3<f32>,
    @location(5) back_diffuse_ambient: vec3<f32>,
    @location(6) back_specular: vec3<f32>,
}

@vertex
fn vs_gouraud(in: VertexIn, @builtin(instance_index) instance: u32) -> GouraudOut {
    let object_index = instance_slots[instance];
    let o = objects[object_index];
    let placed = place(o, in);
    let e = eye_vector(placed.position);
    let front = light_sums(o, placed.position, placed.normal, e, vec3<f32>(0.0));
    let back = light_sums(o, placed.position, -placed.normal, e, vec3<f32>(0.0));
    return GouraudOut(
        placed.clip_position, object_index, in.uv, in.color,
        front.diffuse_ambient, front.specular, back.diffuse_ambient, back.specular,
    );
}

@fragment
fn fs_gouraud(in: GouraudOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    let o = objects[in.object_index];
    let duv_dx = dpdxFine(in.uv);
    let duv_dy = dpdyFine(in.uv);
    if o.translation_lo.w != 0.0 {
        return vec4<f32>(o.diffuse.rgb, 1.0);
    }
    let surface = in.color * texture_color(o, in.uv, duv_dx, duv_dy);
    let outside = front_facing != (o.translation_hi.w < 0.0);
    var diffuse_ambient = in.front_diffuse_ambient;
    var specular = in.front_specular;
    if !outside {
        diffuse_ambient = in.back_diffuse_ambient;
        specular = in.back_specular;
    }
    return vec4<f32>(o.emissive.rgb + surface * diffuse_ambient + specular, 1.0);
}
