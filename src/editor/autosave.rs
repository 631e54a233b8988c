//! Autosave and recovery: unsaved edits are written to a recovery file after a few seconds of
//! idle time, and the next start offers them back. Recovery files live in the settings folder
//! (`<settings>/recovery/`), one per scene file (and one for untitled scenes), written
//! atomically; saving, choosing not to save, going back to the saved state and quitting with
//! nothing unsaved remove them.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

pub use super::layout::now_unix_s;

/// What a recovery file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    /// The scene file the edits belong to; `None` for an untitled scene.
    pub original: Option<PathBuf>,
    /// The folder the scene's paths are relative to.
    pub base_dir: PathBuf,
    /// When it was written, in seconds since 1970.
    pub saved_at_unix_s: u64,
    /// The scene file text of the unsaved state.
    pub scene: String,
}

/// The recovery file for a scene file (or for untitled scenes).
pub fn recovery_path(config_dir: &Path, original: Option<&Path>) -> PathBuf {
    let name = original.map_or_else(
        || "untitled".to_owned(),
        |p| {
            let canonical = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
            let stem = p.file_name().map_or_else(|| "scene".into(), |n| n.to_string_lossy().replace('.', "-"));
            // FNV-1a of the whole path keeps files of the same name apart.
            let hash = canonical
                .to_string_lossy()
                .bytes()
                .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
            format!("{stem}-{hash:016x}")
        },
    );
    config_dir.join("recovery").join(format!("{name}.recovery.ron"))
}

impl Recovery {
    /// The recovery file for `original`, if there is a readable one.
    pub fn find(config_dir: &Path, original: Option<&Path>) -> Option<Self> {
        // A regular file only (a FIFO would block the start), of at most what a scene file may be.
        let text =
            super::layout::read_config(&recovery_path(config_dir, original), crate::import::MAX_FILE_BYTES).ok()??;
        ron::from_str(&text).ok()
    }

    pub fn remove(config_dir: &Path, original: Option<&Path>) {
        let _ = std::fs::remove_file(recovery_path(config_dir, original));
    }
}

/// Decides when to write the recovery file. States are named by the document's history serial
/// ([`super::document::Document::state_serial`]), so telling them apart costs nothing.
#[derive(Debug)]
pub struct Autosave {
    /// Idle time after the last edit before the recovery file is written.
    pub idle: Duration,
    last_state: Option<u64>,
    changed_at: Option<Instant>,
    written: Option<u64>,
}

impl Default for Autosave {
    fn default() -> Self {
        Self { idle: Duration::from_secs(3), last_state: None, changed_at: None, written: None }
    }
}

impl Autosave {
    /// Called every frame with the document's current state. Returns whether to write it now
    /// (it has unsaved changes, has not changed for `idle`, and was not written yet), and else
    /// how long until it may be (for the window to wake up then).
    pub fn tick(&mut self, state: u64, dirty: bool, now: Instant) -> (bool, Option<Duration>) {
        if self.last_state != Some(state) {
            self.last_state = Some(state);
            self.changed_at = Some(now);
        }
        if !dirty || self.written == Some(state) {
            return (false, None);
        }
        let since = now.saturating_duration_since(self.changed_at.unwrap_or(now));
        match self.idle.checked_sub(since) {
            Some(wait) if !wait.is_zero() => (false, Some(wait)),
            _ => (true, None),
        }
    }

    /// Records that `state` was written.
    pub fn written(&mut self, state: u64) {
        self.written = Some(state);
    }

    /// Whether a recovery file was written since the last save and the document has no unsaved
    /// changes now (undone or redone back to what was saved): that file holds nothing to recover.
    pub fn stale(&self, dirty: bool) -> bool {
        !dirty && self.written.is_some()
    }

    /// Forgets what was written (after a save, the next edit starts a new recovery file).
    pub fn reset(&mut self) {
        self.written = None;
    }
}

/// Writes recovery files on a thread of its own, so serialising and writing a large scene never
/// stalls a frame: the UI thread hands over the scene file and carries on.
pub struct Writer {
    jobs: Option<mpsc::Sender<(PathBuf, Recovery, crate::scene::file_cache::FileSnapshot)>>,
    done: mpsc::Receiver<Result<PathBuf, String>>,
    thread: Option<std::thread::JoinHandle<()>>,
    in_flight: usize,
}

impl Default for Writer {
    fn default() -> Self {
        let (jobs, inbox) = mpsc::channel::<(PathBuf, Recovery, crate::scene::file_cache::FileSnapshot)>();
        let (report, done) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("lantern-autosave".into())
            .spawn(move || {
                for (config_dir, mut recovery, snapshot) in inbox {
                    recovery.scene = snapshot.to_file().to_ron_string();
                    // Given up before reporting, so the UI's cache is not shared when it next changes.
                    drop(snapshot);
                    let result = write(&config_dir, &recovery).map_err(|e| e.to_string());
                    if report.send(result).is_err() {
                        break;
                    }
                }
            })
            .ok();
        Self { jobs: Some(jobs), done, thread, in_flight: 0 }
    }
}

impl Writer {
    /// Queues a recovery file for `file` (its `scene` text is filled in on the writer's thread).
    pub fn write(&mut self, config_dir: &Path, recovery: Recovery, file: crate::scene::file_cache::FileSnapshot) {
        let job = (config_dir.to_path_buf(), recovery, file);
        let unsent = match &self.jobs {
            Some(jobs) => jobs.send(job).err().map(|e| e.0),
            None => Some(job),
        };
        match unsent {
            None => self.in_flight += 1,
            Some((config_dir, mut recovery, file)) => {
                // No thread (it could not start): write here rather than lose the edits.
                recovery.scene = file.to_file().to_ron_string();
                let _ = write(&config_dir, &recovery);
            }
        }
    }

    /// Results of writes finished since the last call.
    pub fn finished(&mut self) -> Vec<Result<PathBuf, String>> {
        let results: Vec<_> = self.done.try_iter().collect();
        self.in_flight -= results.len().min(self.in_flight);
        results
    }

    /// Whether a write is queued or running.
    pub fn busy(&self) -> bool {
        self.in_flight > 0
    }

    /// Waits for every queued write (before the editor exits, and in tests).
    pub fn flush(&mut self) -> Vec<Result<PathBuf, String>> {
        let mut results = Vec::new();
        while self.in_flight > 0 {
            match self.done.recv() {
                Ok(r) => {
                    results.push(r);
                    self.in_flight -= 1;
                }
                Err(_) => break,
            }
        }
        results
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Writes the recovery file atomically.
pub fn write(config_dir: &Path, recovery: &Recovery) -> std::io::Result<PathBuf> {
    let path = recovery_path(config_dir, recovery.original.as_deref());
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = ron::ser::to_string_pretty(recovery, ron::ser::PrettyConfig::new()).expect("recovery serialises");
    crate::atomic_write::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_after_idle_time_and_only_once_per_state() {
        let mut autosave = Autosave::default();
        let t0 = Instant::now();
        let (a, b, c) = (1, 2, 3);
        assert_eq!(autosave.tick(a, false, t0), (false, None), "a clean document is not autosaved");
        let (write, wait) = autosave.tick(b, true, t0 + Duration::from_secs(1));
        assert!(!write && wait == Some(Duration::from_secs(3)), "not while the user is working");
        assert!(!autosave.tick(b, true, t0 + Duration::from_secs(3)).0);
        assert!(autosave.tick(b, true, t0 + Duration::from_secs(4)).0, "after 3 s idle");
        autosave.written(b);
        assert!(!autosave.tick(b, true, t0 + Duration::from_secs(9)).0, "written once");
        assert!(!autosave.tick(c, true, t0 + Duration::from_secs(10)).0);
        assert!(autosave.tick(c, true, t0 + Duration::from_secs(13)).0);
    }

    #[test]
    fn recovery_files_round_trip_per_scene() {
        let dir = std::env::temp_dir().join(format!("lantern-recovery-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let a = Path::new("/tmp/a/scene.lantern.ron");
        let b = Path::new("/tmp/b/scene.lantern.ron");
        assert_ne!(recovery_path(&dir, Some(a)), recovery_path(&dir, Some(b)), "same name, other folder");
        let recovery =
            Recovery { original: Some(a.into()), base_dir: "/tmp/a".into(), saved_at_unix_s: 7, scene: "(x)".into() };
        write(&dir, &recovery).unwrap();
        assert_eq!(Recovery::find(&dir, Some(a)), Some(recovery));
        assert_eq!(Recovery::find(&dir, Some(b)), None);
        Recovery::remove(&dir, Some(a));
        assert_eq!(Recovery::find(&dir, Some(a)), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
