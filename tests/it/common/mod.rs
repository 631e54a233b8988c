//! Shared test helpers: a GPU renderer or a loud skip, small scene builders, artefact output.

pub mod pointer;

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use lantern::accuracy::Comparison;
use lantern::assets::library::MeshKey;
use lantern::image_io::LinearImage;
use lantern::reference::ReferenceImage;
use lantern::render::RenderError;
use lantern::render::headless::HeadlessRenderer;
use lantern::scene::mesh_ref::{MeshRef, Shading, Shape};
use lantern::scene::view::{SceneView, ViewOptions};
use lantern::scene::{
    Attenuation, Camera, EntityId, GlobalTransform, Light, LightKind, MeshComponent, PhongMaterial, Projection, Scene,
    Transform,
};

/// The GPU renderer, or `None` with a loud message when this machine has no adapter at all.
/// Under CI (`CI` set) a missing adapter fails the test instead.
pub fn gpu() -> Option<HeadlessRenderer> {
    match HeadlessRenderer::new() {
        Ok(renderer) => Some(renderer),
        Err(RenderError::NoAdapter(e)) if std::env::var_os("CI").is_none() => {
            // Straight to the process's stderr: the harness captures `eprintln!` and shows it
            // only for a failing test, so a run without a GPU would look like one with.
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "\n!!! SKIPPING GPU TEST: no GPU adapter on this machine ({e}).\n\
                 !!! Install mesa-vulkan-drivers (lavapipe) to run it; under CI this is a failure.\n"
            );
            None
        }
        Err(e) => panic!("no usable GPU adapter (required under CI): {e}"),
    }
}

/// The `lantern` binary of this build, as a command (with a runtime folder, which Mesa wants).
pub fn lantern() -> std::process::Command {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_lantern"));
    command.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    command
}

/// The entity named `name` in `world` (the first, if several are).
pub fn entity_named(world: &mut bevy_ecs::world::World, name: &str) -> bevy_ecs::entity::Entity {
    let mut query = world.query::<(bevy_ecs::entity::Entity, &lantern::scene::components::Name)>();
    query.iter(world).find(|(_, n)| n.0 == name).unwrap_or_else(|| panic!("no entity named {name:?}")).0
}

/// The id of the entity named `name` in `world`.
pub fn id_named(world: &mut bevy_ecs::world::World, name: &str) -> u64 {
    let entity = entity_named(world, name);
    world.get::<lantern::scene::components::EntityId>(entity).expect("an id").0
}

/// Rotation that turns local -Z (where cameras look and lights shine) onto `direction`.
pub fn facing(direction: DVec3) -> DQuat {
    DQuat::from_rotation_arc(DVec3::NEG_Z, direction.normalize())
}

/// Builds scenes entity by entity with ids 1, 2, 3...
pub struct Builder {
    pub scene: Scene,
    next_id: u64,
}

impl Builder {
    pub fn new() -> Self {
        Self { scene: Scene::new(), next_id: 1 }
    }

    fn spawn(&mut self, transform: Transform) -> bevy_ecs::world::EntityWorldMut<'_> {
        let id = self.next_id;
        self.next_id += 1;
        self.scene.world.spawn((EntityId(id), transform, GlobalTransform::default()))
    }

    pub fn mesh(&mut self, shape: Shape, transform: Transform, material: PhongMaterial) -> bevy_ecs::entity::Entity {
        self.spawn(transform)
            .insert((MeshComponent(MeshKey::Ref(MeshRef::Primitive { shape, shading: Shading::Smooth })), material))
            .id()
    }

    pub fn light(
        &mut self,
        kind: LightKind,
        color: DVec3,
        attenuation: Attenuation,
        transform: Transform,
    ) -> bevy_ecs::entity::Entity {
        self.spawn(transform)
            .insert(Light { kind, color, intensity: 1.0, attenuation, shadows: false, muted: false })
            .id()
    }

    /// Turns light `light`'s shadows on.
    pub fn shadows_on(&mut self, light: bevy_ecs::entity::Entity) {
        self.scene.world.get_mut::<Light>(light).expect("a light").shadows = true;
    }

    pub fn camera(&mut self, projection: Projection, transform: Transform) -> bevy_ecs::entity::Entity {
        self.spawn(transform).insert(Camera { projection }).id()
    }

    /// An orthographic camera at height `y` looking straight down, image up = world -Z.
    pub fn top_down_camera(&mut self, y: f64, height: f64) -> bevy_ecs::entity::Entity {
        self.camera(
            Projection::Orthographic { height, near: 0.01, far: 2.0 * y },
            Transform { translation: DVec3::new(0.0, y, 0.0), rotation: facing(DVec3::NEG_Y), scale: DVec3::ONE },
        )
    }

    /// Keeps `assets/scenes/closed-form/NAME.lantern.ron` identical to this scene (with light
    /// meshes hidden), so `lantern accuracy` can be run on it; `UPDATE_SCENES=1` rewrites it.
    pub fn check_scene_file(&mut self, name: &str) {
        self.scene.world.resource_mut::<lantern::scene::SceneSettings>().show_light_meshes = false;
        let text = lantern::scene::SceneFile::from_scene(&mut self.scene).to_ron_string();
        let path =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/scenes/closed-form/{name}.lantern.ron"));
        if std::env::var_os("UPDATE_SCENES").is_some() {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(on_disk, text, "{} is out of date; rerun with UPDATE_SCENES=1", path.display());
    }

    pub fn view(&mut self, hide_light_meshes: bool) -> SceneView {
        SceneView::extract(&mut self.scene, &ViewOptions { camera: None, hide_light_meshes, ..ViewOptions::default() })
            .unwrap()
    }
}

/// A diffuse-only material.
pub fn diffuse(k_d: f64) -> PhongMaterial {
    PhongMaterial {
        ambient: DVec3::ZERO,
        diffuse: DVec3::splat(k_d),
        specular: DVec3::ZERO,
        shininess: 1.0,
        emissive: DVec3::ZERO,
        diffuse_texture: None,
    }
}

/// World (x, z) seen at pixel centre (px, py) by [`Builder::top_down_camera`].
pub fn top_down_world_xz(px: u32, py: u32, width: u32, height: u32, view_height: f64) -> (f64, f64) {
    let ndc_x = 2.0 * (f64::from(px) + 0.5) / f64::from(width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f64::from(py) + 0.5) / f64::from(height);
    let aspect = f64::from(width) / f64::from(height);
    (ndc_x * view_height / 2.0 * aspect, -ndc_y * view_height / 2.0)
}

/// Where failing image tests leave their pictures.
pub fn artifact_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A GPU render, the reference render of the same view, and how they compare.
pub struct Checked {
    pub image: LinearImage,
    pub reference: ReferenceImage,
    pub comparison: Comparison,
}

/// Renders `view` on the GPU and with the reference, asserts that neither has a NaN or Inf
/// pixel and that they are within the 1-step bound, and writes `NAME-actual.png`,
/// `NAME-reference.png` and `NAME-diff.png` when they are not.
pub fn check_against_reference(
    gpu: &mut HeadlessRenderer,
    name: &str,
    view: &SceneView,
    width: u32,
    height: u32,
) -> Checked {
    let image = gpu.render(view, width, height).unwrap();
    assert_eq!(image.non_finite_count(), 0, "{name}: the GPU image has NaN or Inf pixels");
    let tracer = lantern::reference::Tracer::new(view, width, height);
    let reference = tracer.render();
    assert_eq!(reference.to_linear_image().non_finite_count(), 0, "{name}: the reference has NaN or Inf pixels");
    let comparison = Comparison::new(&image, &reference, &tracer);
    if !comparison.passes_one_step_bound() {
        let dir = artifact_dir();
        image.save(&dir.join(format!("{name}-actual.png"))).unwrap();
        reference.to_linear_image().save(&dir.join(format!("{name}-reference.png"))).unwrap();
        comparison.heatmap(&reference).save(dir.join(format!("{name}-diff.png"))).unwrap();
        panic!("{name}: GPU image is not within 1 step of the reference:\n{}", comparison.report());
    }
    Checked { image, reference, comparison }
}

/// [`check_against_reference`], printing the comparison's report.
pub fn assert_gpu_matches_reference(
    gpu: &mut HeadlessRenderer,
    name: &str,
    view: &SceneView,
    width: u32,
    height: u32,
) -> (LinearImage, ReferenceImage) {
    let checked = check_against_reference(gpu, name, view, width, height);
    println!("{name}:\n{}", checked.comparison.report());
    (checked.image, checked.reference)
}

/// A fresh folder for one test under the system's temporary folder (`lantern-NAME-` and a random
/// suffix, so runs and tests never share one). It is removed when the test passes, and kept, its
/// path printed, when the test fails, for a look at what it left.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    pub fn new(name: &str) -> Self {
        Self(tempfile::Builder::new().prefix(&format!("lantern-{name}-")).tempdir().unwrap())
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.path().as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.disable_cleanup(true);
            eprintln!("kept the failed test's folder {}", self.0.path().display());
        }
    }
}
