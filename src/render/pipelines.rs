//! The Phong pass's long-lived GPU objects: the shader, its bind group layouts and pipeline
//! layout, and every pipeline specialisation (faces, material features, light types, shading
//! model, shadow technique), each built on first use and kept.

use std::collections::HashMap;

use super::DEPTH_FORMAT;
use super::gpu_data::GpuVertex;
use super::settings::ShadingModel;
use crate::scene::components::LightKind;
use crate::scene::view::LightView;

/// The WGSL source, validated by `tests/it/shader_validation.rs`.
pub const SHADER_SOURCE: &str = include_str!("../../shaders/phong.wgsl");

/// Which faces a pipeline draws. Closed meshes skip their back faces (see
/// [`MeshData::closed`]); open meshes are drawn two-sided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Faces {
    TwoSided,
    /// Closed mesh: culls faces wound clockwise on screen.
    CullBack,
    /// Closed mesh under a mirroring transform, whose outside is wound clockwise on screen.
    CullFront,
}

impl Faces {
    pub(crate) fn cull_mode(self) -> Option<wgpu::Face> {
        match self {
            Self::TwoSided => None,
            Self::CullBack => Some(wgpu::Face::Back),
            Self::CullFront => Some(wgpu::Face::Front),
        }
    }

    pub(crate) fn for_draw(closed: bool, mirrored: bool) -> Self {
        match (closed, mirrored) {
            (false, _) => Self::TwoSided,
            (true, false) => Self::CullBack,
            (true, true) => Self::CullFront,
        }
    }
}

/// Material features a pipeline is specialised for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct MaterialVariant {
    pub specular: bool,
    pub texture: bool,
}

/// Light types present in the frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct LightVariant {
    pub directional: bool,
    pub point: bool,
    pub spot: bool,
}

impl LightVariant {
    /// The light types `lights` hold.
    pub(crate) fn of(lights: &[LightView]) -> Self {
        Self {
            directional: lights.iter().any(|l| l.kind == LightKind::Directional),
            point: lights.iter().any(|l| l.kind == LightKind::Point),
            spot: lights.iter().any(|l| matches!(l.kind, LightKind::Spot { .. })),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct PipelineKey {
    pub faces: Faces,
    pub material: MaterialVariant,
    pub lights: LightVariant,
    pub shading: ShadingModel,
    pub shadows: ShadowMode,
    pub depth: DepthPass,
}

impl PipelineKey {
    /// The depth prepass pipeline that goes with this shading pipeline.
    pub(crate) fn depth_only(self) -> Self {
        Self { depth: DepthPass::Prepass, ..self }
    }
}

/// How a pipeline uses the depth buffer. Exact shadows trace rays per fragment, so a fragment
/// shaded and then hidden costs them in vain: there, a depth-only pass over the same draws
/// runs first, and the shading pass shades only the fragments that pass its depth. Without
/// exact shadows the prepass does not pay (measured on the 10k-object grid: 1.4x the frame).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum DepthPass {
    /// One pass: test and write depth while shading.
    #[default]
    Single,
    /// Depth only, no colour.
    Prepass,
    /// Shading after the prepass: keeps the fragments at the prepass's depth, writes none.
    AfterPrepass,
}

impl DepthPass {
    /// Whether draws with exact shadows and this shading model get a depth prepass.
    pub(crate) fn for_frame(shadows: ShadowMode, shading: ShadingModel) -> Self {
        if shadows == ShadowMode::Exact && shading == ShadingModel::PerFragment {
            Self::AfterPrepass
        } else {
            Self::Single
        }
    }
}

/// How a pipeline draws shadows (some light has shadows on and something casts them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum ShadowMode {
    #[default]
    None,
    /// Shadow rays through the casters' BVHs.
    Exact,
    /// Shadow maps, filtered over `(2 pcf_radius + 1)^2` taps.
    Maps { pcf_radius: u32 },
}

/// The shader, its layouts and the pipelines built from them.
pub(crate) struct Pipelines {
    shader: wgpu::ShaderModule,
    /// Group 0: frame, objects, lights, texels, instances.
    bind_group_layout: wgpu::BindGroupLayout,
    /// Group 1: the exact shadows' BVHs and the shadow maps.
    shadow_bind_group_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    color_format: wgpu::TextureFormat,
    sample_count: u32,
    /// The shader's `SHADOW_COUNTERS`: benchmarks read the exact shadows' counters.
    counters: bool,
    built: HashMap<PipelineKey, wgpu::RenderPipeline>,
}

impl Pipelines {
    /// Group 0's layout: frame, objects, lights, texels, instances.
    pub(crate) fn bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        &self.bind_group_layout
    }

    /// Group 1's layout: the exact shadows' BVHs and the shadow maps.
    pub(crate) fn shadow_bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        &self.shadow_bind_group_layout
    }

    /// `counters`: exact-shadow pipelines write the shader's counters, not colours (benchmarks).
    pub(crate) fn new(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        sample_count: u32,
        counters: bool,
    ) -> Self {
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
                storage_entry(4),
            ],
        });
        let shadow_bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("phong::shadow_bind_group_layout"),
            entries: &[
                storage_entry(0),
                storage_entry(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong::pipeline_layout"),
            bind_group_layouts: &[Some(&bind_group_layout), Some(&shadow_bind_group_layout)],
            immediate_size: 0,
        });
        Self {
            shader,
            bind_group_layout,
            shadow_bind_group_layout,
            pipeline_layout,
            color_format,
            sample_count,
            counters,
            built: HashMap::new(),
        }
    }

    /// Builds the pipeline for `key` unless it was built before.
    pub(crate) fn ensure(&mut self, device: &wgpu::Device, key: PipelineKey) {
        if !self.built.contains_key(&key) {
            let pipeline = self.create(device, key);
            self.built.insert(key, pipeline);
        }
    }

    /// A pipeline [`Pipelines::ensure`] built.
    pub(crate) fn get(&self, key: &PipelineKey) -> &wgpu::RenderPipeline {
        &self.built[key]
    }

    /// Pipelines built so far.
    pub(crate) fn len(&self) -> usize {
        self.built.len()
    }

    fn create(&self, device: &wgpu::Device, key: PipelineKey) -> wgpu::RenderPipeline {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let constants = [
            ("SPECULAR", flag(key.material.specular)),
            ("TEXTURE", flag(key.material.texture)),
            ("DIRECTIONAL_LIGHTS", flag(key.lights.directional)),
            ("POINT_LIGHTS", flag(key.lights.point)),
            ("SPOT_LIGHTS", flag(key.lights.spot)),
            ("SHADOWS", flag(key.shadows == ShadowMode::Exact)),
            ("SHADOW_COUNTERS", flag(self.counters && key.shadows == ShadowMode::Exact)),
            ("SHADOW_MAPS", flag(matches!(key.shadows, ShadowMode::Maps { .. }))),
            ("PCF_RADIUS", if let ShadowMode::Maps { pcf_radius } = key.shadows { f64::from(pcf_radius) } else { 0.0 }),
        ];
        let options = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        let (vertex_entry, fragment_entry) = match (key.shading, key.depth) {
            (ShadingModel::PerFragment, DepthPass::Prepass) => ("vs_depth", "fs_depth"),
            (ShadingModel::PerFragment, _) => ("vs_main", "fs_main"),
            (ShadingModel::PerVertex, _) => ("vs_gouraud", "fs_gouraud"),
        };
        let (depth_write, depth_compare, color_writes) = match key.depth {
            DepthPass::Single => (true, wgpu::CompareFunction::Greater, wgpu::ColorWrites::ALL),
            DepthPass::Prepass => (true, wgpu::CompareFunction::Greater, wgpu::ColorWrites::empty()),
            DepthPass::AfterPrepass => (false, wgpu::CompareFunction::Equal, wgpu::ColorWrites::ALL),
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("phong::pipeline"),
            layout: Some(&self.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &self.shader,
                entry_point: Some(vertex_entry),
                compilation_options: options.clone(),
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
                cull_mode: key.faces.cull_mode(),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(depth_write),
                depth_compare: Some(depth_compare),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState { count: self.sample_count, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: &self.shader,
                entry_point: Some(fragment_entry),
                compilation_options: options,
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.color_format,
                    blend: None,
                    write_mask: color_writes,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}
