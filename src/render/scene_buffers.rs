//! The scene's GPU buffers that the Phong shader binds in group 0 (the frame uniform, the
//! objects in pages, the lights, the texels and the instance list), their bind groups (one per
//! page of objects), and the meshes the draws read. The Phong pass and the benchmark's naive
//! baseline each own one and fill it in their own way.

use std::collections::HashMap;
use std::sync::Arc;

use wgpu::util::DeviceExt as _;

use super::gpu_buffer::{MirroredBuffer, PagedBuffer};
use super::gpu_data::{GpuFrame, GpuLight, GpuObject};
use super::gpu_mesh::{GpuMesh, upload_mesh};
use super::mesh_prep::{Coarse, PreparedMeshes};
use super::texels::TexelBuffer;
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::scene::view::DrawItem;

/// Group 0's buffers, their bind groups and the uploaded meshes.
pub(crate) struct SceneBuffers {
    /// The frame uniform, and what it holds (`None` before the first write).
    pub frame: wgpu::Buffer,
    pub frame_contents: Option<GpuFrame>,
    /// One slot per object, in pages of what one binding may hold.
    pub objects: PagedBuffer<GpuObject>,
    pub lights: MirroredBuffer<GpuLight>,
    /// Each draw's object indices in its page of `objects`.
    pub instances: MirroredBuffer<u32>,
    /// Every texture's mip chain, packed RGBA8 (sRGB colour), and the textures it holds.
    pub texels: TexelBuffer,
    /// Group 0, one per page of `objects`.
    pub bind_groups: Vec<wgpu::BindGroup>,
    pub meshes: HashMap<MeshKey, GpuMesh>,
    /// Meshes' uploads prepared ahead (an import's worker made them), taken on first upload.
    pub prepared: PreparedMeshes,
    /// Whether [`SceneBuffers::upload_new_meshes`] makes coarse versions of big meshes.
    pub make_coarse: bool,
}

impl SceneBuffers {
    /// Empty buffers, objects paged as the device's storage bindings allow, bound with `layout`
    /// (`Pipelines::bind_group_layout`).
    pub fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Self {
        let frame = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("phong::frame"),
            size: size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let limits = device.limits();
        let mut buffers = Self {
            frame,
            frame_contents: None,
            objects: PagedBuffer::new(
                device,
                "phong::objects",
                limits.max_storage_buffer_binding_size.min(limits.max_buffer_size),
            ),
            lights: MirroredBuffer::new(device, "phong::lights", 8),
            instances: MirroredBuffer::new(device, "phong::instances", 64),
            texels: TexelBuffer::new(device),
            bind_groups: Vec::new(),
            meshes: HashMap::new(),
            prepared: PreparedMeshes::default(),
            make_coarse: false,
        };
        buffers.rebind(device, layout);
        buffers
    }

    /// Makes the bind groups again, after a buffer was reallocated.
    pub fn rebind(&mut self, device: &wgpu::Device, layout: &wgpu::BindGroupLayout) {
        self.bind_groups = self
            .objects
            .pages()
            .iter()
            .map(|page| {
                bind_group(
                    device,
                    layout,
                    [&self.frame, page.buffer(), self.lights.buffer(), self.texels.buffer(), self.instances.buffer()],
                )
            })
            .collect();
    }

    /// Writes the frame uniform; returns the bytes written.
    pub fn write_frame(&mut self, queue: &wgpu::Queue, frame: GpuFrame) -> u64 {
        queue.write_buffer(&self.frame, 0, bytemuck::bytes_of(&frame));
        self.frame_contents = Some(frame);
        size_of::<GpuFrame>() as u64
    }

    /// Uploads the meshes of the `dirty` slots of `items` seen for the first time (with coarse
    /// versions where [`SceneBuffers::make_coarse`]); returns the bytes written.
    pub fn upload_new_meshes(
        &mut self,
        device: &wgpu::Device,
        (items, dirty): (&[Option<DrawItem>], &[u32]),
        meshes: &HashMap<MeshKey, Arc<MeshData>>,
    ) -> u64 {
        let mut bytes = 0;
        for &slot in dirty {
            if let Some(Some(item)) = items.get(slot as usize) {
                bytes += self.ensure_mesh(device, &item.mesh, &meshes[&item.mesh], self.make_coarse);
            }
        }
        bytes
    }

    /// Uploads `mesh` under `key` unless it is there, with a coarse version when `make_coarse`
    /// and the mesh is big, from what was prepared for it where it was; returns the bytes written
    /// (0 when it was there).
    pub fn ensure_mesh(
        &mut self,
        device: &wgpu::Device,
        key: &MeshKey,
        mesh: &Arc<MeshData>,
        make_coarse: bool,
    ) -> u64 {
        if self.meshes.contains_key(key) {
            return 0;
        }
        let mut gpu = upload_mesh(device, mesh, self.prepared.take_vertices(mesh));
        let prepared_coarse = self.prepared.take_coarse(mesh);
        if make_coarse {
            let coarse = match prepared_coarse {
                Coarse::Made(coarse) => coarse,
                Coarse::NotMade => super::coarse::coarse_indices(mesh),
            };
            gpu.coarse = coarse.map(|indices| {
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("phong::mesh_coarse_indices"),
                    contents: bytemuck::cast_slice(&indices),
                    usage: wgpu::BufferUsages::INDEX,
                });
                (buffer, indices.len() as u32)
            });
        }
        let bytes = gpu.vertices.size() + gpu.indices.size() + gpu.coarse.as_ref().map_or(0, |(b, _)| b.size());
        self.meshes.insert(key.clone(), gpu);
        bytes
    }
}

/// Frame uniform, objects, lights, texels and instances, in binding order.
fn bind_group(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, buffers: [&wgpu::Buffer; 5]) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(binding, buffer)| wgpu::BindGroupEntry { binding: binding as u32, resource: buffer.as_entire_binding() })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("phong::bind_group"), layout, entries: &entries })
}
