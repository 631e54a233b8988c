//! Shadow maps: the approximate, cheaper shadow technique.
//!
//! Each light with shadows on gets depth views of the casters, layers of one depth texture array:
//! a spot light one perspective view (a cube of six when its cone is wider than
//! [`WIDE_SPOT_DEG`]), a point light a cube, a directional light one orthographic view fitted to
//! what the camera sees of the scene (and to every caster between that and the light). The
//! Phong shader compares against them with slope-scaled bias, a normal offset and PCF.
//!
//! Work follows what changed: a view's map is rendered again whole only when its volume moved;
//! when casters inside it (before or after the change) changed, only the texels their boxes
//! cover are cleared and drawn again, from the casters that reach them
//! (`src/render/shadow_cache.rs`), bit for bit what a whole redraw gives. Casters outside a
//! view's volume are not drawn into it. A static scene renders no shadow pass.

use std::collections::HashMap;
use std::ops::Range;

use glam::{DMat4, DVec3, Vec4};
use wgpu::util::DeviceExt as _;

use super::DEPTH_FORMAT;
use super::culling::{Frustum, world_bounds};
use super::gpu_buffer::PagedBuffer;
use super::gpu_data::{GpuDepthView, GpuShadowView, LightMap, split_f64};
use super::shadow_cache::{Damage, RegionGrid, TexelRect, project_box};
use crate::assets::library::MeshKey;
use crate::scene::components::{LightKind, Projection};
use crate::scene::view::{CameraView, DrawItem, LightView};

/// The WGSL source of the depth pass.
pub const SHADER_SOURCE: &str = include_str!("../../shaders/shadow_depth.wgsl");

/// Most light views (layers) at once: `shadow_views` in `shaders/phong.wgsl` has this many.
/// Lights past the budget cast no shadow in this technique (with a warning).
pub const MAX_VIEWS: usize = 128;

/// Most bytes the depth texture array may take: past it every map is made smaller (halved
/// until the views fit, with a warning), so many shadowed lights with large maps never run the
/// device out of memory. 1 GiB holds the 128 views at 1024 texels, 64 at 2048, 16 at 4096.
pub const MAP_BYTES_BUDGET: u64 = 1 << 30;

/// The map size the views get: `requested`, halved while `layers` maps of it exceed
/// [`MAP_BYTES_BUDGET`] or the device's largest texture, never below 256 texels.
pub fn fitted_map_size(requested: u32, layers: u32, max_texture_side: u32) -> u32 {
    let bytes = |size: u32| u64::from(size) * u64::from(size) * 4 * u64::from(layers.max(1));
    let mut size = requested.min(max_texture_side.max(256));
    while size > 256 && bytes(size) > MAP_BYTES_BUDGET {
        size /= 2;
    }
    size
}

/// Spot cones wider than this half-angle are mapped with a cube, as point lights are: one
/// perspective view that wide would spread its texels too thin at the rim.
pub const WIDE_SPOT_DEG: f64 = 60.0;

/// Field of view of a cube face: a little over 90 degrees, so filter taps at a face's edge
/// still land inside it.
const CUBE_FACE_FOV_DEG: f64 = 92.0;

/// Normal offset of the lookup, in texels.
const NORMAL_OFFSET_TEXELS: f64 = 1.5;

/// Assigns layers to the lights with shadows on, in light order, while they fit.
pub fn assign_maps(lights: &[LightView]) -> Vec<LightMap> {
    let mut next = 0u32;
    lights
        .iter()
        .map(|light| {
            if !light.shadows {
                return LightMap::None;
            }
            let cube = match light.kind {
                LightKind::Directional => false,
                LightKind::Point => true,
                LightKind::Spot { cutoff_deg, .. } => cutoff_deg > WIDE_SPOT_DEG,
            };
            let map = if cube { LightMap::Cube(next) } else { LightMap::Single(next) };
            if (next + map.views()) as usize > MAX_VIEWS {
                return LightMap::None;
            }
            next += map.views();
            map
        })
        .collect()
}

/// A light's view: where it looks from, its projection (relative to `origin`) and its volume.
#[derive(Clone, Copy, Debug, PartialEq)]
struct View {
    origin: DVec3,
    clip_from_origin: DMat4,
    orthographic: bool,
    /// Normal offset: world units (orthographic) or per unit of distance (perspective).
    offset: f64,
}

impl View {
    fn frustum(&self) -> Frustum {
        Frustum::from_clip(&self.clip_from_origin)
    }

    #[cfg(test)]
    fn sees(&self, min: DVec3, max: DVec3) -> bool {
        self.frustum().intersects(min - self.origin, max - self.origin)
    }
}

/// Everything [`ShadowMaps::update`] reads.
pub struct MapInput<'a> {
    pub items: &'a [Option<DrawItem>],
    pub dirty: &'a [u32],
    pub lights: &'a [LightView],
    pub maps: &'a [LightMap],
    pub camera: &'a CameraView,
    pub aspect: f64,
    pub map_size: u32,
    pub pcf: u32,
    /// Local bounds of a mesh.
    pub mesh_bounds: &'a dyn Fn(&MeshKey) -> (DVec3, DVec3),
    /// Objects one page of the object buffer holds.
    pub objects_per_page: usize,
}

/// A view to render this frame: its layer, the regions to clear first (`None`: the whole map)
/// and the casters to draw, batched by mesh and by page.
pub struct PendingView {
    pub layer: u32,
    pub regions: Option<Vec<TexelRect>>,
    pub batches: Vec<CasterBatch>,
}

/// Casters of one mesh in one page of the object buffer, listed in one page of the instance
/// buffer (their indices are into the object page).
#[derive(Clone, Debug)]
pub struct CasterBatch {
    pub mesh: MeshKey,
    pub object_page: u32,
    pub instance_page: u32,
    pub instances: Range<u32>,
}

/// What the maps did, for the benchmarks and the Stats panel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapStats {
    /// Views rendered by the last frame.
    pub passes: u32,
    /// Views rendered so far.
    pub passes_total: u64,
    /// Casters drawn into them by the last frame.
    pub casters_drawn: u32,
    /// Of the views rendered by the last frame, those drawn whole (the rest were patched in
    /// their damaged regions).
    pub whole: u32,
    /// Damaged regions the last frame cleared and drew again.
    pub regions: u32,
    /// Views in use.
    pub views: u32,
}

/// The depth texture array, its views, and what each layer holds.
pub struct ShadowMaps {
    texture: wgpu::Texture,
    pub array_view: wgpu::TextureView,
    layer_views: Vec<wgpu::TextureView>,
    size: u32,
    pub sampler: wgpu::Sampler,
    filtered: bool,
    /// Per view, for the Phong shader.
    pub views_buffer: wgpu::Buffer,
    views_contents: Vec<GpuShadowView>,
    /// Per view, for the depth pass, one uniform slot each (dynamic offsets).
    depth_views: wgpu::Buffer,
    depth_stride: u64,
    instances: PagedBuffer<u32>,
    pipeline: wgpu::RenderPipeline,
    /// Clears the damaged regions of a patched map (`vs_clear`).
    clear_pipeline: wgpu::RenderPipeline,
    bind_group_layout: wgpu::BindGroupLayout,
    /// What each layer holds (its view), `None` until rendered.
    rendered: Vec<Option<View>>,
    /// Per layer, per caster slot: the texels the caster can cover in the layer's view, `None`
    /// outside it (kept for the view in `rendered`).
    caster_rects: Vec<Vec<Option<TexelRect>>>,
    /// Draw every stale view whole (the technique before regions; tests compare the two).
    pub(crate) redraw_whole: bool,
    /// World bounds of every caster slot, and its mesh, as of the last update.
    casters: Vec<Option<(DVec3, DVec3, MeshKey)>>,
    /// Bounds of every lit draw (receivers and casters), as of the last update.
    scene_bounds: Option<(DVec3, DVec3)>,
    active: bool,
    pub pending: Vec<PendingView>,
    pub stats: MapStats,
}

impl ShadowMaps {
    #[expect(clippy::too_many_lines, reason = "the descriptors of every GPU object the maps own, in one place")]
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow_maps::shader"),
            source: wgpu::ShaderSource::Wgsl(SHADER_SOURCE.into()),
        });
        let storage = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow_maps::bind_group_layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(size_of::<GpuDepthView>() as u64),
                    },
                    count: None,
                },
                storage(1),
                storage(2),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow_maps::pipeline_layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow_maps::pipeline"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_depth"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[wgpu::VertexBufferLayout {
                    array_stride: size_of::<super::gpu_data::GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                }],
            },
            // Both faces: a closed mesh's back faces and an open mesh's either side block light.
            primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: wgpu::StencilState::default(),
                // Reverse-Z: the stored depth moves away from the light (smaller) by a constant
                // and by the slope, so a lit surface does not shadow itself (acne).
                bias: wgpu::DepthBiasState { constant: -2, slope_scale: -2.0, clamp: 0.0 },
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let clear_pipeline = clear_pipeline(device, &shader);
        let depth_stride = (size_of::<GpuDepthView>() as u64)
            .next_multiple_of(u64::from(device.limits().min_uniform_buffer_offset_alignment));
        let (texture, array_view, layer_views) = Self::create_texture(device, 1, 1);
        Self {
            texture,
            array_view,
            layer_views,
            size: 1,
            sampler: Self::create_sampler(device, false),
            filtered: false,
            views_buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("shadow_maps::views"),
                size: (MAX_VIEWS * size_of::<GpuShadowView>()) as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            views_contents: Vec::new(),
            depth_views: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("shadow_maps::depth_views"),
                size: MAX_VIEWS as u64 * depth_stride,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            depth_stride,
            instances: PagedBuffer::new(
                device,
                "shadow_maps::instances",
                device.limits().max_storage_buffer_binding_size.min(device.limits().max_buffer_size),
            ),
            pipeline,
            clear_pipeline,
            bind_group_layout,
            rendered: Vec::new(),
            caster_rects: Vec::new(),
            redraw_whole: false,
            casters: Vec::new(),
            scene_bounds: None,
            active: false,
            pending: Vec::new(),
            stats: MapStats::default(),
        }
    }

    fn create_texture(
        device: &wgpu::Device,
        size: u32,
        layers: u32,
    ) -> (wgpu::Texture, wgpu::TextureView, Vec<wgpu::TextureView>) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow_maps::depth"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            // Copies out: tests read the maps back.
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow_maps::array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow_maps::layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        (texture, array_view, layer_views)
    }

    fn create_sampler(device: &wgpu::Device, filtered: bool) -> wgpu::Sampler {
        let filter = if filtered { wgpu::FilterMode::Linear } else { wgpu::FilterMode::Nearest };
        device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow_maps::sampler"),
            mag_filter: filter,
            min_filter: filter,
            // Lit where the fragment is at least as near the light as the stored occluder
            // (reverse-Z: nearer is greater).
            compare: Some(wgpu::CompareFunction::GreaterEqual),
            ..Default::default()
        })
    }

    /// Pages the caster lists at most `instances` a page (see `PhongPass::set_objects_per_page`).
    pub(crate) fn set_instances_per_page(&mut self, device: &wgpu::Device, instances: usize) {
        self.instances.set_per_page(device, instances);
    }

    /// Forgets everything (the technique was switched off).
    pub fn deactivate(&mut self) {
        self.active = false;
        self.rendered.clear();
        self.caster_rects.clear();
        self.casters.clear();
        self.scene_bounds = None;
        self.pending.clear();
        self.stats.passes = 0;
        self.stats.casters_drawn = 0;
        self.stats.whole = 0;
        self.stats.regions = 0;
    }

    /// The depth texture array and its side in texels (tests read it back).
    pub(crate) fn texture(&self) -> (&wgpu::Texture, u32) {
        (&self.texture, self.size)
    }

    /// Works out the views, decides which maps must be drawn again and writes their casters and
    /// uniforms. Returns whether the texture or sampler was made again (rebind).
    pub fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, input: &MapInput<'_>) -> bool {
        let full = !self.active;
        self.active = true;
        self.pending.clear();
        let (changed_boxes, changed_slots) = self.track_casters(input, full);
        self.update_views(device, queue, input, &changed_boxes, &changed_slots)
    }

    /// Brings the casters' bounds and the scene's bounds up to date; returns the boxes (before
    /// and after) of the casters that changed, whose texels the views that see them draw again,
    /// and the slots that changed.
    fn track_casters(&mut self, input: &MapInput<'_>, full: bool) -> (Vec<(DVec3, DVec3)>, Vec<u32>) {
        // Caster bounds: only dirty slots change; a changed caster dirties the views it was or is in.
        let mut changed_boxes: Vec<(DVec3, DVec3)> = Vec::new();
        let mut changed_slots: Vec<u32> = Vec::new();
        if self.casters.len() > input.items.len() {
            changed_boxes.extend(self.casters[input.items.len()..].iter().flatten().map(|c| (c.0, c.1)));
            self.casters.truncate(input.items.len());
            for rects in &mut self.caster_rects {
                rects.truncate(input.items.len());
            }
        }
        self.casters.resize(input.items.len(), None);
        let all: Vec<u32>;
        let work: &[u32] = if full {
            all = (0..input.items.len() as u32).collect();
            &all
        } else {
            input.dirty
        };
        for &slot in work {
            let Some(item) = input.items.get(slot as usize) else { continue };
            // As in the exact technique and the reference: a caster whose transform cannot be
            // inverted in f32 (scaled to 0 on an axis) is left out (docs/lighting.md).
            let new = item.as_ref().filter(|d| d.blocks_shadow_rays()).map(|d| {
                let (lo, hi) = (input.mesh_bounds)(&d.mesh);
                let (min, max) = world_bounds(&d.world_from_local, lo, hi);
                (min, max, d.mesh.clone())
            });
            let old = &mut self.casters[slot as usize];
            if *old != new {
                changed_boxes.extend(old.iter().chain(new.iter()).map(|c| (c.0, c.1)));
                changed_slots.push(slot);
                *old = new;
            }
        }
        if full || !work.is_empty() {
            self.scene_bounds = input
                .items
                .iter()
                .flatten()
                .filter(|d| matches!(d.shading, crate::scene::view::DrawShading::Phong { .. }))
                .map(|d| {
                    let (lo, hi) = (input.mesh_bounds)(&d.mesh);
                    world_bounds(&d.world_from_local, lo, hi)
                })
                .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
        }
        (changed_boxes, changed_slots)
    }

    /// Finishes [`ShadowMaps::update`] from the casters' changed boxes.
    fn update_views(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: &MapInput<'_>,
        changed_boxes: &[(DVec3, DVec3)],
        changed_slots: &[u32],
    ) -> bool {
        let mut rebind = false;
        let layers: u32 = input.maps.iter().map(|m| m.views()).sum();
        let size = fitted_map_size(input.map_size, layers, device.limits().max_texture_dimension_2d);
        if layers.max(1) as usize != self.layer_views.len() || size != self.size {
            if size < input.map_size {
                tracing::warn!(
                    "shadow maps: {layers} views of {0}x{0} texels would take {1} MiB, past the budget of {2} MiB; \
                     drawn at {size}x{size}",
                    input.map_size,
                    (u64::from(input.map_size).pow(2) * 4 * u64::from(layers)) >> 20,
                    MAP_BYTES_BUDGET >> 20,
                );
            }
            let (texture, array_view, layer_views) = Self::create_texture(device, size, layers.max(1));
            (self.texture, self.array_view, self.layer_views) = (texture, array_view, layer_views);
            self.size = size;
            self.rendered.clear();
            rebind = true;
        }
        let filtered = input.pcf > 1;
        if filtered != self.filtered {
            self.sampler = Self::create_sampler(device, filtered);
            self.filtered = filtered;
            rebind = true;
        }
        self.rendered.resize(layers as usize, None);

        let views = self.views(input);
        let mut gpu_views = Vec::with_capacity(views.len());
        let mut instances: Vec<u32> = Vec::new();
        let (mut casters_drawn, mut whole, mut region_count) = (0, 0, 0);
        for (layer, view) in views.iter().enumerate() {
            let camera_from_origin = (input.camera.position() - view.origin).as_vec3();
            gpu_views.push(GpuShadowView {
                clip_from_origin: view.clip_from_origin.as_mat4().to_cols_array_2d(),
                camera_from_origin: camera_from_origin.extend(if view.orthographic { 1.0 } else { 0.0 }),
                params: Vec4::new(view.offset as f32, 0.0, 0.0, 0.0),
            });
            let damage = self.damage(layer, view, self.size, changed_boxes, changed_slots);
            let regions = match damage {
                Damage::None => continue,
                Damage::Whole => None,
                Damage::Regions(regions) => Some(regions),
            };
            // The casters that can reach the texels drawn, batched by mesh and object page; a
            // batch never straddles two instance pages.
            let grid = regions.as_deref().map(|r| RegionGrid::new(r, self.size));
            let mut by_mesh: HashMap<(&MeshKey, usize), Vec<u32>> = HashMap::new();
            for (slot, (c, rect)) in self.casters.iter().zip(&self.caster_rects[layer]).enumerate() {
                if let (Some((_, _, mesh)), Some(rect)) = (c, rect)
                    && grid.as_ref().is_none_or(|grid| grid.touches(rect))
                {
                    let (page, local) = (slot / input.objects_per_page, slot % input.objects_per_page);
                    by_mesh.entry((mesh, page)).or_default().push(local as u32);
                }
            }
            let per_instance_page = self.instances.per_page();
            let mut batches = Vec::new();
            for ((mesh, object_page), slots) in by_mesh {
                casters_drawn += slots.len() as u32;
                let mut rest = slots.as_slice();
                while !rest.is_empty() {
                    let (instance_page, at) =
                        (instances.len() / per_instance_page, instances.len() % per_instance_page);
                    let take = rest.len().min(per_instance_page - at);
                    instances.extend_from_slice(&rest[..take]);
                    rest = &rest[take..];
                    batches.push(CasterBatch {
                        mesh: mesh.clone(),
                        object_page: object_page as u32,
                        instance_page: instance_page as u32,
                        instances: at as u32..(at + take) as u32,
                    });
                }
            }
            match &regions {
                None => whole += 1,
                Some(regions) => region_count += regions.len() as u32,
            }
            let (origin_hi, origin_lo) = split_f64(view.origin);
            let depth = GpuDepthView {
                clip_from_origin: view.clip_from_origin.as_mat4().to_cols_array_2d(),
                origin_hi: origin_hi.extend(0.0),
                origin_lo: origin_lo.extend(0.0),
            };
            queue.write_buffer(&self.depth_views, layer as u64 * self.depth_stride, bytemuck::bytes_of(&depth));
            self.rendered[layer] = Some(*view);
            self.pending.push(PendingView { layer: layer as u32, regions, batches });
        }
        if gpu_views != self.views_contents {
            queue.write_buffer(&self.views_buffer, 0, bytemuck::cast_slice(&gpu_views));
            self.views_contents = gpu_views;
        }
        if !instances.is_empty() {
            self.instances.update(device, queue, &instances);
        }
        self.stats.passes = self.pending.len() as u32;
        self.stats.passes_total += u64::from(self.stats.passes);
        self.stats.casters_drawn = casters_drawn;
        self.stats.whole = whole;
        self.stats.regions = region_count;
        self.stats.views = views.len() as u32;
        rebind
    }

    /// What layer `layer` must draw to show `view`: whole when it showed another view (its
    /// casters' rectangles are then worked out again), else the texels of the casters that
    /// changed (their rectangles brought up to date first).
    fn damage(
        &mut self,
        layer: usize,
        view: &View,
        size: u32,
        changed_boxes: &[(DVec3, DVec3)],
        changed_slots: &[u32],
    ) -> Damage {
        let frustum = view.frustum();
        let rect_of = |min: DVec3, max: DVec3| {
            frustum
                .intersects(min - view.origin, max - view.origin)
                .then(|| project_box(&view.clip_from_origin, view.origin, min, max, size))
                .flatten()
        };
        if self.caster_rects.len() <= layer {
            self.caster_rects.resize(layer + 1, Vec::new());
        }
        let rects = &mut self.caster_rects[layer];
        if self.rendered[layer] != Some(*view) {
            rects.clear();
            rects.extend(self.casters.iter().map(|c| c.as_ref().and_then(|(min, max, _)| rect_of(*min, *max))));
            return Damage::Whole;
        }
        rects.resize(self.casters.len(), None);
        for &slot in changed_slots {
            if let Some(c) = self.casters.get(slot as usize) {
                rects[slot as usize] = c.as_ref().and_then(|(min, max, _)| rect_of(*min, *max));
            }
        }
        let damaged: Vec<TexelRect> = changed_boxes.iter().filter_map(|&(min, max)| rect_of(min, max)).collect();
        match Damage::of(damaged, size) {
            Damage::Regions(_) if self.redraw_whole => Damage::Whole,
            damage => damage,
        }
    }

    /// Every light's views this frame, in layer order.
    fn views(&self, input: &MapInput<'_>) -> Vec<View> {
        let Some((scene_min, scene_max)) = self.scene_bounds else {
            return input.maps.iter().flat_map(|m| (0..m.views()).map(|_| empty_view())).collect();
        };
        let mut views = Vec::new();
        for (light, map) in input.lights.iter().zip(input.maps) {
            match *map {
                LightMap::None => {}
                LightMap::Single(_) if light.kind == LightKind::Directional => {
                    views.push(directional_view(light, input, (scene_min, scene_max), self.size));
                }
                LightMap::Single(_) => {
                    let LightKind::Spot { cutoff_deg, .. } = light.kind else { continue };
                    let far = farthest_corner(light.position, scene_min, scene_max);
                    let fov = (2.0 * cutoff_deg + 2.0).min(179.0).to_radians();
                    views.push(perspective_view(light.position, light.direction, fov, far, self.size));
                }
                LightMap::Cube(_) => {
                    let far = farthest_corner(light.position, scene_min, scene_max);
                    for axis in [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z] {
                        let fov = CUBE_FACE_FOV_DEG.to_radians();
                        views.push(perspective_view(light.position, axis, fov, far, self.size));
                    }
                }
            }
        }
        views
    }

    /// Records the depth passes of the views pending this frame, then forgets them.
    pub fn encode<'m>(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        objects: &[&wgpu::Buffer],
        mut mesh_buffers: impl FnMut(&MeshKey) -> Option<(wgpu::BufferSlice<'m>, wgpu::BufferSlice<'m>, u32)>,
    ) {
        if self.pending.is_empty() {
            return;
        }
        // One bind group per pair of pages the batches use.
        let mut bind_groups: HashMap<(u32, u32), wgpu::BindGroup> = HashMap::new();
        for batch in self.pending.iter().flat_map(|view| &view.batches) {
            bind_groups.entry((batch.object_page, batch.instance_page)).or_insert_with(|| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow_maps::bind_group"),
                    layout: &self.bind_group_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &self.depth_views,
                                offset: 0,
                                size: wgpu::BufferSize::new(size_of::<GpuDepthView>() as u64),
                            }),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: objects[batch.object_page as usize].as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: self.instances.pages()[batch.instance_page as usize].buffer().as_entire_binding(),
                        },
                    ],
                })
            });
        }
        // The damaged regions of every patched view, as quads for the clear pass.
        let quads: Vec<[f32; 4]> =
            self.pending.iter().flat_map(|v| v.regions.iter().flatten()).map(|r| r.ndc(self.size)).collect();
        let quad_buffer = (!quads.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("shadow_maps::regions"),
                contents: bytemuck::cast_slice(&quads),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let mut first_quad = 0u32;
        for view in std::mem::take(&mut self.pending) {
            let load = if view.regions.is_some() { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(0.0) };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow_maps::pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.layer_views[view.layer as usize],
                    depth_ops: Some(wgpu::Operations { load, store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            if let (Some(regions), Some(quad_buffer)) = (&view.regions, &quad_buffer) {
                // Only the damaged regions' bounds are touched: clear them, then draw over.
                let bounds = regions.iter().skip(1).fold(regions[0], |a, r| a.union(r));
                pass.set_scissor_rect(
                    u32::from(bounds.x0),
                    u32::from(bounds.y0),
                    u32::from(bounds.x1 - bounds.x0),
                    u32::from(bounds.y1 - bounds.y0),
                );
                pass.set_pipeline(&self.clear_pipeline);
                pass.set_vertex_buffer(0, quad_buffer.slice(..));
                let count = regions.len() as u32;
                pass.draw(0..6, first_quad..first_quad + count);
                first_quad += count;
            }
            pass.set_pipeline(&self.pipeline);
            let offset = (u64::from(view.layer) * self.depth_stride) as u32;
            for CasterBatch { mesh, object_page, instance_page, instances } in view.batches {
                pass.set_bind_group(0, &bind_groups[&(object_page, instance_page)], &[offset]);
                if let Some((vertices, indices, count)) = mesh_buffers(&mesh) {
                    pass.set_vertex_buffer(0, vertices);
                    pass.set_index_buffer(indices, wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..count, 0, instances);
                }
            }
        }
    }
}

/// The clear pass of a patched map: each damaged region's quad at the far plane (reverse-Z: 0),
/// written whatever the depth there.
fn clear_pipeline(device: &wgpu::Device, shader: &wgpu::ShaderModule) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow_maps::clear_pipeline_layout"),
        bind_group_layouts: &[],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow_maps::clear_pipeline"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_clear"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[wgpu::VertexBufferLayout {
                array_stride: size_of::<[f32; 4]>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![0 => Float32x4],
            }],
        },
        primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

/// A view that sees nothing (a scene with nothing lit): its map stays clear.
fn empty_view() -> View {
    View { origin: DVec3::ZERO, clip_from_origin: DMat4::ZERO, orthographic: true, offset: 0.0 }
}

/// Distance from `p` to the farthest corner of the box, at least a little, rounded up to a
/// quarter power of two: a caster moving at the scene's edge then leaves the views as they
/// are (their maps are patched, not drawn again whole).
fn farthest_corner(p: DVec3, min: DVec3, max: DVec3) -> f64 {
    let far = DVec3::select((p - min).abs().cmpgt((p - max).abs()), min, max);
    snap_up((far - p).length().max(1e-6), 4.0)
}

/// `x` (positive) rounded up to a power of two's `steps`-th root.
fn snap_up(x: f64, steps: f64) -> f64 {
    2f64.powf((x.log2() * steps).ceil() / steps)
}

/// An up vector not parallel to `forward`.
fn up_for(forward: DVec3) -> DVec3 {
    if forward.normalize_or_zero().dot(DVec3::Y).abs() > 0.99 { DVec3::Z } else { DVec3::Y }
}

/// A perspective view from `origin` along `forward`, reverse-Z from `far / 10^4` to `far`.
fn perspective_view(origin: DVec3, forward: DVec3, fov_rad: f64, far: f64, size: u32) -> View {
    let view_from_origin = DMat4::look_to_rh(DVec3::ZERO, forward, up_for(forward));
    // Near and far swapped: depth 1 at the near plane, 0 at the far one.
    let clip_from_view = DMat4::perspective_rh(fov_rad, 1.0, far * 1.01, far * 1e-4);
    let texel_per_distance = 2.0 * (fov_rad / 2.0).tan() / f64::from(size);
    View {
        origin,
        clip_from_origin: clip_from_view * view_from_origin,
        orthographic: false,
        offset: NORMAL_OFFSET_TEXELS * texel_per_distance,
    }
}

/// The eight corners of what the camera sees out to `far` (world space).
fn camera_corners(camera: &CameraView, aspect: f64, far: f64) -> [DVec3; 8] {
    let rotation = camera.world_from_view_rotation();
    let position = camera.position();
    let mut corners = [DVec3::ZERO; 8];
    for (i, corner) in corners.iter_mut().enumerate() {
        let (sx, sy) = (if i & 1 == 0 { -1.0 } else { 1.0 }, if i & 2 == 0 { -1.0 } else { 1.0 });
        let far_side = i & 4 != 0;
        let local = match camera.projection {
            Projection::Perspective { fov_y_deg, near } => {
                let tan = (fov_y_deg.to_radians() / 2.0).tan();
                let depth = if far_side { far.max(near) } else { near };
                DVec3::new(sx * tan * aspect * depth, sy * tan * depth, -depth)
            }
            Projection::Orthographic { height, near, far: ortho_far } => {
                let depth = if far_side { ortho_far.min(far.max(near)) } else { near };
                DVec3::new(sx * height / 2.0 * aspect, sy * height / 2.0, -depth)
            }
        };
        *corner = position + rotation * local;
    }
    corners
}

/// A directional light's orthographic view: across the light, what the camera sees of the
/// scene's box; along it, the whole box (casters behind the visible part cast into it). The box
/// is snapped to whole texels and its size to powers of two, so a small camera move re-renders
/// nothing and the shadow's edge does not shimmer.
fn directional_view(light: &LightView, input: &MapInput<'_>, (min, max): (DVec3, DVec3), size: u32) -> View {
    let light_from_world = DMat4::look_to_rh(DVec3::ZERO, light.direction, up_for(light.direction));
    let to_light = |p: DVec3| light_from_world.transform_point3(p);
    let scene_corners: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new([min.x, max.x][i & 1], [min.y, max.y][(i >> 1) & 1], [min.z, max.z][i >> 2]))
        .collect();
    let far = scene_corners.iter().map(|c| c.distance(input.camera.position())).fold(0.0, f64::max);
    let bounds = |points: &mut dyn Iterator<Item = DVec3>| {
        points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)))
    };
    let (scene_lo, scene_hi) = bounds(&mut scene_corners.iter().map(|&c| to_light(c)));
    let (seen_lo, seen_hi) = bounds(&mut camera_corners(input.camera, input.aspect, far).into_iter().map(to_light));
    let lo = seen_lo.max(scene_lo);
    let hi = seen_hi.min(scene_hi);
    let (lo, hi) = if lo.x < hi.x && lo.y < hi.y { (lo, hi) } else { (scene_lo, scene_hi) };
    // Snap: the side to a power of two, the corner to whole texels.
    let side = (hi.x - lo.x).max(hi.y - lo.y).max(1e-9);
    let side = 2f64.powf(side.log2().ceil());
    let texel = side / f64::from(size);
    let centre_x = (f64::midpoint(lo.x, hi.x) / texel).round() * texel;
    let centre_y = (f64::midpoint(lo.y, hi.y) / texel).round() * texel;
    // Along the light: the box's depth padded and snapped to a sixteenth of its power of two,
    // so a caster moving inside the box leaves the view as it is.
    let depth = snap_up((scene_hi.z - scene_lo.z).max(1e-9), 1.0);
    let (pad, unit) = (depth * 0.01, depth / 16.0);
    let top = ((scene_hi.z + pad) / unit).ceil() * unit;
    let depth = top - ((scene_lo.z - pad) / unit).floor() * unit - 2.0 * pad;
    // Origin on the light's side of the box, in the middle across.
    let origin_light = DVec3::new(centre_x, centre_y, top);
    let origin = light_from_world.inverse().transform_point3(origin_light);
    let view_from_origin = DMat4::look_to_rh(DVec3::ZERO, light.direction, up_for(light.direction));
    let half = side / 2.0 + texel;
    // Reverse-Z: near and far swapped.
    let clip_from_view = DMat4::orthographic_rh(-half, half, -half, half, depth + 3.0 * pad, 0.0);
    View {
        origin,
        clip_from_origin: clip_from_view * view_from_origin,
        orthographic: true,
        offset: NORMAL_OFFSET_TEXELS * texel,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(kind: LightKind, shadows: bool) -> LightView {
        LightView {
            kind,
            color: DVec3::ONE,
            constant: 1.0,
            linear: 0.0,
            quadratic: 0.0,
            position: DVec3::ZERO,
            direction: DVec3::NEG_Y,
            shadows,
        }
    }

    #[test]
    fn layers_go_to_shadowed_lights_in_order_within_the_budget() {
        let narrow = LightKind::Spot { cutoff_deg: 30.0, exponent: 1.0 };
        let wide = LightKind::Spot { cutoff_deg: 80.0, exponent: 1.0 };
        let lights = [
            light(LightKind::Directional, true),
            light(LightKind::Point, false),
            light(LightKind::Point, true),
            light(narrow, true),
            light(wide, true),
        ];
        let maps = assign_maps(&lights);
        assert_eq!(
            maps,
            [LightMap::Single(0), LightMap::None, LightMap::Cube(1), LightMap::Single(7), LightMap::Cube(8)]
        );
        let many: Vec<LightView> = (0..30).map(|_| light(LightKind::Point, true)).collect();
        let maps = assign_maps(&many);
        assert_eq!(maps.iter().filter(|m| **m != LightMap::None).count(), MAX_VIEWS / 6);
    }

    #[test]
    fn a_perspective_view_sees_what_is_in_front_and_maps_it_into_depth_0_to_1() {
        let view = perspective_view(DVec3::new(0.0, 5.0, 0.0), DVec3::NEG_Y, 60f64.to_radians(), 10.0, 1024);
        assert!(view.sees(DVec3::new(-0.5, 0.0, -0.5), DVec3::new(0.5, 1.0, 0.5)));
        assert!(!view.sees(DVec3::new(-0.5, 6.0, -0.5), DVec3::new(0.5, 7.0, 0.5)), "behind the light");
        let clip = view.clip_from_origin * DVec3::new(0.0, -5.0, 0.0).extend(1.0);
        let depth = clip.z / clip.w;
        assert!(depth > 0.0 && depth < 1.0, "{depth}");
        let nearer = view.clip_from_origin * DVec3::new(0.0, -2.0, 0.0).extend(1.0);
        assert!(nearer.z / nearer.w > depth, "reverse-Z: nearer is greater");
    }

    #[test]
    fn maps_past_the_budget_are_halved_until_they_fit() {
        // Within the budget: as asked.
        assert_eq!(fitted_map_size(2048, 6, 16384), 2048);
        assert_eq!(fitted_map_size(1024, MAX_VIEWS as u32, 16384), 1024);
        // 128 views of 4096: 8 GiB asked, 1024 drawn (512 MiB).
        assert_eq!(fitted_map_size(4096, MAX_VIEWS as u32, 16384), 1024);
        // 17 views of 4096 (1.06 GiB) are halved once.
        assert_eq!(fitted_map_size(4096, 17, 16384), 2048);
        // Never past the device's largest texture, never below 256.
        assert_eq!(fitted_map_size(4096, 1, 2048), 2048);
        assert_eq!(fitted_map_size(256, u32::MAX, 16384), 256);
        for layers in 1..=MAX_VIEWS as u32 {
            let size = u64::from(fitted_map_size(4096, layers, 16384));
            assert!(size * size * 4 * u64::from(layers) <= MAP_BYTES_BUDGET, "{layers} views");
        }
    }
}
