//! The editor's commands in one table (after Rerun's `UICommand`): each has its label, its
//! keyboard shortcuts, its tooltip, when it can run and what it does. The menus, the right-click
//! menus, the key handler and the tooltips all read it, so a shortcut is defined once, and menus
//! show it as the platform writes it (`ctx.format_shortcut`: Ctrl on Linux and Windows, ⌘ on a
//! Mac, where egui's COMMAND is Cmd).

use egui::{Key, KeyboardShortcut, Modifiers};

use super::camera::AxisView;
use super::layout::Keymap;
use super::state::{DialogPurpose, EditorState, Pending};
use super::viewport_state::GizmoKind;

/// One thing the user can ask the editor to do from a menu or a key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UiCommand {
    New,
    Open,
    Save,
    SaveAs,
    Import,
    ExportGltf,
    Quit,
    RenderImage,
    Undo,
    Redo,
    FrameSelected,
    Rename,
    Duplicate,
    Copy,
    Paste,
    Delete,
    ToggleHidden,
    ParentToActive,
    ClearParent,
    DropToFloor,
    AimAtActive,
    View(AxisView),
    LookThroughSceneCamera,
    ToggleOrthographic,
    /// The gizmo's mode (W, E, R in the gizmo keymap).
    GizmoMode(GizmoKind),
    /// A transform that follows the mouse (G, R, S in the Blender keymap).
    MouseTransform(GizmoKind),
}

/// When a command's keys are taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyScope {
    /// Always, even while a text field has the keyboard (saving, opening, rendering).
    Everywhere,
    /// Unless a text field, a menu or a dialog has the keyboard, or a Blender-style transform
    /// is taking keys.
    Editor,
    /// As [`KeyScope::Editor`], and not while flying (W, A, S, D, Q and E fly).
    SingleKey,
}

const COMMAND: Modifiers = Modifiers::COMMAND;
const COMMAND_SHIFT: Modifiers = Modifiers::COMMAND.plus(Modifiers::SHIFT);

impl UiCommand {
    /// Every command, in the order the key handler tries them: a shortcut with more modifiers
    /// before the same key with fewer (Ctrl+Shift+S before Ctrl+S), since egui matches Shift
    /// loosely.
    pub const ALL: [Self; 35] = [
        Self::SaveAs,
        Self::Save,
        Self::Open,
        Self::Import,
        Self::New,
        Self::RenderImage,
        Self::ExportGltf,
        Self::Quit,
        Self::Redo,
        Self::Undo,
        Self::Duplicate,
        Self::Copy,
        Self::Paste,
        Self::ParentToActive,
        Self::ClearParent,
        Self::AimAtActive,
        Self::View(AxisView::Back),
        Self::View(AxisView::Left),
        Self::View(AxisView::Bottom),
        Self::Delete,
        Self::GizmoMode(GizmoKind::Translate),
        Self::GizmoMode(GizmoKind::Rotate),
        Self::GizmoMode(GizmoKind::Scale),
        Self::MouseTransform(GizmoKind::Translate),
        Self::MouseTransform(GizmoKind::Rotate),
        Self::MouseTransform(GizmoKind::Scale),
        Self::ToggleHidden,
        Self::DropToFloor,
        Self::Rename,
        Self::FrameSelected,
        Self::View(AxisView::Front),
        Self::View(AxisView::Right),
        Self::View(AxisView::Top),
        Self::LookThroughSceneCamera,
        Self::ToggleOrthographic,
    ];

    /// What a menu calls it.
    pub fn label(self) -> &'static str {
        match self {
            Self::New => "New",
            Self::Open => "Open...",
            Self::Save => "Save",
            Self::SaveAs => "Save as...",
            Self::Import => "Import model...",
            Self::ExportGltf => "Export glTF...",
            Self::Quit => "Quit",
            Self::RenderImage => "Render image",
            Self::Undo => "Undo",
            Self::Redo => "Redo",
            Self::FrameSelected => "Frame selected",
            Self::Rename => "Rename",
            Self::Duplicate => "Duplicate",
            Self::Copy => "Copy",
            Self::Paste => "Paste",
            Self::Delete => "Delete",
            Self::ToggleHidden => "Hide",
            Self::ParentToActive => "Parent to active",
            Self::ClearParent => "Clear parent",
            Self::DropToFloor => "Drop to floor",
            Self::AimAtActive => "Aim lights at active",
            Self::View(AxisView::Front) => "Front",
            Self::View(AxisView::Back) => "Back",
            Self::View(AxisView::Right) => "Right",
            Self::View(AxisView::Left) => "Left",
            Self::View(AxisView::Top) => "Top",
            Self::View(AxisView::Bottom) => "Bottom",
            Self::LookThroughSceneCamera => "Look through the scene camera",
            Self::ToggleOrthographic => "Orthographic",
            Self::GizmoMode(GizmoKind::Translate) => "Move (W)",
            Self::GizmoMode(GizmoKind::Rotate) => "Rotate (E)",
            Self::GizmoMode(GizmoKind::Scale) => "Scale (R)",
            Self::MouseTransform(GizmoKind::Translate) => "Move with the mouse",
            Self::MouseTransform(GizmoKind::Rotate) => "Rotate with the mouse",
            Self::MouseTransform(GizmoKind::Scale) => "Scale with the mouse",
        }
    }

    /// What its tooltip says.
    pub fn tooltip(self) -> &'static str {
        match self {
            Self::New => "A new, empty scene (asks first if there are unsaved changes)",
            Self::Open => "Open a scene file or a model",
            Self::Save => "Save the scene to its file (atomically: a failed save leaves the old file)",
            Self::SaveAs => "Save the scene to a new file",
            Self::Import => "Add a model (OBJ, glTF, GLB) to the scene, framed and selected",
            Self::ExportGltf => "The scene as glTF 2.0 (.glb, or .gltf with its files beside it) for other tools",
            Self::Quit => "Close the editor (asks first if there are unsaved changes)",
            Self::RenderImage => "The active camera's picture at a chosen size, with the scene's own settings",
            Self::Undo => "Take back the last step",
            Self::Redo => "Make the step taken back again",
            Self::FrameSelected => "The view moves to show the selection (everything when nothing is selected)",
            Self::Rename => "Rename the active entity in the outliner",
            Self::Duplicate => "Copies of the selection, beside it, as one step",
            Self::Copy => "The selection to the clipboard",
            Self::Paste => "The clipboard's entities into the scene, as one step",
            Self::Delete => "Delete the selection and what is below it, as one step",
            Self::ToggleHidden => "Hide the selection, or show it when the active entity is hidden",
            Self::ParentToActive => "The other selected entities go under the active one, staying where they are",
            Self::ClearParent => "The selection goes to the top level, staying where it is",
            Self::DropToFloor => "The selection moves down until it rests on what is below it, or on the ground",
            Self::AimAtActive => "The selected lights and cameras turn to look at the active entity",
            Self::View(_) => "Look along an axis (orthographic when View > Axis views are orthographic)",
            Self::LookThroughSceneCamera => "The viewport looks from the scene's active camera",
            Self::ToggleOrthographic => "Switch the viewport between perspective and orthographic",
            Self::GizmoMode(_) => "What the gizmo changes",
            Self::MouseTransform(_) => {
                "Moves, rotates or scales the selection with the mouse; X, Y, Z constrain, typed numbers set \
                 the amount, Enter or a click confirms, Escape or a right click cancels"
            }
        }
    }

    /// Its shortcuts in `keymap`, the one menus show first; none where it has no key.
    pub fn shortcuts(self, keymap: Keymap) -> Vec<KeyboardShortcut> {
        let key = |modifiers, key| vec![KeyboardShortcut::new(modifiers, key)];
        let none = Modifiers::NONE;
        match self {
            Self::New => key(COMMAND, Key::N),
            Self::Open => key(COMMAND, Key::O),
            Self::Save => key(COMMAND, Key::S),
            Self::SaveAs => key(COMMAND_SHIFT, Key::S),
            Self::Import => key(COMMAND, Key::I),
            Self::RenderImage => key(none, Key::F12),
            Self::Quit => key(COMMAND, Key::Q),
            Self::Undo => key(COMMAND, Key::Z),
            Self::Redo => vec![KeyboardShortcut::new(COMMAND_SHIFT, Key::Z), KeyboardShortcut::new(COMMAND, Key::Y)],
            Self::Duplicate => key(COMMAND, Key::D),
            Self::Copy => key(COMMAND, Key::C),
            Self::Paste => key(COMMAND, Key::V),
            Self::ParentToActive => key(COMMAND, Key::P),
            Self::ClearParent => key(Modifiers::ALT, Key::P),
            Self::AimAtActive => key(COMMAND, Key::T),
            Self::View(view) => {
                let (modifiers, digit) = match view {
                    AxisView::Front => (none, Key::Num1),
                    AxisView::Back => (COMMAND, Key::Num1),
                    AxisView::Right => (none, Key::Num3),
                    AxisView::Left => (COMMAND, Key::Num3),
                    AxisView::Top => (none, Key::Num7),
                    AxisView::Bottom => (COMMAND, Key::Num7),
                };
                key(modifiers, digit)
            }
            Self::Delete => vec![KeyboardShortcut::new(none, Key::Delete), KeyboardShortcut::new(none, Key::X)],
            Self::ToggleHidden => key(none, Key::H),
            Self::DropToFloor => key(none, Key::End),
            Self::Rename => key(none, Key::F2),
            Self::FrameSelected => key(none, Key::F),
            Self::LookThroughSceneCamera => key(none, Key::Num0),
            Self::ToggleOrthographic => key(none, Key::Num5),
            Self::GizmoMode(kind) if keymap == Keymap::Gizmo => key(none, gizmo_key(kind, keymap)),
            Self::MouseTransform(kind) if keymap == Keymap::Blender => key(none, gizmo_key(kind, keymap)),
            Self::ExportGltf | Self::GizmoMode(_) | Self::MouseTransform(_) => Vec::new(),
        }
    }

    /// When its keys are taken.
    pub fn scope(self) -> KeyScope {
        match self {
            Self::New | Self::Open | Self::Save | Self::SaveAs | Self::Import | Self::RenderImage | Self::Quit => {
                KeyScope::Everywhere
            }
            Self::ExportGltf
            | Self::Undo
            | Self::Redo
            | Self::Duplicate
            | Self::Copy
            | Self::Paste
            | Self::ParentToActive
            | Self::ClearParent
            | Self::AimAtActive
            | Self::View(AxisView::Back | AxisView::Left | AxisView::Bottom) => KeyScope::Editor,
            _ => KeyScope::SingleKey,
        }
    }

    /// The shortcut a menu shows, as this platform writes it ("Ctrl+Shift+S", "⇧⌘S").
    pub fn shortcut_text(self, ctx: &egui::Context, keymap: Keymap) -> Option<String> {
        self.shortcuts(keymap).first().map(|s| ctx.format_shortcut(s))
    }

    /// Whether it can run now (a menu greys it out otherwise).
    pub fn enabled(self, state: &EditorState) -> bool {
        let selected = state.doc.selection().len();
        match self {
            Self::Undo => state.doc.history().undo_label().is_some(),
            Self::Redo => state.doc.history().redo_label().is_some(),
            Self::Rename => selected == 1,
            Self::Duplicate
            | Self::Copy
            | Self::Delete
            | Self::ToggleHidden
            | Self::ClearParent
            | Self::DropToFloor => selected > 0,
            Self::ParentToActive | Self::AimAtActive => selected >= 2,
            Self::Paste => !state.session.clipboard.is_empty(),
            _ => true,
        }
    }

    /// The label in a menu now: the step Undo and Redo would take, Hide or Show.
    pub fn menu_label(self, state: &EditorState) -> String {
        match self {
            Self::Undo => state.doc.history().undo_label().map_or_else(|| "Undo".into(), |l| format!("Undo {l}")),
            Self::Redo => state.doc.history().redo_label().map_or_else(|| "Redo".into(), |l| format!("Redo {l}")),
            Self::ToggleHidden if state.active_is_hidden() => "Show".into(),
            _ => self.label().into(),
        }
    }

    /// A menu item: label, shortcut and tooltip from the table; clicked, it runs and the menu
    /// closes.
    pub fn menu_item(self, ui: &mut egui::Ui, state: &mut EditorState) {
        let mut button = egui::Button::new(self.menu_label(state));
        if let Some(text) = self.shortcut_text(ui.ctx(), state.viewport.keymap) {
            button = button.shortcut_text(text);
        }
        let ctx = ui.ctx().clone();
        if ui.add_enabled(self.enabled(state), button).on_hover_text(self.tooltip()).clicked() {
            state.run_command(&ctx, self);
            ui.close();
        }
    }
}

/// The key of a transform kind in `keymap`: W, E, R (gizmo) or G, R, S (Blender).
fn gizmo_key(kind: GizmoKind, keymap: Keymap) -> Key {
    match (keymap, kind) {
        (Keymap::Gizmo, GizmoKind::Translate) => Key::W,
        (Keymap::Gizmo, GizmoKind::Rotate) => Key::E,
        (Keymap::Gizmo, GizmoKind::Scale) | (Keymap::Blender, GizmoKind::Rotate) => Key::R,
        (Keymap::Blender, GizmoKind::Translate) => Key::G,
        (Keymap::Blender, GizmoKind::Scale) => Key::S,
    }
}

impl EditorState {
    /// Does what `command` asks.
    pub fn run_command(&mut self, ctx: &egui::Context, command: UiCommand) {
        match command {
            UiCommand::New => self.guard(Pending::New),
            UiCommand::Open => self.open_dialog(DialogPurpose::Open),
            UiCommand::Save => {
                self.save();
            }
            UiCommand::SaveAs => self.open_dialog(DialogPurpose::SaveAs),
            UiCommand::Import => self.open_dialog(DialogPurpose::Import),
            UiCommand::ExportGltf => self.open_dialog(DialogPurpose::ExportGltf),
            UiCommand::Quit => self.guard(Pending::Quit),
            UiCommand::RenderImage => self.render_image(),
            UiCommand::Undo => self.undo(),
            UiCommand::Redo => self.redo(),
            UiCommand::FrameSelected => self.focus_selection(),
            UiCommand::Rename => {
                if let Some(&id) = self.doc.selection().last() {
                    self.panels.renaming = Some((id, self.doc.display_name(id)));
                }
            }
            UiCommand::Duplicate => self.duplicate_selection(),
            UiCommand::Copy => self.copy_selection(),
            UiCommand::Paste => self.paste(),
            UiCommand::Delete => self.delete_selection(),
            UiCommand::ToggleHidden => self.toggle_hidden(),
            UiCommand::ParentToActive => self.parent_to_active(),
            UiCommand::ClearParent => self.clear_parent(),
            UiCommand::DropToFloor => self.drop_to_floor(),
            UiCommand::AimAtActive => self.aim_at_active(),
            UiCommand::View(view) => self.camera.axis_view(view),
            UiCommand::LookThroughSceneCamera => self.look_through_scene_camera(),
            UiCommand::ToggleOrthographic => self.camera.orthographic = !self.camera.orthographic,
            UiCommand::GizmoMode(kind) => self.viewport.gizmo_kind = kind,
            UiCommand::MouseTransform(kind) => self.start_modal(ctx, kind),
        }
    }

    /// The keys of the frame: each command whose shortcut was pressed, where its scope lets it.
    pub(super) fn command_keys(&mut self, ctx: &egui::Context) {
        // A text field has the keyboard, or a menu or dialog is open: no editor shortcut takes
        // a key from it (typed paths and names keep every character).
        let typing = ctx.egui_wants_keyboard_input() || self.overlay_open(ctx);
        let taking_keys = typing || self.viewport.modal.is_some();
        let keymap = self.viewport.keymap;
        // Most frames (pointer moves, repaints) press no key: nothing to look up.
        if !ctx.input(|i| i.events.iter().any(|e| matches!(e, egui::Event::Key { pressed: true, .. }))) {
            return;
        }
        for command in UiCommand::ALL {
            let allowed = match command.scope() {
                KeyScope::Everywhere => true,
                KeyScope::Editor => !taking_keys,
                KeyScope::SingleKey => !taking_keys && !self.viewport.flying,
            };
            if allowed
                && command.shortcuts(keymap).iter().any(|shortcut| ctx.input_mut(|i| i.consume_shortcut(shortcut)))
            {
                self.run_command(ctx, command);
            }
        }
        if !taking_keys && !self.viewport.flying {
            self.escape_key(ctx);
        }
    }

    /// Whether the active entity is hidden (its menu item then reads "Show").
    pub fn active_is_hidden(&self) -> bool {
        let hidden = |e| self.doc.world().get::<crate::scene::components::Hidden>(e).is_some();
        self.doc.selection().last().and_then(|id| self.doc.entity(*id)).is_some_and(hidden)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_two_commands_share_a_shortcut_in_a_keymap() {
        for keymap in [Keymap::Gizmo, Keymap::Blender] {
            let mut seen: Vec<(KeyboardShortcut, UiCommand)> = Vec::new();
            for command in UiCommand::ALL {
                for shortcut in command.shortcuts(keymap) {
                    let clash = seen.iter().find(|(s, _)| *s == shortcut);
                    assert!(clash.is_none(), "{keymap:?}: {command:?} and {clash:?} share {shortcut:?}");
                    seen.push((shortcut, command));
                }
            }
        }
    }

    #[test]
    fn each_command_is_listed_once_with_its_own_label() {
        for (i, a) in UiCommand::ALL.iter().enumerate() {
            for b in &UiCommand::ALL[i + 1..] {
                assert_ne!(a, b, "listed twice");
                assert_ne!(a.label(), b.label(), "{a:?} and {b:?}");
            }
            assert!(!a.tooltip().is_empty(), "{a:?}");
        }
    }

    #[test]
    fn a_shortcut_with_more_modifiers_is_tried_before_the_same_key_with_fewer() {
        // egui matches Shift loosely: Ctrl+Z also matches a Ctrl+Shift+Z press, so Redo first.
        let position = |c: UiCommand| UiCommand::ALL.iter().position(|x| *x == c).unwrap();
        for keymap in [Keymap::Gizmo, Keymap::Blender] {
            for a in UiCommand::ALL {
                for b in UiCommand::ALL {
                    for (sa, sb) in a
                        .shortcuts(keymap)
                        .iter()
                        .flat_map(|sa| b.shortcuts(keymap).into_iter().map(move |sb| (*sa, sb)))
                    {
                        if sa.logical_key == sb.logical_key
                            && sa.modifiers.contains(sb.modifiers)
                            && sa.modifiers != sb.modifiers
                        {
                            assert!(position(a) < position(b), "{a:?} ({sa:?}) must come before {b:?} ({sb:?})");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn menus_write_shortcuts_as_the_platform_does() {
        let ctx = egui::Context::default();
        let text = |os, command: UiCommand, keymap| {
            ctx.set_os(os);
            let mut text = None;
            // Formatting looks at the fonts, which exist once a pass has begun.
            let _ = ctx.run_ui(egui::RawInput::default(), |ui| text = command.shortcut_text(ui.ctx(), keymap));
            text
        };
        let linux = egui::os::OperatingSystem::Nix;
        assert_eq!(text(linux, UiCommand::SaveAs, Keymap::Gizmo).as_deref(), Some("Ctrl+Shift+S"));
        assert_eq!(text(linux, UiCommand::Redo, Keymap::Gizmo).as_deref(), Some("Ctrl+Shift+Z"));
        let mac = text(egui::os::OperatingSystem::Mac, UiCommand::Save, Keymap::Gizmo).unwrap();
        assert!((mac.contains('⌘') || mac.starts_with("Cmd")) && !mac.contains("Ctrl"), "{mac}");
        let scale = |kind, keymap| text(linux, kind, keymap);
        assert_eq!(scale(UiCommand::GizmoMode(GizmoKind::Scale), Keymap::Gizmo).as_deref(), Some("R"));
        assert_eq!(scale(UiCommand::GizmoMode(GizmoKind::Scale), Keymap::Blender), None);
        assert_eq!(scale(UiCommand::MouseTransform(GizmoKind::Scale), Keymap::Blender).as_deref(), Some("S"));
    }
}
