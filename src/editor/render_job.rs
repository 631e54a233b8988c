//! Render > Render image (F12): a scene camera's picture at a chosen size, rendered on a worker
//! thread exactly as `lantern render` renders it (the GPU renderer, or the f64 reference renderer
//! where no adapter can draw it), so the editor keeps answering. No egui: the window that shows
//! it is in `render_window.rs`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use crate::image_io::LinearImage;
use crate::render::RenderError;
use crate::render::headless::HeadlessRenderer;
use crate::scene::view::SceneView;

/// How a render ended.
pub enum RenderOutcome {
    Done {
        image: LinearImage,
        /// Which renderer drew it ("GPU: llvmpipe (Vulkan)", "f64 reference renderer").
        by: String,
        ms: f64,
    },
    Failed(String),
    Cancelled,
}

/// A render running on its own thread.
pub struct RenderJob {
    pub size: (u32, u32),
    pub camera: String,
    pub started: Instant,
    cancel: Arc<AtomicBool>,
    rows_done: Arc<AtomicU32>,
    /// Whether the reference renderer is drawing it (rows count as progress).
    by_reference: Arc<AtomicBool>,
    done: mpsc::Receiver<RenderOutcome>,
}

impl RenderJob {
    /// Starts rendering `view` at `size` (`camera` names it for the window).
    pub fn start(view: SceneView, size: (u32, u32), camera: String) -> Self {
        let (sender, done) = mpsc::channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let rows_done = Arc::new(AtomicU32::new(0));
        let by_reference = Arc::new(AtomicBool::new(false));
        let (c, r, b) = (cancel.clone(), rows_done.clone(), by_reference.clone());
        std::thread::Builder::new()
            .name("lantern-render".into())
            .spawn(move || {
                let outcome = render(&view, size, &c, &r, &b);
                sender.send(outcome).ok();
            })
            .expect("a thread for the render");
        Self { size, camera, started: Instant::now(), cancel, rows_done, by_reference, done }
    }

    /// The outcome, once the worker finished.
    pub fn poll(&self) -> Option<RenderOutcome> {
        match self.done.try_recv() {
            Ok(outcome) => Some(outcome),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(RenderOutcome::Failed("the render thread stopped".into())),
        }
    }

    /// Asks the worker to stop: the picture it is drawing is thrown away.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// What it is doing, and the fraction done where that is known (the reference renderer's
    /// rows; the GPU draws the picture in one go).
    pub fn status(&self) -> (&'static str, Option<f32>) {
        if self.by_reference.load(Ordering::Relaxed) {
            let rows = self.rows_done.load(Ordering::Relaxed);
            ("tracing with the f64 reference renderer", Some(rows as f32 / self.size.1.max(1) as f32))
        } else {
            ("rendering on the GPU", None)
        }
    }
}

fn render(
    view: &SceneView,
    (width, height): (u32, u32),
    cancel: &AtomicBool,
    rows_done: &AtomicU32,
    by_reference: &AtomicBool,
) -> RenderOutcome {
    let started = Instant::now();
    let reference = |why: String| {
        tracing::warn!("{why}; rendering with the f64 reference renderer instead (slower, same image)");
        by_reference.store(true, Ordering::Relaxed);
        let tracer = crate::reference::Tracer::new(view, width, height);
        let image = tracer.render_with_progress(&|rows| {
            rows_done.store(rows, Ordering::Relaxed);
        });
        (image.to_linear_image(), "f64 reference renderer".to_owned())
    };
    let result = match HeadlessRenderer::new() {
        Ok(mut gpu) => match gpu.render(view, width, height) {
            Ok(image) => Ok((image, format!("GPU: {}", gpu.context.describe()))),
            Err(e @ (RenderError::BadSize { .. } | RenderError::TooManyPixels { .. })) => Ok(reference(e.to_string())),
            Err(e) => Err(e.to_string()),
        },
        Err(RenderError::NoAdapter(e)) => Ok(reference(format!("no GPU adapter can render Lantern's images ({e})"))),
        Err(e) => Err(e.to_string()),
    };
    if cancel.load(Ordering::Relaxed) {
        return RenderOutcome::Cancelled;
    }
    match result {
        Ok((image, by)) => RenderOutcome::Done { image, by, ms: started.elapsed().as_secs_f64() * 1e3 },
        Err(message) => RenderOutcome::Failed(message),
    }
}
