//! The Phong pass's shadows: which technique a frame uses (`docs/lighting.md`), the exact
//! technique's caster BVHs, the shadow maps and the view each light's map starts at, and the bind
//! group (group 1) the shader reads them through.

use std::collections::HashMap;
use std::sync::Arc;

use glam::DVec3;

use super::gpu_buffer::MirroredBuffer;
use super::gpu_data::LightMap;
use super::gpu_mesh::GpuMesh;
use super::mesh_prep::PreparedMeshes;
use super::pipelines::ShadowMode;
use super::scene_buffers::SceneBuffers;
use super::shadow::{ShadowScene, ShadowStats};
use super::shadow_maps::{MapInput, MapStats, ShadowMaps, assign_maps};
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::scene::view::{CameraView, DrawItem, LightView};
use crate::scene::{ShadowSettings, ShadowTechnique};

/// What the shadow maps read of one frame, besides what the shadow state holds.
pub(crate) struct MapFrame<'a> {
    pub items: &'a [Option<DrawItem>],
    pub dirty: &'a [u32],
    pub lights: &'a [LightView],
    pub camera: &'a CameraView,
    pub aspect: f64,
}

/// The shadow technique in effect and the GPU data of both techniques.
pub(crate) struct ShadowState {
    /// Exact shadows: the casters' BVHs.
    exact: ShadowScene,
    /// Shadow maps, and the view each light's map starts at.
    maps: ShadowMaps,
    light_maps: Vec<LightMap>,
    /// Group 1: both techniques' buffers.
    bind_group: wgpu::BindGroup,
    /// Some light has shadows on (from the last light list).
    lights_shadowed: bool,
    /// The technique the light buffer was last written for (`None`: no light has shadows; the
    /// first frame writes the lights either way, as they are new).
    technique: Option<ShadowTechnique>,
    /// How pipelines draw shadows this frame.
    mode: ShadowMode,
    /// This frame is drawn without shadows (a preview while dragging: `render::budget`); the
    /// shadows' data is kept up to date all the same.
    frame_shadows_off: bool,
    /// The scene's shadow settings, unless the render settings override them.
    scene_shadows: ShadowSettings,
}

impl ShadowState {
    /// No shadows yet, bound with `layout` (`Pipelines::shadow_bind_group_layout`).
    pub fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Self {
        let exact = ShadowScene::new(device);
        let maps = ShadowMaps::new(device);
        let bind_group = bind_group(device, layout, &exact, &maps);
        Self {
            exact,
            maps,
            light_maps: Vec::new(),
            bind_group,
            lights_shadowed: false,
            technique: None,
            mode: ShadowMode::None,
            frame_shadows_off: false,
            scene_shadows: ShadowSettings::default(),
        }
    }

    /// Group 1, for the shader.
    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Keeps shadow-map caster lists and the exact technique's structure within `max_bytes` a
    /// binding.
    pub fn limit_bindings(&mut self, device: &wgpu::Device, max_bytes: u64) {
        self.maps.set_instances_per_page(device, super::gpu_buffer::elements_per_binding::<u32>(max_bytes));
        self.exact.limit_binding(max_bytes);
    }

    /// The scene's shadow settings (overridden by `RenderSettings::shadows` where it is set).
    pub fn set_scene_shadows(&mut self, shadows: ShadowSettings) {
        self.scene_shadows = shadows;
    }

    /// Draws the next frames without shadows (`false`) or with them as the scene has them.
    pub fn set_frame_shadows(&mut self, on: bool) {
        self.frame_shadows_off = !on;
    }

    /// The shadow settings in effect: `overridden`, else the scene's.
    pub fn settings(&self, overridden: Option<ShadowSettings>) -> ShadowSettings {
        overridden.unwrap_or(self.scene_shadows)
    }

    /// How pipelines draw shadows this frame.
    pub fn mode(&self) -> ShadowMode {
        self.mode
    }

    /// The map each light's shadows start at (all `None` unless the technique is `Maps`).
    pub fn light_maps(&self) -> &[LightMap] {
        &self.light_maps
    }

    /// The exact technique's top-level nodes, first quad and count, for the frame uniform
    /// (`[0, 0]` unless the technique is `Exact` and something casts).
    pub fn exact_tlas(&self) -> [u32; 2] {
        if self.technique == Some(ShadowTechnique::Exact) && self.exact.tlas_nodes > 0 {
            [self.exact.tlas_base, self.exact.tlas_nodes]
        } else {
            [0, 0]
        }
    }

    /// What the exact technique's structure holds and uploaded.
    pub fn exact_stats(&self) -> ShadowStats {
        self.exact.stats
    }

    /// What the shadow maps did.
    pub fn map_stats(&self) -> MapStats {
        self.maps.stats
    }

    /// Draws every stale shadow map whole (`true`) instead of patching its damaged regions.
    pub fn redraw_maps_whole(&mut self, whole: bool) {
        self.maps.redraw_whole = whole;
    }

    /// Every shadow map's texels, layer by layer.
    pub fn map_texels(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Vec<Vec<f32>> {
        let (texture, size) = self.maps.texture();
        (0..texture.depth_or_array_layers())
            .map(|layer| super::shadow_cache::read_depth_layer(device, queue, texture, size, layer))
            .collect()
    }

    /// Picks this frame's technique from the lights (`lights_changed`: a new light list) and
    /// `settings`, and brings the exact technique's structure up to date with draw slots `items`,
    /// of which `dirty` changed. Returns whether the technique changed (the lights and every
    /// object's data then need writing again).
    #[expect(clippy::too_many_arguments, reason = "the device, the frame's draws and lights, and the settings")]
    pub fn update_technique(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        items: &[Option<DrawItem>],
        dirty: &[u32],
        (meshes, prepared): (&HashMap<MeshKey, Arc<MeshData>>, &mut PreparedMeshes),
        lights: &[LightView],
        lights_changed: bool,
        settings: ShadowSettings,
    ) -> bool {
        if lights_changed {
            self.lights_shadowed = lights.iter().any(|l| l.shadows);
        }
        let mut technique = self.lights_shadowed.then_some(settings.technique);
        let exact = technique == Some(ShadowTechnique::Exact);
        let mut prepared_bvh = |mesh: &Arc<MeshData>| prepared.take_shadow_bvh(mesh);
        if self.exact.update(device, queue, items, dirty, (meshes, &mut prepared_bvh), exact) {
            self.rebind(device, layout);
        }
        if exact && self.exact.too_many_casters.is_some() {
            // More casters than the exact technique's structure can bind (see its warning).
            technique = Some(ShadowTechnique::Maps);
        }
        let maps = technique == Some(ShadowTechnique::Maps);
        let technique_changed = self.technique != technique;
        self.technique = technique;
        if lights_changed || technique_changed {
            self.light_maps = if maps { assign_maps(lights) } else { vec![LightMap::None; lights.len()] };
        }
        technique_changed
    }

    /// Brings the shadow maps up to date (technique `Maps`) or lets them go (when the technique
    /// changed to another), and picks the pipelines' shadow mode. Call after the objects are
    /// written: the depth passes read their slots. Returns the shadow map views to render.
    #[expect(clippy::too_many_arguments, reason = "the device, the frame, the scene's buffers and the settings")]
    pub fn prepare_maps(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        frame: &MapFrame<'_>,
        buffers: &SceneBuffers,
        settings: ShadowSettings,
        technique_changed: bool,
    ) -> u32 {
        let exact = self.technique == Some(ShadowTechnique::Exact);
        let maps = self.technique == Some(ShadowTechnique::Maps);
        let mut passes = 0;
        if maps {
            let mesh_bounds =
                |key: &MeshKey| buffers.meshes.get(key).map_or((DVec3::ZERO, DVec3::ZERO), |m: &GpuMesh| m.bounds);
            let input = MapInput {
                items: frame.items,
                dirty: frame.dirty,
                lights: frame.lights,
                maps: &self.light_maps,
                camera: frame.camera,
                aspect: frame.aspect,
                map_size: settings.map_size,
                pcf: settings.pcf,
                mesh_bounds: &mesh_bounds,
                objects_per_page: buffers.objects.per_page(),
            };
            if self.maps.update(device, queue, &input) {
                self.rebind(device, layout);
            }
            passes = self.maps.stats.passes;
        } else if technique_changed {
            self.maps.deactivate();
        }
        self.mode = if self.frame_shadows_off {
            ShadowMode::None
        } else if exact && self.exact.tlas_nodes > 0 {
            ShadowMode::Exact
        } else if maps && self.light_maps.iter().any(|m| *m != LightMap::None) {
            ShadowMode::Maps { pcf_radius: settings.pcf / 2 }
        } else {
            ShadowMode::None
        };
        passes
    }

    /// Records the shadow map passes this frame needs (none when nothing they show changed),
    /// drawing the casters of `buffers`.
    pub fn encode_maps(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, buffers: &SceneBuffers) {
        let pages: Vec<&wgpu::Buffer> = buffers.objects.pages().iter().map(MirroredBuffer::buffer).collect();
        self.maps.encode(device, encoder, &pages, |key| {
            buffers.meshes.get(key).map(|m| (m.vertices.slice(..), m.indices.slice(..), m.index_count))
        });
    }

    fn rebind(&mut self, device: &wgpu::Device, layout: &wgpu::BindGroupLayout) {
        self.bind_group = bind_group(device, layout, &self.exact, &self.maps);
    }
}

/// The exact technique's bottom and top levels, the shadow map views, the map array and its
/// sampler, in binding order.
fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    exact: &ShadowScene,
    maps: &ShadowMaps,
) -> wgpu::BindGroup {
    let [blas, tlas] = exact.buffers();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("phong::shadow_bind_group"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: blas.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: tlas.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: maps.views_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&maps.array_view) },
            wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&maps.sampler) },
        ],
    })
}
