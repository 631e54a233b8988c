//! Edits: the one way the editor changes a scene. Panels, menus, shortcuts, the gizmo and the
//! tests build an [`Edit`] and hand it to `Document::apply`; the document
//! lowers it to [`Op`]s, applies them to the live world and keeps each op's inverse for undo.
//!
//! An op changes only the entities it names, so undo and redo cost what the step changed: the
//! renderer sees change detection on those entities alone. No egui and no wgpu here.

use std::path::PathBuf;
use std::sync::Arc;

use bevy_ecs::prelude::{ChildOf, Children, Entity, World};
use glam::{DAffine3, DVec3};

use crate::assets::library::MeshKey;
use crate::import::Model;
use crate::scene::SceneSettings;
use crate::scene::components::{
    Attenuation, Camera, CastsNoShadows, EntityId, GlobalTransform, Hidden, Light, LightKind, MeshComponent, Name,
    PhongMaterial, Projection, Transform,
};
use crate::scene::file::{CutoffDeg, Finite, FovDeg, NonNegative, Positive, SceneFile};
use crate::scene::model::{ModelNodeOf, ModelRoot};

/// What "Create" makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NewEntity {
    Primitive(crate::scene::mesh_ref::Shape),
    Light(LightKind),
    Camera,
    Empty,
}

impl NewEntity {
    /// Every kind the Create menu offers, with its label.
    pub const ALL: [(&'static str, NewEntity); 11] = {
        use crate::scene::mesh_ref::{DEFAULT_SEGMENTS, Shape};
        [
            ("Plane", NewEntity::Primitive(Shape::Plane)),
            ("Cube", NewEntity::Primitive(Shape::Cube)),
            ("Sphere", NewEntity::Primitive(Shape::Sphere { segments: DEFAULT_SEGMENTS })),
            ("Cylinder", NewEntity::Primitive(Shape::Cylinder { segments: DEFAULT_SEGMENTS })),
            ("Cone", NewEntity::Primitive(Shape::Cone { segments: DEFAULT_SEGMENTS })),
            ("Arrow", NewEntity::Primitive(Shape::Arrow { segments: DEFAULT_SEGMENTS })),
            ("Directional light", NewEntity::Light(LightKind::Directional)),
            ("Point light", NewEntity::Light(LightKind::Point)),
            ("Spot light", NewEntity::Light(LightKind::Spot { cutoff_deg: 30.0, exponent: 2.0 })),
            ("Camera", NewEntity::Camera),
            ("Empty", NewEntity::Empty),
        ]
    };

    /// The name a new entity of this kind gets (numbered when taken).
    pub fn base_name(self) -> &'static str {
        use crate::scene::mesh_ref::Shape;
        match self {
            NewEntity::Primitive(Shape::Plane) => "Plane",
            NewEntity::Primitive(Shape::Cube) => "Cube",
            NewEntity::Primitive(Shape::Sphere { .. }) => "Sphere",
            NewEntity::Primitive(Shape::Cylinder { .. }) => "Cylinder",
            NewEntity::Primitive(Shape::Cone { .. }) => "Cone",
            NewEntity::Primitive(Shape::Arrow { .. }) => "Arrow",
            NewEntity::Light(LightKind::Directional) => "Directional light",
            NewEntity::Light(LightKind::Point) => "Point light",
            NewEntity::Light(LightKind::Spot { .. }) => "Spot light",
            NewEntity::Camera => "Camera",
            NewEntity::Empty => "Empty",
        }
    }
}

/// One value of one entity that an edit sets.
#[derive(Clone, Debug, PartialEq)]
pub enum Property {
    /// The local transform (relative to the parent).
    Transform(Transform),
    Material(Box<PhongMaterial>),
    Light(Light),
    Camera(Camera),
    /// The name; empty removes it.
    Name(String),
    Hidden(bool),
    /// Whether the entity's mesh casts shadows (false: [`CastsNoShadows`]).
    CastsShadows(bool),
    /// A model root's file, as the scene file writes it (relative to the scene's folder): the
    /// model already loaded stays (the file was copied, not changed).
    ModelPath(String),
}

impl Property {
    /// Which component it sets: two sets of the same kind on one entity replace each other.
    fn kind(&self) -> u8 {
        match self {
            Property::Transform(_) => 0,
            Property::Material(_) => 1,
            Property::Light(_) => 2,
            Property::Camera(_) => 3,
            Property::Name(_) => 4,
            Property::Hidden(_) => 5,
            Property::ModelPath(_) => 6,
            Property::CastsShadows(_) => 7,
        }
    }

    /// The value under the scene's rule for small numbers (`elements::MIN_MAGNITUDE`: a magnitude
    /// below 1e-15 is 0), as a scene file reads it, so the live scene and its saved file agree.
    /// Rotations are left as they are (a quaternion is scaled to unit length, never flushed).
    #[must_use]
    pub fn normalized(self) -> Self {
        use crate::elements::{flush_tiny as f, flush_tiny_vec as v};
        match self {
            Property::Transform(t) => Property::Transform(normalized_transform(t)),
            Property::Material(mut m) => {
                (m.ambient, m.diffuse, m.specular, m.emissive) =
                    (v(m.ambient), v(m.diffuse), v(m.specular), v(m.emissive));
                m.shininess = f(m.shininess);
                Property::Material(m)
            }
            Property::Light(mut l) => {
                (l.color, l.intensity) = (v(l.color), f(l.intensity));
                let a = &mut l.attenuation;
                (a.constant, a.linear, a.quadratic) = (f(a.constant), f(a.linear), f(a.quadratic));
                if let LightKind::Spot { cutoff_deg, exponent } = &mut l.kind {
                    (*cutoff_deg, *exponent) = (f(*cutoff_deg), f(*exponent));
                }
                Property::Light(l)
            }
            Property::Camera(Camera { projection }) => Property::Camera(Camera {
                projection: match projection {
                    Projection::Perspective { fov_y_deg, near } => {
                        Projection::Perspective { fov_y_deg: f(fov_y_deg), near: f(near) }
                    }
                    Projection::Orthographic { height, near, far } => {
                        Projection::Orthographic { height: f(height), near: f(near), far: f(far) }
                    }
                },
            }),
            other => other,
        }
    }

    /// Checks the value with the scene file's own rules, so no edit makes a file that would not load.
    pub fn check(&self) -> Result<(), String> {
        match self {
            Property::Transform(t) => {
                let q = t.rotation;
                for v in t.translation.to_array().into_iter().chain(t.scale.to_array()).chain([q.x, q.y, q.z, q.w]) {
                    Finite::try_from(v)?;
                }
                let q = t.rotation;
                if crate::scene::file::unit_quaternion(q.x, q.y, q.z, q.w).is_none() {
                    return Err("the rotation is a zero quaternion".into());
                }
                Ok(())
            }
            Property::Material(m) => {
                for c in [m.ambient, m.diffuse, m.specular, m.emissive] {
                    check_color(c)?;
                }
                NonNegative::try_from(m.shininess).map(|_| ())
            }
            Property::Light(l) => {
                check_color(l.color)?;
                NonNegative::try_from(l.intensity)?;
                if let Some(problem) = crate::elements::radiance_problem(l.radiance()) {
                    return Err(problem);
                }
                if l.kind != LightKind::Directional {
                    check_attenuation(l.attenuation)?;
                }
                if let LightKind::Spot { cutoff_deg, exponent } = l.kind {
                    CutoffDeg::try_from(cutoff_deg)?;
                    NonNegative::try_from(exponent)?;
                }
                Ok(())
            }
            Property::Camera(c) => match c.projection {
                Projection::Perspective { fov_y_deg, near } => {
                    FovDeg::try_from(fov_y_deg)?;
                    Positive::try_from(near).map(|_| ())
                }
                Projection::Orthographic { height, near, far } => {
                    Positive::try_from(height)?;
                    Finite::try_from(near)?;
                    Finite::try_from(far)?;
                    if far > near {
                        Ok(())
                    } else {
                        Err(format!("expected finite near < far, found near {near} and far {far}"))
                    }
                }
            },
            Property::Name(_) | Property::Hidden(_) | Property::CastsShadows(_) => Ok(()),
            Property::ModelPath(p) => {
                if p.trim().is_empty() {
                    Err("expected a model file's path, found an empty one".into())
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Heap bytes it holds beyond its own size (for the history's budget).
    fn heap_bytes(&self) -> usize {
        match self {
            Property::Material(_) => size_of::<PhongMaterial>(),
            Property::Name(n) | Property::ModelPath(n) => n.capacity(),
            _ => 0,
        }
    }
}

/// A colour or reflectance: finite and >= 0 in every channel.
pub fn check_color(v: DVec3) -> Result<DVec3, String> {
    for c in v.to_array() {
        NonNegative::try_from(c)?;
    }
    Ok(v)
}

/// Attenuation terms: each finite and >= 0, not all zero (that would be infinitely bright).
pub fn check_attenuation(a: Attenuation) -> Result<Attenuation, String> {
    for v in [a.constant, a.linear, a.quadratic] {
        NonNegative::try_from(v)?;
    }
    if a.constant == 0.0 && a.linear == 0.0 && a.quadratic == 0.0 {
        return Err("the three terms cannot all be 0 (the light would be infinitely bright)".into());
    }
    Ok(a)
}

/// A change the user asks for. `Document::apply` turns each into one undo
/// step (or none, when it changes nothing).
#[derive(Clone, Debug)]
pub enum Edit {
    /// Sets one value of one entity ("Move Cube", "Rename Cube to Box").
    Set { id: u64, value: Property },
    /// Sets values of several entities as one step ("Move 3 entities").
    SetMany(Vec<(u64, Property)>),
    /// Names the camera renders use (`None`: the first camera).
    SetActiveCamera(Option<String>),
    /// Sets the scene's shadow technique and quality.
    SetShadowSettings(crate::scene::ShadowSettings),
    /// Makes a new entity at a world position and selects it; with `aim_at`, turned so that its
    /// -Z (a light's direction, a camera's view) points at that world point.
    Create { kind: NewEntity, position: DVec3, aim_at: Option<DVec3> },
    /// Adds an imported model (already loaded, off the UI thread) as a new root, and selects it.
    AddModel { path: PathBuf, model: Arc<Model>, position: DVec3 },
    /// Deletes entities and everything below them.
    Delete(Vec<u64>),
    /// Copies entities (with what is below them) and pastes the copies, offset by `offset`.
    Duplicate { ids: Vec<u64>, offset: DVec3 },
    /// Pastes copied entities with fresh ids and names, offset by `offset` in their parent's frame.
    Paste { clipboard: Clipboard, offset: DVec3 },
    /// Moves entities under `parent` (or to the top level), keeping where they are in the world.
    Reparent { ids: Vec<u64>, parent: Option<u64> },
    /// Replaces the whole scene (recovering an autosave), as one step.
    ReplaceScene(Box<SceneFile>),
}

/// An entity's scene data, as the undo history and the clipboard keep it: every component the
/// scene file is made from, with the parent by id.
#[derive(Clone, Debug, PartialEq)]
pub struct EntityRecord {
    pub id: u64,
    pub parent: Option<u64>,
    pub name: Option<String>,
    pub transform: Transform,
    pub mesh: Option<MeshKey>,
    pub material: Option<PhongMaterial>,
    pub light: Option<Light>,
    pub camera: Option<Camera>,
    pub hidden: bool,
    pub casts_no_shadows: bool,
    pub model_root: Option<ModelRoot>,
    pub model_node: Option<ModelNodeOf>,
}

impl EntityRecord {
    /// The record under the scene's rule for small numbers (see [`Property::normalized`]).
    #[must_use]
    pub fn normalized(mut self) -> Self {
        self.transform = normalized_transform(self.transform);
        if let Some(m) = self.material.take()
            && let Property::Material(m) = Property::Material(Box::new(m)).normalized()
        {
            self.material = Some(*m);
        }
        if let Some(l) = self.light.take()
            && let Property::Light(l) = Property::Light(l).normalized()
        {
            self.light = Some(l);
        }
        if let Some(c) = self.camera.take()
            && let Property::Camera(c) = Property::Camera(c).normalized()
        {
            self.camera = Some(c);
        }
        self
    }

    /// A record with only an id, a name and a transform.
    pub fn new(id: u64, name: &str, transform: Transform) -> Self {
        Self {
            id,
            parent: None,
            name: (!name.is_empty()).then(|| name.to_owned()),
            transform,
            mesh: None,
            material: None,
            light: None,
            camera: None,
            hidden: false,
            casts_no_shadows: false,
            model_root: None,
            model_node: None,
        }
    }

    /// The record of `entity` as it is in `world`; `None` when it is not a scene entity.
    pub fn capture(world: &World, entity: Entity) -> Option<Self> {
        let e = world.get_entity(entity).ok()?;
        let id = e.get::<EntityId>()?.0;
        Some(Self {
            id,
            parent: e.get::<ChildOf>().and_then(|c| world.get::<EntityId>(c.parent())).map(|p| p.0),
            name: e.get::<Name>().map(|n| n.0.clone()),
            transform: e.get::<Transform>().copied().unwrap_or_default(),
            mesh: e.get::<MeshComponent>().map(|m| m.0.clone()),
            material: e.get::<PhongMaterial>().cloned(),
            light: e.get::<Light>().copied(),
            camera: e.get::<Camera>().copied(),
            hidden: e.contains::<Hidden>(),
            casts_no_shadows: e.contains::<CastsNoShadows>(),
            model_root: e.get::<ModelRoot>().cloned(),
            model_node: e.get::<ModelNodeOf>().cloned(),
        })
    }

    /// `entity` and everything below it, parents before children.
    pub fn capture_subtree(world: &World, entity: Entity, out: &mut Vec<Self>) {
        let mut stack = vec![entity];
        while let Some(e) = stack.pop() {
            if let Some(record) = Self::capture(world, e) {
                out.push(record);
            }
            if let Some(children) = world.get::<Children>(e) {
                stack.extend(children.iter().rev());
            }
        }
    }

    /// Spawns the entity (its parent, by id, must exist already).
    fn spawn(&self, world: &mut World) -> Entity {
        let parent = self.parent.and_then(|p| crate::scene::components::entity_by_id(world, p));
        let mut e = world.spawn((EntityId(self.id), self.transform, GlobalTransform::default()));
        if let Some(name) = &self.name {
            e.insert(Name(name.clone()));
        }
        if let Some(mesh) = &self.mesh {
            e.insert(MeshComponent(mesh.clone()));
        }
        if let Some(material) = &self.material {
            e.insert(material.clone());
        }
        if let Some(light) = self.light {
            e.insert(light);
        }
        if let Some(camera) = self.camera {
            e.insert(camera);
        }
        if self.hidden {
            e.insert(Hidden);
        }
        if self.casts_no_shadows {
            e.insert(CastsNoShadows);
        }
        if let Some(root) = &self.model_root {
            e.insert(root.clone());
        }
        if let Some(node) = &self.model_node {
            e.insert(node.clone());
        }
        if let Some(parent) = parent {
            e.insert(ChildOf(parent));
        }
        e.id()
    }

    /// Heap bytes it holds (for the history's budget).
    fn heap_bytes(&self) -> usize {
        let strings = self.name.as_ref().map_or(0, String::capacity);
        let root = self.model_root.as_ref().map_or(0, |r| {
            r.path.capacity()
                + r.keys.iter().map(|(k, _)| k.capacity() + size_of::<(String, Option<usize>)>()).sum::<usize>()
        });
        let node =
            self.model_node.as_ref().map_or(0, |n| n.key.capacity() + size_of::<crate::scene::model::NodeBase>());
        size_of::<Self>() + strings + root + node
    }
}

/// Entities copied with Ctrl+C, each with everything below it: pasted with fresh ids.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clipboard {
    pub records: Vec<EntityRecord>,
}

impl Clipboard {
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}

/// A primitive change to the live world. Applying one returns its inverse.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Set {
        id: u64,
        value: Property,
    },
    /// Spawns the records, parents first.
    Spawn(Vec<EntityRecord>),
    /// Despawns the entities and everything below them.
    Despawn(Vec<u64>),
    /// Moves `id` under `parent` with a new local transform.
    Parent {
        id: u64,
        parent: Option<u64>,
        transform: Transform,
    },
    Settings(Box<SceneSettings>),
}

impl Op {
    /// The op under the scene's rule for small numbers (see [`Property::normalized`]), whatever
    /// made its values: a set, a reparent's new local transform, a spawned record's components.
    /// The document runs every op through it, so no step writes what a saved file would not read back.
    #[must_use]
    pub fn normalized(self) -> Self {
        match self {
            Op::Set { id, value } => Op::Set { id, value: value.normalized() },
            Op::Parent { id, parent, transform } => {
                Op::Parent { id, parent, transform: normalized_transform(transform) }
            }
            Op::Spawn(records) => Op::Spawn(records.into_iter().map(EntityRecord::normalized).collect()),
            other @ (Op::Despawn(_) | Op::Settings(_)) => other,
        }
    }

    /// The entity and component a `Set` writes, so a live drag keeps one op per value.
    pub fn set_key(&self) -> Option<(u64, u8)> {
        match self {
            Op::Set { id, value } => Some((*id, value.kind())),
            Op::Settings(_) => Some((u64::MAX, u8::MAX)),
            _ => None,
        }
    }

    /// Heap bytes it holds, its own size included.
    pub fn heap_bytes(&self) -> usize {
        size_of::<Self>()
            + match self {
                Op::Set { value, .. } => value.heap_bytes(),
                Op::Spawn(records) => records.iter().map(EntityRecord::heap_bytes).sum(),
                Op::Despawn(ids) => ids.capacity() * size_of::<u64>(),
                Op::Parent { .. } => 0,
                Op::Settings(_) => size_of::<SceneSettings>(),
            }
    }

    /// Applies the op to `world`; returns the op that undoes it. A refused op changes nothing.
    pub fn apply(self, world: &mut World) -> Result<Op, String> {
        let find = |world: &World, id: u64| {
            crate::scene::components::entity_by_id(world, id).ok_or_else(|| format!("no entity {id}"))
        };
        match self {
            Op::Set { id, value } => {
                let entity = find(world, id)?;
                let old = set(world, entity, id, value)?;
                Ok(Op::Set { id, value: old })
            }
            Op::Spawn(records) => {
                for r in &records {
                    if crate::scene::components::entity_by_id(world, r.id).is_some() {
                        return Err(format!("entity {} exists already", r.id));
                    }
                }
                let ids: std::collections::HashSet<u64> = records.iter().map(|r| r.id).collect();
                let roots =
                    records.iter().filter(|r| r.parent.is_none_or(|p| !ids.contains(&p))).map(|r| r.id).collect();
                for r in &records {
                    r.spawn(world);
                }
                Ok(Op::Despawn(roots))
            }
            Op::Despawn(ids) => {
                let entities: Vec<Entity> = ids.iter().map(|id| find(world, *id)).collect::<Result<_, _>>()?;
                // An entity below another one being deleted goes with it.
                let roots = topmost(world, &entities);
                let mut records = Vec::new();
                for &root in &roots {
                    EntityRecord::capture_subtree(world, root, &mut records);
                }
                for root in roots {
                    world.entity_mut(root).despawn();
                }
                Ok(Op::Spawn(records))
            }
            Op::Parent { id, parent, transform } => {
                let entity = find(world, id)?;
                let parent_entity = parent.map(|p| find(world, p)).transpose()?;
                let old_parent =
                    world.get::<ChildOf>(entity).and_then(|c| world.get::<EntityId>(c.parent())).map(|p| p.0);
                let old_transform = world.get::<Transform>(entity).copied().unwrap_or_default();
                let mut e = world.entity_mut(entity);
                match parent_entity {
                    Some(p) => {
                        e.insert(ChildOf(p));
                    }
                    None => {
                        e.remove::<ChildOf>();
                    }
                }
                e.insert(transform);
                Ok(Op::Parent { id, parent: old_parent, transform: old_transform })
            }
            Op::Settings(settings) => {
                let old = world.resource::<SceneSettings>().clone();
                if old != *settings {
                    world.insert_resource(*settings);
                }
                Ok(Op::Settings(Box::new(old)))
            }
        }
    }
}

/// Sets one value of `entity` (scene id `id`); returns what it was. A value equal to the one
/// there is not written, so change detection sees only real changes.
fn set(world: &mut World, entity: Entity, id: u64, value: Property) -> Result<Property, String> {
    let mut e = world.entity_mut(entity);
    let old = match value {
        Property::Transform(t) => {
            let old = e.get::<Transform>().copied().ok_or_else(|| format!("entity {id} has no transform"))?;
            if old != t {
                e.insert(t);
            }
            Property::Transform(old)
        }
        Property::Material(m) => {
            let old = e.get::<PhongMaterial>().cloned().ok_or_else(|| format!("entity {id} has no material"))?;
            if old != *m {
                e.insert(*m);
            }
            Property::Material(Box::new(old))
        }
        Property::Light(l) => {
            let old = e.get::<Light>().copied().ok_or_else(|| format!("entity {id} is not a light"))?;
            if old != l {
                e.insert(l);
            }
            Property::Light(old)
        }
        Property::Camera(c) => {
            let old = e.get::<Camera>().copied().ok_or_else(|| format!("entity {id} is not a camera"))?;
            if old != c {
                e.insert(c);
            }
            Property::Camera(old)
        }
        Property::Name(n) => {
            let old = e.get::<Name>().map(|n| n.0.clone()).unwrap_or_default();
            if n == old {
            } else if n.is_empty() {
                e.remove::<Name>();
            } else {
                e.insert(Name(n));
            }
            Property::Name(old)
        }
        Property::Hidden(hidden) => {
            let old = e.contains::<Hidden>();
            if hidden == old {
            } else if hidden {
                e.insert(Hidden);
            } else {
                e.remove::<Hidden>();
            }
            Property::Hidden(old)
        }
        Property::CastsShadows(casts) => {
            let old = !e.contains::<CastsNoShadows>();
            if casts == old {
            } else if casts {
                e.remove::<CastsNoShadows>();
            } else {
                e.insert(CastsNoShadows);
            }
            Property::CastsShadows(old)
        }
        Property::ModelPath(path) => {
            let mut root = e.get_mut::<ModelRoot>().ok_or_else(|| format!("entity {id} is not a model"))?;
            let old = root.path.clone();
            if old != path {
                root.path = path;
            }
            Property::ModelPath(old)
        }
    };
    Ok(old)
}

/// The transform under the scene's rule for small numbers: translation and scale flushed, the
/// rotation left as it is.
fn normalized_transform(t: Transform) -> Transform {
    use crate::elements::flush_tiny_vec as v;
    Transform { translation: v(t.translation), scale: v(t.scale), ..t }
}

/// Applies `ops` in order; returns their inverses in the order that undoes them. When one is
/// refused, those already applied are undone and the world is as it was.
pub fn apply_ops(world: &mut World, ops: Vec<Op>) -> Result<Vec<Op>, String> {
    let mut inverse = Vec::with_capacity(ops.len());
    for op in ops {
        match op.apply(world) {
            Ok(undo) => inverse.push(undo),
            Err(message) => {
                for undo in inverse.into_iter().rev() {
                    if let Err(e) = undo.apply(world) {
                        tracing::error!("rolling back a refused edit failed: {e}");
                    }
                }
                return Err(message);
            }
        }
    }
    inverse.reverse();
    Ok(inverse)
}

/// The entities of `entities` that no other of them is above, each once, in order: the roots
/// of the subtrees they make together.
pub fn topmost(world: &World, entities: &[Entity]) -> Vec<Entity> {
    let chosen: std::collections::HashSet<Entity> = entities.iter().copied().collect();
    let mut roots = Vec::new();
    for &entity in entities {
        let mut at = world.get::<ChildOf>(entity).map(ChildOf::parent);
        let mut covered = false;
        while let Some(p) = at {
            covered |= chosen.contains(&p);
            at = world.get::<ChildOf>(p).map(ChildOf::parent);
        }
        if !covered && !roots.contains(&entity) {
            roots.push(entity);
        }
    }
    roots
}

/// `world_from_local` of an entity from the local transforms up its parent chain, exact whether
/// or not the schedule has run since the last edit.
pub fn world_from_local(world: &World, entity: Entity) -> DAffine3 {
    let mut m = DAffine3::IDENTITY;
    let mut at = Some(entity);
    while let Some(e) = at {
        if let Some(t) = world.get::<Transform>(e) {
            m = t.to_affine() * m;
        }
        at = world.get::<ChildOf>(e).map(ChildOf::parent);
    }
    m
}
