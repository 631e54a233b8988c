//! Edits: the one way the editor changes a scene. Panels, menus, shortcuts, the gizmo and the
//! tests build an [`Edit`] and hand it to `Document::apply`; the document
//! lowers it to ops (`edit_ops`), applies them to the live world and keeps each op's inverse for undo.
//!
//! An op changes only the entities it names, so undo and redo cost what the step changed: the
//! renderer sees change detection on those entities alone. No egui and no wgpu here.

use std::path::PathBuf;
use std::sync::Arc;

use bevy_ecs::prelude::{ChildOf, Children, Entity, World};
use glam::DVec3;

use crate::assets::library::MeshKey;
use crate::import::Model;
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
    pub(super) fn kind(&self) -> u8 {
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
    pub(super) fn heap_bytes(&self) -> usize {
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
    pub(super) fn spawn(&self, world: &mut World) -> Entity {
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
    pub(super) fn heap_bytes(&self) -> usize {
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

/// The transform under the scene's rule for small numbers: translation and scale flushed, the
/// rotation left as it is.
pub(super) fn normalized_transform(t: Transform) -> Transform {
    use crate::elements::flush_tiny_vec as v;
    Transform { translation: v(t.translation), scale: v(t.scale), ..t }
}
