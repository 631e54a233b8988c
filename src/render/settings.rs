//! The renderer's quality settings: where the light model is evaluated, what a frame may skip,
//! samples and shadows. `docs/performance.md` measures each for time and error.

use crate::scene::ShadowSettings;

/// Where the light model is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadingModel {
    /// Per fragment (Phong shading): the reference's model.
    #[default]
    PerFragment,
    /// Per vertex, colours interpolated (Gouraud shading): cheaper, less accurate.
    PerVertex,
}

/// Quality settings; `docs/performance.md` measures each for time and error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub shading: ShadingModel,
    /// Skip, per object, the weakest lights while the most they can add up to stays under this
    /// many half 8-bit steps (1 keeps the 1-step bound; 0 skips only lights that add nothing).
    pub light_range_scale: f64,
    /// Skip objects outside the view frustum.
    pub frustum_culling: bool,
    /// Samples per pixel (1, or 4 for MSAA); used by the renderer that owns the targets.
    pub samples: u32,
    /// Shadow technique and quality instead of the scene's own (`lantern render --shadows`).
    pub shadows: Option<ShadowSettings>,
    /// Benchmarks only: the exact shadows' pipelines write each pixel's counters (rays traced
    /// and blocked, rays skipped, BVH nodes visited) instead of its colour (`lantern bench shadows`).
    pub shadow_counters: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            shading: ShadingModel::PerFragment,
            light_range_scale: 1.0,
            frustum_culling: true,
            samples: 1,
            shadows: None,
            shadow_counters: false,
        }
    }
}
