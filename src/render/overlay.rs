//! Overlay lines drawn over the Phong pass: the editor's grid and axes, selection boxes and
//! camera frustums. Depth-tested lines hide behind surfaces; "x-ray" lines are always seen.

use glam::{DAffine3, DMat4, DVec3, Vec4};
use wgpu::util::DeviceExt as _;

use super::DEPTH_FORMAT;
use crate::scene::view::CameraView;

/// The overlay's WGSL source, validated by `tests/it/shader_validation.rs`.
pub const OVERLAY_SHADER_SOURCE: &str = include_str!("../../shaders/overlay.wgsl");

/// One end of a line, in world space (f64), with a linear RGBA colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineVertex {
    pub position: DVec3,
    pub color: Vec4,
}

/// Lines to draw this frame, as pairs of vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lines {
    /// Hidden where a surface is in front.
    pub depth_tested: Vec<LineVertex>,
    /// Drawn over everything.
    pub xray: Vec<LineVertex>,
}

impl Lines {
    /// A segment from `a` to `b`.
    pub fn line(&mut self, a: DVec3, b: DVec3, color: Vec4, xray: bool) {
        let list = if xray { &mut self.xray } else { &mut self.depth_tested };
        list.push(LineVertex { position: a, color });
        list.push(LineVertex { position: b, color });
    }

    /// The twelve edges of the box `lo..hi` in a local frame placed by `world_from_local`.
    pub fn oriented_box(&mut self, world_from_local: DAffine3, lo: DVec3, hi: DVec3, color: Vec4, xray: bool) {
        let corner = |i: usize| {
            let pick = |bit: usize, axis: usize| if i & bit == 0 { lo[axis] } else { hi[axis] };
            world_from_local.transform_point3(DVec3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
        };
        for i in 0..8 {
            for bit in [1, 2, 4] {
                if i & bit == 0 {
                    self.line(corner(i), corner(i | bit), color, xray);
                }
            }
        }
    }

    pub fn is_empty(&self) -> bool {
        self.depth_tested.is_empty() && self.xray.is_empty()
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuLineVertex {
    position: [f32; 3],
    color: [f32; 4],
}

/// Draws [`Lines`] into a pass that has the Phong pass's depth buffer.
pub struct OverlayPass {
    depth_tested: wgpu::RenderPipeline,
    xray: wgpu::RenderPipeline,
    frame_buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: Option<wgpu::Buffer>,
    /// The vertices last uploaded, so an unchanged overlay uploads nothing.
    uploaded: Vec<GpuLineVertex>,
    frame_contents: Option<[f32; 16]>,
    depth_tested_count: u32,
    xray_count: u32,
}

impl OverlayPass {
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overlay::shader"),
            source: wgpu::ShaderSource::Wgsl(OVERLAY_SHADER_SOURCE.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("overlay::layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("overlay::frame"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("overlay::bind_group"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay::pipeline_layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |depth_compare: wgpu::CompareFunction, label: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[wgpu::VertexBufferLayout {
                        array_stride: size_of::<GpuLineVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4],
                    }],
                },
                primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::LineList, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(depth_compare),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState { count: sample_count, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Self {
            // Reverse-Z: nearer is greater; a line on a surface passes.
            depth_tested: pipeline(wgpu::CompareFunction::GreaterEqual, "overlay::depth_tested"),
            xray: pipeline(wgpu::CompareFunction::Always, "overlay::xray"),
            frame_buffer,
            bind_group,
            vertices: None,
            uploaded: Vec::new(),
            frame_contents: None,
            depth_tested_count: 0,
            xray_count: 0,
        }
    }

    /// Uploads the camera and `lines` where they changed; returns the bytes written.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        camera: &CameraView,
        aspect: f64,
        lines: &Lines,
    ) -> u64 {
        let mut bytes = 0;
        let clip = camera.clip_from_view(aspect) * DMat4::from_mat3(camera.world_from_view_rotation().transpose());
        let frame = clip.as_mat4().to_cols_array();
        if self.frame_contents != Some(frame) {
            queue.write_buffer(&self.frame_buffer, 0, bytemuck::cast_slice(&frame));
            self.frame_contents = Some(frame);
            bytes += 64;
        }
        let eye = camera.position();
        let to_gpu = |v: &LineVertex| GpuLineVertex {
            position: (v.position - eye).as_vec3().to_array(),
            color: v.color.to_array(),
        };
        let vertices: Vec<GpuLineVertex> = lines.depth_tested.iter().chain(&lines.xray).map(to_gpu).collect();
        self.depth_tested_count = lines.depth_tested.len() as u32;
        self.xray_count = lines.xray.len() as u32;
        if vertices != self.uploaded {
            let fits = self.vertices.as_ref().is_some_and(|b| b.size() >= size_of_val(vertices.as_slice()) as u64);
            if fits {
                queue.write_buffer(self.vertices.as_ref().expect("checked"), 0, bytemuck::cast_slice(&vertices));
            } else if !vertices.is_empty() {
                self.vertices = Some(device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("overlay::vertices"),
                    contents: bytemuck::cast_slice(&vertices),
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                }));
            }
            bytes += size_of_val(vertices.as_slice()) as u64;
            self.uploaded = vertices;
        }
        bytes
    }

    /// Records the lines of the last `prepare`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(vertices) = &self.vertices else { return };
        pass.push_debug_group("overlay");
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        if self.depth_tested_count > 0 {
            pass.set_pipeline(&self.depth_tested);
            pass.draw(0..self.depth_tested_count, 0..1);
        }
        if self.xray_count > 0 {
            pass.set_pipeline(&self.xray);
            pass.draw(self.depth_tested_count..self.depth_tested_count + self.xray_count, 0..1);
        }
        pass.pop_debug_group();
    }
}
