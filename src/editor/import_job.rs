//! Model import off the UI thread: a worker parses, triangulates and decodes textures while the
//! window keeps drawing; the editor polls it each frame, shows its progress, and applies the
//! model as one edit when it is ready. No egui here.

use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use glam::DVec3;

use crate::import::{ImportError, ImportOptions, Model, Progress, load_model_with};
use crate::render::mesh_prep::{PREPARE_ABOVE_TRIANGLES, Parts, PreparedMesh};

/// An import running on a worker thread.
pub struct ImportJob {
    pub path: PathBuf,
    /// Where the model goes (world space), decided when the import began.
    pub position: DVec3,
    pub progress: Arc<Progress>,
    pub started: Instant,
    result: mpsc::Receiver<Result<Loaded, ImportError>>,
}

/// A model as the worker hands it over: its big meshes' uploads prepared (the CPU work of the
/// first frame that draws them: about 0.9 s for a million triangles on the development machine).
type Loaded = (Model, Vec<PreparedMesh>);

/// What a finished import gave.
pub enum ImportOutcome {
    /// The model, and its big meshes' uploads prepared for the viewport's renderer.
    Loaded(Arc<Model>, Vec<PreparedMesh>),
    Failed(String),
    Cancelled,
}

impl ImportJob {
    /// Starts importing `path` on a new thread, which then prepares the `parts` of its big
    /// meshes' uploads.
    pub fn start(path: &Path, options: ImportOptions, position: DVec3, parts: Parts) -> Self {
        let progress = Arc::new(Progress::default());
        let (send, result) = mpsc::channel();
        let (worker_path, worker_progress) = (path.to_path_buf(), progress.clone());
        let spawned = std::thread::Builder::new().name("lantern-import".into()).spawn(move || {
            let loaded = load_model_with(&worker_path, &options, &worker_progress)
                .and_then(|model| prepare_uploads(&worker_path, model, parts, &worker_progress));
            let _ = send.send(loaded);
        });
        if let Err(e) = spawned {
            tracing::error!("could not start an import thread: {e}");
        }
        Self { path: path.to_path_buf(), position, progress, started: Instant::now(), result }
    }

    /// The stage and fraction the worker last reported.
    pub fn status(&self) -> (&'static str, f32) {
        self.progress.get()
    }

    /// Asks the worker to stop at its next stage.
    pub fn cancel(&self) {
        self.progress.cancel();
    }

    /// The outcome once the worker is done; `None` while it runs.
    pub fn poll(&self) -> Option<ImportOutcome> {
        match self.result.try_recv() {
            Ok(Ok(_)) if self.progress.is_cancelled() => Some(ImportOutcome::Cancelled),
            Ok(Ok((model, prepared))) => Some(ImportOutcome::Loaded(Arc::new(model), prepared)),
            Ok(Err(ImportError::Cancelled { .. })) => Some(ImportOutcome::Cancelled),
            Ok(Err(e)) => Some(ImportOutcome::Failed(e.to_string())),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => {
                Some(ImportOutcome::Failed(format!("{}: the import stopped unexpectedly", self.path.display())))
            }
        }
    }

    /// Blocks until the worker is done (tests and scripts).
    pub fn wait(&self) -> ImportOutcome {
        loop {
            if let Some(outcome) = self.poll() {
                return outcome;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
}

/// Prepares the uploads of `model`'s meshes of more than [`PREPARE_ABOVE_TRIANGLES`] triangles.
fn prepare_uploads(path: &Path, model: Model, parts: Parts, progress: &Progress) -> Result<Loaded, ImportError> {
    let big: Vec<_> = model.meshes.iter().filter(|m| m.triangle_count() > PREPARE_ABOVE_TRIANGLES).collect();
    let mut prepared = Vec::with_capacity(big.len());
    for (done, mesh) in big.iter().enumerate() {
        progress.set(path, "preparing for the GPU", 0.9 + 0.1 * done as f32 / big.len() as f32)?;
        prepared.push(PreparedMesh::new(mesh, parts));
    }
    Ok((model, prepared))
}
