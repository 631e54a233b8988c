//! The pointer as a hand moves it in the editor's kittests: to a point, pressed, moved a step a
//! frame, released; and where a point or an entity is on the viewport's screen, to click it,
//! drag it or drag onto it.

use egui::{PointerButton, Pos2};
use egui_kittest::Harness;
use glam::DVec3;
use lantern::editor::EditorApp;

/// A press or release of `which` at `pos`, with no modifier held.
pub fn button(pos: Pos2, which: PointerButton, pressed: bool) -> egui::Event {
    egui::Event::PointerButton { pos, button: which, pressed, modifiers: egui::Modifiers::NONE }
}

/// Moves the pointer from `from` to `to` in `steps` frames, as a hand does. (A frame may ask
/// for more while a file dialog reads its folder: that is let run out.)
pub fn glide(harness: &mut Harness<'_, EditorApp>, from: Pos2, to: Pos2, steps: u32) {
    for i in 1..=steps {
        harness.event(egui::Event::PointerMoved(from + (to - from) * (i as f32 / steps as f32)));
        let _ = harness.run_ok();
    }
}

/// A click of `which` at `at`: the pointer arrives, then the button goes down and up in frames
/// of their own.
pub fn click(harness: &mut Harness<'_, EditorApp>, at: Pos2, which: PointerButton) {
    harness.event(egui::Event::PointerMoved(at));
    harness.run();
    harness.event(button(at, which, true));
    harness.run();
    harness.event(button(at, which, false));
    harness.run();
}

/// A drag of `which` from `from` to `to`: the pointer arrives and presses, moves in `steps`
/// frames (`each` sees the harness after every one, to watch the drag), and is released at `to`.
pub fn drag(
    harness: &mut Harness<'_, EditorApp>,
    which: PointerButton,
    from: Pos2,
    to: Pos2,
    steps: u32,
    mut each: impl FnMut(&mut Harness<'_, EditorApp>, u32),
) {
    harness.event(egui::Event::PointerMoved(from));
    harness.run();
    harness.event(button(from, which, true));
    harness.run();
    for i in 1..=steps {
        harness.event(egui::Event::PointerMoved(from + (to - from) * (i as f32 / steps as f32)));
        harness.run();
        each(harness, i);
    }
    harness.event(button(to, which, false));
    harness.run();
}

/// Where the world point `p` is on the screen, in the viewport as last laid out.
pub fn on_screen(app: &EditorApp, p: DVec3) -> Pos2 {
    let rect = app.state.viewport.rect;
    let aspect = f64::from(rect.width()) / f64::from(rect.height());
    let at = app.state.camera.project(p, aspect).expect("the point is in front of the viewport's camera");
    egui::pos2(rect.left() + at.x as f32 * rect.width(), rect.top() + at.y as f32 * rect.height())
}

/// Where the entity named `name` is on the screen (its world origin).
pub fn entity_on_screen(app: &mut EditorApp, name: &str) -> Pos2 {
    let id = super::id_named(&mut app.state.doc.scene_for_queries().world, name);
    let world = app.state.doc.world_from_local(id).expect("a placed entity").translation;
    on_screen(app, world)
}
