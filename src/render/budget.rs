//! The viewport's frame budget: while the user drags, orbits or flies, each frame is drawn at
//! the quality that fits the budget, chosen from the cost measured on the scene in hand; when
//! input stops, the full image with the scene's own settings. Lowering the render scale costs
//! least error, so it goes first; switching shadows off for the frame comes only where even the
//! smallest scale does not fit, and the big meshes' coarse versions (`render::coarse`) only where
//! the geometry itself does not fit. Where the full frame fits (a real GPU, a small scene),
//! nothing is ever lowered.

/// The render scales a preview may use (of each side), best first.
pub const SCALES: [f32; 6] = [1.0, 0.75, 0.5, 0.375, 0.25, 0.125];

/// How one viewport frame is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Fraction of each side of the viewport rendered (1: every pixel).
    pub scale: f32,
    /// Shadows as the scene has them; `false` draws this frame without shadows.
    pub shadows: bool,
    /// Big meshes drawn by their coarse versions (never with shadows: a coarse surface would
    /// shadow itself against the full one).
    pub coarse: bool,
}

impl Quality {
    /// The scene's own settings at full resolution: what `lantern render` draws.
    pub const FULL: Self = Self { scale: 1.0, shadows: true, coarse: false };

    /// A preview at `scale` with shadows as the scene has them or none, every mesh in full.
    pub const fn at(scale: f32, shadows: bool) -> Self {
        Self { scale, shadows, coarse: false }
    }

    pub fn is_full(self) -> bool {
        self == Self::FULL
    }

    /// "1/2" and the like, for the viewport's mark.
    pub fn scale_text(self) -> String {
        match self.scale {
            s if s >= 1.0 => "1".to_owned(),
            s if (s - 0.75).abs() < 1e-6 => "3/4".to_owned(),
            s if (s - 0.375).abs() < 1e-6 => "3/8".to_owned(),
            s => format!("1/{}", (1.0 / s).round()),
        }
    }
}

/// Cost measured for one shadow mode: the recent frames' (milliseconds, megapixels drawn).
#[derive(Clone, Debug, Default, PartialEq)]
struct Cost {
    samples: std::collections::VecDeque<(f64, f64)>,
}

impl Cost {
    /// Frames the fit looks at: the view and the scene change while dragging.
    const KEPT: usize = 8;

    fn record(&mut self, ms: f64, megapixels: f64) {
        if !(ms.is_finite() && megapixels.is_finite() && megapixels > 0.0) {
            return;
        }
        if self.samples.len() == Self::KEPT {
            self.samples.pop_front();
        }
        self.samples.push_back((ms, megapixels));
    }

    /// Predicted milliseconds at `megapixels`, or `None` before any frame was measured: a
    /// fixed part plus a part per pixel, fitted by least squares to the recent frames (with
    /// frames of one size only, all of it per pixel).
    fn predict(&self, megapixels: f64) -> Option<f64> {
        let n = self.samples.len() as f64;
        if n == 0.0 {
            return None;
        }
        let mean_mp = self.samples.iter().map(|s| s.1).sum::<f64>() / n;
        let mean_ms = self.samples.iter().map(|s| s.0).sum::<f64>() / n;
        let spread: f64 = self.samples.iter().map(|s| (s.1 - mean_mp).powi(2)).sum();
        let (fixed, per_mp) = if spread > 1e-9 * mean_mp * mean_mp {
            let slope = self.samples.iter().map(|s| (s.1 - mean_mp) * (s.0 - mean_ms)).sum::<f64>() / spread;
            let slope = slope.max(0.0);
            let fixed = (mean_ms - slope * mean_mp).max(0.0);
            (fixed, slope)
        } else {
            (0.0, mean_ms / mean_mp)
        };
        Some(fixed + per_mp * megapixels)
    }

    /// The part of the prediction that grows with the pixels (with frames of one size only,
    /// nothing is known of it: `None`).
    fn predict_per_pixel_part(&self, megapixels: f64) -> Option<f64> {
        let fixed = self.predict(0.0)?;
        Some(self.predict(megapixels)? - fixed)
    }
}

/// Chooses each frame's quality from measured costs.
#[derive(Clone, Debug)]
pub struct FrameBudget {
    /// The whole window frame's budget while interacting, milliseconds.
    pub budget_ms: f64,
    /// Off: every frame is the full one (the build "without the budget" in the benchmark).
    pub enabled: bool,
    with_shadows: Cost,
    without_shadows: Cost,
    coarse: Cost,
    /// Some mesh in view has a coarse version (set by the viewport each frame): the last
    /// resort of a frame whose geometry does not fit.
    pub coarse_available: bool,
    /// Milliseconds of a window frame spent outside the viewport (the panels, egui's drawing),
    /// `None` until measured.
    ui_ms: Option<f64>,
}

impl Default for FrameBudget {
    fn default() -> Self {
        Self {
            budget_ms: 50.0,
            enabled: true,
            with_shadows: Cost::default(),
            without_shadows: Cost::default(),
            coarse: Cost::default(),
            coarse_available: false,
            ui_ms: None,
        }
    }
}

impl FrameBudget {
    /// The quality of the next frame of `pixels` pixels: the full one when not `interacting`;
    /// else the best that fits in what the budget leaves after the rest of the window frame.
    pub fn choose(&self, interacting: bool, pixels: u64) -> Quality {
        if !interacting || !self.enabled {
            return Quality::FULL;
        }
        let megapixels = pixels as f64 / 1e6;
        let room = (self.budget_ms - self.ui_ms.unwrap_or(0.0)).max(self.budget_ms * 0.25);
        let fits = |cost: &Cost, scale: f32| {
            let scaled = megapixels * f64::from(scale) * f64::from(scale);
            // Unmeasured: try it (the first frame measures it).
            cost.predict(scaled).is_none_or(|ms| ms <= room)
        };
        for scale in SCALES {
            if fits(&self.with_shadows, scale) {
                return Quality::at(scale, true);
            }
        }
        // Unmeasured without shadows: taken to cost what it costs with them (it costs no more),
        // so the first frame without shadows is not tried at a size that cannot fit.
        let without = if self.without_shadows.samples.is_empty() { &self.with_shadows } else { &self.without_shadows };
        for scale in SCALES {
            if fits(without, scale) {
                return Quality::at(scale, false);
            }
        }
        let scaled = |scale: f32| megapixels * f64::from(scale) * f64::from(scale);
        if self.coarse_available {
            // The geometry does not fit: the coarse meshes. Unmeasured, they are taken to cost
            // the per-pixel part of the frame without shadows (the geometry is what they cut).
            let predict = |scale: f32| {
                if self.coarse.samples.is_empty() {
                    without.predict_per_pixel_part(scaled(scale))
                } else {
                    self.coarse.predict(scaled(scale))
                }
            };
            if let Some(scale) = SCALES.into_iter().find(|s| predict(*s).is_none_or(|ms| ms <= room)) {
                return Quality { scale, shadows: false, coarse: true };
            }
            return Quality { scale: Self::no_lower_than_pays(predict), shadows: false, coarse: true };
        }
        // Nothing fits.
        Quality::at(Self::no_lower_than_pays(|scale| without.predict(scaled(scale))), false)
    }

    /// The largest scale that costs about what the smallest does, by `predict` (a part that
    /// does not shrink with the pixels, the geometry, makes smaller scales only blurrier).
    fn no_lower_than_pays(predict: impl Fn(f32) -> Option<f64>) -> f32 {
        let smallest = SCALES[SCALES.len() - 1];
        let cost = |scale: f32| predict(scale).unwrap_or(0.0);
        let least = cost(smallest);
        SCALES.into_iter().find(|s| cost(*s) <= least * 1.1 + 1.0).unwrap_or(smallest)
    }

    /// Records what a viewport frame of `quality` and `pixels` (before scaling) cost, and the
    /// whole window frame it was part of.
    pub fn record(&mut self, quality: Quality, pixels: u64, viewport_ms: f64, window_frame_ms: Option<f64>) {
        let scaled = pixels as f64 / 1e6 * f64::from(quality.scale) * f64::from(quality.scale);
        if quality.coarse {
            self.coarse.record(viewport_ms, scaled);
        } else if quality.shadows {
            self.with_shadows.record(viewport_ms, scaled);
        } else {
            self.without_shadows.record(viewport_ms, scaled);
        }
        if let Some(frame) = window_frame_ms {
            self.record_ui((frame - viewport_ms).max(0.0));
        }
    }

    /// Records the part of a window frame spent outside the viewport.
    pub fn record_ui(&mut self, ms: f64) {
        if ms.is_finite() {
            self.ui_ms = Some(self.ui_ms.map_or(ms, |ui| ui + (ms - ui) * 0.5));
        }
    }

    /// Milliseconds a window frame spends outside the viewport, as measured.
    pub fn ui_ms(&self) -> Option<f64> {
        self.ui_ms
    }

    /// Whether a full frame of `pixels` is predicted to fit the budget (then no preview is needed).
    pub fn full_fits(&self, pixels: u64) -> bool {
        self.with_shadows
            .predict(pixels as f64 / 1e6)
            .is_some_and(|ms| ms + self.ui_ms.unwrap_or(0.0) <= self.budget_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PIXELS: u64 = 1280 * 720;

    #[test]
    fn still_is_always_full_and_a_fast_frame_is_never_lowered() {
        let mut budget = FrameBudget::default();
        assert_eq!(budget.choose(false, PIXELS), Quality::FULL);
        assert_eq!(budget.choose(true, PIXELS), Quality::FULL, "unmeasured: the full frame is tried first");
        // A real GPU: 2 ms a frame.
        for _ in 0..10 {
            budget.record(Quality::FULL, PIXELS, 2.0, Some(6.0));
        }
        assert_eq!(budget.choose(true, PIXELS), Quality::FULL);
        assert!(budget.full_fits(PIXELS));
    }

    #[test]
    fn a_slow_frame_lowers_the_scale_first_then_the_shadows() {
        let mut budget = FrameBudget::default();
        // 200 ms at full size, 10 ms of UI: a quarter of the pixels takes 50 ms, too much; 1/8
        // of them (scale 3/8: 0.14) takes 28 ms and fits the 40 ms left.
        budget.record(Quality::FULL, PIXELS, 200.0, Some(210.0));
        let q = budget.choose(true, PIXELS);
        assert!(q.shadows, "a lower scale fits: shadows stay");
        assert_eq!(q.scale, 0.375);
        assert!(!budget.full_fits(PIXELS));
        // Shadows so slow that even 1/8 does not fit: they go for the frame.
        budget.record(Quality::at(0.125, true), PIXELS, 100.0, Some(110.0));
        let q = budget.choose(true, PIXELS);
        assert!(!q.shadows, "{q:?}");
        // Unmeasured without shadows: taken to cost what it costs with them, whose fixed part
        // (98 ms) no scale fits under; so the largest scale that costs about what 1/8 does.
        assert_eq!(q.scale, 0.25, "{q:?}");
        budget.record(Quality::at(1.0, false), PIXELS, 20.0, Some(30.0));
        assert_eq!(budget.choose(true, PIXELS), Quality::at(1.0, false));
        assert_eq!(budget.choose(false, PIXELS), Quality::FULL, "still: the scene's own settings");
    }

    #[test]
    fn where_nothing_fits_the_scale_goes_no_lower_than_pays() {
        let mut budget = FrameBudget::default();
        // 150 ms that do not shrink with the pixels (the geometry), and a little that does.
        for (scale, ms) in [(1.0, 170.0), (0.5, 155.0), (0.25, 151.0)] {
            budget.record(Quality::at(scale, false), PIXELS, ms, Some(ms + 30.0));
            budget.record(Quality::at(scale, true), PIXELS, ms + 50.0, Some(ms + 80.0));
        }
        let q = budget.choose(true, PIXELS);
        assert!(!q.shadows);
        assert!(q.scale >= 0.375, "1/8 would be no faster, only blurrier: {q:?}");
    }

    #[test]
    fn where_the_geometry_does_not_fit_the_coarse_meshes_are_the_last_resort() {
        let mut budget = FrameBudget::default();
        for (scale, ms) in [(1.0, 170.0), (0.5, 155.0), (0.25, 151.0)] {
            budget.record(Quality::at(scale, false), PIXELS, ms, Some(ms + 30.0));
            budget.record(Quality::at(scale, true), PIXELS, ms + 50.0, Some(ms + 80.0));
        }
        assert!(!budget.choose(true, PIXELS).coarse, "no mesh has a coarse version");
        budget.coarse_available = true;
        // Unmeasured: the per-pixel part alone (about 20 ms at full size) fits the 20 ms left
        // at 3/4, not at full size.
        let q = budget.choose(true, PIXELS);
        assert_eq!(q, Quality { scale: 0.75, shadows: false, coarse: true });
        // Measured: 4 ms of geometry and 20 ms per full frame of pixels: 1/2 fits (9 ms), 3/4
        // (15.2 ms) too.
        for (scale, ms) in [(0.75, 15.2), (0.5, 9.0), (0.75, 15.2), (0.5, 9.0)] {
            budget.record(Quality { scale, shadows: false, coarse: true }, PIXELS, ms, Some(ms + 30.0));
        }
        assert_eq!(budget.choose(true, PIXELS), Quality { scale: 0.75, shadows: false, coarse: true });
        // Where a lower scale fits without them, the meshes stay whole.
        for _ in 0..8 {
            budget.record(Quality::at(0.125, false), PIXELS, 10.0, Some(40.0));
            budget.record(Quality::at(0.25, false), PIXELS, 12.0, Some(42.0));
        }
        assert!(!budget.choose(true, PIXELS).coarse, "{:?}", budget.choose(true, PIXELS));
        assert_eq!(budget.choose(false, PIXELS), Quality::FULL, "still: the scene's own settings");
    }

    #[test]
    fn off_means_always_full() {
        let mut budget = FrameBudget { enabled: false, ..FrameBudget::default() };
        budget.record(Quality::FULL, PIXELS, 900.0, Some(950.0));
        assert_eq!(budget.choose(true, PIXELS), Quality::FULL);
    }

    #[test]
    fn marks_name_the_scale() {
        assert_eq!(Quality::at(0.5, true).scale_text(), "1/2");
        assert_eq!(Quality::at(0.25, true).scale_text(), "1/4");
        assert_eq!(Quality::FULL.scale_text(), "1");
    }
}
