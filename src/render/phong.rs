//! The Phong pass: lit objects and unlit light meshes into a colour and a reverse-Z depth target.
//!
//! Work follows what changed and what is visible:
//! - Objects live in storage buffers, one slot each, in pages of what one binding may hold
//!   (a draw binds the page of its instances; `gpu_buffer::PagedBuffer`); only slots whose draw changed are
//!   written (from `bevy_ecs` change detection through [`DrawSlots`], or by comparison for a
//!   one-shot [`SceneView`]). A static scene uploads 0 bytes.
//! - Draws are grouped by (mesh, pipeline) into instanced batches; an instance buffer lists the
//!   visible slots of each batch, so an object outside the frustum costs no draw.
//! - Each object carries a mask of the lights that can reach it (see [`super::culling`]); the
//!   shader skips the others, and black lights.
//! - Pipelines are specialised with WGSL override constants for the light types present and
//!   for materials without specular or texture, built on first use and cached.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{DMat4, DVec3};
use wgpu::util::DeviceExt as _;

use super::culling::Frustum;
use super::draw_list::DrawList;
use super::gpu_buffer::{MirroredBuffer, PagedBuffer};
use super::gpu_data::{GpuFrame, GpuLight, GpuObject, LightMap, gpu_frame, gpu_light, gpu_object};
use super::gpu_mesh::{GpuMesh, upload_mesh};
use super::pipelines::{DepthPass, LightVariant, PipelineKey, Pipelines, ShadowMode};
use super::settings::RenderSettings;
use super::shadow::ShadowScene;
use super::shadow_maps::{MapInput, ShadowMaps, assign_maps};
use super::texels::TexelBuffer;
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::assets::texture::TextureData;
use crate::scene::components::LightKind;
use crate::scene::render_sync::{DrawSlots, SlotChanges, SlotCursor};
use crate::scene::view::{CameraView, DrawItem, LightView, SceneView};
use crate::scene::{ShadowSettings, ShadowTechnique};

/// What a consumer of [`DrawSlots`] has seen of them: its cursor into the slot writes, and the
/// light list's generation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SlotsSeen {
    pub slots: Option<SlotCursor>,
    pub lights_generation: Option<u64>,
}

/// What the last `prepare` did, for the Stats panel and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PrepareStats {
    pub bytes_uploaded: u64,
    pub draw_calls: u32,
    /// Triangles drawn, every visible instance counted.
    pub triangles: u64,
    pub visible_objects: u32,
    pub culled_objects: u32,
    /// Pipelines built so far (each specialisation once).
    pub pipelines: u32,
    /// Lights evaluated, summed over visible lit objects (each object's mask).
    pub light_evaluations: u64,
    /// Object slots written to the GPU by the last frame.
    pub slots_uploaded: u32,
    /// Bytes of shadow acceleration structure written by the last frame (part of `bytes_uploaded`).
    pub shadow_bytes_uploaded: u64,
    /// Shadow map views rendered by the last frame.
    pub shadow_passes: u32,
}

/// Everything `prepare` reads for one frame.
struct FrameInput<'a> {
    items: &'a [Option<DrawItem>],
    dirty: &'a [u32],
    lights: &'a [LightView],
    lights_changed: bool,
    meshes: &'a HashMap<MeshKey, Arc<MeshData>>,
    textures: &'a [Arc<TextureData>],
    camera: &'a CameraView,
    aspect: f64,
    show_light_meshes: bool,
}

/// Renders a scene with the light model of `docs/lighting.md`.
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent switches: what the lights need, what a preview frame leaves out"
)]
pub struct PhongPass {
    /// The shader, its layouts and every pipeline specialisation built so far.
    pub(crate) pipelines: Pipelines,
    pub(crate) frame_buffer: wgpu::Buffer,
    frame_contents: Option<GpuFrame>,
    pub(crate) objects: PagedBuffer<GpuObject>,
    pub(crate) lights: MirroredBuffer<GpuLight>,
    pub(crate) instances: MirroredBuffer<u32>,
    /// Every texture's mip chain, packed RGBA8 (sRGB colour), and the textures it holds.
    pub(crate) texels: TexelBuffer,
    /// Group 0, one per page of `objects`.
    pub(crate) bind_groups: Vec<wgpu::BindGroup>,
    pub(crate) meshes: HashMap<MeshKey, GpuMesh>,
    /// Each slot's bounds, batch and light mask, and the frame's draw calls.
    draw_list: DrawList,
    light_variant: LightVariant,
    /// Exact shadows: the casters' BVHs, and their bind group (group 1).
    shadow: ShadowScene,
    pub(crate) shadow_bind_group: wgpu::BindGroup,
    /// Some light has shadows on (from the last light list).
    lights_shadowed: bool,
    /// How pipelines draw shadows this frame.
    shadow_variant: ShadowMode,
    /// This frame is drawn without shadows (a preview while dragging: `render::budget`); the
    /// shadows' data is kept up to date all the same.
    frame_shadows_off: bool,
    /// Big meshes get coarse versions when uploaded (the viewport's pass: previews draw them).
    make_coarse: bool,
    /// This frame draws the coarse versions (a preview whose geometry does not fit).
    frame_coarse: bool,
    /// Some mesh of the last draw list has a coarse version.
    coarse_in_view: bool,
    /// Shadow maps, and the view each light's map starts at.
    shadow_maps: ShadowMaps,
    light_maps: Vec<LightMap>,
    /// The technique the light buffer was last written for (`None`: no light has shadows; the
    /// first frame writes the lights either way, as they are new).
    lights_technique: Option<ShadowTechnique>,
    /// The scene's shadow settings, unless [`RenderSettings::shadows`] overrides them.
    scene_shadows: ShadowSettings,
    /// The last one-shot view's draws and lights, to find what changed (see [`PhongPass::prepare`]).
    view_items: Vec<Option<DrawItem>>,
    view_lights: Vec<LightView>,
    settings: RenderSettings,
    pub stats: PrepareStats,
}

impl PhongPass {
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        Self::with_settings(device, color_format, 1, RenderSettings::default())
    }

    /// A pass drawing into targets of `sample_count` samples, with quality `settings`.
    pub fn with_settings(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        sample_count: u32,
        settings: RenderSettings,
    ) -> Self {
        let pipelines = Pipelines::new(device, color_format, sample_count);
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("phong::frame"),
            size: size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let limits = device.limits();
        let objects = PagedBuffer::new(
            device,
            "phong::objects",
            limits.max_storage_buffer_binding_size.min(limits.max_buffer_size),
        );
        let lights = MirroredBuffer::new(device, "phong::lights", 8);
        let instances = MirroredBuffer::new(device, "phong::instances", 64);
        let texels = TexelBuffer::new(device);
        let bind_groups = objects
            .pages
            .iter()
            .map(|page| {
                Self::bind_group(
                    device,
                    &pipelines.bind_group_layout,
                    [&frame_buffer, &page.buffer, &lights.buffer, &texels.buffer, &instances.buffer],
                )
            })
            .collect();
        let objects_per_page = objects.per_page();
        let shadow = ShadowScene::new(device);
        let shadow_maps = ShadowMaps::new(device);
        let shadow_bind_group =
            Self::shadow_bind_group(device, &pipelines.shadow_bind_group_layout, &shadow, &shadow_maps);
        Self {
            pipelines,
            frame_buffer,
            frame_contents: None,
            objects,
            lights,
            instances,
            texels,
            bind_groups,
            meshes: HashMap::new(),
            draw_list: DrawList::new(objects_per_page),
            light_variant: LightVariant::default(),
            shadow,
            shadow_bind_group,
            lights_shadowed: false,
            shadow_variant: ShadowMode::None,
            frame_shadows_off: false,
            make_coarse: false,
            frame_coarse: false,
            coarse_in_view: false,
            shadow_maps,
            light_maps: Vec::new(),
            lights_technique: None,
            scene_shadows: ShadowSettings::default(),
            view_items: Vec::new(),
            view_lights: Vec::new(),
            settings,
            stats: PrepareStats::default(),
        }
    }

    /// Frame uniform, objects, lights, texels and instances, in binding order.
    fn bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffers: [&wgpu::Buffer; 5],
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

    fn shadow_bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        shadow: &ShadowScene,
        maps: &ShadowMaps,
    ) -> wgpu::BindGroup {
        let [blas, tlas] = shadow.buffers();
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

    /// Draws from now on as a device whose storage bindings hold at most `max_bytes` would:
    /// objects and shadow-map caster lists in pages of that size, and the exact technique's
    /// structure within it (past it, shadow maps). Tests draw small scenes over many pages and
    /// past the limits this way. Call before the first frame.
    pub fn limit_bindings(&mut self, device: &wgpu::Device, max_bytes: u64) {
        self.objects.set_per_page(device, super::gpu_buffer::elements_per_binding::<GpuObject>(max_bytes));
        self.shadow_maps.set_instances_per_page(device, super::gpu_buffer::elements_per_binding::<u32>(max_bytes));
        self.shadow.limit_binding(max_bytes);
        self.draw_list = DrawList::new(self.objects.per_page());
        self.rebind(device);
    }

    fn rebind_shadows(&mut self, device: &wgpu::Device) {
        self.shadow_bind_group =
            Self::shadow_bind_group(device, &self.pipelines.shadow_bind_group_layout, &self.shadow, &self.shadow_maps);
    }

    /// Records the shadow map passes this frame needs (none when nothing they show changed);
    /// call before the pass that [`PhongPass::draw`] records into.
    pub fn encode_shadow_maps(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let meshes = &self.meshes;
        let pages: Vec<&wgpu::Buffer> = self.objects.pages.iter().map(|page| &page.buffer).collect();
        self.shadow_maps.encode(device, encoder, &pages, |key| {
            meshes.get(key).map(|m| (m.vertices.slice(..), m.indices.slice(..), m.index_count))
        });
    }

    /// What the shadow maps did.
    pub fn shadow_map_stats(&self) -> crate::render::shadow_maps::MapStats {
        self.shadow_maps.stats
    }

    /// The scene's shadow settings (the viewport passes them each frame; a one-shot view
    /// carries its own).
    pub fn set_scene_shadows(&mut self, shadows: ShadowSettings) {
        self.scene_shadows = shadows;
    }

    /// Draws the next frames without shadows (`false`) or with them as the scene has them.
    pub fn set_frame_shadows(&mut self, on: bool) {
        self.frame_shadows_off = !on;
    }

    /// Makes coarse versions of the big meshes uploaded from now on, for previews
    /// ([`PhongPass::set_frame_coarse`]).
    #[must_use]
    pub fn with_coarse_meshes(mut self) -> Self {
        self.make_coarse = true;
        self
    }

    /// Draws the next frames with the big meshes' coarse versions (`true`, a preview; never
    /// with shadows) or in full.
    pub fn set_frame_coarse(&mut self, coarse: bool) {
        if coarse != self.frame_coarse {
            self.frame_coarse = coarse;
            // The triangle count in the stats changes with it.
            self.draw_list.calls_dirty = true;
        }
    }

    /// Whether some mesh the last frame listed has a coarse version.
    pub fn coarse_in_view(&self) -> bool {
        self.coarse_in_view
    }

    /// The shadow settings in effect.
    pub fn shadow_settings(&self) -> ShadowSettings {
        self.settings.shadows.unwrap_or(self.scene_shadows)
    }

    /// What the exact technique's structure holds and uploaded.
    pub fn shadow_stats(&self) -> crate::render::shadow::ShadowStats {
        self.shadow.stats
    }

    /// Prepares a one-shot view (tests, `lantern render`): the draws are compared with the last
    /// view's, so only what changed is uploaded.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view: &SceneView, aspect: f64) {
        let items: Vec<Option<DrawItem>> = view.draws.iter().cloned().map(Some).collect();
        let mut dirty: Vec<u32> = (0..items.len().max(self.view_items.len()) as u32)
            .filter(|&i| items.get(i as usize) != self.view_items.get(i as usize))
            .collect();
        let mut padded = items;
        padded.resize(padded.len().max(self.view_items.len()), None);
        dirty.sort_unstable();
        let lights_changed = view.lights != self.view_lights;
        self.scene_shadows = view.shadows;
        self.update(
            device,
            queue,
            &FrameInput {
                items: &padded,
                dirty: &dirty,
                lights: &view.lights,
                lights_changed,
                meshes: &view.meshes,
                textures: &view.textures,
                camera: &view.camera,
                aspect,
                show_light_meshes: true,
            },
        );
        self.view_items = padded;
        self.view_lights.clone_from(&view.lights);
    }

    /// Prepares a frame from the scene's [`DrawSlots`], uploading the slots written since
    /// `seen` and nothing else; `seen` moves on to the newest write.
    #[expect(clippy::too_many_arguments, reason = "the device, the scene's draws and the camera")]
    pub fn prepare_slots(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        slots: &DrawSlots,
        seen: &mut SlotsSeen,
        camera: &CameraView,
        aspect: f64,
        show_light_meshes: bool,
    ) {
        let dirty = match slots.changes_since(seen.slots) {
            SlotChanges::Slots(dirty) => dirty,
            SlotChanges::All => (0..slots.items.len() as u32).collect(),
        };
        seen.slots = Some(slots.cursor());
        let lights_changed = seen.lights_generation != Some(slots.lights_generation);
        seen.lights_generation = Some(slots.lights_generation);
        self.update(
            device,
            queue,
            &FrameInput {
                items: &slots.items,
                dirty: &dirty,
                lights: &slots.lights,
                lights_changed,
                meshes: &slots.meshes,
                textures: &slots.textures,
                camera,
                aspect,
                show_light_meshes,
            },
        );
    }

    /// Uploads the meshes of dirty slots seen for the first time; returns the bytes written.
    fn upload_new_meshes(&mut self, device: &wgpu::Device, input: &FrameInput<'_>) -> u64 {
        let mut bytes = 0;
        for &slot in input.dirty {
            if let Some(Some(item)) = input.items.get(slot as usize)
                && !self.meshes.contains_key(&item.mesh)
            {
                let mesh = &input.meshes[&item.mesh];
                let mut gpu = upload_mesh(device, mesh);
                if self.make_coarse {
                    gpu.coarse = super::coarse::coarse_indices(mesh).map(|indices| {
                        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("phong::mesh_coarse_indices"),
                            contents: bytemuck::cast_slice(&indices),
                            usage: wgpu::BufferUsages::INDEX,
                        });
                        (buffer, indices.len() as u32)
                    });
                }
                bytes += gpu.vertices.size() + gpu.indices.size() + gpu.coarse.as_ref().map_or(0, |(b, _)| b.size());
                self.meshes.insert(item.mesh.clone(), gpu);
            }
        }
        bytes
    }

    fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, input: &FrameInput<'_>) {
        let mut bytes = self.upload_new_meshes(device, input);
        let (texel_bytes, texels_rebound, texels_moved) = self.texels.update(device, input.textures);
        bytes += texel_bytes;

        if input.lights_changed {
            self.lights_shadowed = input.lights.iter().any(|l| l.shadows);
        }
        let shadow_settings = self.shadow_settings();
        let mut technique = self.lights_shadowed.then_some(shadow_settings.technique);
        let exact = technique == Some(ShadowTechnique::Exact);
        if self.shadow.update(device, queue, input.items, input.dirty, input.meshes, exact) {
            self.rebind_shadows(device);
        }
        if exact && self.shadow.too_many_casters.is_some() {
            // More casters than the exact technique's structure can bind (see its warning).
            technique = Some(ShadowTechnique::Maps);
        }
        let exact = technique == Some(ShadowTechnique::Exact);
        let maps = technique == Some(ShadowTechnique::Maps);
        let technique_changed = self.lights_technique != technique;
        self.stats.shadow_bytes_uploaded = self.shadow.stats.bytes_uploaded;
        bytes += self.shadow.stats.bytes_uploaded;
        if input.lights_changed || technique_changed {
            self.light_maps = if maps { assign_maps(input.lights) } else { vec![LightMap::None; input.lights.len()] };
        }
        let tlas =
            if exact && self.shadow.tlas_nodes > 0 { [self.shadow.tlas_base, self.shadow.tlas_nodes] } else { [0, 0] };

        let frame = gpu_frame(input.camera, input.lights.len(), input.aspect, tlas);
        let camera_moved = self.frame_contents != Some(frame);
        if camera_moved {
            queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
            bytes += size_of::<GpuFrame>() as u64;
            self.frame_contents = Some(frame);
            let clip = input.camera.clip_from_view(input.aspect)
                * DMat4::from_mat3(input.camera.world_from_view_rotation().transpose());
            let frustum = self.settings.frustum_culling.then(|| Frustum::from_clip(&clip));
            self.draw_list.set_view(frustum, input.camera.position());
        }

        // Slots to recompute: the dirty ones, or all when what every mask depends on changed.
        self.draw_list.ensure_slots(input.items.len());
        let mut recompute_all = false;
        let brightest = self.draw_list.brightest_after(input.items, input.dirty);
        if input.lights_changed || brightest != self.draw_list.brightest() || technique_changed {
            self.lights_technique = technique;
            self.draw_list.set_lights(input.lights, brightest);
            self.light_variant = LightVariant {
                directional: input.lights.iter().any(|l| l.kind == LightKind::Directional),
                point: input.lights.iter().any(|l| l.kind == LightKind::Point),
                spot: input.lights.iter().any(|l| matches!(l.kind, LightKind::Spot { .. })),
            };
            let gpu_lights: Vec<GpuLight> =
                input.lights.iter().zip(&self.light_maps).map(|(l, &map)| gpu_light(l, map)).collect();
            let (light_bytes, lights_moved) = self.lights.update(device, queue, &gpu_lights);
            bytes += light_bytes;
            recompute_all = true;
            if lights_moved {
                self.rebind(device);
            }
        }
        let objects_moved = self.objects.reserve(device, input.items.len());
        if objects_moved || texels_rebound {
            self.rebind(device);
        }
        if objects_moved || texels_moved {
            recompute_all = true;
        }
        let all: Vec<u32>;
        let work: &[u32] = if recompute_all {
            all = (0..input.items.len() as u32).collect();
            &all
        } else {
            input.dirty
        };
        let mut written = Vec::with_capacity(work.len());
        for &slot in work {
            let item = input.items.get(slot as usize).and_then(Option::as_ref);
            let mask = self.draw_list.update_slot(slot, item, &self.meshes, self.settings.light_range_scale);
            let changed = match (item, mask) {
                (Some(item), Some(mask)) => {
                    let gpu = gpu_object(item, &self.texels.textures, &self.texels.offsets, mask);
                    self.objects.set(slot as usize, gpu)
                }
                _ => false,
            };
            if changed || objects_moved {
                written.push(slot);
            }
        }
        bytes += self.objects.flush(queue, &written);
        self.stats.slots_uploaded = written.len() as u32;

        // Visibility: everything when the camera moved, else only what changed.
        let all_visibility = camera_moved || recompute_all;
        self.draw_list.update_visibility((!all_visibility).then_some(input.dirty), input.show_light_meshes);

        // Shadow maps: after the objects, whose slots the depth passes read.
        self.prepare_shadow_maps(device, queue, input, technique, technique_changed);

        if std::mem::take(&mut self.draw_list.calls_dirty) {
            bytes += self.build_calls(device, queue);
        }
        self.stats.bytes_uploaded = bytes;
        self.stats.pipelines = self.pipelines.len() as u32;
    }

    /// Brings the shadow maps up to date (technique `Maps`) or lets them go, and picks the
    /// pipelines' shadow variant.
    fn prepare_shadow_maps(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: &FrameInput<'_>,
        technique: Option<ShadowTechnique>,
        technique_changed: bool,
    ) {
        let shadow_settings = self.shadow_settings();
        let (exact, maps) = (technique == Some(ShadowTechnique::Exact), technique == Some(ShadowTechnique::Maps));
        self.stats.shadow_passes = 0;
        if maps {
            let meshes = &self.meshes;
            let mesh_bounds =
                |key: &MeshKey| meshes.get(key).map_or((DVec3::ZERO, DVec3::ZERO), |m: &GpuMesh| m.bounds);
            let map_input = MapInput {
                items: input.items,
                dirty: input.dirty,
                lights: input.lights,
                maps: &self.light_maps,
                camera: input.camera,
                aspect: input.aspect,
                map_size: shadow_settings.map_size,
                pcf: shadow_settings.pcf,
                mesh_bounds: &mesh_bounds,
                objects_per_page: self.objects.per_page(),
            };
            if self.shadow_maps.update(device, queue, &map_input) {
                self.rebind_shadows(device);
            }
            self.stats.shadow_passes = self.shadow_maps.stats.passes;
        } else if technique_changed {
            self.shadow_maps.deactivate();
        }
        let shadow_variant = if self.frame_shadows_off {
            ShadowMode::None
        } else if exact && self.shadow.tlas_nodes > 0 {
            ShadowMode::Exact
        } else if maps && self.light_maps.iter().any(|m| *m != LightMap::None) {
            ShadowMode::Maps { pcf_radius: shadow_settings.pcf / 2 }
        } else {
            ShadowMode::None
        };
        if shadow_variant != self.shadow_variant {
            self.shadow_variant = shadow_variant;
            self.draw_list.calls_dirty = true;
        }
    }

    pub(crate) fn rebind(&mut self, device: &wgpu::Device) {
        self.bind_groups = self
            .objects
            .pages
            .iter()
            .map(|page| {
                Self::bind_group(
                    device,
                    &self.pipelines.bind_group_layout,
                    [
                        &self.frame_buffer,
                        &page.buffer,
                        &self.lights.buffer,
                        &self.texels.buffer,
                        &self.instances.buffer,
                    ],
                )
            })
            .collect();
    }

    /// Lists the visible slots batch by batch into the instance buffer and builds the pipelines
    /// the draw calls need; returns the bytes written (none when nothing changed).
    fn build_calls(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> u64 {
        let (lights, shading, shadows) = (self.light_variant, self.settings.shading, self.shadow_variant);
        let listed = self.draw_list.list(&self.meshes, self.instances.contents.len(), |batch| PipelineKey {
            faces: batch.faces,
            material: batch.material,
            lights,
            shading,
            shadows,
            depth: DepthPass::for_frame(shadows, shading),
        });
        for call in &self.draw_list.calls {
            self.pipelines.ensure(device, call.pipeline);
            if call.pipeline.depth == DepthPass::AfterPrepass {
                self.pipelines.ensure(device, call.pipeline.depth_only());
            }
        }
        self.stats.light_evaluations = listed.light_evaluations;
        let (bytes, moved) = self.instances.update(device, queue, &listed.instances);
        if moved {
            self.rebind(device);
        }
        self.stats.draw_calls = self.draw_list.calls.len() as u32;
        self.coarse_in_view = self.draw_list.calls.iter().any(|call| self.meshes[&call.mesh].coarse.is_some());
        self.stats.triangles = if self.frame_coarse {
            // What is drawn: the coarse versions where there are some.
            self.draw_list
                .calls
                .iter()
                .map(|call| u64::from(self.draw_count(&self.meshes[&call.mesh]) / 3) * call.instances.len() as u64)
                .sum()
        } else {
            listed.triangles
        };
        self.stats.visible_objects = listed.visible;
        self.stats.culled_objects = listed.total - listed.visible;
        bytes
    }

    /// Records the draws of the last `prepare`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.push_debug_group("phong");
        pass.set_bind_group(1, &self.shadow_bind_group, &[]);
        if self.draw_list.calls.iter().any(|c| c.pipeline.depth == DepthPass::AfterPrepass) {
            pass.push_debug_group("depth prepass");
            self.record_calls(pass, PipelineKey::depth_only);
            pass.pop_debug_group();
        }
        self.record_calls(pass, |key| key);
        pass.pop_debug_group();
    }

    /// Records every draw call with the pipeline `pipeline` picks for its key.
    fn record_calls(&self, pass: &mut wgpu::RenderPass<'_>, pipeline: impl Fn(PipelineKey) -> PipelineKey) {
        let mut bound_page = None;
        for call in &self.draw_list.calls {
            if bound_page != Some(call.page) {
                pass.set_bind_group(0, &self.bind_groups[call.page as usize], &[]);
                bound_page = Some(call.page);
            }
            pass.set_pipeline(self.pipelines.get(&pipeline(call.pipeline)));
            let mesh = &self.meshes[&call.mesh];
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            let indices = match &mesh.coarse {
                Some((coarse, _)) if self.frame_coarse => coarse,
                _ => &mesh.indices,
            };
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.draw_count(mesh), 0, call.instances.clone());
        }
    }

    /// The indices this frame draws of `mesh`: its coarse version's in a coarse frame.
    fn draw_count(&self, mesh: &GpuMesh) -> u32 {
        match &mesh.coarse {
            Some((_, count)) if self.frame_coarse => *count,
            _ => mesh.index_count,
        }
    }
}
