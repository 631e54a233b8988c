//! What a shadow map keeps between frames: every caster's texel rectangle in each light view,
//! and the damaged regions a frame redraws (`src/render/shadow_maps.rs` uses both).
//!
//! A map holds, at each texel, the greatest (reverse-Z: nearest) depth of any caster there.
//! When casters change, only the texels their boxes covered before or cover now can change. So a
//! view that still looks the same is not drawn again whole: its damaged regions (the changed
//! casters' old and new boxes, projected and padded to whole texels) are cleared to the far
//! plane, and every caster whose own rectangle overlaps a region is drawn again over the map
//! as it is. Outside the regions a caster drawn again writes nothing: each of its fragments is
//! at most the depth already stored there (the same triangles give the same depths, and the
//! depth test is `Greater`). Inside them the map is rebuilt from every caster that can reach
//! them. The result is the map a whole redraw gives, bit for bit
//! (`tests/it/shadow_cache.rs`), at the cost of the casters near what moved.

use glam::{DMat4, DVec3, DVec4};

/// Texels added around a projected box on every side: the GPU projects in f32 what this
/// projects in f64, and a texel whose centre is on a rectangle's edge must not be lost.
const PAD_TEXELS: f64 = 2.0;

/// Damaged area past which the view is drawn again whole (as a share of the map's texels):
/// one pass over every caster is then cheaper than the regions' clears and redraws.
const WHOLE_SHARE: f64 = 0.4;

/// Most damaged regions a view is patched with; more are drawn whole.
const MAX_REGIONS: usize = 4096;

/// Cells across one side of the grid regions are looked up in.
const GRID: usize = 32;

/// A rectangle of whole texels of a map, `x0..x1` by `y0..y1` (y down, as the framebuffer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TexelRect {
    pub x0: u16,
    pub y0: u16,
    pub x1: u16,
    pub y1: u16,
}

impl TexelRect {
    /// The whole map of `size` texels a side.
    pub fn whole(size: u32) -> Self {
        let side = size.min(u32::from(u16::MAX)) as u16;
        Self { x0: 0, y0: 0, x1: side, y1: side }
    }

    pub fn overlaps(&self, other: &Self) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    /// Texels covered.
    pub fn area(&self) -> u64 {
        u64::from(self.x1 - self.x0) * u64::from(self.y1 - self.y0)
    }

    /// The smallest rectangle holding both.
    pub fn union(&self, other: &Self) -> Self {
        Self {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    /// The rectangle in normalised device coordinates: `[x0, y_bottom, x1, y_top]`, exact in f32
    /// for a power-of-two map (what the clear pass draws).
    pub fn ndc(&self, size: u32) -> [f32; 4] {
        let s = size as f32;
        let x = |t: u16| f32::from(t) / s * 2.0 - 1.0;
        let y = |t: u16| 1.0 - f32::from(t) / s * 2.0;
        [x(self.x0), y(self.y1), x(self.x1), y(self.y0)]
    }
}

/// The texels of a `size`-texel map that a world box `min..max` can cover, seen through
/// `clip_from_origin` from `origin`, padded by two texels; `None` when it covers none.
/// Conservative: a box reaching behind a perspective view's eye covers the whole map.
pub fn project_box(clip_from_origin: &DMat4, origin: DVec3, min: DVec3, max: DVec3, size: u32) -> Option<TexelRect> {
    let (lo, hi) = (min - origin, max - origin);
    let (mut ndc_min, mut ndc_max) = (glam::DVec2::INFINITY, glam::DVec2::NEG_INFINITY);
    for i in 0..8 {
        let corner = DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
        let clip: DVec4 = *clip_from_origin * corner.extend(1.0);
        if clip.w <= 1e-12 || !clip.is_finite() {
            return Some(TexelRect::whole(size));
        }
        let ndc = clip.truncate().truncate() / clip.w;
        ndc_min = ndc_min.min(ndc);
        ndc_max = ndc_max.max(ndc);
    }
    let s = f64::from(size);
    // NDC to texels: x right, y down.
    let texel_x = |ndc: f64| (ndc * 0.5 + 0.5) * s;
    let (tx0, tx1) = (texel_x(ndc_min.x) - PAD_TEXELS, texel_x(ndc_max.x) + PAD_TEXELS);
    let (ty0, ty1) = ((1.0 - ndc_max.y) / 2.0 * s - PAD_TEXELS, (1.0 - ndc_min.y) / 2.0 * s + PAD_TEXELS);
    if tx1 <= 0.0 || ty1 <= 0.0 || tx0 >= s || ty0 >= s {
        return None;
    }
    let side = f64::from(TexelRect::whole(size).x1);
    let clamp = |t: f64| t.clamp(0.0, side) as u16;
    Some(TexelRect { x0: clamp(tx0.floor()), y0: clamp(ty0.floor()), x1: clamp(tx1.ceil()), y1: clamp(ty1.ceil()) })
}

/// What a view needs drawn this frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Damage {
    /// Nothing it shows changed.
    None,
    /// Everything: a new view, or too much damaged to patch.
    Whole,
    /// These regions, cleared and drawn again.
    Regions(Vec<TexelRect>),
}

impl Damage {
    /// The damage of `rects` (the changed boxes' rectangles in this view) on a `size` map.
    pub fn of(mut rects: Vec<TexelRect>, size: u32) -> Self {
        if rects.is_empty() {
            return Self::None;
        }
        rects.sort_unstable_by_key(|r| (r.y0, r.x0, r.y1, r.x1));
        rects.dedup();
        let area: u64 = rects.iter().map(TexelRect::area).sum();
        if rects.len() > MAX_REGIONS || area as f64 > WHOLE_SHARE * TexelRect::whole(size).area() as f64 {
            return Self::Whole;
        }
        Self::Regions(rects)
    }
}

/// Regions bucketed into a coarse grid of the map, so testing a caster's rectangle against
/// hundreds of them looks at the few in its cells.
pub struct RegionGrid<'a> {
    regions: &'a [TexelRect],
    cell: u32,
    cells: Vec<Vec<u32>>,
    bounds: TexelRect,
}

impl<'a> RegionGrid<'a> {
    pub fn new(regions: &'a [TexelRect], size: u32) -> Self {
        let cell = size.div_ceil(GRID as u32).max(1);
        let mut cells = vec![Vec::new(); GRID * GRID];
        let mut bounds = regions.first().copied().unwrap_or(TexelRect { x0: 0, y0: 0, x1: 0, y1: 0 });
        for (i, r) in regions.iter().enumerate() {
            bounds = bounds.union(r);
            for cy in Self::span(r.y0, r.y1, cell) {
                for cx in Self::span(r.x0, r.x1, cell) {
                    cells[cy * GRID + cx].push(i as u32);
                }
            }
        }
        Self { regions, cell, cells, bounds }
    }

    fn span(from: u16, to: u16, cell: u32) -> std::ops::Range<usize> {
        let first = (u32::from(from) / cell) as usize;
        let last = (u32::from(to.max(from + 1) - 1) / cell) as usize;
        first.min(GRID - 1)..last.min(GRID - 1) + 1
    }

    /// The smallest rectangle holding every region.
    pub fn bounds(&self) -> TexelRect {
        self.bounds
    }

    /// Whether `rect` overlaps any region.
    pub fn touches(&self, rect: &TexelRect) -> bool {
        if !rect.overlaps(&self.bounds) {
            return false;
        }
        for cy in Self::span(rect.y0, rect.y1, self.cell) {
            for cx in Self::span(rect.x0, rect.x1, self.cell) {
                if self.cells[cy * GRID + cx].iter().any(|&i| self.regions[i as usize].overlaps(rect)) {
                    return true;
                }
            }
        }
        false
    }
}

/// Reads layer `layer` of a depth texture array of `size` texels a side (it must allow
/// `COPY_SRC`): its texels in rows, top first. For tests that compare maps bit for bit.
pub fn read_depth_layer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    size: u32,
    layer: u32,
) -> Vec<f32> {
    let row_bytes = (size * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("shadow_cache::readback"),
        size: u64::from(row_bytes) * u64::from(size),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder =
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("shadow_cache::readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
            aspect: wgpu::TextureAspect::DepthOnly,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row_bytes), rows_per_image: None },
        },
        wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    let _ = device.poll(wgpu::PollType::wait_indefinitely());
    let data = slice.get_mapped_range();
    let mut texels = Vec::with_capacity((size * size) as usize);
    for row in data.chunks_exact(row_bytes as usize) {
        texels.extend(bytemuck::cast_slice::<u8, f32>(&row[..(size * 4) as usize]));
    }
    texels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_projects_to_the_texels_it_covers_padded_and_clamped() {
        // Orthographic, 2 units across: world x in [-1, 1] maps to texels 0..size.
        let clip = DMat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, 10.0, 0.0);
        let rect =
            project_box(&clip, DVec3::ZERO, DVec3::new(0.0, 0.0, -2.0), DVec3::new(0.5, 0.5, -1.0), 256).unwrap();
        // x 0..0.5 is texels 128..192; y 0..0.5 is rows 64..128 (y down); 2 texels of pad.
        assert_eq!(rect, TexelRect { x0: 126, y0: 62, x1: 194, y1: 130 });
        let edge = project_box(&clip, DVec3::ZERO, DVec3::new(0.9, -5.0, -2.0), DVec3::new(5.0, 5.0, -1.0), 256);
        assert_eq!(edge, Some(TexelRect { x0: 241, y0: 0, x1: 256, y1: 256 }));
        assert_eq!(project_box(&clip, DVec3::ZERO, DVec3::splat(3.0), DVec3::splat(4.0), 256), None, "outside");
    }

    #[test]
    fn a_box_behind_a_perspective_eye_covers_the_whole_map() {
        let clip =
            DMat4::perspective_rh(1.0, 1.0, 100.0, 0.01) * DMat4::look_to_rh(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        let around = project_box(&clip, DVec3::ZERO, DVec3::splat(-1.0), DVec3::splat(1.0), 512);
        assert_eq!(around, Some(TexelRect::whole(512)));
    }

    #[test]
    fn damage_is_regions_until_they_cover_too_much() {
        let small = TexelRect { x0: 10, y0: 10, x1: 20, y1: 20 };
        assert_eq!(Damage::of(Vec::new(), 256), Damage::None);
        assert_eq!(Damage::of(vec![small, small], 256), Damage::Regions(vec![small]), "duplicates go");
        let big = TexelRect { x0: 0, y0: 0, x1: 200, y1: 200 };
        assert_eq!(Damage::of(vec![small, big], 256), Damage::Whole);
    }

    #[test]
    fn the_region_grid_finds_exactly_the_overlapping_rectangles() {
        let regions = [TexelRect { x0: 10, y0: 10, x1: 20, y1: 20 }, TexelRect { x0: 500, y0: 0, x1: 512, y1: 40 }];
        let grid = RegionGrid::new(&regions, 512);
        let mut rng = 12345u64;
        let mut next = |n: u16| {
            rng = rng.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((rng >> 33) % u64::from(n)) as u16
        };
        for _ in 0..2000 {
            let (x0, y0) = (next(511), next(511));
            let rect = TexelRect { x0, y0, x1: x0 + 1 + next(512 - x0), y1: y0 + 1 + next(512 - y0) };
            assert_eq!(grid.touches(&rect), regions.iter().any(|r| r.overlaps(&rect)), "{rect:?}");
        }
    }

    #[test]
    fn ndc_rectangles_land_on_texel_edges() {
        let rect = TexelRect { x0: 0, y0: 0, x1: 128, y1: 64 };
        assert_eq!(rect.ndc(256), [-1.0, 0.5, 0.0, 1.0]);
    }
}
