//! Lantern: an interactive 3D scene editor with a classic Phong renderer on wgpu, and an f64 CPU
//! reference renderer of the same light model that serves as its oracle.
//!
//! Layers, each knowing only the ones before it in this list:
//! - [`elements`]: transforms, Phong materials, lights and cameras as plain data, and the rule
//!   for the numbers in them; [`assets`]: meshes, textures, mesh references and the built-in
//!   primitives on the CPU (with [`atomic_write`] and [`image_io`], files on disk).
//! - [`import`]: OBJ/MTL and glTF models into plain node trees of those elements.
//! - [`scene`]: ECS components, hierarchy, scene files, the code that turns a file and its models
//!   into entities (`scene::model`), and the per-frame [`scene::view::SceneView`].
//! - [`shading`]: the light model in f64, and sRGB encoding.
//! - [`export`]: a scene as glTF 2.0 for other tools (scene data only).
//! - [`render`]: the wgpu renderer (no egui).
//! - [`reference`](mod@reference): the f64 ray-traced reference renderer.
//! - [`accuracy`], [`bench`](mod@bench), [`cli`] and [`editor`]: comparisons, measurements, the command line
//!   and the editor, driving the others.
//!
//! The renderer and the drivers need the `app` feature (on by default); without it the crate is the
//! scene data, the importers and the reference renderer, which is what the fuzz targets build.
//!
//! `tests/it/layers.rs` checks that no module reaches into a layer after its own.

#[cfg(feature = "app")]
pub mod accuracy;
pub mod assets;
pub mod atomic_write;
#[cfg(feature = "app")]
pub mod bench;
#[cfg(feature = "app")]
pub mod cli;
#[cfg(feature = "app")]
pub mod editor;
pub mod elements;
pub mod export;
pub mod image_io;
pub mod import;
#[cfg(feature = "app")]
pub mod plot;
#[cfg(feature = "app")]
pub mod probe;
pub mod reference;
#[cfg(feature = "app")]
pub mod render;
pub mod scene;
pub mod shading;

/// The built-in default scene, also at `assets/scenes/default.lantern.ron`.
pub const DEFAULT_SCENE_RON: &str = include_str!("../assets/scenes/default.lantern.ron");
