//! A mesh on the GPU: its vertex and index buffers (and a coarse version's indices), bounds and
//! closedness, as the passes draw it.

use glam::DVec3;
use wgpu::util::DeviceExt as _;

use super::gpu_data::GpuVertex;
use crate::assets::mesh::MeshData;

/// A mesh's buffers and what the draw list reads of it.
pub(crate) struct GpuMesh {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// The coarse version's indices (into the same vertices) and their count, where the pass
    /// makes them and the mesh is big (`render::coarse`).
    pub coarse: Option<(wgpu::Buffer, u32)>,
    pub bounds: (DVec3, DVec3),
    pub closed: bool,
}

/// Uploads `mesh`'s vertices (`vertices`: as prepared ahead, or made here) and indices.
pub(crate) fn upload_mesh(device: &wgpu::Device, mesh: &MeshData, vertices: Option<Vec<GpuVertex>>) -> GpuMesh {
    let vertices = vertices.unwrap_or_else(|| super::mesh_prep::gpu_vertices(mesh));
    // wgpu refuses zero-sized vertex buffers; an empty mesh draws nothing either way.
    let vertex_bytes: &[u8] =
        if vertices.is_empty() { &[0; size_of::<GpuVertex>()] } else { bytemuck::cast_slice(&vertices) };
    let index_bytes: &[u8] = if mesh.indices.is_empty() { &[0; 4] } else { bytemuck::cast_slice(&mesh.indices) };
    let bounds = mesh.bounds().map_or((DVec3::ZERO, DVec3::ZERO), |(lo, hi)| (lo.as_dvec3(), hi.as_dvec3()));
    GpuMesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phong::mesh_vertices"),
            contents: vertex_bytes,
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phong::mesh_indices"),
            contents: index_bytes,
            usage: wgpu::BufferUsages::INDEX,
        }),
        index_count: mesh.indices.len() as u32,
        coarse: None,
        bounds,
        closed: mesh.closed,
    }
}
