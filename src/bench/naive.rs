//! The baseline a first implementation would be, kept to measure the Phong pass against: every
//! object's data written with its own `write_buffer` call every frame, one draw call per object,
//! no culling of objects or lights, one unspecialised pipeline per face mode. It borrows a
//! `PhongPass` for its buffers and pipelines and shares none of its bookkeeping.

use crate::assets::library::MeshKey;
use crate::render::gpu_data::{GpuFrame, GpuLight};
use crate::render::gpu_data::{LightMap, gpu_frame, gpu_light, gpu_object};
use crate::render::gpu_mesh::upload_mesh;
use crate::render::phong::{PhongPass, PrepareStats};
use crate::render::pipelines::{DepthPass, Faces, LightVariant, MaterialVariant, PipelineKey, ShadowMode};
use crate::render::settings::ShadingModel;
use crate::scene::view::SceneView;

/// The naive renderer: a pass for its GPU resources, and one draw per object.
pub struct NaivePass {
    pass: PhongPass,
    calls: Vec<(MeshKey, PipelineKey)>,
    pub stats: PrepareStats,
}

impl NaivePass {
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        Self { pass: PhongPass::new(device, color_format), calls: Vec::new(), stats: PrepareStats::default() }
    }

    /// Uploads everything of `view` and lists one draw per object.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view: &SceneView, aspect: f64) {
        let pass = &mut self.pass;
        let mut bytes = 0;
        for draw in &view.draws {
            if !pass.meshes.contains_key(&draw.mesh) {
                let gpu = upload_mesh(device, &view.meshes[&draw.mesh]);
                bytes += gpu.vertices.size() + gpu.indices.size();
                pass.meshes.insert(draw.mesh.clone(), gpu);
            }
        }
        let (texel_bytes, texels_rebound, _) = pass.texels.update(device, &view.textures);
        bytes += texel_bytes;
        let frame = gpu_frame(&view.camera, view.lights.len(), aspect, [0, 0]);
        queue.write_buffer(&pass.frame_buffer, 0, bytemuck::bytes_of(&frame));
        bytes += size_of::<GpuFrame>() as u64;
        let gpu_lights: Vec<GpuLight> = view.lights.iter().map(|l| gpu_light(l, LightMap::None)).collect();
        let mut moved = pass.lights.reserve(device, gpu_lights.len()) || texels_rebound;
        bytes += pass.lights.write(queue, 0, &gpu_lights);
        moved |= pass.objects.reserve(device, view.draws.len());
        moved |= pass.instances.reserve(device, view.draws.len());
        if moved {
            pass.rebind(device);
        }
        // Each instance is its object's index in the object's page.
        let per_page = pass.objects.per_page() as u32;
        let identity: Vec<u32> = (0..view.draws.len() as u32).map(|i| i % per_page).collect();
        if pass.instances.contents != identity {
            bytes += pass.instances.write(queue, 0, &identity);
        }
        self.calls.clear();
        let everything = LightVariant { directional: true, point: true, spot: true };
        let generic = MaterialVariant { specular: true, texture: true };
        for (i, draw) in view.draws.iter().enumerate() {
            let object = gpu_object(draw, &pass.texels.textures, &pass.texels.offsets, [u32::MAX; 8]);
            bytes += pass.objects.write(queue, i, object);
            let mesh = &pass.meshes[&draw.mesh];
            let mirrored = draw.world_from_local.matrix3.determinant() < 0.0;
            let pipeline = PipelineKey {
                faces: Faces::for_draw(mesh.closed, mirrored),
                material: generic,
                lights: everything,
                shading: ShadingModel::PerFragment,
                shadows: ShadowMode::None,
                depth: DepthPass::Single,
            };
            pass.pipelines.ensure(device, pipeline);
            self.calls.push((draw.mesh.clone(), pipeline));
        }
        self.stats = PrepareStats {
            bytes_uploaded: bytes,
            draw_calls: self.calls.len() as u32,
            triangles: view.triangle_count() as u64,
            visible_objects: view.draws.len() as u32,
            culled_objects: 0,
            pipelines: pass.pipelines.len() as u32,
            light_evaluations: (view.draws.len() * view.lights.len()) as u64,
            slots_uploaded: view.draws.len() as u32,
            shadow_bytes_uploaded: 0,
            shadow_passes: 0,
        };
    }

    /// Records one draw per object.
    pub fn draw(&self, render_pass: &mut wgpu::RenderPass<'_>) {
        let pass = &self.pass;
        render_pass.set_bind_group(1, &pass.shadow_bind_group, &[]);
        let per_page = pass.objects.per_page();
        for (i, (mesh, pipeline)) in self.calls.iter().enumerate() {
            if i % per_page == 0 {
                render_pass.set_bind_group(0, &pass.bind_groups[i / per_page], &[]);
            }
            render_pass.set_pipeline(pass.pipelines.get(pipeline));
            let mesh = &pass.meshes[mesh];
            render_pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            render_pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            render_pass.draw_indexed(0..mesh.index_count, 0, i as u32..i as u32 + 1);
        }
    }
}
