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
