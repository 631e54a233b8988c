//! Scene-wide settings (lights drawn in renders, the active camera, the background, how the GPU
//! draws shadows): an ECS resource the renderers read, written in the scene file's `settings`.

use bevy_ecs::prelude::Resource;
use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::values::{ColorFile, color_file, color_from, is_default, is_true, yes};

/// Scene-wide settings; also an ECS resource.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Resource)]
#[serde(deny_unknown_fields)]
pub struct SceneSettings {
    /// Draw lights as meshes in final renders (the editor always draws them).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub show_light_meshes: bool,
    /// Name of the camera `render` uses; the first camera by id when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active_camera: Option<String>,
    /// Linear colour where no surface is hit.
    #[serde(default = "default_background", skip_serializing_if = "is_default_background")]
    pub background: ColorFile,
    /// How the GPU draws the shadows of lights with shadows on.
    #[serde(default, skip_serializing_if = "is_default")]
    pub shadows: ShadowSettings,
}

/// How the GPU draws shadows; the reference renderer always traces them exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShadowTechnique {
    /// A shadow ray per fragment and light through a BVH of the casters: matches the reference.
    #[default]
    Exact,
    /// A depth map per light (spot: perspective, directional: orthographic, point: cube),
    /// compared with slope-scaled bias and filtered with PCF: cheaper, approximate.
    Maps,
}

/// Shadow quality, per scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowSettings {
    #[serde(default)]
    pub technique: ShadowTechnique,
    /// Texels per side of each shadow map (and of each cube face), 256 to 4096.
    #[serde(default = "default_map_size")]
    pub map_size: u32,
    /// Width of the PCF kernel in texels: 1 (a single comparison), 3 or 5.
    #[serde(default = "default_pcf")]
    pub pcf: u32,
}

impl ShadowSettings {
    pub const MAP_SIZES: std::ops::RangeInclusive<u32> = 256..=4096;
    pub const PCF_WIDTHS: [u32; 3] = [1, 3, 5];

    /// Why these settings cannot be used, or `None`.
    pub fn problem(&self) -> Option<String> {
        if !Self::MAP_SIZES.contains(&self.map_size) {
            return Some(format!("shadows: map_size is {}; expected 256 to 4096 texels", self.map_size));
        }
        if !Self::PCF_WIDTHS.contains(&self.pcf) {
            return Some(format!("shadows: pcf is {}; expected 1, 3 or 5", self.pcf));
        }
        None
    }
}

fn default_map_size() -> u32 {
    2048
}
fn default_pcf() -> u32 {
    3
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self { technique: ShadowTechnique::Exact, map_size: default_map_size(), pcf: default_pcf() }
    }
}

fn default_background() -> ColorFile {
    color_file(DVec3::splat(0.02))
}
fn is_default_background(c: &ColorFile) -> bool {
    *c == default_background()
}

impl Default for SceneSettings {
    fn default() -> Self {
        Self {
            show_light_meshes: true,
            active_camera: None,
            background: default_background(),
            shadows: ShadowSettings::default(),
        }
    }
}

impl SceneSettings {
    pub fn background_rgb(&self) -> DVec3 {
        color_from(self.background)
    }
}
