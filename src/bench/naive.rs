//! The baseline a first implementation would be, kept to measure the Phong pass against: every
//! object's data written with its own `write_buffer` call every frame, one draw call per object,
//! no culling of objects or lights, one unspecialised pipeline per face mode. It has its own
//! pipelines (the Phong shader's) and buffers (the layout the shader binds), and none of the
//! Phong pass's bookkeeping.

use crate::assets::library::MeshKey;
use crate::render::PrepareStats;
use crate::render::gpu_data::{GpuLight, LightMap, gpu_frame, gpu_light, gpu_object};
use crate::render::pipelines::{DepthPass, Faces, LightVariant, MaterialVariant, PipelineKey, Pipelines, ShadowMode};
use crate::render::scene_buffers::SceneBuffers;
use crate::render::settings::ShadingModel;
use crate::render::shadow_state::ShadowState;
use crate::scene::view::SceneView;

/// The naive renderer: the Phong shader's pipelines and buffers, and one draw per object.
pub struct NaivePass {
    pipelines: Pipelines,
    buffers: SceneBuffers,
    /// Never holds a shadow: what the shader's group 1 binds.
    shadows: ShadowState,
    calls: Vec<(MeshKey, PipelineKey)>,
    pub stats: PrepareStats,
}

impl NaivePass {
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        let pipelines = Pipelines::new(device, color_format, 1, false);
        let buffers = SceneBuffers::new(device, pipelines.bind_group_layout());
        let shadows = ShadowState::new(device, pipelines.shadow_bind_group_layout());
        Self { pipelines, buffers, shadows, calls: Vec::new(), stats: PrepareStats::default() }
    }

    /// Uploads everything of `view` and lists one draw per object.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view: &SceneView, aspect: f64) {
        let buffers = &mut self.buffers;
        let mut bytes = 0;
        for draw in &view.draws {
            bytes += buffers.ensure_mesh(device, &draw.mesh, &view.meshes[&draw.mesh], false);
        }
        let (texel_bytes, texels_rebound, _) = buffers.texels.update(device, &view.textures);
        bytes += texel_bytes;
        bytes += buffers.write_frame(queue, gpu_frame(&view.camera, view.lights.len(), aspect, [0, 0]));
        let gpu_lights: Vec<GpuLight> = view.lights.iter().map(|l| gpu_light(l, LightMap::None)).collect();
        let mut moved = buffers.lights.reserve(device, gpu_lights.len()) || texels_rebound;
        bytes += buffers.lights.write(queue, 0, &gpu_lights);
        moved |= buffers.objects.reserve(device, view.draws.len());
        moved |= buffers.instances.reserve(device, view.draws.len());
        if moved {
            buffers.rebind(device, self.pipelines.bind_group_layout());
        }
        // Each instance is its object's index in the object's page.
        let per_page = buffers.objects.per_page() as u32;
        let identity: Vec<u32> = (0..view.draws.len() as u32).map(|i| i % per_page).collect();
        if buffers.instances.contents() != identity {
            bytes += buffers.instances.write(queue, 0, &identity);
        }
        self.calls.clear();
        let everything = LightVariant { directional: true, point: true, spot: true };
        let generic = MaterialVariant { specular: true, texture: true };
        for (i, draw) in view.draws.iter().enumerate() {
            let object = gpu_object(draw, buffers.texels.textures(), buffers.texels.offsets(), [u32::MAX; 8]);
            bytes += buffers.objects.write(queue, i, object);
            let mesh = &buffers.meshes[&draw.mesh];
            let mirrored = draw.world_from_local.matrix3.determinant() < 0.0;
            let pipeline = PipelineKey {
                faces: Faces::for_draw(mesh.closed, mirrored),
                material: generic,
                lights: everything,
                shading: ShadingModel::PerFragment,
                shadows: ShadowMode::None,
                depth: DepthPass::Single,
            };
            self.pipelines.ensure(device, pipeline);
            self.calls.push((draw.mesh.clone(), pipeline));
        }
        self.stats = PrepareStats {
            bytes_uploaded: bytes,
            draw_calls: self.calls.len() as u32,
            triangles: view.triangle_count() as u64,
            visible_objects: view.draws.len() as u32,
            culled_objects: 0,
            pipelines: self.pipelines.len() as u32,
            light_evaluations: (view.draws.len() * view.lights.len()) as u64,
            slots_uploaded: view.draws.len() as u32,
            shadow_bytes_uploaded: 0,
            shadow_passes: 0,
        };
    }

    /// Records one draw per object.
    pub fn draw(&self, render_pass: &mut wgpu::RenderPass<'_>) {
        let buffers = &self.buffers;
        render_pass.set_bind_group(1, self.shadows.bind_group(), &[]);
        let per_page = buffers.objects.per_page();
        for (i, (mesh, pipeline)) in self.calls.iter().enumerate() {
            if i % per_page == 0 {
                render_pass.set_bind_group(0, &buffers.bind_groups[i / per_page], &[]);
            }
            render_pass.set_pipeline(self.pipelines.get(pipeline));
            let mesh = &buffers.meshes[mesh];
            render_pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            render_pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            render_pass.draw_indexed(0..mesh.index_count, 0, i as u32..i as u32 + 1);
        }
    }
}
