//! The editor's state and its top level: one frame of the UI, the dock of panels, and the one
//! schedule run per frame. Actions live in `commands`, menus in `menus`, dialogs and questions
//! in `dialogs`. The window and the UI tests both drive [`EditorApp::ui`];
//! the viewport is rendered by [`EditorApp::render_viewport`] with whatever wgpu device the
//! caller has.

use std::path::PathBuf;
use std::time::Instant;

use egui::Key;
use egui_dock::{DockArea, DockState};

use super::autosave::{Autosave, Writer};
use super::camera::ViewportCamera;
use super::document::{Clipboard, Document};
use super::layout::{self, EditorSettings, Tab};
use super::state::{Dialogs, EditorState, Jobs, Level, LogLine, Messages, PanelMemory, Pending, Session};
use super::viewport_gpu::ViewportGpu;
use super::viewport_state::ViewportUi;

/// The editor: its state and the dock layout of its panels.
pub struct EditorApp {
    pub dock: DockState<Tab>,
    pub state: EditorState,
    pub gpu: Option<ViewportGpu>,
}

impl EditorApp {
    /// The editor on `doc`, with settings from `config_dir` (the last layout comes back).
    pub fn new(doc: Document, config_dir: PathBuf) -> Self {
        let (settings, settings_problem) = EditorSettings::load_reporting(&config_dir);
        let wanted = if settings.layout.is_empty() { "default".to_owned() } else { settings.layout.clone() };
        let mut log = Vec::new();
        if let Some(problem) = &settings_problem {
            log.push(LogLine { level: Level::Warning, text: problem.clone() });
        }
        let (dock, layout_name) = match layout::load_layout(&config_dir, &wanted) {
            Ok(dock) => (dock, wanted),
            Err(message) => {
                log.push(LogLine { level: Level::Warning, text: format!("{message}; using the default layout") });
                (layout::default_layout(), "default".to_owned())
            }
        };
        let mut state = EditorState {
            camera: ViewportCamera::default(),
            viewport: ViewportUi::default(),
            panels: PanelMemory::default(),
            session: Session {
                settings,
                config_dir,
                layout_name,
                layout_name_edit: None,
                layout_request: None,
                clipboard: Clipboard::default(),
                autosave: Autosave::default(),
                autosave_writer: Writer::default(),
            },
            messages: Messages { log, status: settings_problem.map(|p| (Level::Warning, p)) },
            dialogs: Dialogs::default(),
            jobs: Jobs::default(),
            quit: false,
            doc,
        };
        state.viewport.keymap = state.session.settings.keymap;
        state.camera.axis_views_orthographic = state.session.settings.axis_views_orthographic;
        if let Some(ms) = state.session.settings.frame_budget_ms.filter(|ms| ms.is_finite() && *ms >= 0.0) {
            state.viewport.frame_budget_ms = ms;
        }
        if let Some((on, distance, angle_deg)) = state.session.settings.snap {
            // Within the toolbar's ranges, or left at the defaults.
            state.viewport.snapping = on;
            if (0.001..=1000.0).contains(&distance) {
                state.viewport.snap_distance = distance;
            }
            if (0.1..=180.0).contains(&angle_deg) {
                state.viewport.snap_angle_deg = angle_deg;
            }
        }
        state.document_opened();
        Self { dock, state, gpu: None }
    }

    /// The window title: the file's name, a star when there are unsaved changes.
    pub fn title(&self) -> String {
        let name = self.state.doc.path.as_ref().and_then(|p| p.file_name()).map_or_else(
            || self.state.doc.unsaved_name.clone().unwrap_or_else(|| "Untitled".to_owned()),
            |n| n.to_string_lossy().into_owned(),
        );
        let star = if self.state.doc.is_dirty() { "*" } else { "" };
        format!("{name}{star} - Lantern")
    }

    /// The window asks to close: closes, or asks about unsaved changes first.
    pub fn request_quit(&mut self) {
        self.state.guard(Pending::Quit);
    }

    /// One frame of the user interface.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let shown_before = self.state.shown_state();
        self.state.dropped_files(&ctx);
        self.state.command_keys(&ctx);
        egui::Panel::top("lantern_menu").show_inside(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("lantern_status").show_inside(ui, |ui| self.state.status_line(ui));
        egui::CentralPanel::default().frame(egui::Frame::NONE).show_inside(ui, |ui| {
            let mut viewer = Panels { state: &mut self.state, gpu: self.gpu.as_ref() };
            DockArea::new(&mut self.dock)
                .show_leaf_collapse_buttons(false)
                .show_close_buttons(false)
                .show_leaf_close_all_buttons(false)
                .show_inside(ui, &mut viewer);
        });
        self.state.dialogs(&ctx);
        self.state.import_progress(&ctx);
        self.state.export_progress(&ctx);
        self.state.render_window(&ctx);
        super::probe_panel::show(&ctx, &mut self.state);
        self.state.finish_live_edit(&ctx);
        self.state.autosave_tick(&ctx, Instant::now());
        if let Some(dock) = self.state.session.layout_request.take() {
            self.dock = dock;
        }
        // One schedule run per frame, after the frame's edits: world transforms and draw slots
        // are then current for the viewport, the overlay and the next frame's panels.
        self.state.doc.update();
        if std::mem::take(&mut self.state.jobs.focus_after_update) {
            self.state.focus_selection();
        }
        // A step, an undo, a selection or a solo made during this pass: the panels drawn before
        // it show the old values (a mute button, the inspector). Drawn again at once, so the
        // frame on screen shows the change everywhere, the viewport included (drawn after).
        if self.state.shown_state() != shown_before {
            ctx.request_discard("the scene changed during the pass");
        }
    }

    /// Draws the viewport if anything it shows changed; returns whether it drew.
    pub fn render_viewport(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        egui_renderer: &mut egui_wgpu::Renderer,
    ) -> bool {
        let gpu = self.gpu.get_or_insert_with(|| ViewportGpu::new(device, queue));
        for prepared in self.state.jobs.prepared_meshes.drain(..) {
            gpu.add_prepared(prepared);
        }
        let drew = gpu.render(device, queue, egui_renderer, &self.state);
        // Said once per new reason: the GPU repeats it every frame it is asked to draw.
        if let Some(error) = gpu.take_gpu_error()
            && self.state.messages.status.as_ref().is_none_or(|(_, text)| !text.contains(&error))
        {
            self.state.error(format!(
                "the viewport cannot draw this scene on this GPU: {error}; `lantern render` draws it with the reference"
            ));
        }
        drew
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| self.state.file_menu(ui));
            ui.menu_button("Edit", |ui| self.state.edit_menu(ui));
            ui.menu_button("Create", |ui| self.state.create_menu(ui));
            ui.menu_button("View", |ui| self.state.view_menu(ui));
            ui.menu_button("Render", |ui| {
                super::ui_command::UiCommand::RenderImage.menu_item(ui, &mut self.state);
                if ui.button("Render window").clicked() {
                    self.state.jobs.render.open = true;
                    ui.close();
                }
            });
            ui.menu_button("Window", |ui| self.window_menu(ui));
        });
    }

    fn window_menu(&mut self, ui: &mut egui::Ui) {
        let state = &mut self.state;
        ui.label("Layouts");
        for name in layout::layout_names(&state.session.config_dir) {
            let current = name == state.session.layout_name;
            if ui.selectable_label(current, &name).clicked() {
                state.switch_layout(&name);
                ui.close();
            }
        }
        ui.separator();
        if let Some(mut name) = state.session.layout_name_edit.take() {
            let mut save = false;
            ui.horizontal(|ui| {
                ui.label("Name");
                let edit = ui.text_edit_singleline(&mut name);
                let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                save = ui.button("Save").clicked() || enter;
            });
            if save {
                match layout::save_layout(&state.session.config_dir, &name, &self.dock) {
                    Ok(path) => {
                        state.info(format!("layout {name:?} saved to {}", path.display()));
                        state.session.layout_name = name;
                        state.remember_layout();
                        ui.close();
                    }
                    Err(message) => {
                        state.error(message);
                        state.session.layout_name_edit = Some(name);
                    }
                }
            } else {
                state.session.layout_name_edit = Some(name);
            }
        } else if ui.button("Save layout as...").clicked() {
            state.session.layout_name_edit = Some(state.session.layout_name.clone());
        }
        if ui.button("Reset layout").clicked() {
            self.dock = layout::default_layout();
            state.session.layout_name = "default".into();
            state.remember_layout();
            ui.close();
        }
    }
}

/// The dock's view of the panels.
struct Panels<'a> {
    state: &'a mut EditorState,
    gpu: Option<&'a ViewportGpu>,
}

impl egui_dock::TabViewer for Panels<'_> {
    type Tab = Tab;

    fn title(&mut self, tab: &mut Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn id(&mut self, tab: &mut Tab) -> egui::Id {
        egui::Id::new(("lantern_tab", tab.title()))
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut Tab) {
        match tab {
            Tab::Viewport => super::viewport_panel::show(ui, self.state, self.gpu),
            Tab::Outliner => super::outliner::outliner(ui, self.state),
            Tab::Inspector => super::inspector::inspector(ui, self.state),
            Tab::Assets => super::panels::assets(ui, self.state),
            Tab::Log => super::panels::log(ui, self.state),
            Tab::Stats => super::panels::stats(ui, self.state, self.gpu),
            Tab::History => super::panels::history(ui, self.state),
        }
    }

    fn is_closeable(&self, _tab: &Tab) -> bool {
        false
    }

    fn scroll_bars(&self, tab: &Tab) -> [bool; 2] {
        if *tab == Tab::Viewport { [false, false] } else { [true, true] }
    }

    fn clear_background(&self, tab: &Tab) -> bool {
        *tab != Tab::Viewport
    }
}
