//! The per-scene draw list: each object slot's world bounds, batch, light mask and visibility,
//! the instanced batches they form, and the draw calls of the last frame. It knows meshes only
//! by their bounds and faces; the GPU buffers stay with the Phong pass (`scene_buffers`).

use std::collections::HashMap;
use std::ops::Range;

use glam::DVec3;

use super::culling::{Frustum, HALF_STEP_LINEAR, LightReach, light_mask, light_reaches, world_bounds};
use super::gpu_mesh::GpuMesh;
use super::pipelines::{Faces, MaterialVariant, PipelineKey};
use crate::assets::library::MeshKey;
use crate::scene::view::{DrawItem, DrawShading, LightView, SceneView};

/// Objects drawn with one instanced draw: same mesh, same pipeline, same page of the object
/// buffer (`gpu_buffer::PagedBuffer`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct BatchKey {
    pub mesh: MeshKey,
    pub page: u32,
    pub faces: Faces,
    pub material: MaterialVariant,
}

/// The slots of one batch.
struct Batch {
    key: BatchKey,
    slots: Vec<u32>,
}

/// What the list knows about a slot between frames.
#[derive(Clone, Copy, Debug)]
struct SlotState {
    batch: u32,
    index_in_batch: u32,
    min: DVec3,
    max: DVec3,
    visible: bool,
    light_mesh: bool,
    /// Brightest channel of `k_a + k_d + k_s` (0 for unlit draws).
    brightness: f64,
    /// Lights its mask lets through.
    lights: u32,
}

/// One instanced draw of the last frame.
pub(crate) struct DrawCall {
    pub mesh: MeshKey,
    /// The page of the object buffer its instances are in (their indices are into that page).
    pub page: u32,
    pub instances: Range<u32>,
    pub pipeline: PipelineKey,
}

/// The visible instances (indices into their batch's page), batch by batch, and what they add up to.
pub(crate) struct Listed {
    pub instances: Vec<u32>,
    pub triangles: u64,
    pub visible: u32,
    pub total: u32,
    pub light_evaluations: u64,
}

#[derive(Default)]
pub(crate) struct DrawList {
    slots: Vec<Option<SlotState>>,
    batches: Vec<Batch>,
    batch_of: HashMap<BatchKey, u32>,
    calls: Vec<DrawCall>,
    reach: Vec<LightReach>,
    brightest: f64,
    frustum: Option<Frustum>,
    camera_position: DVec3,
    /// Objects one page of the object buffer holds.
    objects_per_page: u32,
    /// Something the calls depend on changed (a slot's batch, visibility or lights).
    calls_dirty: bool,
}

impl DrawList {
    /// A list for an object buffer of pages of `objects_per_page` objects.
    pub(crate) fn new(objects_per_page: usize) -> Self {
        let objects_per_page = u32::try_from(objects_per_page).unwrap_or(u32::MAX);
        Self { calls_dirty: true, objects_per_page, ..Self::default() }
    }

    /// The draw calls of the last [`DrawList::list`].
    pub(crate) fn calls(&self) -> &[DrawCall] {
        &self.calls
    }

    /// Makes the next frame list its calls again (something they depend on changed outside the list).
    pub(crate) fn mark_calls_dirty(&mut self) {
        self.calls_dirty = true;
    }

    /// Whether the calls must be listed again; the next call says `false` until something changes.
    pub(crate) fn take_calls_dirty(&mut self) -> bool {
        std::mem::take(&mut self.calls_dirty)
    }

    /// Makes room for `count` slots.
    pub(crate) fn ensure_slots(&mut self, count: usize) {
        if self.slots.len() < count {
            self.slots.resize(count, None);
        }
    }

    /// The view the visibility test uses (`None`: no frustum culling).
    pub(crate) fn set_view(&mut self, frustum: Option<Frustum>, camera_position: DVec3) {
        self.frustum = frustum;
        self.camera_position = camera_position;
    }

    pub(crate) fn brightest(&self) -> f64 {
        self.brightest
    }

    /// New lights (or a new brightest material): every mask must be recomputed after this.
    pub(crate) fn set_lights(&mut self, lights: &[LightView], brightest: f64) {
        self.brightest = brightest;
        self.reach = light_reaches(lights);
        self.calls_dirty = true;
    }

    /// The brightest material once this frame's changes are in: recomputed over every slot only
    /// when a changed slot was or becomes the brightest.
    pub(crate) fn brightest_after(&self, items: &[Option<DrawItem>], dirty: &[u32]) -> f64 {
        let mut needs_scan = false;
        let mut brightest = self.brightest;
        for &slot in dirty {
            let old = self.slots.get(slot as usize).copied().flatten().map_or(0.0, |s| s.brightness);
            let new = items.get(slot as usize).and_then(Option::as_ref).map_or(0.0, brightness);
            if new > brightest {
                brightest = new;
            } else if old >= self.brightest && new < old {
                needs_scan = true;
            }
        }
        if needs_scan { items.iter().flatten().map(brightness).fold(0.0, f64::max) } else { brightest }
    }

    /// Recomputes one slot's bounds, batch and light mask; returns the mask, or `None` for an
    /// empty slot.
    pub(crate) fn update_slot(
        &mut self,
        slot: u32,
        item: Option<&DrawItem>,
        meshes: &HashMap<MeshKey, GpuMesh>,
        light_range_scale: f64,
    ) -> Option<[u32; 8]> {
        let index = slot as usize;
        let old = self.slots[index];
        let Some(item) = item else {
            if let Some(old) = old {
                self.leave_batch(slot, old);
                self.calls_dirty = true;
            }
            self.slots[index] = None;
            return None;
        };
        let mesh = &meshes[&item.mesh];
        let (min, max) = world_bounds(&item.world_from_local, mesh.bounds.0, mesh.bounds.1);
        let mirrored = item.world_from_local.matrix3.determinant() < 0.0;
        let material = match item.shading {
            DrawShading::Phong { specular, texture, .. } => {
                MaterialVariant { specular: specular.max_element() > 0.0, texture: texture.is_some() }
            }
            DrawShading::Unlit { .. } => MaterialVariant { specular: false, texture: false },
        };
        let page = slot / self.objects_per_page;
        let key = BatchKey { mesh: item.mesh.clone(), page, faces: Faces::for_draw(mesh.closed, mirrored), material };
        let unlit = matches!(item.shading, DrawShading::Unlit { .. });
        let mask = if unlit {
            [0; 8]
        } else {
            light_mask(&self.reach, self.brightest, HALF_STEP_LINEAR * light_range_scale, min, max)
        };
        let batch = if let Some(&b) = self.batch_of.get(&key) {
            b
        } else {
            self.batches.push(Batch { key: key.clone(), slots: Vec::new() });
            let b = (self.batches.len() - 1) as u32;
            self.batch_of.insert(key, b);
            b
        };
        let mut state = SlotState {
            batch,
            index_in_batch: 0,
            min,
            max,
            visible: old.is_some_and(|o| o.visible),
            light_mesh: item.mesh.is_light_mesh(),
            brightness: brightness(item),
            lights: mask.iter().map(|w| w.count_ones()).sum::<u32>() + self.reach.len().saturating_sub(256) as u32,
        };
        if old.is_none_or(|o| o.batch != batch || o.lights != state.lights) {
            self.calls_dirty = true;
        }
        match old {
            Some(old) if old.batch == batch => state.index_in_batch = old.index_in_batch,
            _ => {
                if let Some(old) = old {
                    self.leave_batch(slot, old);
                }
                let members = &mut self.batches[batch as usize].slots;
                state.index_in_batch = members.len() as u32;
                members.push(slot);
            }
        }
        self.slots[index] = Some(state);
        Some(mask)
    }

    fn leave_batch(&mut self, slot: u32, state: SlotState) {
        let members = &mut self.batches[state.batch as usize].slots;
        let at = state.index_in_batch as usize;
        debug_assert_eq!(members[at], slot);
        members.swap_remove(at);
        if let Some(&moved) = members.get(at)
            && let Some(s) = self.slots[moved as usize].as_mut()
        {
            s.index_in_batch = at as u32;
        }
    }

    /// Tests `slots` (every slot when `None`) against the view.
    pub(crate) fn update_visibility(&mut self, slots: Option<&[u32]>, show_light_meshes: bool) {
        match slots {
            Some(slots) => {
                for &slot in slots {
                    self.update_slot_visibility(slot as usize, show_light_meshes);
                }
            }
            None => {
                for slot in 0..self.slots.len() {
                    self.update_slot_visibility(slot, show_light_meshes);
                }
            }
        }
    }

    fn update_slot_visibility(&mut self, slot: usize, show_light_meshes: bool) {
        let frustum = self.frustum;
        let camera = self.camera_position;
        if let Some(Some(state)) = self.slots.get_mut(slot) {
            let visible = (show_light_meshes || !state.light_mesh)
                && frustum.is_none_or(|f| f.intersects(state.min - camera, state.max - camera));
            if visible != state.visible {
                state.visible = visible;
                self.calls_dirty = true;
            }
        }
    }

    /// Lists the visible slots batch by batch and makes one draw call per batch with any, its
    /// pipeline from `pipeline`.
    pub(crate) fn list(
        &mut self,
        meshes: &HashMap<MeshKey, GpuMesh>,
        capacity: usize,
        pipeline: impl Fn(&BatchKey) -> PipelineKey,
    ) -> Listed {
        let mut instances: Vec<u32> = Vec::with_capacity(capacity);
        self.calls.clear();
        let mut triangles = 0u64;
        let mut light_evaluations = 0u64;
        for batch in &self.batches {
            let start = instances.len() as u32;
            for &slot in &batch.slots {
                if let Some(state) = self.slots[slot as usize].filter(|s| s.visible) {
                    instances.push(slot % self.objects_per_page);
                    light_evaluations += u64::from(state.lights);
                }
            }
            let end = instances.len() as u32;
            if end > start {
                triangles += u64::from(end - start) * u64::from(meshes[&batch.key.mesh].index_count / 3);
                self.calls.push(DrawCall {
                    mesh: batch.key.mesh.clone(),
                    page: batch.key.page,
                    instances: start..end,
                    pipeline: pipeline(&batch.key),
                });
            }
        }
        Listed {
            visible: instances.len() as u32,
            total: self.slots.iter().flatten().count() as u32,
            instances,
            triangles,
            light_evaluations,
        }
    }
}

/// Brightest channel of `k_a + k_d + k_s`: what the light ranges are computed for.
/// The light mask the GPU gives draw `draw` of `view` (bit `i` set where light `i`, of the first
/// 256, is evaluated; lights past 256 always are), with the default light range; `None` for an
/// unlit draw. The same rule as [`DrawList::update_slot`], for `lantern probe`.
pub fn light_mask_of_draw(view: &SceneView, draw: usize) -> Option<[u32; 8]> {
    let item = view.draws.get(draw)?;
    if matches!(item.shading, DrawShading::Unlit { .. }) {
        return None;
    }
    let (lo, hi) = view.meshes[&item.mesh].bounds()?;
    let (min, max) = world_bounds(&item.world_from_local, lo.as_dvec3(), hi.as_dvec3());
    let brightest = view.draws.iter().map(brightness).fold(0.0, f64::max);
    let scale = super::settings::RenderSettings::default().light_range_scale;
    Some(light_mask(&light_reaches(&view.lights), brightest, HALF_STEP_LINEAR * scale, min, max))
}

fn brightness(item: &DrawItem) -> f64 {
    match item.shading {
        DrawShading::Phong { ambient, diffuse, specular, .. } => (ambient + diffuse + specular).max_element(),
        DrawShading::Unlit { .. } => 0.0,
    }
}
