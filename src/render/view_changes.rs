//! What changed from one one-shot [`SceneView`] to the next (tests, `lantern render`), so that
//! a pass prepared from views uploads only that: the draws that differ, slot by slot, and
//! whether the light list differs.

use crate::scene::view::{DrawItem, LightView, SceneView};

/// The draws and lights of the last view a pass was prepared from.
#[derive(Default)]
pub(crate) struct LastView {
    items: Vec<Option<DrawItem>>,
    lights: Vec<LightView>,
}

/// A view as draw slots, and what differs in it from the last view.
pub(crate) struct ViewChanges {
    /// The view's draws, one slot each, padded with empty slots to the last view's length.
    pub items: Vec<Option<DrawItem>>,
    /// The slots whose draw differs, in order.
    pub dirty: Vec<u32>,
    pub lights_changed: bool,
}

impl LastView {
    /// What differs in `view` from the last view.
    pub fn changes(&self, view: &SceneView) -> ViewChanges {
        let items: Vec<Option<DrawItem>> = view.draws.iter().cloned().map(Some).collect();
        let mut dirty: Vec<u32> = (0..items.len().max(self.items.len()) as u32)
            .filter(|&i| items.get(i as usize) != self.items.get(i as usize))
            .collect();
        let mut padded = items;
        padded.resize(padded.len().max(self.items.len()), None);
        dirty.sort_unstable();
        ViewChanges { items: padded, dirty, lights_changed: view.lights != self.lights }
    }

    /// Makes `items` (from [`LastView::changes`]) and `lights` the last view.
    pub fn remember(&mut self, items: Vec<Option<DrawItem>>, lights: &[LightView]) {
        self.items = items;
        self.lights.clear();
        self.lights.extend_from_slice(lights);
    }
}
