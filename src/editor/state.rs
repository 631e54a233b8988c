//! The editor's state: what every panel reads and every action changes, in groups (the
//! document, the viewport's camera and UI, what the panels remember, the session, messages,
//! dialogs, jobs on worker threads). Actions live in `commands`, menus in `menus`, dialogs in
//! `dialogs`; `app` draws the frame.

use std::path::PathBuf;

use egui_dock::DockState;
use egui_file_dialog::FileDialog;

use super::camera::ViewportCamera;
use super::document::{Clipboard, Document};
use super::import_job::ImportJob;
use super::layout::{EditorSettings, Tab};
use super::render_job::RenderJob;
use super::viewport_state::ViewportUi;
use crate::image_io::LinearImage;

/// How bad a log line is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// One line of the Log panel.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub level: Level,
    pub text: String,
}

/// What the file dialog is open for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum DialogPurpose {
    Open,
    SaveAs,
    Import,
    /// The Render window's picture, in this format ("png" or "exr").
    SaveRender(&'static str),
    /// The scene as glTF (`.glb` or `.gltf`).
    ExportGltf,
}

/// An action that would lose unsaved changes, waiting for the user's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    New,
    Open(PathBuf),
    Quit,
}

/// The outliner's rows (entity, depth), with the document instance and state they were made for.
pub(super) type OutlinerRows = ((u64, (u64, bool), String), Vec<(bevy_ecs::entity::Entity, usize)>);

/// Everything the panels share, in groups.
pub struct EditorState {
    pub doc: Document,
    /// The viewport's camera (orbit, pan, zoom, fly; editor state, not the scene's cameras).
    pub camera: ViewportCamera,
    /// The viewport's UI: gizmo, snapping, tools, probe, the frame budget.
    pub viewport: ViewportUi,
    /// What the panels remember between frames.
    pub panels: PanelMemory,
    /// This run of the editor: settings, layout, clipboard, autosave.
    pub session: Session,
    /// The Log and the status line.
    pub messages: Messages,
    /// The file dialog and the questions being asked.
    pub dialogs: Dialogs,
    /// Work on worker threads: an import, an export, the Render window's render.
    pub jobs: Jobs,
    /// Set when the editor should close (the window obeys).
    pub quit: bool,
}

/// What the panels remember between frames.
#[derive(Default)]
pub struct PanelMemory {
    /// The inspector's message for a refused value: the field's label and the message.
    pub inspector_error: Option<(String, String)>,
    /// The entity the inspector showed last (a refused value's message goes with it).
    pub(super) inspected: Option<u64>,
    /// The Euler angles the inspector showed last: entity, the rotation they were for, degrees.
    pub(super) euler_shown: Option<(u64, glam::DQuat, glam::DVec3)>,
    /// The outliner's rows (entity and depth) and the document state they were made for.
    pub(super) outliner_rows: Option<OutlinerRows>,
    /// The outliner's search text: only rows whose name contains it (and those above them) show.
    pub outliner_filter: String,
    /// The search field had the keyboard in the last pass (Escape there clears it).
    pub(super) outliner_search_focused: bool,
    /// The history state the History panel last scrolled to.
    pub(super) history_seen: Option<(usize, usize)>,
    /// The outliner's rename in progress: entity id and text.
    pub renaming: Option<(u64, String)>,
    /// Model and scene files for the Assets panel, found when the folder changes.
    pub assets: Option<(PathBuf, Vec<PathBuf>)>,
}

/// This run of the editor: its settings and layout, the clipboard and autosave.
pub struct Session {
    pub settings: EditorSettings,
    pub config_dir: PathBuf,
    pub layout_name: String,
    /// A layout name being typed in Window > Save layout.
    pub(super) layout_name_edit: Option<String>,
    /// A new layout the dock should switch to at the end of the frame.
    pub(super) layout_request: Option<DockState<Tab>>,
    pub clipboard: Clipboard,
    pub autosave: super::autosave::Autosave,
    /// Writes recovery files off the UI thread.
    pub autosave_writer: super::autosave::Writer,
}

/// The Log panel's lines and the status line's message.
#[derive(Default)]
pub struct Messages {
    pub log: Vec<LogLine>,
    /// The last message for the user (an error, a finished import), shown in the status line
    /// until the next action, with when it was shown.
    pub status: Option<(Level, String)>,
}

/// Work on worker threads, each with its progress window.
#[derive(Default)]
pub struct Jobs {
    /// A model being imported on a worker thread.
    pub import_job: Option<ImportJob>,
    /// A finished import's big meshes' uploads, prepared on its worker, for the viewport's
    /// renderer to take before its next frame.
    pub prepared_meshes: Vec<crate::render::mesh_prep::PreparedMesh>,
    /// Frame the selection once the schedule has run (after an import).
    pub(super) focus_after_update: bool,
    /// A glTF export being written on a worker thread.
    pub export_job: Option<super::export_job::ExportJob>,
    /// The Render window (F12): what to render, the render running, the last picture.
    pub render: RenderWindow,
}

/// What the panels show that an action in the middle of a pass can change: the document and
/// its step, the selection, the soloed light, the layout. (A drag's live values are left out:
/// they change every frame of the drag, and the next frame shows them.)
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ShownState {
    document: (u64, u64),
    selection: Vec<u64>,
    solo: Option<u64>,
    layout: String,
    status: Option<String>,
}

impl EditorState {
    pub(super) fn shown_state(&self) -> ShownState {
        ShownState {
            document: (self.doc.instance(), self.doc.history().serial()),
            selection: self.doc.selection().to_vec(),
            solo: self.doc.solo(),
            layout: self.session.layout_name.clone(),
            status: self.messages.status.as_ref().map(|(_, text)| text.clone()),
        }
    }
}

/// The file dialog and the questions the editor may be asking, each waiting for an answer.
#[derive(Default)]
pub struct Dialogs {
    pub(super) file: FileDialog,
    /// What the file dialog is open for.
    pub(super) purpose: Option<DialogPurpose>,
    /// An action that would lose unsaved changes, waiting for Save, Don't save or Cancel.
    pub pending: Option<Pending>,
    /// Files outside the opened scene's folder that were not read, waiting to be allowed.
    pub outside: Option<Vec<String>>,
    /// After a save: models outside the scene's folder, offered to be copied into it.
    pub copy_models: Option<Vec<(u64, String)>>,
    /// Unsaved edits from a session that ended without saving, offered back.
    pub recovery: Option<super::autosave::Recovery>,
    /// A Save as target that exists under the name Lantern gave it, waiting for Replace or Cancel.
    pub overwrite: Option<PathBuf>,
    /// The frame in which the file dialog's choice was taken (the dialog leaves the screen in
    /// the frames after it, before the work the choice starts).
    pub(super) closed_at_frame: Option<u64>,
    /// The window's size in points when the dialogs were last drawn (the file dialog's is made
    /// to fit it).
    pub(super) screen_size: egui::Vec2,
}

/// A finished render.
pub struct Rendered {
    pub image: LinearImage,
    pub by: String,
    pub ms: f64,
    pub camera: String,
    pub(super) texture: egui::TextureHandle,
}

/// The window's state: what to render, the render running, the last picture.
pub struct RenderWindow {
    pub open: bool,
    /// The camera to render from (`None`: the scene's active camera).
    pub camera: Option<String>,
    pub size: (u32, u32),
    /// Draw the light meshes (the editor's markers for lights), as `lantern render` does unless
    /// `--hide-light-meshes`; off by default, as a final render in Blender or Godot.
    pub light_meshes: bool,
    pub job: Option<RenderJob>,
    pub result: Option<Rendered>,
}

impl Default for RenderWindow {
    fn default() -> Self {
        Self { open: false, camera: None, size: (1280, 720), light_meshes: false, job: None, result: None }
    }
}
