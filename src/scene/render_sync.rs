//! What renderers draw, kept between frames and updated from change detection: one slot per
//! drawn mesh (objects and light meshes), written only when its entity's world transform, mesh
//! or material changed, and the light list, rebuilt only when a light changed.
//!
//! Every slot write goes into a change log; each consumer (the GPU renderer, the editor's redraw
//! check) keeps its own [`SlotCursor`] into it and reads what changed since, so any number of
//! them can follow the same slots. The GPU renderer uploads exactly the slots written since its
//! cursor, so a static scene costs nothing.
//! The one-shot view (`SceneView::extract`, in `view.rs`) is built from the same slots, so both
//! paths agree on what is drawn.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::DVec3;

use super::components::{
    CastsNoShadows, EntityId, GlobalTransform, Hidden, Light, LightKind, MeshComponent, PhongMaterial,
};
use super::draw::{DrawItem, DrawShading, DrawTexture, LightView, PLACEHOLDER_COLOR};
use crate::assets::library::{MeshKey, MeshLibrary};
use crate::assets::mesh::MeshData;
use crate::assets::texture::TextureData;

/// Which draw of an entity a slot holds: its mesh, or the mesh that shows its light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DrawPart {
    Mesh,
    LightMesh,
}

/// Where a consumer has read [`DrawSlots`]' change log up to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotCursor {
    /// Which `DrawSlots` it reads (a replaced scene has new slots).
    instance: u64,
    /// Writes seen.
    generation: u64,
}

/// What changed since a cursor.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SlotChanges {
    /// Everything: the cursor is from other slots, or older than the log keeps.
    All,
    /// These slots, each once, in increasing order.
    Slots(Vec<u32>),
}

static NEXT_INSTANCE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// The draws and lights of a scene, slot by slot.
#[derive(Resource)]
pub struct DrawSlots {
    slot_of: HashMap<(Entity, DrawPart), u32>,
    free: Vec<u32>,
    /// The draw in each slot; `None` for a free slot.
    pub items: Vec<Option<DrawItem>>,
    /// Slots written, in order (may repeat): `log[i]` is write number `log_start + i`.
    log: Vec<u32>,
    log_start: u64,
    instance: u64,
    /// Every texture a draw has used; [`DrawTexture::index`] points here.
    pub textures: Vec<Arc<TextureData>>,
    /// Texture index by the address of its data (compared, never dereferenced).
    texture_index: HashMap<usize, u32>,
    /// The mesh data of every mesh key in use.
    pub meshes: HashMap<MeshKey, Arc<MeshData>>,
    /// The local box of each mesh in `meshes`, found once when it was added (none when empty),
    /// for the editor's selection boxes and picking.
    local_bounds: HashMap<MeshKey, (DVec3, DVec3)>,
    /// Lights in entity-id order.
    pub lights: Vec<LightView>,
    /// The entity id of each of `lights`.
    pub light_ids: Vec<u64>,
    /// Bumped whenever `lights` changes.
    pub lights_generation: u64,
}

impl Default for DrawSlots {
    fn default() -> Self {
        Self {
            slot_of: HashMap::new(),
            free: Vec::new(),
            items: Vec::new(),
            log: Vec::new(),
            log_start: 0,
            instance: NEXT_INSTANCE.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            textures: Vec::new(),
            texture_index: HashMap::new(),
            meshes: HashMap::new(),
            local_bounds: HashMap::new(),
            lights: Vec::new(),
            light_ids: Vec::new(),
            lights_generation: 0,
        }
    }
}

impl DrawSlots {
    /// A cursor at the newest write: reading from it later gives what was written after now.
    pub fn cursor(&self) -> SlotCursor {
        SlotCursor { instance: self.instance, generation: self.log_start + self.log.len() as u64 }
    }

    /// The slots written after `cursor` (`None`: a consumer that has seen nothing).
    pub fn changes_since(&self, cursor: Option<SlotCursor>) -> SlotChanges {
        match cursor {
            Some(c) if c.instance == self.instance && c.generation >= self.log_start => {
                let from = ((c.generation - self.log_start) as usize).min(self.log.len());
                let mut slots = self.log[from..].to_vec();
                slots.sort_unstable();
                slots.dedup();
                SlotChanges::Slots(slots)
            }
            _ => SlotChanges::All,
        }
    }

    /// Whether any slot was written after `cursor`.
    pub fn changed_since(&self, cursor: Option<SlotCursor>) -> bool {
        cursor != Some(self.cursor())
    }

    /// Whether `cursor` reads these slots (not ones of a replaced scene).
    pub fn is_same_instance(&self, cursor: SlotCursor) -> bool {
        cursor.instance == self.instance
    }

    fn logged(&mut self, slot: u32) {
        self.log.push(slot);
        // The log holds at most about twice the slots: a consumer further behind reads everything.
        if self.log.len() > (2 * self.items.len()).max(4096) {
            self.log_start += self.log.len() as u64;
            self.log.clear();
        }
    }

    /// Number of slots (used and free).
    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    fn set(&mut self, key: (Entity, DrawPart), item: DrawItem) {
        let slot = if let Some(&slot) = self.slot_of.get(&key) {
            slot
        } else {
            let slot = self.free.pop().unwrap_or_else(|| {
                self.items.push(None);
                (self.items.len() - 1) as u32
            });
            self.slot_of.insert(key, slot);
            slot
        };
        self.items[slot as usize] = Some(item);
        self.logged(slot);
    }

    fn contains(&self, key: (Entity, DrawPart)) -> bool {
        self.slot_of.contains_key(&key)
    }

    fn clear(&mut self, key: (Entity, DrawPart)) {
        if let Some(slot) = self.slot_of.remove(&key) {
            self.items[slot as usize] = None;
            self.free.push(slot);
            self.logged(slot);
        }
    }

    fn texture(&mut self, texture: &Arc<TextureData>) -> u32 {
        let key = Arc::as_ptr(texture) as usize;
        if let Some(&index) = self.texture_index.get(&key) {
            return index;
        }
        let index = self.textures.len() as u32;
        self.textures.push(texture.clone());
        self.texture_index.insert(key, index);
        index
    }

    fn mesh(&mut self, key: &MeshKey, library: &mut MeshLibrary) {
        if !self.meshes.contains_key(key) {
            let mesh = library.get_or_build(key);
            if let Some((lo, hi)) = mesh.bounds() {
                self.local_bounds.insert(key.clone(), (lo.as_dvec3(), hi.as_dvec3()));
            }
            self.meshes.insert(key.clone(), mesh);
        }
    }

    /// The smallest box in the mesh's local frame holding every vertex of `key`'s mesh; `None`
    /// for an empty mesh or one no slot uses.
    pub fn local_bounds(&self, key: &MeshKey) -> Option<(DVec3, DVec3)> {
        self.local_bounds.get(key).copied()
    }
}

/// How an entity's mesh is shaded.
fn shading(slots: &mut DrawSlots, mesh: &MeshKey, material: Option<&PhongMaterial>) -> DrawShading {
    if *mesh == MeshKey::Placeholder {
        return DrawShading::Unlit { color: PLACEHOLDER_COLOR };
    }
    let default = PhongMaterial::default();
    let m = material.unwrap_or(&default);
    let texture = m.diffuse_texture.as_ref().map(|binding| DrawTexture {
        index: slots.texture(&binding.texture),
        sampler: binding.sampler,
        uv_transform: binding.uv_transform,
    });
    DrawShading::Phong {
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        shininess: m.shininess,
        emissive: m.emissive,
        texture,
    }
}

/// The light in world space.
pub fn light_view(global: &GlobalTransform, light: &Light) -> LightView {
    let direction = global.0.transform_vector3(Light::FORWARD_LOCAL).try_normalize().unwrap_or(Light::FORWARD_LOCAL);
    let a = light.attenuation;
    LightView {
        kind: light.kind,
        color: light.radiance(),
        constant: a.constant,
        linear: a.linear,
        quadratic: a.quadratic,
        position: global.0.translation,
        direction,
        shadows: light.shadows,
    }
}

/// The mesh drawn at a light.
pub fn light_mesh(kind: LightKind) -> MeshKey {
    match kind {
        LightKind::Directional => MeshKey::LightDirectional,
        LightKind::Point => MeshKey::LightPoint,
        LightKind::Spot { .. } => MeshKey::LightSpot,
    }
}

type ChangedMesh =
    Or<(Changed<GlobalTransform>, Changed<MeshComponent>, Changed<PhongMaterial>, Changed<CastsNoShadows>)>;
/// What a mesh's draw is made from.
type MeshRow = (
    Entity,
    &'static EntityId,
    &'static GlobalTransform,
    &'static MeshComponent,
    Option<&'static PhongMaterial>,
    Has<CastsNoShadows>,
);
type ChangedLight = Or<(Changed<GlobalTransform>, Changed<Light>)>;
type ChangedVisibility = Or<(Changed<Hidden>, Changed<ChildOf>)>;

/// What says where visibility may have changed: the hierarchy, and entities hidden, shown or
/// moved in it.
type VisibilityParams<'w, 's> = (
    Hierarchy<'w, 's>,
    Query<'w, 's, &'static Children>,
    Query<'w, 's, Entity, ChangedVisibility>,
    RemovedComponents<'w, 's, Hidden>,
    RemovedComponents<'w, 's, ChildOf>,
);

/// What decides whether an entity is shown: its parent and its own [`Hidden`].
type Hierarchy<'w, 's> = Query<'w, 's, (Option<&'static ChildOf>, Has<Hidden>)>;

/// Whether an entity or one of its ancestors is [`Hidden`], remembered for every entity on the
/// paths walked, so that a frame asking of every entity in a chain 20,000 deep walks it once.
struct HiddenMemo<'a, 'w, 's> {
    hierarchy: &'a Hierarchy<'w, 's>,
    known: std::cell::RefCell<HashMap<Entity, bool>>,
}

impl<'a, 'w, 's> HiddenMemo<'a, 'w, 's> {
    fn new(hierarchy: &'a Hierarchy<'w, 's>) -> Self {
        Self { hierarchy, known: std::cell::RefCell::new(HashMap::new()) }
    }

    fn is_hidden(&self, entity: Entity) -> bool {
        let mut known = self.known.borrow_mut();
        let mut path = Vec::new();
        let mut at = Some(entity);
        let mut hidden = false;
        while let Some(e) = at {
            if let Some(&k) = known.get(&e) {
                hidden = k;
                break;
            }
            let Ok((parent, own)) = self.hierarchy.get(e) else { break };
            path.push(e);
            if own {
                hidden = true;
                break;
            }
            at = parent.map(ChildOf::parent);
        }
        for e in path {
            known.insert(e, hidden);
        }
        hidden
    }
}

/// `starts` and every entity below them.
fn with_subtrees(
    mut stack: Vec<Entity>,
    children: &Query<'_, '_, &'static Children>,
) -> std::collections::HashSet<Entity> {
    let mut all = std::collections::HashSet::new();
    while let Some(entity) = stack.pop() {
        if all.insert(entity)
            && let Ok(kids) = children.get(entity)
        {
            stack.extend(kids.iter());
        }
    }
    all
}

/// Brings [`DrawSlots`] up to date with what changed since it last ran.
///
/// Hiding or showing an entity, or moving it in the hierarchy, rechecks which entities are
/// shown; only the slots whose visibility changed are written.
#[expect(clippy::too_many_arguments, reason = "a system: each query is one kind of change")]
pub fn sync_draws(
    meshes: Query<MeshRow, ChangedMesh>,
    all_meshes: Query<MeshRow>,
    mut removed_meshes: RemovedComponents<MeshComponent>,
    (mut removed_materials, mut removed_no_shadows): (
        RemovedComponents<PhongMaterial>,
        RemovedComponents<CastsNoShadows>,
    ),
    lights: Query<(Entity, &EntityId, &GlobalTransform, &Light)>,
    changed_lights: Query<(Entity, &EntityId, &GlobalTransform, &Light), ChangedLight>,
    mut removed_lights: RemovedComponents<Light>,
    (hierarchy, children, visibility_changed, mut removed_hidden, mut removed_parents): VisibilityParams,
    mut library: ResMut<MeshLibrary>,
    (mut slots, solo): (ResMut<DrawSlots>, Res<crate::scene::components::SoloLight>),
) {
    let slots = &mut *slots;
    let hidden = HiddenMemo::new(&hierarchy);
    // Below an entity hidden, shown or moved in the hierarchy, what is shown may have changed:
    // those subtrees are rechecked, and nothing else.
    let mut starts: Vec<Entity> = visibility_changed.iter().collect();
    starts.extend(removed_hidden.read().chain(removed_parents.read()));
    let rechecked = with_subtrees(starts, &children);
    for entity in removed_meshes.read() {
        if !all_meshes.contains(entity) {
            slots.clear((entity, DrawPart::Mesh));
        }
    }
    let mut write_mesh = |slots: &mut DrawSlots,
                          (entity, id, global, mesh, material, no_shadows): (
        Entity,
        &EntityId,
        &GlobalTransform,
        &MeshComponent,
        Option<&PhongMaterial>,
        bool,
    )| {
        if hidden.is_hidden(entity) {
            slots.clear((entity, DrawPart::Mesh));
            return;
        }
        slots.mesh(&mesh.0, &mut library);
        let shading = shading(slots, &mesh.0, material);
        let casts_shadows = !no_shadows && matches!(shading, DrawShading::Phong { .. });
        let item =
            DrawItem { mesh: mesh.0.clone(), world_from_local: global.0, shading, entity_id: id.0, casts_shadows };
        slots.set((entity, DrawPart::Mesh), item);
    };
    for row in rechecked.iter().filter_map(|e| all_meshes.get(*e).ok()) {
        let shown = slots.contains((row.0, DrawPart::Mesh));
        if shown == hidden.is_hidden(row.0) || meshes.contains(row.0) {
            write_mesh(slots, row);
        }
    }
    for row in &meshes {
        if !rechecked.contains(&row.0) {
            write_mesh(slots, row);
        }
    }
    for entity in removed_materials.read().chain(removed_no_shadows.read()) {
        if let Ok(row) = all_meshes.get(entity) {
            write_mesh(slots, row);
        }
    }

    let mut lights_changed = solo.is_changed();
    for entity in removed_lights.read() {
        if !lights.contains(entity) {
            slots.clear((entity, DrawPart::LightMesh));
            lights_changed = true;
        }
    }
    let mut write_light =
        |slots: &mut DrawSlots, (entity, id, global, light): (Entity, &EntityId, &GlobalTransform, &Light)| {
            if hidden.is_hidden(entity) {
                slots.clear((entity, DrawPart::LightMesh));
                return;
            }
            let mesh = light_mesh(light.kind);
            slots.mesh(&mesh, &mut library);
            let item = DrawItem {
                mesh,
                world_from_local: global.0,
                shading: DrawShading::Unlit { color: light.color },
                entity_id: id.0,
                casts_shadows: false,
            };
            slots.set((entity, DrawPart::LightMesh), item);
        };
    for row in rechecked.iter().filter_map(|e| lights.get(*e).ok()) {
        // A light below a change in visibility: the light list is made again.
        lights_changed = true;
        let shown = slots.contains((row.0, DrawPart::LightMesh));
        if shown == hidden.is_hidden(row.0) || changed_lights.contains(row.0) {
            write_light(slots, row);
        }
    }
    for row in &changed_lights {
        lights_changed = true;
        if !rechecked.contains(&row.0) {
            write_light(slots, row);
        }
    }
    if lights_changed {
        let mut all: Vec<(u64, LightView)> = lights
            .iter()
            .filter(|(entity, id, _, light)| {
                !hidden.is_hidden(*entity) && !light.muted && solo.0.is_none_or(|s| s == id.0)
            })
            .map(|(_, id, g, l)| (id.0, light_view(g, l)))
            .collect();
        all.sort_by_key(|(id, _)| *id);
        slots.light_ids = all.iter().map(|(id, _)| *id).collect();
        slots.lights = all.into_iter().map(|(_, l)| l).collect();
        slots.lights_generation += 1;
    }
}
