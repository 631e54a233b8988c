//! Why a pixel has its colour: the reference renderer's surface at the pixel's centre and each
//! light's terms (adding up exactly to the colour it renders), with names, shares and the GPU
//! light mask's skips. `lantern probe` prints it; the editor's probe tool shows it.

use std::collections::HashMap;

use glam::DVec3;

use crate::reference::{Probe, Tracer};
use crate::scene::Scene;
use crate::scene::components::{EntityId, Light, LightKind, Name};
use crate::scene::view::SceneView;
use crate::shading::{LightTerms, linear_to_srgb8};

/// One light's row of the report.
pub struct LightRow {
    pub id: u64,
    pub name: String,
    pub kind: LightKind,
    pub terms: LightTerms,
    /// Skipped by the GPU's light mask for the draw hit (never for lights past 256).
    pub skipped: bool,
}

pub fn srgb8(c: DVec3) -> [u8; 3] {
    [c.x, c.y, c.z].map(linear_to_srgb8)
}

/// The share of `part` in `whole`: the sum of its channels over the whole's (0 for a black whole).
pub fn share(part: DVec3, whole: DVec3) -> f64 {
    let whole = whole.x + whole.y + whole.z;
    if whole > 0.0 { (part.x + part.y + part.z) / whole } else { 0.0 }
}

pub fn kind_name(kind: LightKind) -> &'static str {
    match kind {
        LightKind::Directional => "directional",
        LightKind::Point => "point",
        LightKind::Spot { .. } => "spot",
    }
}

/// Names of entities by id.
pub fn names(scene: &mut Scene) -> HashMap<u64, String> {
    let world = &mut scene.world;
    world.query::<(&EntityId, &Name)>().iter(world).map(|(id, name)| (id.0, name.0.clone())).collect()
}

/// Everything the probe found, for either output.
pub struct Report {
    pub pixel: (u32, u32),
    pub size: (u32, u32),
    pub probe: Probe,
    /// The entity hit (id and name), `None` for the background.
    pub entity: Option<(u64, String)>,
    pub rows: Vec<LightRow>,
}

impl Report {
    pub fn color(&self) -> DVec3 {
        self.probe.color()
    }

    pub fn what(&self) -> &'static str {
        match &self.probe {
            Probe::Surface(_) => "surface",
            Probe::Unlit { .. } => "light mesh (unlit)",
            Probe::Background { .. } => "background",
        }
    }
}

/// Probes pixel `pixel` of `view` drawn at `size`; `scene` names the entities and lights.
pub fn probe(scene: &mut Scene, view: &SceneView, (x, y): (u32, u32), (width, height): (u32, u32)) -> Report {
    let names = names(scene);
    let kinds: HashMap<u64, LightKind> = {
        let world = &mut scene.world;
        world.query::<(&EntityId, &Light)>().iter(world).map(|(id, l)| (id.0, l.kind)).collect()
    };
    let tracer = Tracer::new(view, width, height);
    let probe = tracer.probe(f64::from(x) + 0.5, f64::from(y) + 0.5);
    let (entity, rows) = match &probe {
        Probe::Surface(surface) => {
            let draw = &view.draws[surface.draw as usize];
            let mask = crate::render::draw_list::light_mask_of_draw(view, surface.draw as usize);
            let rows: Vec<LightRow> = surface
                .lights
                .iter()
                .zip(&view.light_ids)
                .enumerate()
                .map(|(i, (terms, &id))| LightRow {
                    id,
                    name: names.get(&id).cloned().unwrap_or_default(),
                    kind: kinds.get(&id).copied().unwrap_or(LightKind::Point),
                    terms: *terms,
                    skipped: i < 256 && mask.is_some_and(|m| m[i / 32] & (1 << (i % 32)) == 0),
                })
                .collect();
            (Some((draw.entity_id, names.get(&draw.entity_id).cloned().unwrap_or_default())), rows)
        }
        Probe::Unlit { draw, .. } => {
            let id = view.draws[*draw as usize].entity_id;
            (Some((id, names.get(&id).cloned().unwrap_or_default())), Vec::new())
        }
        Probe::Background { .. } => (None, Vec::new()),
    };
    Report { pixel: (x, y), size: (width, height), probe, entity, rows }
}

/// A false-colour view of an image: what each pixel's light is, rather than its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FalseColour {
    /// Each pixel in the colour of the light that adds most to it (a legend names them).
    BrightestLight,
    /// Where any channel passes 1 before clamping (clips), and where every channel is under one
    /// 8-bit step (black in the image); the rest in grey.
    Exposure,
}

/// The colours of the brightest-light view, one per light in order (repeating past 12).
pub const LIGHT_PALETTE: [[u8; 3]; 12] = [
    [230, 25, 75],
    [60, 180, 75],
    [255, 225, 25],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
    [210, 245, 60],
    [250, 190, 212],
    [0, 128, 128],
    [170, 110, 40],
];
/// Pixels with no surface, or lit by no light.
pub const NOTHING_COLOUR: [u8; 3] = [24, 24, 24];
/// Light meshes (unlit).
pub const LIGHT_MESH_COLOUR: [u8; 3] = [255, 255, 255];
/// The exposure view's clipping and too-dark colours.
pub const CLIPPED_COLOUR: [u8; 3] = [255, 0, 0];
pub const UNDER_ONE_STEP_COLOUR: [u8; 3] = [0, 64, 255];

/// The false-colour pixel for `probe`, and for the brightest-light view the index of the light.
pub fn false_colour_of(probe: &Probe, kind: FalseColour) -> ([u8; 3], Option<usize>) {
    match kind {
        FalseColour::BrightestLight => match probe {
            Probe::Background { .. } => (NOTHING_COLOUR, None),
            Probe::Unlit { .. } => (LIGHT_MESH_COLOUR, None),
            Probe::Surface(s) => {
                let brightest = s
                    .lights
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.reaches)
                    .map(|(i, t)| (i, t.total().element_sum()))
                    .filter(|(_, sum)| *sum > 0.0)
                    .fold(None, |best: Option<(usize, f64)>, (i, sum)| match best {
                        Some((_, b)) if b >= sum => best,
                        _ => Some((i, sum)),
                    });
                match brightest {
                    Some((i, _)) => (LIGHT_PALETTE[i % LIGHT_PALETTE.len()], Some(i)),
                    None => (NOTHING_COLOUR, None),
                }
            }
        },
        FalseColour::Exposure => {
            let c = probe.color();
            if c.max_element() > 1.0 {
                (CLIPPED_COLOUR, None)
            } else if srgb8(c) == [0, 0, 0] {
                (UNDER_ONE_STEP_COLOUR, None)
            } else {
                // Grey by the pixel's own brightness, so the picture stays readable.
                let grey = linear_to_srgb8(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z);
                ([grey; 3], None)
            }
        }
    }
}

/// The false-colour image of `view` at `width` x `height`, traced by the reference renderer
/// (rows in parallel), and its legend: each colour with what it means.
pub fn false_colour_image(
    scene: &mut Scene,
    view: &SceneView,
    (width, height): (u32, u32),
    kind: FalseColour,
) -> (image::RgbImage, Vec<([u8; 3], String)>) {
    use rayon::prelude::*;
    let tracer = Tracer::new(view, width, height);
    let rows: Vec<Vec<([u8; 3], Option<usize>)>> = (0..height)
        .into_par_iter()
        .map(|y| {
            (0..width).map(|x| false_colour_of(&tracer.probe(f64::from(x) + 0.5, f64::from(y) + 0.5), kind)).collect()
        })
        .collect();
    let mut image = image::RgbImage::new(width, height);
    let mut used = vec![false; view.lights.len()];
    for (y, row) in rows.iter().enumerate() {
        for (x, (colour, light)) in row.iter().enumerate() {
            image.put_pixel(x as u32, y as u32, image::Rgb(*colour));
            if let Some(i) = light {
                used[*i] = true;
            }
        }
    }
    let legend = match kind {
        FalseColour::BrightestLight => {
            let names = names(scene);
            let mut legend: Vec<([u8; 3], String)> = view
                .light_ids
                .iter()
                .enumerate()
                .filter(|(i, _)| used[*i])
                .map(|(i, id)| {
                    let name = names.get(id).cloned().unwrap_or_else(|| format!("light {id}"));
                    (LIGHT_PALETTE[i % LIGHT_PALETTE.len()], name)
                })
                .collect();
            legend.push((NOTHING_COLOUR, "no surface, or no light".to_owned()));
            legend.push((LIGHT_MESH_COLOUR, "a light's mesh".to_owned()));
            legend
        }
        FalseColour::Exposure => vec![
            (CLIPPED_COLOUR, "a channel over 1 before clamping (clips)".to_owned()),
            (UNDER_ONE_STEP_COLOUR, "every channel under one 8-bit step (black)".to_owned()),
            ([128, 128, 128], "in range: grey by brightness".to_owned()),
        ],
    };
    (image, legend)
}
