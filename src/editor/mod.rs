//! The interactive editor: a winit window with egui panels in a dock layout around a viewport
//! that Lantern's renderer draws. It drives the scene (`crate::scene`) and the renderer
//! (`crate::render`); neither knows about it.

pub mod app;
pub mod autosave;
pub mod bench;
pub mod bench_driver;
pub mod bench_interactive;
pub mod camera;
mod commands;
pub mod dialogs;
pub mod document;
pub mod edit;
pub mod edit_ops;
mod export;
pub mod export_job;
pub mod frame;
pub mod history;
pub mod import_job;
pub mod inspector;
pub mod inspector_fields;
pub mod inspector_sections;
pub mod layout;
pub mod light_handles;
pub mod menus;
pub mod modal;
pub mod outliner;
pub mod panels;
pub mod placement;
pub mod probe_panel;
pub mod questions;
pub mod render_job;
pub mod render_window;
pub mod state;
pub mod ui_command;
pub mod view_commands;
pub mod viewport_gizmo;
pub mod viewport_gpu;
pub mod viewport_input;
pub mod viewport_overlay;
pub mod viewport_panel;
pub mod viewport_state;
pub mod window;

pub use app::EditorApp;
pub use window::run;
