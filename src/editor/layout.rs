//! Dock layouts and the editor's settings file. Layouts shipped with Lantern are the files in
//! `editor_layouts/` (built into the binary); layouts the user saves go to the settings folder
//! and win over a shipped one of the same name. The settings remember the last layout and the
//! recent files.

use std::path::{Path, PathBuf};

use egui_dock::{DockState, NodeIndex};
use serde::{Deserialize, Serialize};

/// The panels of the editor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Tab {
    Viewport,
    Outliner,
    Inspector,
    Assets,
    Log,
    Stats,
    History,
}

impl Tab {
    pub const ALL: [Tab; 7] =
        [Tab::Viewport, Tab::Outliner, Tab::Inspector, Tab::Assets, Tab::Log, Tab::Stats, Tab::History];

    pub fn title(self) -> &'static str {
        match self {
            Tab::Viewport => "Viewport",
            Tab::Outliner => "Outliner",
            Tab::Inspector => "Inspector",
            Tab::Assets => "Assets",
            Tab::Log => "Log",
            Tab::Stats => "Stats",
            Tab::History => "History",
        }
    }
}

/// The layouts shipped in `editor_layouts/`, by name.
pub const SHIPPED_LAYOUTS: [(&str, &str); 2] = [
    ("default", include_str!("../../editor_layouts/default.ron")),
    ("lighting", include_str!("../../editor_layouts/lighting.ron")),
];

/// The "default" layout as code: the shipped file is this, written out (a test keeps them equal).
pub fn default_layout() -> DockState<Tab> {
    let mut dock = DockState::new(vec![Tab::Viewport]);
    let tree = dock.main_surface_mut();
    let [viewport, right] = tree.split_right(NodeIndex::root(), 0.74, vec![Tab::Outliner]);
    tree.split_below(right, 0.4, vec![Tab::Inspector]);
    tree.split_below(viewport, 0.78, vec![Tab::Log, Tab::Assets, Tab::Stats, Tab::History]);
    dock
}

/// The "lighting" layout as code: a large viewport next to the inspector.
pub fn lighting_layout() -> DockState<Tab> {
    let mut dock = DockState::new(vec![Tab::Viewport]);
    let tree = dock.main_surface_mut();
    let [_, right] = tree.split_right(NodeIndex::root(), 0.7, vec![Tab::Inspector]);
    tree.split_below(right, 0.65, vec![Tab::Outliner, Tab::Stats, Tab::Log, Tab::History, Tab::Assets]);
    dock
}

pub fn to_ron(dock: &DockState<Tab>) -> String {
    let mut text =
        ron::ser::to_string_pretty(dock, ron::ser::PrettyConfig::new().indentor("  ")).expect("layouts serialise");
    text.push('\n');
    text
}

pub fn from_ron(text: &str, origin: &str) -> Result<DockState<Tab>, String> {
    ron::from_str(text).map_err(|e| format!("{origin}: not a layout: {e}"))
}

/// Where the editor keeps its settings: `$LANTERN_CONFIG_DIR`, else the platform's config
/// folder (`$XDG_CONFIG_HOME/lantern` or `~/.config/lantern`).
pub fn config_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("LANTERN_CONFIG_DIR") {
        return dir.into();
    }
    if let Some(dir) = std::env::var_os("XDG_CONFIG_HOME") {
        return PathBuf::from(dir).join("lantern");
    }
    std::env::var_os("HOME").map_or_else(|| PathBuf::from(".lantern"), |h| PathBuf::from(h).join(".config/lantern"))
}

/// What the editor remembers between runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EditorSettings {
    /// The layout in use when the editor last closed.
    pub layout: String,
    /// Scene files opened or saved, most recent first.
    pub recent: Vec<PathBuf>,
    /// The folder the last model was imported from (the Import dialog opens there).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_import_dir: Option<PathBuf>,
    /// The folders the Open and Save as dialogs were last used in.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_open_dir: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_save_dir: Option<PathBuf>,
    /// The transform keys: W/E/R for the gizmo, or Blender's G/R/S.
    pub keymap: Keymap,
    /// Folders this user imported models from or saved scenes to: a scene's files in them are
    /// read without asking (see `docs/robustness.md`).
    pub trusted_dirs: Vec<PathBuf>,
    /// The viewport's frame budget while interacting, milliseconds (0: never lower the quality).
    pub frame_budget_ms: Option<f64>,
    /// Axis views switch to orthographic (Blender's auto perspective).
    pub axis_views_orthographic: bool,
    /// The toolbar's Snap, grid step (world units) and rotation step (degrees).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snap: Option<(bool, f64, f64)>,
}

impl EditorSettings {
    const RECENT: usize = 10;

    /// The settings in `dir`, or as much of them as parses (see [`EditorSettings::load_reporting`]).
    pub fn load(dir: &Path) -> Self {
        match read_config(&dir.join("editor.ron"), MAX_SETTINGS_BYTES) {
            Ok(Some(text)) => ron::from_str(&text).unwrap_or_else(|_| salvage(&text).0),
            Ok(None) | Err(_) => Self::default(),
        }
    }

    /// [`EditorSettings::load`], and what went wrong, for the status line and the Log: a file
    /// that does not parse is kept aside (`editor.ron.bad-SECONDS`) and every setting that still
    /// parses on its own is kept (recent files, trusted folders, layout, keymap...); one that is
    /// not a regular file of at most 1 MiB is not read (never blocking on a FIFO).
    pub fn load_reporting(dir: &Path) -> (Self, Option<String>) {
        let path = dir.join("editor.ron");
        let text = match read_config(&path, MAX_SETTINGS_BYTES) {
            Ok(Some(text)) => text,
            Ok(None) => return (Self::default(), None),
            Err(e) => {
                return (Self::default(), Some(format!("{}: {e}; the default settings are used", path.display())));
            }
        };
        let error = match ron::from_str::<Self>(&text) {
            Ok(settings) => return (settings, None),
            Err(e) => e,
        };
        let (settings, lost) = salvage(&text);
        let aside = path.with_file_name(format!("editor.ron.bad-{}", now_unix_s()));
        let kept = match std::fs::rename(&path, &aside) {
            Ok(()) => format!("kept as {}", aside.display()),
            Err(e) => format!("could not be kept aside ({e})"),
        };
        let what = if lost.is_empty() {
            "every setting that parses was kept".to_owned()
        } else {
            format!("lost: {}; the rest was kept", lost.join(", "))
        };
        (settings, Some(format!("{}: does not parse ({error}); {kept}; {what}", path.display())))
    }

    pub fn save(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let text = ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new()).expect("settings serialise");
        crate::atomic_write::write_atomic(&dir.join("editor.ron"), text.as_bytes())
    }

    pub fn add_recent(&mut self, path: &Path) {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.recent.retain(|p| *p != path);
        self.recent.insert(0, path);
        self.recent.truncate(Self::RECENT);
    }
}

/// The largest settings file read (`editor.ron`, a layout, a view): far past any real one.
const MAX_SETTINGS_BYTES: u64 = 1 << 20;

/// The text of the settings file at `path`: `None` where there is none; an error where it is not
/// a regular file (judged before opening it: opening a FIFO blocks), is larger than `max_bytes`,
/// or is not UTF-8.
pub fn read_config(path: &Path, max_bytes: u64) -> Result<Option<String>, String> {
    use std::io::Read as _;
    let meta = match std::fs::metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read it: {e}")),
    };
    if !meta.is_file() {
        return Err("is not a regular file (a folder, device or pipe), so it is not read".into());
    }
    if meta.len() > max_bytes {
        return Err(format!("is {} bytes, more than the {max_bytes} a settings file may have", meta.len()));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(max_bytes).read_to_string(&mut text))
        .map_err(|e| format!("cannot read it: {e}"))?;
    Ok(Some(text))
}

/// The settings a file that does not parse as a whole still holds: each top-level field that
/// parses on its own, and the names of those that do not (all of them when the text is not
/// even RON).
fn salvage(text: &str) -> (EditorSettings, Vec<String>) {
    let Ok(ron::Value::Map(map)) = ron::from_str::<ron::Value>(text) else {
        return (EditorSettings::default(), vec!["everything (the text is not RON)".to_owned()]);
    };
    let mut kept = ron::Map::new();
    let mut lost = Vec::new();
    for (key, value) in map.iter() {
        let mut one = ron::Map::new();
        one.insert(key.clone(), value.clone());
        if ron::Value::Map(one).into_rust::<EditorSettings>().is_ok() {
            kept.insert(key.clone(), value.clone());
        } else {
            lost.push(match key {
                ron::Value::String(name) => name.clone(),
                other => format!("{other:?}"),
            });
        }
    }
    (ron::Value::Map(kept).into_rust().unwrap_or_default(), lost)
}

/// The names of every layout: shipped ones, then the user's.
pub fn layout_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = SHIPPED_LAYOUTS.iter().map(|(n, _)| (*n).to_owned()).collect();
    if let Ok(read) = std::fs::read_dir(dir.join("layouts")) {
        let mut user: Vec<String> = read
            .flatten()
            .filter_map(|e| e.file_name().to_str()?.strip_suffix(".ron").map(str::to_owned))
            .filter(|n| !names.contains(n))
            .collect();
        user.sort();
        names.extend(user);
    }
    names
}

/// The layout called `name`: the user's file if there is one, else the shipped one.
pub fn load_layout(dir: &Path, name: &str) -> Result<DockState<Tab>, String> {
    let user = dir.join("layouts").join(format!("{name}.ron"));
    match read_config(&user, MAX_SETTINGS_BYTES) {
        Ok(Some(text)) => return from_ron(&text, &user.display().to_string()),
        Ok(None) => {}
        Err(e) => return Err(format!("{}: {e}", user.display())),
    }
    SHIPPED_LAYOUTS.iter().find(|(n, _)| *n == name).map_or_else(
        || Err(format!("no layout named {name:?}")),
        |(n, text)| from_ron(text, &format!("editor_layouts/{n}.ron")),
    )
}

/// Saves a layout under `name` in the user's layouts folder.
pub fn save_layout(dir: &Path, name: &str, dock: &DockState<Tab>) -> Result<PathBuf, String> {
    let valid = !name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | ' '));
    if !valid {
        return Err(format!("layout name {name:?}: use letters, digits, spaces, '-' and '_'"));
    }
    let folder = dir.join("layouts");
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let path = folder.join(format!("{name}.ron"));
    crate::atomic_write::write_atomic(&path, to_ron(dock).as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_corrupt_settings_file_is_kept_aside_and_what_parses_is_kept() {
        let dir = std::env::temp_dir().join(format!("lantern-settings-salvage-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("editor.ron");
        // A keymap that is not one, beside recent files and trusted folders that are fine.
        std::fs::write(
            &path,
            "(layout: \"lighting\", recent: [\"/a.lantern.ron\"], keymap: Wrong, trusted_dirs: [\"/models\"])",
        )
        .unwrap();
        let (settings, problem) = EditorSettings::load_reporting(&dir);
        let problem = problem.expect("said");
        assert!(problem.contains("keymap") && problem.contains("kept as"), "{problem}");
        assert_eq!(settings.layout, "lighting");
        assert_eq!(settings.recent, [PathBuf::from("/a.lantern.ron")]);
        assert_eq!(settings.trusted_dirs, [PathBuf::from("/models")]);
        assert!(!path.exists(), "moved aside");
        let aside: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(aside.len(), 1);
        assert!(aside[0].to_string_lossy().starts_with("editor.ron.bad-"));
        // Not RON at all: defaults, said, kept aside too.
        std::fs::write(&path, "\u{0}garbage((").unwrap();
        let (settings, problem) = EditorSettings::load_reporting(&dir);
        assert_eq!(settings, EditorSettings::default());
        assert!(problem.unwrap().contains("not RON"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn settings_that_are_fifos_are_not_read() {
        let dir = std::env::temp_dir().join(format!("lantern-settings-fifo-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("layouts")).unwrap();
        for fifo in [dir.join("editor.ron"), dir.join("layouts/mine.ron")] {
            assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        }
        let (settings, problem) = EditorSettings::load_reporting(&dir);
        assert_eq!(settings, EditorSettings::default());
        assert!(problem.unwrap().contains("not a regular file"));
        let error = load_layout(&dir, "mine").unwrap_err();
        assert!(error.contains("mine.ron") && error.contains("not a regular file"), "{error}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn shipped_layouts_are_the_code_layouts_and_hold_every_tab() {
        for ((name, text), code) in SHIPPED_LAYOUTS.iter().zip([default_layout(), lighting_layout()]) {
            if std::env::var_os("UPDATE_LAYOUTS").is_some() {
                let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("editor_layouts/{name}.ron"));
                std::fs::write(path, to_ron(&code)).unwrap();
                continue;
            }
            assert_eq!(*text, to_ron(&code), "editor_layouts/{name}.ron differs from the code; regenerate it");
            let dock = from_ron(text, name).unwrap();
            let tabs: Vec<Tab> = dock.iter_all_tabs().map(|(_, t)| *t).collect();
            for tab in Tab::ALL {
                assert!(tabs.contains(&tab), "{name} lacks {tab:?}");
            }
        }
    }

    #[test]
    fn user_layouts_and_settings_round_trip() {
        let dir = std::env::temp_dir().join(format!("lantern-layout-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(save_layout(&dir, "../evil", &default_layout()).is_err());
        save_layout(&dir, "my layout", &lighting_layout()).unwrap();
        assert_eq!(layout_names(&dir), ["default", "lighting", "my layout"]);
        assert_eq!(to_ron(&load_layout(&dir, "my layout").unwrap()), to_ron(&lighting_layout()));
        assert!(load_layout(&dir, "missing").is_err());
        let mut settings =
            EditorSettings { layout: "my layout".into(), recent: Vec::new(), ..EditorSettings::default() };
        settings.add_recent(Path::new("/a.lantern.ron"));
        settings.add_recent(Path::new("/b.lantern.ron"));
        settings.add_recent(Path::new("/a.lantern.ron"));
        settings.save(&dir).unwrap();
        let loaded = EditorSettings::load(&dir);
        assert_eq!(loaded, settings);
        assert_eq!(loaded.recent[0], Path::new("/a.lantern.ron"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The transform keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Keymap {
    /// W, E, R pick the gizmo's move, rotate and scale (Godot, three.js editor).
    #[default]
    Gizmo,
    /// G, R, S move, rotate and scale with the mouse, X/Y/Z constrain, typed numbers set the
    /// amount, Enter or a click confirms and Escape or a right click cancels (Blender).
    Blender,
}

/// Seconds since 1970, for time stamps in the editor's files (recovery, a settings file set
/// aside).
pub fn now_unix_s() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs())
}
