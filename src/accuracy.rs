//! GPU against reference: per-pixel error in 8-bit sRGB steps, summarised for `lantern accuracy`
//! and the tests.
//!
//! Interior pixels are compared directly. An edge pixel (one whose 3x3 neighbourhood in the
//! reference crosses a silhouette, a crease, a texture seam, a spot cone's rim or a shadow's edge) may legitimately show what lies
//! up to a pixel away, since the rasteriser snaps vertices to a sub-pixel grid where the ray does
//! not: it is compared with the best of its reference neighbours; if none is within 1 step, with
//! the reference traced on a 1/16-pixel grid over the square 1 pixel around its centre; and if
//! still none is, with every surface passing within 1 pixel of its centre, shaded at its point
//! nearest to the centre (slivers seen edge-on, thinner than the grid, that the rasteriser may
//! cover after snapping).

use glam::DVec3;

use crate::image_io::LinearImage;
use crate::reference::{BACKGROUND, PixelHit, ReferenceImage, Tracer};
use crate::shading::linear_to_srgb8;

/// Sub-pixel probes per pixel of offset when searching an edge pixel's neighbourhood.
const PROBES_PER_PIXEL: i32 = 16;

/// Normals more than this far apart in neighbouring pixels mark a crease (a discontinuity).
const CREASE_COS: f32 = 0.939_692_6; // cos 20 degrees

/// The comparison of one GPU image with its reference.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    /// Per pixel: max over RGB of the 8-bit difference (edge pixels: best neighbour); 255 for NaN/Inf.
    pub errors: Vec<u8>,
    /// Per pixel: whether it sits on a discontinuity of the reference image.
    pub edge: Vec<bool>,
    pub non_finite: usize,
    /// Sum of squared per-channel 8-bit errors, for PSNR.
    squared_error_sum: f64,
}

fn srgb8(c: DVec3) -> [i32; 3] {
    [c.x, c.y, c.z].map(|v| i32::from(linear_to_srgb8(v)))
}

fn channel_errors(gpu: [i32; 3], reference: [i32; 3]) -> [i32; 3] {
    [0, 1, 2].map(|k| (gpu[k] - reference[k]).abs())
}

/// Neighbouring pixels whose texture positions are further apart than this many times their
/// texels per pixel (at least 1) lie on two sides of a texture seam.
const SEAM_STEPS: f32 = 4.0;

/// Whether `a` and `b` lie on the same smooth piece of the image function.
fn continuous(a: &PixelHit, b: &PixelHit) -> bool {
    let seam = a.texel_step > 0.0
        && b.texel_step > 0.0
        && a.texel.distance(b.texel) > SEAM_STEPS * a.texel_step.max(b.texel_step).max(1.0);
    a.draw == b.draw
        && a.patch == b.patch
        && a.spot_mask == b.spot_mask
        && a.shadow_mask == b.shadow_mask
        && !seam
        && (a.draw == BACKGROUND || a.normal.dot(b.normal) >= CREASE_COS || a.normal == b.normal)
}

/// Errors against the reference traced on a fine grid within 1 pixel of pixel (x, y)'s centre.
fn subpixel_best(tracer: &Tracer<'_>, gpu8: [i32; 3], x: i64, y: i64) -> impl Iterator<Item = [i32; 3]> {
    let steps = -PROBES_PER_PIXEL..=PROBES_PER_PIXEL;
    steps.clone().flat_map(move |dy| steps.clone().map(move |dx| (dx, dy))).map(move |(dx, dy)| {
        let offset = |d: i32| f64::from(d) / f64::from(PROBES_PER_PIXEL);
        let (color, _) = tracer.trace(x as f64 + 0.5 + offset(dx), y as f64 + 0.5 + offset(dy));
        channel_errors(gpu8, srgb8(color))
    })
}

impl Comparison {
    /// Compares `gpu` with `reference`, which `tracer` rendered.
    pub fn new(gpu: &LinearImage, reference: &ReferenceImage, tracer: &Tracer<'_>) -> Self {
        let gpu8: Vec<Option<[i32; 3]>> = gpu
            .pixels
            .iter()
            .map(|&[r, g, b, _]| {
                (r.is_finite() && g.is_finite() && b.is_finite())
                    .then(|| srgb8(DVec3::new(f64::from(r), f64::from(g), f64::from(b))))
            })
            .collect();
        Self::compare(gpu.width, gpu.height, &gpu8, reference, tracer)
    }

    /// Compares an 8-bit sRGB image (the editor's viewport texture, read back) with `reference`.
    pub fn from_srgb8(gpu: &image::RgbaImage, reference: &ReferenceImage, tracer: &Tracer<'_>) -> Self {
        let gpu8: Vec<Option<[i32; 3]>> =
            gpu.pixels().map(|p| Some([i32::from(p.0[0]), i32::from(p.0[1]), i32::from(p.0[2])])).collect();
        Self::compare(gpu.width(), gpu.height(), &gpu8, reference, tracer)
    }

    /// Per pixel, the GPU's 8-bit value (`None`: not finite) against the reference's.
    fn compare(
        width: u32,
        height: u32,
        gpu: &[Option<[i32; 3]>],
        reference: &ReferenceImage,
        tracer: &Tracer<'_>,
    ) -> Self {
        assert_eq!((width, height), (reference.width, reference.height), "images differ in size");
        let (w, h) = (i64::from(width), i64::from(height));
        let reference8: Vec<[i32; 3]> = reference.linear.iter().map(|&c| srgb8(c)).collect();
        let mut errors = Vec::with_capacity((w * h) as usize);
        let mut edge = Vec::with_capacity((w * h) as usize);
        let mut non_finite = 0;
        let mut squared_error_sum = 0.0;
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                let Some(gpu8) = gpu[i] else {
                    non_finite += 1;
                    errors.push(255);
                    edge.push(false);
                    squared_error_sum += 3.0 * 255.0 * 255.0;
                    continue;
                };
                let neighbours = (-1..=1)
                    .flat_map(|dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
                    .filter(|&(nx, ny)| nx >= 0 && ny >= 0 && nx < w && ny < h)
                    .map(|(nx, ny)| (ny * w + nx) as usize);
                let is_edge = neighbours.clone().any(|j| !continuous(&reference.hits[i], &reference.hits[j]));
                let candidates: Vec<usize> = if is_edge { neighbours.collect() } else { vec![i] };
                let worst = |e: &[i32; 3]| *e.iter().max().expect("three channels");
                let mut best = candidates
                    .iter()
                    .map(|&j| channel_errors(gpu8, reference8[j]))
                    .min_by_key(worst)
                    .expect("a pixel is its own neighbour");
                if is_edge && worst(&best) > 1 {
                    best = subpixel_best(tracer, gpu8, x, y)
                        .min_by_key(worst)
                        .map_or(best, |e| if worst(&e) < worst(&best) { e } else { best });
                }
                if is_edge && worst(&best) > 1 {
                    best = tracer
                        .nearby_colors(x as f64 + 0.5, y as f64 + 0.5, 1.0)
                        .into_iter()
                        .map(|c| channel_errors(gpu8, srgb8(c)))
                        .min_by_key(worst)
                        .map_or(best, |e| if worst(&e) < worst(&best) { e } else { best });
                }
                errors.push(*best.iter().max().expect("three channels") as u8);
                edge.push(is_edge);
                squared_error_sum += best.iter().map(|&e| f64::from(e * e)).sum::<f64>();
            }
        }
        Self { width, height, errors, edge, non_finite, squared_error_sum }
    }

    pub fn pixel_count(&self) -> usize {
        self.errors.len()
    }

    pub fn edge_count(&self) -> usize {
        self.edge.iter().filter(|&&e| e).count()
    }

    pub fn interior_count(&self) -> usize {
        self.pixel_count() - self.edge_count()
    }

    /// Share of interior pixels within `steps` 8-bit steps of the reference.
    pub fn interior_share_within(&self, steps: u8) -> f64 {
        let within = self.errors.iter().zip(&self.edge).filter(|&(&e, &edge)| !edge && e <= steps).count();
        within as f64 / self.interior_count().max(1) as f64
    }

    /// Edge pixels farther than `steps` from every reference pixel in their 3x3 neighbourhood.
    pub fn edge_failures(&self, steps: u8) -> usize {
        self.errors.iter().zip(&self.edge).filter(|&(&e, &edge)| edge && e > steps).count()
    }

    pub fn max_error(&self) -> u8 {
        self.errors.iter().copied().max().unwrap_or(0)
    }

    /// The error that 99.9% of pixels do not exceed.
    pub fn percentile_error(&self, fraction: f64) -> u8 {
        let mut sorted = self.errors.clone();
        sorted.sort_unstable();
        let k = ((sorted.len() as f64 * fraction).ceil() as usize).clamp(1, sorted.len().max(1)) - 1;
        sorted.get(k).copied().unwrap_or(0)
    }

    pub fn mean_error(&self) -> f64 {
        self.errors.iter().map(|&e| f64::from(e)).sum::<f64>() / self.pixel_count().max(1) as f64
    }

    /// Peak signal-to-noise ratio over 8-bit RGB, infinite for identical images.
    pub fn psnr_db(&self) -> f64 {
        let mse = self.squared_error_sum / (3 * self.pixel_count().max(1)) as f64;
        if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0 * 255.0 / mse).log10() }
    }

    /// The 1-step acceptance rule of the tests: 99.9% of interior pixels within 1 step, every edge
    /// pixel within 1 step of its reference neighbourhood, no NaN/Inf.
    pub fn passes_one_step_bound(&self) -> bool {
        self.non_finite == 0 && self.interior_share_within(1) >= 0.999 && self.edge_failures(1) == 0
    }

    /// A readable summary, as `lantern accuracy` prints it.
    pub fn report(&self) -> String {
        let psnr = self.psnr_db();
        let psnr = if psnr.is_infinite() { "inf (identical)".to_string() } else { format!("{psnr:.2} dB") };
        let total = self.pixel_count().max(1) as f64;
        format!(
            "max error: {} steps (8-bit sRGB)\n\
             99.9th percentile error: {} steps\n\
             mean error: {:.4} steps\n\
             PSNR: {psnr}\n\
             NaN/Inf pixels: {}\n\
             pixels compared: {} ({:.2}% interior, compared directly; {:.2}% edge, against a 3x3 neighbourhood)\n\
             interior within 1 step: {:.4}%\n\
             edge pixels beyond 1 step of their neighbourhood: {}",
            self.max_error(),
            self.percentile_error(0.999),
            self.mean_error(),
            self.non_finite,
            self.pixel_count(),
            100.0 * self.interior_count() as f64 / total,
            100.0 * self.edge_count() as f64 / total,
            100.0 * self.interior_share_within(1),
            self.edge_failures(1),
        )
    }

    /// A picture of the difference: the reference dimmed, 1 step blue, 2-3 orange, 4+ red,
    /// NaN/Inf magenta.
    pub fn heatmap(&self, reference: &ReferenceImage) -> image::RgbaImage {
        image::RgbaImage::from_fn(self.width, self.height, |x, y| {
            let i = (y * self.width + x) as usize;
            match self.errors[i] {
                0 => {
                    let c = reference.linear[i] * 0.35;
                    image::Rgba([linear_to_srgb8(c.x), linear_to_srgb8(c.y), linear_to_srgb8(c.z), 255])
                }
                1 => image::Rgba([40, 90, 255, 255]),
                2..=3 => image::Rgba([255, 160, 0, 255]),
                255 => image::Rgba([255, 0, 255, 255]),
                _ => image::Rgba([255, 0, 0, 255]),
            }
        })
    }
}
