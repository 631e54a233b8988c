//! Where exact shadows spend their time: the shader's counters (`SHADOW_COUNTERS`) read back
//! from one frame of the benchmark grid, summed over the pixels it shades.

use std::fmt::Write as _;

use glam::DVec3;

use super::{HEIGHT, WIDTH, shadowed_grid_scene};
use crate::render::RenderError;
use crate::render::headless::HeadlessRenderer;
use crate::render::settings::RenderSettings;
use crate::scene::ShadowSettings;
use crate::scene::view::{SceneView, ViewOptions};

/// The counters of one frame, summed over its shaded pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowCounters {
    /// Pixels the shading pass shaded (after the depth prepass: the pixels seen).
    pub pixels: u64,
    /// Shadow rays traced, and those of them something blocked.
    pub traced: u64,
    pub blocked: u64,
    /// Shadow rays the skip rule left out (`docs/lighting.md`).
    pub skipped: u64,
    /// Top-level and bottom-level BVH nodes the traced rays visited.
    pub tlas_nodes: u64,
    pub blas_nodes: u64,
}

impl ShadowCounters {
    /// Sums the counters `fs_main` writes with `SHADOW_COUNTERS` on (see `shaders/phong.wgsl`).
    pub fn of_pixels(pixels: &[[f32; 4]]) -> Self {
        let mut sum = Self::default();
        for p in pixels.iter().filter(|p| p[0] >= 1.0) {
            let rays = (p[0] - 1.0).round() as u64;
            sum.pixels += 1;
            sum.traced += rays % 512;
            sum.blocked += rays / 512;
            sum.skipped += p[1].round() as u64;
            sum.tlas_nodes += p[2].round() as u64;
            sum.blas_nodes += p[3].round() as u64;
        }
        sum
    }

    /// One row of the counters' table.
    pub fn row(&self, objects: usize, lights: usize) -> String {
        let per = |n: u64, d: u64| n as f64 / d.max(1) as f64;
        format!(
            "| {objects} | {lights} | {} | {:.2} | {:.2} | {:.1} % | {:.1} % | {:.1} | {:.1} |",
            self.pixels,
            per(self.traced + self.skipped, self.pixels),
            per(self.traced, self.pixels),
            100.0 * per(self.skipped, self.traced + self.skipped),
            100.0 * per(self.blocked, self.traced),
            per(self.tlas_nodes, self.traced),
            per(self.blas_nodes, self.traced),
        )
    }
}

/// The header of [`ShadowCounters::row`]'s table.
pub const HEADER: &str = "| objects | lights | pixels shaded | candidate rays per pixel | rays traced per pixel | skip rule's hit rate | traced rays blocked | top-level nodes per ray | bottom-level nodes per ray |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|";

/// Renders one frame of the shadowed benchmark grid with exact shadows and the counters on.
pub fn measure(objects: usize, lights: usize) -> Result<ShadowCounters, RenderError> {
    let mut scene = shadowed_grid_scene(objects, lights, 16, true);
    let mut view =
        SceneView::extract(&mut scene, &ViewOptions::default()).map_err(|e| RenderError::Readback(e.to_string()))?;
    view.background = DVec3::ZERO;
    let settings =
        RenderSettings { shadows: Some(ShadowSettings::default()), shadow_counters: true, ..RenderSettings::default() };
    let mut gpu = HeadlessRenderer::with_settings(settings)?;
    let image = gpu.render(&view, WIDTH, HEIGHT)?;
    Ok(ShadowCounters::of_pixels(&image.pixels))
}

/// The counters' table for the grids of `objects`, `lights` lights each.
pub fn table(objects: &[usize], lights: usize) -> Result<String, RenderError> {
    let mut report = String::from(HEADER);
    report.push('\n');
    for &n in objects {
        let _ = writeln!(report, "{}", measure(n, lights)?.row(n, lights));
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_counters_decode_as_the_shader_writes_them() {
        // Background, then a pixel with 3 rays traced (1 blocked), 2 skipped, 40 and 90 nodes.
        let pixels = [[0.0; 4], [1.0 + 3.0 + 512.0, 2.0, 40.0, 90.0]];
        let c = ShadowCounters::of_pixels(&pixels);
        assert_eq!(c, ShadowCounters { pixels: 1, traced: 3, blocked: 1, skipped: 2, tlas_nodes: 40, blas_nodes: 90 });
    }
}
