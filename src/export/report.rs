//! How far a glTF reader's picture will be from Lantern's (`lantern export --report`): the f64
//! reference traces the scene once, and for every pixel each light's terms are taken as Lantern
//! lights them and as a reader of the file's standard values alone does (inverse-square
//! falloff times the written intensity, the format's cone edge, no ambient term). For each light
//! alone and for all of them, the largest and the mean difference in 8-bit steps.

use glam::DVec3;
use rayon::prelude::*;

use super::mapping::{self, DistanceSpan};
use crate::elements::{Light, LightKind};
use crate::reference::{Probe, Tracer};
use crate::scene::view::{LightView, SceneView};
use crate::scene::{Name, Scene};

/// One light's part of the report (or the whole image's, named "all lights").
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LightFidelity {
    pub name: String,
    /// The largest difference over the image, in 8-bit sRGB steps (of any channel).
    pub max_steps: u8,
    /// The mean over every pixel.
    pub mean_steps: f64,
    /// Pixels more than one step apart.
    pub pixels_over_one_step: usize,
}

/// The report: each light with the others as Lantern lights them, then all lights at once.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FidelityReport {
    pub width: u32,
    pub height: u32,
    pub lights: Vec<LightFidelity>,
    pub all: LightFidelity,
    /// Per pixel of the whole image, the difference in steps (row by row), for a heatmap.
    #[serde(skip)]
    pub all_steps: Vec<u8>,
    /// The same for each light alone.
    #[serde(skip)]
    pub light_steps: Vec<Vec<u8>>,
}

/// How a reader of the standard values scales one light's diffuse and specular terms.
struct Reading {
    /// The written intensity's falloff factor (`s` of `docs/export.md`; 1 for directional).
    factor: f64,
    /// Inner and outer cone angles (spot lights).
    cones: Option<[f64; 2]>,
}

impl Reading {
    fn new(light: &Light, span: Option<DistanceSpan>) -> Self {
        match light.kind {
            LightKind::Directional => Self { factor: 1.0, cones: None },
            LightKind::Point => Self { factor: mapping::inverse_square_factor(light.attenuation, span).0, cones: None },
            LightKind::Spot { cutoff_deg, exponent } => Self {
                factor: mapping::inverse_square_factor(light.attenuation, span).0,
                cones: Some(mapping::spot_cones(cutoff_deg, exponent).0),
            },
        }
    }

    /// The factor on Lantern's diffuse and specular terms at `p` where Lantern has
    /// `attenuation` and `spot_factor`: the reader's falloff and cone over Lantern's.
    fn scale(&self, light: &LightView, p: DVec3, distance: Option<f64>, attenuation: f64, spot_factor: f64) -> f64 {
        let falloff = match distance {
            Some(d) if attenuation > 0.0 => self.factor / (d * d).max(1e-300) / attenuation,
            Some(_) => 0.0,
            None => 1.0,
        };
        let cone = match self.cones {
            Some([inner, outer]) if spot_factor > 0.0 => {
                let to_point = (p - light.position).normalize_or_zero();
                mapping::gltf_cone_falloff(to_point.dot(light.direction), inner, outer) / spot_factor
            }
            Some(_) => 0.0,
            None => 1.0,
        };
        falloff * cone
    }
}

/// Traces `view` (light meshes hidden, as the file has none) at `width` x `height` and compares,
/// pixel by pixel, Lantern's lighting with a reader's of the standard values `scene` exports to.
pub fn fidelity(scene: &mut Scene, view: &SceneView, width: u32, height: u32) -> FidelityReport {
    let bounds = super::gltf::drawn_bounds(scene);
    Readers::new(scene, view, bounds).trace(view, width, height)
}

/// How a reader of the file sees each light of a view: what [`fidelity`] reads of the scene,
/// so the tracing can run on another thread.
pub struct Readers {
    names: Vec<String>,
    readings: Vec<Reading>,
}

impl Readers {
    /// For each light of `view`, its name and the standard values an export writes for it, the
    /// falloff fitted over `bounds` (the exported meshes' world box).
    pub fn new(scene: &Scene, view: &SceneView, bounds: Option<(DVec3, DVec3)>) -> Self {
        let mut names = Vec::with_capacity(view.lights.len());
        let mut readings = Vec::with_capacity(view.lights.len());
        for (i, light_view) in view.lights.iter().enumerate() {
            let entity = view.light_ids.get(i).and_then(|id| scene.entity(*id));
            let light = entity.and_then(|e| scene.world.get::<Light>(e)).copied();
            let name =
                entity.and_then(|e| scene.world.get::<Name>(e)).map_or_else(|| format!("light {i}"), |n| n.0.clone());
            let span = bounds.map(|(lo, hi)| super::gltf::distance_span(light_view.position, lo, hi));
            readings.push(light.map_or(Reading { factor: 1.0, cones: None }, |l| Reading::new(&l, span)));
            names.push(name);
        }
        Self { names, readings }
    }

    /// The report of [`fidelity`].
    pub fn trace(self, view: &SceneView, width: u32, height: u32) -> FidelityReport {
        let Self { names, readings } = self;
        trace(view, &names, &readings, width, height)
    }
}

fn trace(view: &SceneView, names: &[String], readings: &[Reading], width: u32, height: u32) -> FidelityReport {
    let tracer = Tracer::new(view, width, height);
    let count = view.lights.len();
    // Per pixel: the whole image's steps, then each light's.
    let rows: Vec<Vec<Vec<u8>>> = (0..height)
        .into_par_iter()
        .map(|y| {
            (0..width)
                .map(|x| {
                    let probe = tracer.probe(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let Probe::Surface(surface) = probe else { return vec![0; count + 1] };
                    let lantern = surface.total;
                    let mut read_all = surface.emissive;
                    let mut out = vec![0; count + 1];
                    for (i, terms) in surface.lights.iter().enumerate() {
                        let own = if terms.reaches { terms.total() } else { DVec3::ZERO };
                        let read = if terms.reaches {
                            let scale = readings[i].scale(
                                &view.lights[i],
                                surface.position,
                                terms.distance,
                                terms.attenuation,
                                terms.spot_factor,
                            );
                            (terms.diffuse + terms.specular) * scale
                        } else {
                            DVec3::ZERO
                        };
                        read_all += read;
                        out[i + 1] = steps(lantern, lantern - own + read);
                    }
                    out[0] = steps(lantern, read_all);
                    out
                })
                .collect()
        })
        .collect();
    let pixels: Vec<&Vec<u8>> = rows.iter().flatten().collect();
    let summarise = |name: String, k: usize| {
        let values: Vec<u8> = pixels.iter().map(|p| p[k]).collect();
        let figures = LightFidelity {
            name,
            max_steps: values.iter().copied().max().unwrap_or(0),
            mean_steps: values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len().max(1) as f64,
            pixels_over_one_step: values.iter().filter(|&&v| v > 1).count(),
        };
        (figures, values)
    };
    let (all, all_steps) = summarise("all lights".to_owned(), 0);
    let (lights, light_steps): (Vec<_>, Vec<_>) =
        names.iter().enumerate().map(|(i, n)| summarise(n.clone(), i + 1)).unzip();
    FidelityReport { width, height, lights, all, all_steps, light_steps }
}

/// The largest difference of the three channels between two linear colours, in 8-bit sRGB steps.
fn steps(a: DVec3, b: DVec3) -> u8 {
    let encode = |c: DVec3| c.to_array().map(crate::shading::linear_to_srgb8);
    let (a, b) = (encode(a), encode(b));
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)
}

/// A picture of `steps` (`width` x `height`): black where the reader matches Lantern, then red
/// to yellow to white as the difference grows to 32 steps and more.
pub fn heatmap(steps: &[u8], width: u32, height: u32) -> image::RgbImage {
    image::RgbImage::from_fn(width, height, |x, y| {
        let s = f64::from(steps[(y * width + x) as usize]);
        let t = (s / 32.0).min(1.0);
        let ramp = |from: f64| (((t - from) * 3.0).clamp(0.0, 1.0) * 255.0) as u8;
        image::Rgb([ramp(0.0), ramp(1.0 / 3.0), ramp(2.0 / 3.0)])
    })
}
