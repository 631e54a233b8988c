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

use glam::DMat4;

use super::PrepareStats;
use super::culling::Frustum;
use super::draw_list::DrawList;
use super::gpu_data::{GpuLight, GpuObject, gpu_frame, gpu_light, gpu_object};
use super::gpu_mesh::GpuMesh;
use super::pipelines::{DepthPass, LightVariant, PipelineKey, Pipelines};
use super::scene_buffers::SceneBuffers;
use super::settings::RenderSettings;
use super::shadow::ShadowStats;
use super::shadow_maps::MapStats;
use super::shadow_state::{MapFrame, ShadowState};
use super::view_changes::LastView;
use crate::assets::library::MeshKey;
use crate::assets::mesh::MeshData;
use crate::assets::texture::TextureData;
use crate::scene::ShadowSettings;
use crate::scene::render_sync::{DrawSlots, SlotChanges, SlotCursor};
use crate::scene::view::{CameraView, DrawItem, LightView, SceneView};

/// What a consumer of [`DrawSlots`] has seen of them: its cursor into the slot writes, and the
/// light list's generation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SlotsSeen {
    pub slots: Option<SlotCursor>,
    pub lights_generation: Option<u64>,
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
pub struct PhongPass {
    /// The shader, its layouts and every pipeline specialisation built so far.
    pipelines: Pipelines,
    /// Group 0's buffers and the meshes.
    buffers: SceneBuffers,
    /// Each slot's bounds, batch and light mask, and the frame's draw calls.
    draw_list: DrawList,
    light_variant: LightVariant,
    /// The shadow technique and its GPU data (group 1).
    shadows: ShadowState,
    /// This frame draws the coarse versions (a preview whose geometry does not fit).
    frame_coarse: bool,
    /// Some mesh of the last draw list has a coarse version.
    coarse_in_view: bool,
    /// The last one-shot view, to find what changed (see [`PhongPass::prepare`]).
    last_view: LastView,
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
        let pipelines = Pipelines::new(device, color_format, sample_count, settings.shadow_counters);
        let buffers = SceneBuffers::new(device, pipelines.bind_group_layout());
        let shadows = ShadowState::new(device, pipelines.shadow_bind_group_layout());
        Self {
            draw_list: DrawList::new(buffers.objects.per_page()),
            pipelines,
            buffers,
            light_variant: LightVariant::default(),
            shadows,
            frame_coarse: false,
            coarse_in_view: false,
            last_view: LastView::default(),
            settings,
            stats: PrepareStats::default(),
        }
    }

    /// Draws from now on as a device whose storage bindings hold at most `max_bytes` would:
    /// objects and shadow-map caster lists in pages of that size, and the exact technique's
    /// structure within it (past it, shadow maps). Tests draw small scenes over many pages and
    /// past the limits this way. Call before the first frame.
    pub fn limit_bindings(&mut self, device: &wgpu::Device, max_bytes: u64) {
        self.buffers.objects.set_per_page(device, super::gpu_buffer::elements_per_binding::<GpuObject>(max_bytes));
        self.shadows.limit_bindings(device, max_bytes);
        self.draw_list = DrawList::new(self.buffers.objects.per_page());
        self.rebind(device);
    }

    /// Records the shadow map passes this frame needs (none when nothing they show changed);
    /// call before the pass that [`PhongPass::draw`] records into.
    pub fn encode_shadow_maps(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        self.shadows.encode_maps(device, encoder, &self.buffers);
    }

    /// What the shadow maps did.
    pub fn shadow_map_stats(&self) -> MapStats {
        self.shadows.map_stats()
    }

    /// Draws stale shadow maps whole (`true`), not patched (`render::shadow_cache`): for tests.
    pub fn redraw_shadow_maps_whole(&mut self, whole: bool) {
        self.shadows.redraw_maps_whole(whole);
    }

    /// Every shadow map's texels, layer by layer (tests compare maps bit for bit).
    pub fn shadow_map_texels(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Vec<Vec<f32>> {
        self.shadows.map_texels(device, queue)
    }

    /// The scene's shadow settings (the viewport passes them each frame; a one-shot view
    /// carries its own).
    pub fn set_scene_shadows(&mut self, shadows: ShadowSettings) {
        self.shadows.set_scene_shadows(shadows);
    }

    /// Draws the next frames without shadows (`false`) or with them as the scene has them.
    pub fn set_frame_shadows(&mut self, on: bool) {
        self.shadows.set_frame_shadows(on);
    }

    /// Makes coarse versions of the big meshes uploaded from now on, for previews
    /// ([`PhongPass::set_frame_coarse`]).
    #[must_use]
    pub fn with_coarse_meshes(mut self) -> Self {
        self.buffers.make_coarse = true;
        self
    }

    /// Draws the next frames with the big meshes' coarse versions (`true`, a preview; never
    /// with shadows) or in full.
    pub fn set_frame_coarse(&mut self, coarse: bool) {
        if coarse != self.frame_coarse {
            self.frame_coarse = coarse;
            // The triangle count in the stats changes with it.
            self.draw_list.mark_calls_dirty();
        }
    }

    /// Meshes' uploads prepared ahead (`render::mesh_prep`), taken by the frame that draws them.
    pub fn prepared_meshes(&mut self) -> &mut super::mesh_prep::PreparedMeshes {
        &mut self.buffers.prepared
    }

    /// Whether some mesh the last frame listed has a coarse version.
    pub fn coarse_in_view(&self) -> bool {
        self.coarse_in_view
    }

    /// The shadow settings in effect.
    pub fn shadow_settings(&self) -> ShadowSettings {
        self.shadows.settings(self.settings.shadows)
    }

    /// What the exact technique's structure holds and uploaded.
    pub fn shadow_stats(&self) -> ShadowStats {
        self.shadows.exact_stats()
    }

    /// Prepares a one-shot view (tests, `lantern render`): the draws are compared with the last
    /// view's, so only what changed is uploaded.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, view: &SceneView, aspect: f64) {
        let changes = self.last_view.changes(view);
        self.shadows.set_scene_shadows(view.shadows);
        self.update(
            device,
            queue,
            &FrameInput {
                items: &changes.items,
                dirty: &changes.dirty,
                lights: &view.lights,
                lights_changed: changes.lights_changed,
                meshes: &view.meshes,
                textures: &view.textures,
                camera: &view.camera,
                aspect,
                show_light_meshes: true,
            },
        );
        self.last_view.remember(changes.items, &view.lights);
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

    fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, input: &FrameInput<'_>) {
        let mut bytes = self.buffers.upload_new_meshes(device, (input.items, input.dirty), input.meshes);
        let (texel_bytes, texels_rebound, texels_moved) = self.buffers.texels.update(device, input.textures);
        bytes += texel_bytes;

        let shadow_settings = self.shadow_settings();
        let technique_changed = self.shadows.update_technique(
            device,
            queue,
            self.pipelines.shadow_bind_group_layout(),
            input.items,
            input.dirty,
            (input.meshes, &mut self.buffers.prepared),
            input.lights,
            input.lights_changed,
            shadow_settings,
        );
        self.stats.shadow_bytes_uploaded = self.shadows.exact_stats().bytes_uploaded;
        bytes += self.stats.shadow_bytes_uploaded;

        let frame = gpu_frame(input.camera, input.lights.len(), input.aspect, self.shadows.exact_tlas());
        let camera_moved = self.buffers.frame_contents != Some(frame);
        if camera_moved {
            bytes += self.buffers.write_frame(queue, frame);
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
            self.draw_list.set_lights(input.lights, brightest);
            self.light_variant = LightVariant::of(input.lights);
            let gpu_lights: Vec<GpuLight> =
                input.lights.iter().zip(self.shadows.light_maps()).map(|(l, &map)| gpu_light(l, map)).collect();
            let (light_bytes, lights_moved) = self.buffers.lights.update(device, queue, &gpu_lights);
            bytes += light_bytes;
            recompute_all = true;
            if lights_moved {
                self.rebind(device);
            }
        }
        let objects_moved = self.buffers.objects.reserve(device, input.items.len());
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
            let mask = self.draw_list.update_slot(slot, item, &self.buffers.meshes, self.settings.light_range_scale);
            let changed = match (item, mask) {
                (Some(item), Some(mask)) => {
                    let texels = &self.buffers.texels;
                    self.buffers.objects.set(slot as usize, gpu_object(item, texels.textures(), texels.offsets(), mask))
                }
                _ => false,
            };
            if changed || objects_moved {
                written.push(slot);
            }
        }
        bytes += self.buffers.objects.flush(queue, &written);
        self.stats.slots_uploaded = written.len() as u32;

        // Visibility: everything when the camera moved, else only what changed.
        let all_visibility = camera_moved || recompute_all;
        self.draw_list.update_visibility((!all_visibility).then_some(input.dirty), input.show_light_meshes);

        // Shadow maps: after the objects, whose slots the depth passes read.
        let map_frame = MapFrame {
            items: input.items,
            dirty: input.dirty,
            lights: input.lights,
            camera: input.camera,
            aspect: input.aspect,
        };
        let mode_before = self.shadows.mode();
        let layout = self.pipelines.shadow_bind_group_layout();
        self.stats.shadow_passes = self.shadows.prepare_maps(
            device,
            queue,
            layout,
            &map_frame,
            &self.buffers,
            shadow_settings,
            technique_changed,
        );
        if self.shadows.mode() != mode_before {
            self.draw_list.mark_calls_dirty();
        }

        if self.draw_list.take_calls_dirty() {
            bytes += self.build_calls(device, queue);
        }
        self.stats.bytes_uploaded = bytes;
        self.stats.pipelines = self.pipelines.len() as u32;
    }

    fn rebind(&mut self, device: &wgpu::Device) {
        self.buffers.rebind(device, self.pipelines.bind_group_layout());
    }

    /// Lists the visible slots batch by batch into the instance buffer and builds the pipelines
    /// the draw calls need; returns the bytes written (none when nothing changed).
    fn build_calls(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> u64 {
        let (lights, shading, shadows) = (self.light_variant, self.settings.shading, self.shadows.mode());
        let listed =
            self.draw_list.list(&self.buffers.meshes, self.buffers.instances.contents().len(), |batch| PipelineKey {
                faces: batch.faces,
                material: batch.material,
                lights,
                shading,
                shadows,
                depth: DepthPass::for_frame(shadows, shading),
            });
        for call in self.draw_list.calls() {
            self.pipelines.ensure(device, call.pipeline);
            if call.pipeline.depth == DepthPass::AfterPrepass {
                self.pipelines.ensure(device, call.pipeline.depth_only());
            }
        }
        self.stats.light_evaluations = listed.light_evaluations;
        let (bytes, moved) = self.buffers.instances.update(device, queue, &listed.instances);
        if moved {
            self.rebind(device);
        }
        self.stats.draw_calls = self.draw_list.calls().len() as u32;
        self.coarse_in_view =
            self.draw_list.calls().iter().any(|call| self.buffers.meshes[&call.mesh].coarse.is_some());
        self.stats.triangles = if self.frame_coarse {
            // What is drawn: the coarse versions where there are some.
            self.draw_list
                .calls()
                .iter()
                .map(|call| {
                    u64::from(self.draw_count(&self.buffers.meshes[&call.mesh]) / 3) * call.instances.len() as u64
                })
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
        pass.set_bind_group(1, self.shadows.bind_group(), &[]);
        if self.draw_list.calls().iter().any(|c| c.pipeline.depth == DepthPass::AfterPrepass) {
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
        for call in self.draw_list.calls() {
            if bound_page != Some(call.page) {
                pass.set_bind_group(0, &self.buffers.bind_groups[call.page as usize], &[]);
                bound_page = Some(call.page);
            }
            pass.set_pipeline(self.pipelines.get(&pipeline(call.pipeline)));
            let mesh = &self.buffers.meshes[&call.mesh];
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
