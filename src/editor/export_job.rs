//! glTF export off the UI thread: the scene is read at once (meshes shared, not copied), then
//! a worker lays out the file, writes it atomically and traces the fidelity report while the
//! window keeps drawing its progress. No egui here.

use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use crate::export::files::{check_target, targets, write_files};
use crate::export::gltf::{Container, ExportSnapshot, ExportSummary};
use crate::export::report::{FidelityReport, Readers};
use crate::import::Progress;
use crate::scene::view::SceneView;

/// The fidelity report's size in the editor: a fraction of a second on the default scene.
pub const REPORT_SIZE: (u32, u32) = (160, 90);

/// What a finished export wrote.
pub struct ExportDone {
    pub summary: ExportSummary,
    /// A reader of the standard values against Lantern, from the view the export began in.
    pub fidelity: Option<FidelityReport>,
}

/// What the worker needs besides the snapshot.
pub struct ExportRequest {
    pub path: PathBuf,
    pub container: Container,
    /// Files the scene reads: never targets.
    pub reads: Vec<PathBuf>,
    /// Whether the main file may be replaced (the dialog asked).
    pub replace_main: bool,
    /// The view for the fidelity report, and how a reader sees its lights.
    pub report: Option<(SceneView, Readers)>,
}

/// An export running on a worker thread.
pub struct ExportJob {
    pub path: PathBuf,
    pub progress: Arc<Progress>,
    pub started: Instant,
    result: mpsc::Receiver<Result<ExportDone, String>>,
}

impl ExportJob {
    /// Starts writing `snapshot` as `request` says on a new thread.
    pub fn start(snapshot: ExportSnapshot, request: ExportRequest) -> Self {
        let progress = Arc::new(Progress::default());
        let (send, result) = mpsc::channel();
        let (path, worker_progress) = (request.path.clone(), progress.clone());
        let spawned = std::thread::Builder::new().name("lantern-export".into()).spawn(move || {
            let _ = send.send(run(&snapshot, request, &worker_progress));
        });
        if let Err(e) = spawned {
            tracing::error!("could not start an export thread: {e}");
        }
        Self { path, progress, started: Instant::now(), result }
    }

    /// The stage and fraction the worker last reported.
    pub fn status(&self) -> (&'static str, f32) {
        self.progress.get()
    }

    /// Asks the worker to stop; the file being written is left as it was.
    pub fn cancel(&self) {
        self.progress.cancel();
    }

    /// The outcome once the worker is done; `None` while it runs.
    pub fn poll(&self) -> Option<Result<ExportDone, String>> {
        match self.result.try_recv() {
            Ok(outcome) => Some(outcome),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => {
                Some(Err(format!("{}: the export stopped unexpectedly", self.path.display())))
            }
        }
    }
}

fn run(snapshot: &ExportSnapshot, request: ExportRequest, progress: &Progress) -> Result<ExportDone, String> {
    let path = &request.path;
    let report = |stage: &'static str, fraction: f32| progress.set(path, stage, fraction).is_ok();
    let stem = path.file_stem().map_or_else(|| "scene".to_owned(), |s| s.to_string_lossy().into_owned());
    let exported = snapshot
        .build(&stem, request.container, glam::DVec3::ZERO, &report)
        .map_err(|e| format!("{}: not exported: {e}", path.display()))?;
    for target in targets(&exported, path) {
        // The dialog asked about the main file; the files beside it are the export's own
        // (named after it) and replaced with it.
        let replace = request.replace_main || target != *path;
        check_target(&target, &request.reads, replace).map_err(|e| format!("not exported: {e}"))?;
    }
    write_files(&exported, path, &report).map_err(|e| {
        if progress.is_cancelled() {
            format!("{}: export cancelled; the file being written was left as it was", path.display())
        } else {
            format!("not exported: {e}")
        }
    })?;
    let fidelity = request.report.map(|(view, readers)| {
        let _ = progress.set(path, "comparing with a glTF reader", 1.0);
        let (width, height) = REPORT_SIZE;
        readers.trace(&view, width, height)
    });
    Ok(ExportDone { summary: exported.summary, fidelity })
}

/// `path` with `.glb` added unless it ends in `.glb` or `.gltf`, and whether it was kept as typed.
pub fn with_extension(path: &Path) -> (PathBuf, bool) {
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if let Some("glb" | "gltf") = extension.as_deref() {
        (path.to_path_buf(), true)
    } else {
        let mut name = path.as_os_str().to_owned();
        name.push(".glb");
        (PathBuf::from(name), false)
    }
}
