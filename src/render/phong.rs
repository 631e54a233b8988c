//! The Phong pass: one pipeline drawing lit objects and unlit light meshes into a colour and a
//! reverse-Z depth target.
//!
//! `new` builds layouts and the pipeline once; `prepare` only uploads, and only what changed
//! since the last frame (a CPU copy of every GPU buffer is compared first); `draw` only records.

use std::collections::HashMap;
use std::ops::Range;

use glam::{DMat4, Vec4};
use wgpu::util::DeviceExt as _;

use std::sync::Arc;

use super::gpu_data::{
    GpuFrame, GpuLight, GpuObject, GpuVertex, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, split_f64, texture_flags,
};
use crate::assets::mesh::{MeshData, MeshKey};
use crate::assets::texture::TextureData;
use crate::scene::components::{LightKind, Projection};
use crate::scene::view::{DrawShading, SceneView, normal_matrix};
use crate::shading::cos_cutoff;

/// Depth format of every Lantern pass: reverse-Z, cleared to 0, nearer is greater.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The WGSL source, validated by `tests/shader_validation.rs`.
pub const SHADER_SOURCE: &str = include_str!("../../shaders/phong.wgsl");

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// A storage buffer with a CPU copy of what it holds, so only changed elements are written.
struct MirroredBuffer<T> {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: usize,
    contents: Vec<T>,
}

impl<T: bytemuck::Pod + PartialEq> MirroredBuffer<T> {
    fn new(device: &wgpu::Device, label: &'static str, capacity: usize) -> Self {
        Self { label, buffer: Self::allocate(device, label, capacity), capacity, contents: Vec::new() }
    }

    fn allocate(device: &wgpu::Device, label: &str, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (capacity.max(1) * size_of::<T>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Makes the buffer hold `new`, writing only runs of elements that differ. Returns the bytes
    /// written and whether the buffer was reallocated (its bind group must then be rebuilt).
    fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, new: &[T]) -> (u64, bool) {
        let reallocated = new.len() > self.capacity;
        if reallocated {
            self.capacity = new.len().next_power_of_two();
            self.buffer = Self::allocate(device, self.label, self.capacity);
            self.contents.clear();
        }
        let mut bytes = 0;
        let mut i = 0;
        while i < new.len() {
            if self.contents.get(i) == Some(&new[i]) {
                i += 1;
                continue;
            }
            let start = i;
            while i < new.len() && self.contents.get(i) != Some(&new[i]) {
                i += 1;
            }
            let run = bytemuck::cast_slice(&new[start..i]);
            queue.write_buffer(&self.buffer, (start * size_of::<T>()) as u64, run);
            bytes += run.len() as u64;
        }
        self.contents.clear();
        self.contents.extend_from_slice(new);
        (bytes, reallocated)
    }
}

/// Which faces a pipeline draws. Closed meshes skip their back faces (see
/// [`MeshData::closed`]); open meshes are drawn two-sided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Faces {
    TwoSided,
    /// Closed mesh: culls faces wound clockwise on screen.
    CullBack,
    /// Closed mesh under a mirroring transform, whose outside is wound clockwise on screen.
    CullFront,
}

impl Faces {
    const ALL: [Self; 3] = [Self::TwoSided, Self::CullBack, Self::CullFront];

    fn cull_mode(self) -> Option<wgpu::Face> {
        match self {
            Self::TwoSided => None,
            Self::CullBack => Some(wgpu::Face::Back),
            Self::CullFront => Some(wgpu::Face::Front),
        }
    }

    fn for_draw(closed: bool, mirrored: bool) -> Self {
        match (closed, mirrored) {
            (false, _) => Self::TwoSided,
            (true, false) => Self::CullBack,
            (true, true) => Self::CullFront,
        }
    }
}

/// Consecutive objects drawing the same mesh with the same pipeline: one instanced draw.
struct Batch {
    mesh: MeshKey,
    faces: Faces,
    instances: Range<u32>,
}

/// What the last `prepare` did, for the Stats panel and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PrepareStats {
    pub bytes_uploaded: u64,
    pub draw_calls: u32,
    pub triangles: u64,
}

/// Renders a [`SceneView`] with the light model of `docs/lighting.md`.
pub struct PhongPass {
    pipelines: HashMap<Faces, wgpu::RenderPipeline>,
    bind_group_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    frame_contents: Option<GpuFrame>,
    objects: MirroredBuffer<GpuObject>,
    lights: MirroredBuffer<GpuLight>,
    /// Every texture's mip chain, packed RGBA8 (sRGB colour), and the textures it holds.
    texels: wgpu::Buffer,
    texel_textures: Vec<Arc<TextureData>>,
    texel_offsets: Vec<u32>,
    bind_group: wgpu::BindGroup,
    meshes: HashMap<MeshKey, GpuMesh>,
    batches: Vec<Batch>,
    pub stats: PrepareStats,
}

impl PhongPass {
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("phong::shader"),
            source: wgpu::ShaderSource::Wgsl(SHADER_SOURCE.into()),
        });
        let storage_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("phong::bind_group_layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage_entry(1),
                storage_entry(2),
                storage_entry(3),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong::pipeline_layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipelines = Faces::ALL
            .into_iter()
            .map(|faces| (faces, create_pipeline(device, &layout, &shader, color_format, faces)))
            .collect();
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("phong::frame"),
            size: size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let objects = MirroredBuffer::new(device, "phong::objects", 64);
        let lights = MirroredBuffer::new(device, "phong::lights", 8);
        let texels = Self::texel_buffer(device, &[0]);
        let bind_group =
            Self::bind_group(device, &bind_group_layout, [&frame_buffer, &objects.buffer, &lights.buffer, &texels]);
        Self {
            pipelines,
            bind_group_layout,
            frame_buffer,
            frame_contents: None,
            objects,
            lights,
            texels,
            texel_textures: Vec::new(),
            texel_offsets: Vec::new(),
            bind_group,
            meshes: HashMap::new(),
            batches: Vec::new(),
            stats: PrepareStats::default(),
        }
    }

    /// Frame uniform, objects, lights and texels, in binding order.
    fn bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffers: [&wgpu::Buffer; 4],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(binding, buffer)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("phong::bind_group"),
            layout,
            entries: &entries,
        })
    }

    fn texel_buffer(device: &wgpu::Device, texels: &[u32]) -> wgpu::Buffer {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phong::texels"),
            contents: bytemuck::cast_slice(texels),
            usage: wgpu::BufferUsages::STORAGE,
        })
    }

    /// Rebuilds the texel buffer when the set of textures changed; returns the bytes uploaded
    /// and whether the buffer is new.
    fn update_texels(&mut self, device: &wgpu::Device, textures: &[Arc<TextureData>]) -> (u64, bool) {
        let same = textures.len() == self.texel_textures.len()
            && textures.iter().zip(&self.texel_textures).all(|(a, b)| Arc::ptr_eq(a, b));
        if same {
            return (0, false);
        }
        let mut texels: Vec<u32> = Vec::with_capacity(textures.iter().map(|t| t.texel_count()).sum::<usize>().max(1));
        self.texel_offsets.clear();
        for texture in textures {
            self.texel_offsets.push(texels.len() as u32);
            for level in &texture.levels {
                texels.extend(level.texels.iter().map(|t| u32::from_le_bytes(*t)));
            }
        }
        if texels.is_empty() {
            texels.push(0);
        }
        self.texels = Self::texel_buffer(device, &texels);
        self.texel_textures = textures.to_vec();
        ((texels.len() * 4) as u64, true)
    }

    /// Uploads what changed since the last call: meshes not yet on the GPU, the frame uniform,
    /// and the objects and lights that differ.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view: &SceneView, aspect: f64) {
        let mut bytes = 0;
        for (key, mesh) in &view.meshes {
            if !self.meshes.contains_key(key) {
                let gpu = upload_mesh(device, mesh);
                bytes += gpu.vertices.size() + gpu.indices.size();
                self.meshes.insert(key.clone(), gpu);
            }
        }

        let frame = gpu_frame(view, aspect);
        if self.frame_contents != Some(frame) {
            queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
            bytes += size_of::<GpuFrame>() as u64;
            self.frame_contents = Some(frame);
        }

        let (texel_bytes, texels_moved) = self.update_texels(device, &view.textures);
        let objects: Vec<GpuObject> = view.draws.iter().map(|d| gpu_object(d, view, &self.texel_offsets)).collect();
        let lights: Vec<GpuLight> = view.lights.iter().map(gpu_light).collect();
        let (object_bytes, objects_moved) = self.objects.update(device, queue, &objects);
        let (light_bytes, lights_moved) = self.lights.update(device, queue, &lights);
        bytes += object_bytes + light_bytes + texel_bytes;
        if objects_moved || lights_moved || texels_moved {
            self.bind_group = Self::bind_group(
                device,
                &self.bind_group_layout,
                [&self.frame_buffer, &self.objects.buffer, &self.lights.buffer, &self.texels],
            );
        }

        self.batches.clear();
        for (i, draw) in view.draws.iter().enumerate() {
            let i = i as u32;
            let mirrored = draw.world_from_local.matrix3.determinant() < 0.0;
            let faces = Faces::for_draw(view.meshes[&draw.mesh].closed, mirrored);
            match self.batches.last_mut() {
                Some(batch) if batch.mesh == draw.mesh && batch.faces == faces => batch.instances.end = i + 1,
                _ => self.batches.push(Batch { mesh: draw.mesh.clone(), faces, instances: i..i + 1 }),
            }
        }
        self.stats = PrepareStats {
            bytes_uploaded: bytes,
            draw_calls: self.batches.len() as u32,
            triangles: view.triangle_count() as u64,
        };
    }

    /// Records the draws of the last `prepare`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.push_debug_group("phong");
        pass.set_bind_group(0, &self.bind_group, &[]);
        for batch in &self.batches {
            pass.set_pipeline(&self.pipelines[&batch.faces]);
            let mesh = &self.meshes[&batch.mesh];
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, batch.instances.clone());
        }
        pass.pop_debug_group();
    }
}

fn create_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    color_format: wgpu::TextureFormat,
    faces: Faces,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(match faces {
            Faces::TwoSided => "phong::pipeline_two_sided",
            Faces::CullBack => "phong::pipeline_cull_back",
            Faces::CullFront => "phong::pipeline_cull_front",
        }),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[wgpu::VertexBufferLayout {
                array_stride: size_of::<GpuVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3],
            }],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            // Always counter-clockwise, so the shader's `front_facing` means the same in every
            // pipeline; mirrored transforms choose which face to cull instead.
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: faces.cull_mode(),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some("fs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: color_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn upload_mesh(device: &wgpu::Device, mesh: &MeshData) -> GpuMesh {
    let vertices: Vec<GpuVertex> = (0..mesh.positions.len() as u32)
        .map(|i| GpuVertex {
            position: mesh.positions[i as usize],
            normal: mesh.normals[i as usize],
            uv: mesh.uv(i),
            color: mesh.color(i),
        })
        .collect();
    // wgpu refuses zero-sized vertex buffers; an empty mesh draws nothing either way.
    let vertex_bytes: &[u8] =
        if vertices.is_empty() { &[0; size_of::<GpuVertex>()] } else { bytemuck::cast_slice(&vertices) };
    let index_bytes: &[u8] = if mesh.indices.is_empty() { &[0; 4] } else { bytemuck::cast_slice(&mesh.indices) };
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
    }
}

fn gpu_frame(view: &SceneView, aspect: f64) -> GpuFrame {
    let camera = &view.camera;
    let view_from_world_rotation = DMat4::from_mat3(camera.world_from_view_rotation().transpose());
    let clip_from_camera_relative = (camera.clip_from_view(aspect) * view_from_world_rotation).as_mat4();
    let (hi, lo) = split_f64(camera.position());
    let orthographic = matches!(camera.projection, Projection::Orthographic { .. });
    let back = camera.world_from_view_rotation().z_axis.as_vec3();
    GpuFrame {
        clip_from_camera_relative: clip_from_camera_relative.to_cols_array_2d(),
        camera_position_hi: hi.extend(0.0),
        camera_position_lo: lo.extend(0.0),
        camera_back: back.extend(if orthographic { 1.0 } else { 0.0 }),
        counts: [view.lights.len() as u32, 0, 0, 0],
    }
}

fn gpu_object(draw: &crate::scene::view::DrawItem, view: &SceneView, texel_offsets: &[u32]) -> GpuObject {
    let linear = draw.world_from_local.matrix3;
    let normal = normal_matrix(linear);
    let (hi, lo) = split_f64(draw.world_from_local.translation);
    let det_sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    let column = |c: glam::DVec3| c.as_vec3().extend(0.0);
    let mut texture = [0; 4];
    let mut uv_rows = [Vec4::X, Vec4::Y];
    let (unlit, ambient, diffuse, specular, emissive) = match draw.shading {
        DrawShading::Phong { ambient, diffuse, specular, shininess, emissive, texture: sampled } => {
            if let Some(t) = sampled {
                let data = &view.textures[t.index as usize];
                texture = [
                    texel_offsets[t.index as usize],
                    data.width(),
                    data.height(),
                    texture_flags(data.levels.len() as u32, &t.sampler),
                ];
                uv_rows = t.uv_transform.rows.map(|r| glam::DVec3::from(r).as_vec3().extend(0.0));
            }
            (0.0, column(ambient), column(diffuse), specular.as_vec3().extend(shininess as f32), column(emissive))
        }
        DrawShading::Unlit { color } => (1.0, Vec4::ZERO, column(color), Vec4::ZERO, Vec4::ZERO),
    };
    GpuObject {
        world_from_local: [column(linear.x_axis), column(linear.y_axis), column(linear.z_axis)],
        translation_hi: hi.extend(det_sign),
        translation_lo: lo.extend(unlit),
        normal_from_local: [column(normal.x_axis), column(normal.y_axis), column(normal.z_axis)],
        ambient,
        diffuse,
        specular,
        emissive,
        texture,
        uv_row_0: uv_rows[0],
        uv_row_1: uv_rows[1],
    }
}

fn gpu_light(light: &crate::scene::view::LightView) -> GpuLight {
    let (kind, cos, exponent) = match light.kind {
        LightKind::Directional => (LIGHT_DIRECTIONAL, 0.0, 0.0),
        LightKind::Point => (LIGHT_POINT, 0.0, 0.0),
        LightKind::Spot { cutoff_deg, exponent } => (LIGHT_SPOT, cos_cutoff(cutoff_deg), exponent),
    };
    let (hi, lo) = split_f64(light.position);
    GpuLight {
        color: light.color.as_vec3().extend(kind),
        position_hi: hi.extend(light.constant as f32),
        position_lo: lo.extend(light.linear as f32),
        direction: light.direction.as_vec3().extend(light.quadratic as f32),
        spot: Vec4::new(cos as f32, exponent as f32, 0.0, 0.0),
    }
}
