//! Model import off the UI thread: a worker parses, triangulates and decodes textures while the
//! window keeps drawing; the editor polls it each frame, shows its progress, and applies the
//! model as one edit when it is ready. No egui here.

use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use glam::DVec3;

use crate::import::{ImportError, ImportOptions, Model, Progress, load_model_with};

/// An import running on a worker thread.
pub struct ImportJob {
    pub path: PathBuf,
    /// Where the model goes (world space), decided when the import began.
    pub position: DVec3,
    pub progress: Arc<Progress>,
    pub started: Instant,
    result: mpsc::Receiver<Result<Model, ImportError>>,
}

/// What a finished import gave.
pub enum ImportOutcome {
    Loaded(Arc<Model>),
    Failed(String),
    Cancelled,
}

impl ImportJob {
    /// Starts importing `path` on a new thread.
    pub fn start(path: &Path, options: ImportOptions, position: DVec3) -> Self {
        let progress = Arc::new(Progress::default());
        let (send, result) = mpsc::channel();
        let (worker_path, worker_progress) = (path.to_path_buf(), progress.clone());
        let spawned = std::thread::Builder::new().name("lantern-import".into()).spawn(move || {
            let _ = send.send(load_model_with(&worker_path, &options, &worker_progress));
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
            Ok(Ok(model)) => Some(ImportOutcome::Loaded(Arc::new(model))),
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
