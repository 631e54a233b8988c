//! The interactive editor: a winit window with egui panels in a dock layout around a viewport
//! that Lantern's renderer draws. It drives the scene (`crate::scene`) and the renderer
//! (`crate::render`); neither knows about it.

pub mod camera;
pub mod document;
pub mod history;
