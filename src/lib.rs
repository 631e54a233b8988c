//! Lantern: an interactive 3D scene editor with a classic Phong renderer on wgpu, and an f64 CPU
//! reference renderer of the same light model that serves as its oracle.
//!
//! Layers, each knowing only the ones above it in this list:
//! - [`scene`]: ECS components, hierarchy, scene files, the per-frame [`scene::view::SceneView`].
//! - [`assets`]: meshes and textures on the CPU, built-in primitives.
//! - [`import`]: OBJ/MTL and glTF models into plain node trees the scene instantiates.
//! - [`shading`]: the light model in f64, and sRGB encoding.
//! - [`render`]: the wgpu renderer (no egui).
//! - [`reference`]: the f64 ray-traced reference renderer.
//! - [`accuracy`] and [`cli`]: comparisons and the command line, driving the others.

pub mod accuracy;
pub mod assets;
pub mod atomic_write;
pub mod bench;
pub mod cli;
pub mod editor;
pub mod image_io;
pub mod import;
pub mod plot;
pub mod reference;
pub mod render;
pub mod scene;
pub mod shading;

/// The built-in default scene, also at `assets/scenes/default.lantern.ron`.
pub const DEFAULT_SCENE_RON: &str = include_str!("../assets/scenes/default.lantern.ron");
