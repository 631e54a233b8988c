//! The f64 reference renderer: one ray per pixel centre through the same camera, closest hit
//! over a BVH, normals interpolated with the hit's barycentrics as the rasteriser does, the light
//! model of [`crate::shading`] in f64. It is the oracle for tests and for `lantern accuracy`.

pub mod bvh;

use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;

use crate::image_io::LinearImage;
use crate::scene::components::{LightKind, Projection};
use crate::scene::view::{DrawShading, DrawTexture, SceneView, normal_matrix};
use crate::shading::{LightTerms, Material, cos_cutoff, light_terms, shade_with_shadows};
use bvh::{Bvh, Triangle};

/// No surface at this pixel.
pub const BACKGROUND: u32 = u32::MAX;

/// What the ray through one pixel centre hit: used to find discontinuities (edges).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelHit {
    /// Index of the draw hit, or [`BACKGROUND`].
    pub draw: u32,
    /// Shading normal used (after facing the viewer), zero for background and unlit draws.
    pub normal: Vec3,
    /// The smooth patch of the draw's mesh it hit (see [`smooth_patches`]): two hits on
    /// different patches may straddle a jump of the normal field however small the angle.
    pub patch: u32,
    /// Bit `k` set where the k-th spot light (of the first 32) reaches the point.
    pub spot_mask: u32,
    /// Texture position in texels of level 0 (zero when untextured): a jump between
    /// neighbours marks a texture seam.
    pub texel: glam::Vec2,
    /// Texels per pixel there (0 when untextured).
    pub texel_step: f32,
    /// Bit `k` set where the k-th light with shadows on (of the first 32) is blocked at the
    /// point: a change between neighbours marks a shadow's edge.
    pub shadow_mask: u32,
}

impl PixelHit {
    const NOTHING: Self = Self {
        draw: BACKGROUND,
        normal: Vec3::ZERO,
        patch: 0,
        spot_mask: 0,
        texel: glam::Vec2::ZERO,
        texel_step: 0.0,
        shadow_mask: 0,
    };
}

/// A reference render: linear f64 colour and what each pixel hit.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub linear: Vec<DVec3>,
    pub hits: Vec<PixelHit>,
}

impl ReferenceImage {
    pub fn at(&self, x: u32, y: u32) -> DVec3 {
        self.linear[(y * self.width + x) as usize]
    }

    /// The same image as f32 RGBA, for writing PNG or EXR.
    pub fn to_linear_image(&self) -> LinearImage {
        LinearImage {
            width: self.width,
            height: self.height,
            pixels: self.linear.iter().map(|c| [c.x as f32, c.y as f32, c.z as f32, 1.0]).collect(),
        }
    }
}

/// Flattens every draw `keep` accepts into world-space triangles with world-space vertex normals.
fn world_triangles(view: &SceneView, keep: impl Fn(&crate::scene::view::DrawItem) -> bool) -> Vec<Triangle> {
    let mut triangles = Vec::new();
    let mut patches: std::collections::HashMap<&crate::assets::library::MeshKey, Vec<u32>> =
        std::collections::HashMap::new();
    for (draw_index, draw) in view.draws.iter().enumerate().filter(|(_, d)| keep(d)) {
        let mesh = &view.meshes[&draw.mesh];
        let patch = patches.entry(&draw.mesh).or_insert_with(|| smooth_patches(&mesh.indices));
        let m = draw.world_from_local;
        // The GPU receives the normal matrix in f32; use the same values.
        let n = normal_matrix(m.matrix3).as_mat3().as_dmat3();
        let position = |i: u32| m.transform_point3(Vec3::from(mesh.positions[i as usize]).as_dvec3());
        let normal = |i: u32| (n * Vec3::from(mesh.normals[i as usize]).as_dvec3()).normalize_or_zero();
        let det_sign = if m.matrix3.determinant() < 0.0 { -1.0 } else { 1.0 };
        for (k, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let p0 = position(tri[0]);
            triangles.push(Triangle {
                p0,
                edge1: position(tri[1]) - p0,
                edge2: position(tri[2]) - p0,
                normals: [normal(tri[0]), normal(tri[1]), normal(tri[2])],
                draw: draw_index as u32,
                det_sign,
                cull_back: mesh.closed,
                vertices: [tri[0], tri[1], tri[2]],
                patch: patch[k],
            });
        }
    }
    triangles
}

/// Each triangle's smooth patch: triangles sharing an edge by vertex index (its two corners the
/// same two vertices, so the same positions and normals) are in one patch, and the interpolated
/// normal is continuous across that edge. Between patches it may jump: a cone's side triangles
/// each have their own apex vertex (its normal the side's at that segment), so along the edge two
/// of them share only below the apex the normals differ, by a few degrees, and a pixel centre on
/// that line is lit one way by the rasteriser and the other by a ray. The comparison treats such
/// a line as an edge (`accuracy::Comparison`).
pub fn smooth_patches(indices: &[u32]) -> Vec<u32> {
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    let count = indices.len() / 3;
    let mut parent: Vec<u32> = (0..count as u32).collect();
    let mut first_by_edge: std::collections::HashMap<(u32, u32), u32> =
        std::collections::HashMap::with_capacity(indices.len());
    for (k, tri) in indices.chunks_exact(3).enumerate() {
        for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            let edge = (a.min(b), a.max(b));
            let other = *first_by_edge.entry(edge).or_insert(k as u32);
            let (ra, rb) = (root(&mut parent, k as u32), root(&mut parent, other));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    (0..count as u32).map(|k| root(&mut parent, k)).collect()
}

/// Traces rays through a view: the reference renderer's core, also used to probe sub-pixel
/// positions when comparing edges.
pub struct Tracer<'a> {
    view: &'a SceneView,
    bvh: Bvh,
    width: u32,
    height: u32,
    /// Indices of the first 32 spot lights, for [`PixelHit::spot_mask`].
    spots: Vec<usize>,
    /// The triangles that block shadow rays, both faces; `None` when no light has shadows.
    casters: Option<Bvh>,
    /// Bit of each light in [`PixelHit::shadow_mask`] (the first 32 lights with shadows on).
    shadow_bits: Vec<Option<u32>>,
}

impl<'a> Tracer<'a> {
    pub fn new(view: &'a SceneView, width: u32, height: u32) -> Self {
        let spots = view
            .lights
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l.kind, LightKind::Spot { .. }))
            .map(|(i, _)| i)
            .take(32)
            .collect();
        let casters = view.has_shadows().then(|| {
            let mut triangles = world_triangles(view, crate::scene::view::DrawItem::blocks_shadow_rays);
            for tri in &mut triangles {
                tri.cull_back = false;
            }
            Bvh::build(triangles)
        });
        let mut next_bit = 0;
        let shadow_bits = view
            .lights
            .iter()
            .map(|l| {
                let bit = (l.shadows && next_bit < 32).then_some(next_bit);
                next_bit += u32::from(l.shadows);
                bit
            })
            .collect();
        Self { view, bvh: Bvh::build(world_triangles(view, |_| true)), width, height, spots, casters, shadow_bits }
    }

    /// Whether light `light` (index `i`), arriving along `l`, is blocked at `p` with normal `n`.
    pub fn in_shadow(&self, i: usize, p: DVec3, n: DVec3, l: DVec3) -> bool {
        let Some(casters) = &self.casters else { return false };
        let light = &self.view.lights[i];
        if !light.shadows {
            return false;
        }
        let (origin, dir, t_max) = crate::shading::shadow_ray(light, p, n, l, self.view.camera.position());
        casters.any_hit(origin, dir, 0.0, t_max)
    }

    /// The ray through image position (`px`, `py`): origin, direction, and the range of the
    /// ray parameter between the near and far planes.
    fn ray(&self, px: f64, py: f64) -> (DVec3, DVec3, f64, f64) {
        let camera = &self.view.camera;
        let rotation = camera.world_from_view_rotation();
        let aspect = f64::from(self.width) / f64::from(self.height);
        let ndc_x = 2.0 * px / f64::from(self.width) - 1.0;
        let ndc_y = 1.0 - 2.0 * py / f64::from(self.height);
        // Directions have view-space z = -1 so the ray parameter t is the view depth.
        match camera.projection {
            Projection::Perspective { fov_y_deg, near } => {
                let tan_half = (fov_y_deg.to_radians() / 2.0).tan();
                let dir_view = DVec3::new(ndc_x * tan_half * aspect, ndc_y * tan_half, -1.0);
                (camera.position(), rotation * dir_view, near, f64::INFINITY)
            }
            Projection::Orthographic { height, near, far } => {
                let offset = DVec3::new(ndc_x * height / 2.0 * aspect, ndc_y * height / 2.0, 0.0);
                (camera.position() + rotation * offset, rotation * DVec3::NEG_Z, near, far)
            }
        }
    }

    /// Interpolated texture coordinate (after the draw's transform of them) where the ray
    /// through (`px`, `py`) meets the plane of `tri`.
    fn uv_at(&self, tri: &Triangle, texture: &DrawTexture, px: f64, py: f64) -> Option<DVec2> {
        let (origin, dir, _, _) = self.ray(px, py);
        let (u, v) = tri.plane_barycentrics(origin, dir)?;
        let mesh = &self.view.meshes[&self.view.draws[tri.draw as usize].mesh];
        let [a, b, c] = tri.vertices.map(|i| glam::Vec2::from(mesh.uv(i)).as_dvec2());
        Some(texture.uv_transform.apply(a * (1.0 - u - v) + b * u + c * v))
    }

    /// The texture's colour at the hit, with the level of detail the GPU computes: fine
    /// differences across the 2x2 pixel quad holding (`px`, `py`), in texels of level 0. Also
    /// returns the texel position and the texels per pixel.
    fn texture_color(&self, tri: &Triangle, texture: &DrawTexture, px: f64, py: f64) -> (DVec3, DVec2, f64) {
        let data = &self.view.textures[texture.index as usize];
        let Some(uv) = self.uv_at(tri, texture, px, py) else {
            return (DVec3::ONE, DVec2::ZERO, 0.0);
        };
        let quad_left = px - f64::from(px.floor() as i64 as i32 & 1);
        let quad_top = py - f64::from(py.floor() as i64 as i32 & 1);
        let size = DVec2::new(data.width().into(), data.height().into());
        let difference = |a: Option<DVec2>, b: Option<DVec2>| a.zip(b).map_or(DVec2::ZERO, |(a, b)| (b - a) * size);
        let dx = difference(self.uv_at(tri, texture, quad_left, py), self.uv_at(tri, texture, quad_left + 1.0, py));
        let dy = difference(self.uv_at(tri, texture, px, quad_top), self.uv_at(tri, texture, px, quad_top + 1.0));
        let rho_squared = dx.length_squared().max(dy.length_squared());
        let lod = if rho_squared > 0.0 { 0.5 * rho_squared.log2() } else { -1.0 };
        (data.sample(&texture.sampler, uv, lod), uv * size, rho_squared.sqrt())
    }

    /// The colour and hit at image position (`px`, `py`) in pixels from the top-left corner
    /// (pixel centres are at `x + 0.5`).
    /// Why pixel position (`px`, `py`) has its colour: the surface hit and each light's terms,
    /// computed as [`Tracer::trace`] computes the colour, so they add up to it exactly.
    pub fn probe(&self, px: f64, py: f64) -> Probe {
        let (origin, dir, t_min, t_max) = self.ray(px, py);
        let Some(hit) = self.bvh.closest_hit(origin, dir, t_min, t_max) else {
            return Probe::Background { color: self.view.background };
        };
        let p = origin + dir * hit.t;
        let draw = self.bvh.triangles[hit.triangle as usize].draw;
        match self.surface(hit.triangle, hit.u, hit.v, dir, px, py) {
            Err(color) => Probe::Unlit { draw, color },
            Ok(surface) => {
                let lights: Vec<LightTerms> = self
                    .view
                    .lights
                    .iter()
                    .enumerate()
                    .map(|(i, light)| {
                        light_terms(&surface.material, light, p, surface.n, surface.e, |l| {
                            self.in_shadow(i, p, surface.n, l)
                        })
                    })
                    .collect();
                let mut total = surface.emissive;
                let mut sum = DVec3::ZERO;
                for terms in lights.iter().filter(|t| t.reaches) {
                    sum += terms.total();
                }
                total = (total + sum).min(DVec3::splat(crate::shading::RADIANCE_MAX));
                Probe::Surface(Box::new(SurfaceProbe {
                    draw,
                    position: p,
                    normal: surface.n,
                    eye: surface.e,
                    material: surface.material,
                    emissive: surface.emissive,
                    lights,
                    total,
                }))
            }
        }
    }

    pub fn trace(&self, px: f64, py: f64) -> (DVec3, PixelHit) {
        let (origin, dir, t_min, t_max) = self.ray(px, py);
        let Some(hit) = self.bvh.closest_hit(origin, dir, t_min, t_max) else {
            return (self.view.background, PixelHit::NOTHING);
        };
        self.shade_triangle(hit.triangle, hit.u, hit.v, origin + dir * hit.t, dir, px, py)
    }

    /// What the surface of triangle `k` is at barycentrics (`u`, `v`), seen along `dir` at image
    /// position (`px`, `py`): its material (vertex colour and texture applied), emission, the
    /// shading normal (turned to face the viewer), the eye direction, and the texel; `Err` with
    /// the colour of an unlit draw.
    fn surface(&self, k: u32, u: f64, v: f64, dir: DVec3, px: f64, py: f64) -> Result<Surface, DVec3> {
        let view = self.view;
        let tri = &self.bvh.triangles[k as usize];
        let w = 1.0 - u - v;
        let (mut texel, mut texel_step) = (DVec2::ZERO, 0.0);
        let (material, emissive) = match view.draws[tri.draw as usize].shading {
            DrawShading::Unlit { color } => return Err(color),
            DrawShading::Phong { ambient, diffuse, specular, shininess, emissive, texture } => {
                let mesh = &view.meshes[&view.draws[tri.draw as usize].mesh];
                let [a, b, c] = tri.vertices.map(|i| Vec3::from(mesh.color(i)).as_dvec3());
                let mut surface = a * w + b * u + c * v;
                if let Some(texture) = texture {
                    let (color, at, step) = self.texture_color(tri, &texture, px, py);
                    surface *= color;
                    (texel, texel_step) = (at, step);
                }
                (Material { ambient: ambient * surface, diffuse: diffuse * surface, specular, shininess }, emissive)
            }
        };
        let mut n = (tri.normals[0] * w + tri.normals[1] * u + tri.normals[2] * v).normalize_or_zero();
        // Two-sided: seen from behind, the normal turns round, as in the shader.
        if !tri.faces(dir) {
            n = -n;
        }
        let e = (-dir).normalize_or_zero();
        Ok(Surface { material, emissive, n, e, texel, texel_step })
    }

    /// Shades triangle `k` at barycentrics (`u`, `v`), point `p`, seen along `dir` from the
    /// camera, at image position (`px`, `py`) (for the texture's level of detail).
    #[expect(clippy::too_many_arguments, reason = "the hit, the ray and the pixel, each needed")]
    fn shade_triangle(&self, k: u32, u: f64, v: f64, p: DVec3, dir: DVec3, px: f64, py: f64) -> (DVec3, PixelHit) {
        let view = self.view;
        let tri = &self.bvh.triangles[k as usize];
        let Surface { material, emissive, n, e, texel, texel_step } = match self.surface(k, u, v, dir, px, py) {
            Ok(surface) => surface,
            Err(color) => return (color, PixelHit { draw: tri.draw, ..PixelHit::NOTHING }),
        };
        let mut shadow_mask = 0;
        let color = emissive
            + shade_with_shadows(&material, &view.lights, p, n, e, |i, _, l| {
                let blocked = self.in_shadow(i, p, n, l);
                if blocked && let Some(bit) = self.shadow_bits[i] {
                    shadow_mask |= 1 << bit;
                }
                blocked
            });
        let color = color.min(DVec3::splat(crate::shading::RADIANCE_MAX));
        let mut spot_mask = 0;
        for (bit, &i) in self.spots.iter().enumerate() {
            let light = &view.lights[i];
            if let LightKind::Spot { cutoff_deg, .. } = light.kind {
                let l = (light.position - p).normalize_or_zero();
                if (-l).dot(light.direction) > cos_cutoff(cutoff_deg) {
                    spot_mask |= 1 << bit;
                }
            }
        }
        let texel = texel.as_vec2();
        (
            color,
            PixelHit {
                draw: tri.draw,
                normal: n.as_vec3(),
                patch: tri.patch,
                spot_mask,
                texel,
                texel_step: texel_step as f32,
                shadow_mask,
            },
        )
    }

    /// Image position (pixels from the top-left) and view depth of world point `p`, or `None`
    /// in front of the near plane.
    fn project(&self, p: DVec3) -> Option<(DVec2, f64)> {
        let camera = &self.view.camera;
        let local = camera.world_from_view_rotation().transpose() * (p - camera.position());
        let depth = -local.z;
        let aspect = f64::from(self.width) / f64::from(self.height);
        let ndc = match camera.projection {
            Projection::Perspective { fov_y_deg, near } => {
                if depth < near {
                    return None;
                }
                let tan_half = (fov_y_deg.to_radians() / 2.0).tan();
                DVec2::new(local.x / (depth * tan_half * aspect), local.y / (depth * tan_half))
            }
            Projection::Orthographic { height, .. } => {
                DVec2::new(local.x / (height / 2.0 * aspect), local.y / (height / 2.0))
            }
        };
        let pixel =
            DVec2::new(f64::midpoint(ndc.x, 1.0) * f64::from(self.width), (1.0 - ndc.y) / 2.0 * f64::from(self.height));
        Some((pixel, depth))
    }

    /// Colours of the surfaces that pass within `radius` pixels of image position (`px`, `py`),
    /// each shaded at its point nearest to it: what a rasteriser may show at a silhouette, where
    /// it snaps vertices to a sub-pixel grid and may cover a pixel centre that a sliver of a
    /// triangle, seen almost edge-on, only grazes.
    pub fn nearby_colors(&self, px: f64, py: f64, radius: f64) -> Vec<DVec3> {
        let camera = &self.view.camera;
        let (origin, dir, _, _) = self.ray(px, py);
        let pixel_size = match camera.projection {
            Projection::Perspective { fov_y_deg, .. } => {
                2.0 * (fov_y_deg.to_radians() / 2.0).tan() / f64::from(self.height)
            }
            Projection::Orthographic { height, .. } => height / f64::from(self.height),
        };
        let orthographic = matches!(camera.projection, Projection::Orthographic { .. });
        let pad = |distance: f64| radius * 2.0 * pixel_size * if orthographic { 1.0 } else { distance };
        let mut colors = Vec::new();
        let centre = DVec2::new(px, py);
        for k in self.bvh.near_ray(origin, dir, pad) {
            let tri = &self.bvh.triangles[k as usize];
            let corners = [tri.p0, tri.p0 + tri.edge1, tri.p0 + tri.edge2];
            let Some(projected) = corners.iter().map(|&c| self.project(c)).collect::<Option<Vec<_>>>() else {
                continue;
            };
            let screen = [projected[0].0, projected[1].0, projected[2].0];
            let (nearest, b) = closest_point_on_triangle_2d(screen, centre);
            if nearest.distance(centre) > radius {
                continue;
            }
            // Screen-space barycentrics to the triangle's own (perspective-correct) ones.
            let weights = [0, 1, 2].map(|i| b[i] / projected[i].1);
            let sum: f64 = weights.iter().sum();
            if sum <= 0.0 || !sum.is_finite() {
                continue;
            }
            let (u, v) = (weights[1] / sum, weights[2] / sum);
            let q = tri.p0 + tri.edge1 * u + tri.edge2 * v;
            let view_dir = if orthographic { dir } else { q - camera.position() };
            if tri.cull_back && !tri.faces(view_dir) {
                continue;
            }
            colors.push(self.shade_triangle(k, u, v, q, view_dir, nearest.x, nearest.y).0);
        }
        colors
    }

    /// Renders every pixel centre, rows in parallel.
    pub fn render(&self) -> ReferenceImage {
        self.render_with_progress(&|_| {})
    }

    /// [`Tracer::render`], calling `rows_done` with the number of rows finished after each row.
    pub fn render_with_progress(&self, rows_done: &(dyn Fn(u32) + Sync)) -> ReferenceImage {
        let done = std::sync::atomic::AtomicU32::new(0);
        let rows: Vec<Vec<(DVec3, PixelHit)>> = (0..self.height)
            .into_par_iter()
            .map(|y| {
                let row = (0..self.width).map(|x| self.trace(f64::from(x) + 0.5, f64::from(y) + 0.5)).collect();
                rows_done(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                row
            })
            .collect();
        let (linear, hits) = rows.into_iter().flatten().unzip();
        ReferenceImage { width: self.width, height: self.height, linear, hits }
    }
}

/// The point of 2D triangle `t` nearest to `p`, and its barycentrics. Degenerate triangles
/// (segments, points) are handled through their edges.
fn closest_point_on_triangle_2d(t: [DVec2; 3], p: DVec2) -> (DVec2, [f64; 3]) {
    let [a, b, c] = t;
    let area = (b - a).perp_dot(c - a);
    if area != 0.0 {
        // Barycentrics by sub-areas: inside when all have the sign of the whole.
        let w0 = (c - b).perp_dot(p - b) / area;
        let w1 = (a - c).perp_dot(p - c) / area;
        let w2 = (b - a).perp_dot(p - a) / area;
        if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
            return (p, [w0, w1, w2]);
        }
    }
    let mut best = (a, [1.0, 0.0, 0.0]);
    let mut best_distance = f64::INFINITY;
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let (from, to) = (t[i], t[j]);
        let d = to - from;
        let s = if d.length_squared() > 0.0 { ((p - from).dot(d) / d.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
        let q = from + d * s;
        let distance = q.distance_squared(p);
        if distance < best_distance {
            best_distance = distance;
            let mut weights = [0.0; 3];
            weights[i] = 1.0 - s;
            weights[j] = s;
            best = (q, weights);
        }
    }
    best
}

/// The surface at a pixel, as [`Tracer::surface`] finds it.
struct Surface {
    material: Material,
    emissive: DVec3,
    n: DVec3,
    e: DVec3,
    texel: DVec2,
    texel_step: f64,
}

/// What a probed pixel shows.
#[derive(Clone, Debug)]
pub enum Probe {
    /// No surface: the background colour.
    Background {
        color: DVec3,
    },
    /// An unlit draw (a light's mesh) and its colour.
    Unlit {
        draw: u32,
        color: DVec3,
    },
    Surface(Box<SurfaceProbe>),
}

impl Probe {
    /// The pixel's linear colour, exactly as the reference renders it.
    pub fn color(&self) -> DVec3 {
        match self {
            Self::Background { color } | Self::Unlit { color, .. } => *color,
            Self::Surface(s) => s.total,
        }
    }
}

/// A lit surface at a probed pixel.
#[derive(Clone, Debug)]
pub struct SurfaceProbe {
    /// Index into the view's draws.
    pub draw: u32,
    /// World position, unit shading normal (facing the viewer) and unit direction to the eye.
    pub position: DVec3,
    pub normal: DVec3,
    pub eye: DVec3,
    /// The material as the light model sees it there (vertex colour and texture applied).
    pub material: Material,
    pub emissive: DVec3,
    /// Each light's terms, in the view's light order.
    pub lights: Vec<LightTerms>,
    /// `emissive` plus the sum of the lights' totals: the reference's colour.
    pub total: DVec3,
}

/// Renders `view` at `width` x `height`.
pub fn render(view: &SceneView, width: u32, height: u32) -> ReferenceImage {
    Tracer::new(view, width, height).render()
}

#[cfg(test)]
mod tests {
    #[test]
    fn triangles_sharing_an_edge_are_one_patch_and_a_shared_corner_is_not_enough() {
        // 0-1-2 and 2-1-3 share the edge 1-2; 4-2-5 shares only the corner 2; 6-7-8 nothing.
        let indices = [0, 1, 2, 2, 1, 3, 4, 2, 5, 6, 7, 8];
        let patches = super::smooth_patches(&indices);
        assert_eq!(patches[0], patches[1]);
        assert_ne!(patches[0], patches[2]);
        assert_ne!(patches[2], patches[3]);
        assert_ne!(patches[0], patches[3]);
        // The cone's side: each triangle its own apex vertex, one base vertex shared.
        let cone = super::smooth_patches(&[0, 10, 11, 1, 11, 12, 2, 12, 13]);
        assert!(cone[0] != cone[1] && cone[1] != cone[2]);
    }
}
