//! Lantern's integration tests, one binary with a module per area, so the egui, wgpu and
//! `bevy_ecs` stack is linked once for all of them (it was linked once per file, 14 times).

#![allow(clippy::unwrap_used, reason = "a test fails loudly by unwrapping, helpers included")]

mod cli;
mod closed_form;
mod common;
mod editor_e2e;
mod editor_history;
mod editor_second_hour;
mod editor_ui;
mod export;
mod gpu_vs_reference;
mod hostile;
mod import;
mod import_render;
mod layers;
mod probe;
mod scene_file;
mod scene_models;
mod shader_validation;
mod shadow_cache;
mod speed;
mod stress;
